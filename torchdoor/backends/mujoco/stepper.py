"""The MuJoCo inner loop in C (``stepper.c``), compiled on first use, and its ctypes mirror.

:func:`load` compiles ``stepper.c`` against the installed ``mujoco`` package's own headers and
``libmujoco`` (a C compiler is needed; the result is cached under the system's temporary folder,
named by a hash of the source and MuJoCo's version) and returns the library, or None where it
cannot (no compiler: :class:`~torchdoor.backends.mujoco.world.MuJoCoWorlds` then steps in
Python, the same doubles, slower; said once). ``physics.inner_loop`` chooses as for PyBullet:
``auto``, ``plugin`` (the compiled loop or an error), ``python``.
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import mujoco

log = logging.getLogger(__name__)

SOURCE = Path(__file__).with_name("stepper.c")
MAX_JOINTS = 16
_said: set[str] = set()
_lib: dict[str, ctypes.CDLL | None] = {}


class WorldParams(ctypes.Structure):
    """One world's indices and rules: ``TdWorld`` of ``stepper.c``, field for field."""

    _fields_ = [
        ("n", ctypes.c_int),
        ("qadr", ctypes.c_int * MAX_JOINTS),
        ("vadr", ctypes.c_int * MAX_JOINTS),
        ("act", ctypes.c_int * MAX_JOINTS),
        ("guard_on", ctypes.c_int),
        ("onset", ctypes.c_double * MAX_JOINTS),
        ("gdamp", ctypes.c_double * MAX_JOINTS),
        ("opening_q", ctypes.c_int),
        ("opening_v", ctypes.c_int),
        ("handle_q", ctypes.c_int),
        ("handle_v", ctypes.c_int),
        ("opening_jnt", ctypes.c_int),
        ("n_springs", ctypes.c_int),
        ("spring_q", ctypes.c_int * 2),
        ("spring_v", ctypes.c_int * 2),
        ("spring_k", ctypes.c_double * 2),
        ("spring_rest", ctypes.c_double * 2),
        ("latch_enabled", ctypes.c_int),
        ("latched", ctypes.c_int),
        ("threshold", ctypes.c_double),
        ("relatch_below", ctypes.c_double),
        ("play", ctypes.c_double),
        ("lower", ctypes.c_double),
        ("upper", ctypes.c_double),
        ("tool", ctypes.c_int),
        ("grip_body", ctypes.c_int),
        ("weld", ctypes.c_int),
        ("grip", ctypes.c_double * 3),
    ]


def readout_layout(n: int) -> dict[str, slice]:
    """Where each quantity sits in one world's readout row (``torchdoor_mj_readout`` of
    ``stepper.c``) for an arm of ``n`` joints: ``q`` (n) rad, ``qd`` (n) rad/s, ``tool`` (3) m,
    ``quat`` (4) wxyz, ``jacobian`` (6 n, rows linear then angular) base frame, ``grip`` (3) m,
    ``wrench`` (6) N, N m, ``opening``, ``handle`` (1 each)."""
    sizes = [("q", n), ("qd", n), ("tool", 3), ("quat", 4), ("jacobian", 6 * n), ("grip", 3),
             ("wrench", 6), ("opening", 1), ("handle", 1)]  # fmt: skip
    out, start = {}, 0
    for name, size in sizes:
        out[name] = slice(start, start + size)
        start += size
    return out


def readout_size(n: int) -> int:
    """Doubles in one world's readout row for an arm of ``n`` joints."""
    return readout_layout(n)["handle"].stop


class StepperError(RuntimeError):
    """The compiled loop was asked for (``inner_loop: plugin``) and could not be built."""


def _say_once(message: str) -> None:
    if message not in _said:
        _said.add(message)
        log.warning(message)


def _library_file() -> Path:
    root = Path(mujoco.__file__).parent
    return next(root.glob("libmujoco.so*"))


def _build() -> Path:
    """Compile ``stepper.c`` (once per source and MuJoCo version) and return the library."""
    root = Path(mujoco.__file__).parent
    lib = _library_file()
    text = SOURCE.read_bytes()
    key = hashlib.sha1(text + mujoco.__version__.encode()).hexdigest()[:12]
    folder = Path(tempfile.gettempdir()) / "torchdoor-mujoco"
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"stepper-{key}.so"
    if out.is_file():
        return out
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise StepperError("no C compiler (cc) to build the MuJoCo inner loop")
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    cmd = [cc, "-O2", "-ffp-contract=off", "-shared", "-fPIC", str(SOURCE), f"-I{root / 'include'}",
           str(lib), f"-Wl,-rpath,{lib.parent}", "-o", str(tmp)]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise StepperError(f"building the MuJoCo inner loop failed: {res.stderr.strip()[-500:]}")
    os.replace(tmp, out)  # atomic: concurrent workers never load a half-written file
    return out


def load(mode: str = "auto") -> ctypes.CDLL | None:
    """The compiled inner loop for ``mode`` (``auto``/``plugin``/``python``), or None for the
    Python loop (``auto`` says once why). Raises :class:`StepperError` for ``plugin`` when it
    cannot be built."""
    if mode == "python":
        return None
    if mode not in _lib:
        try:
            lib = ctypes.CDLL(str(_build()))
        except (StepperError, OSError) as exc:
            if mode == "plugin":
                raise StepperError(f"{exc}; set physics.inner_loop: python (or auto)") from exc
            _say_once(f"{exc}: the MuJoCo inner loop runs in Python (slower, the same roll-outs)")
            _lib[mode] = None
            return None
        ptr = ctypes.c_void_p
        lib.torchdoor_mj_step_worlds.argtypes = [ptr, ptr, ptr, ptr, ctypes.c_int, ptr, ptr,
                                                 ptr, ptr, ctypes.c_int, ptr]  # fmt: skip
        lib.torchdoor_mj_step_worlds.restype = ctypes.c_int
        lib.torchdoor_mj_readout.argtypes = [ptr, ptr, ctypes.POINTER(WorldParams), ptr]
        lib.torchdoor_mj_readout.restype = ctypes.c_int
        lib.torchdoor_mj_readout_size.argtypes = [ctypes.c_int]
        if lib.torchdoor_mj_world_size() != ctypes.sizeof(WorldParams):
            raise StepperError("stepper.c's TdWorld and stepper.py's WorldParams disagree")
        if any(lib.torchdoor_mj_readout_size(n) != readout_size(n) for n in (6, 7)):
            raise StepperError("stepper.c's readout and stepper.py's readout_layout disagree")
        _lib[mode] = lib
    return _lib[mode]


__all__ = ["MAX_JOINTS", "StepperError", "WorldParams", "load", "readout_layout", "readout_size"]
