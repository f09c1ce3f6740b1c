"""Files a run writes and reads back: written atomically, read without executing code.

``policy.pt`` and ``checkpoint.pt`` hold tensors, numbers, strings and nested dicts / lists of
them only, so they are read with ``torch.load(weights_only=True)``: a file that smuggles in any
other pickled object (which could run code on the machine that opens it) is refused with a
:class:`torchdoor.config.ConfigError` naming the file, instead of being executed.
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path
from typing import Any

import torch

from torchdoor.config import ConfigError

POLICY_FORMAT = "torchdoor.policy/2"  # weights, phase tables, sampler, task, config, provenance


def atomic_save(obj: Any, path: Path) -> None:
    """``torch.save`` to ``path`` through a temporary file: readers never see half a file."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def atomic_write_text(text: str, path: Path) -> None:
    """Write ``text`` to ``path`` through a temporary file."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def provenance() -> dict[str, str | None]:
    """What wrote a run file: torchdoor's version and, in a git checkout, its commit."""
    import subprocess

    from torchdoor import __version__

    package = Path(__file__).resolve().parent
    commit: str | None = None
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--show-toplevel", "HEAD"],
            cwd=package,
            capture_output=True,
            text=True,
            timeout=5,
        )
        lines = out.stdout.splitlines()
        # only torchdoor's own checkout: an installed copy inside some other repository
        # (a virtual environment in a project folder) has no commit of torchdoor's
        if (
            out.returncode == 0
            and len(lines) == 2
            and Path(lines[0]).resolve() / "torchdoor" == package
        ):
            commit = lines[1]
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"torchdoor_version": __version__, "git_commit": commit}


def load_tensors(path: Path) -> Any:
    """Read a file written by :func:`atomic_save` (``weights_only=True``: no code runs)."""
    try:
        return torch.load(path, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(
            "refused: holds pickled objects other than tensors and plain containers, which "
            f"could run code when loaded ({first})",
            source=path,
        ) from None
    except (RuntimeError, EOFError, ValueError, KeyError) as exc:  # truncated, not a torch file
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(
            f"cannot be read: truncated or not a torchdoor file ({first})", source=path
        ) from None


__all__ = ["POLICY_FORMAT", "atomic_save", "atomic_write_text", "load_tensors", "provenance"]
