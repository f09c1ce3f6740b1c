"""The inner loop inside PyBullet: torchdoor's step plugin (``plugin/torchdoor_step.cpp``).

The install compiles the plugin (a setuptools extension,
``torchdoor.backends.pybullet._stepplugin``, built where a C++ compiler is found). Loaded into a
world's client, its pre-tick callback runs what
:func:`torchdoor.backends.pybullet.world.step_worlds` and
:meth:`torchdoor.backends.pybullet.mechanism.Mechanism.pre_step` do in Python, before every
simulation step: the affine torque law of the inner loop (1)-(2) with gravity compensation, the
speed guard and the torque limits, the mechanism's springs and latch. Python writes the law once
per outer step into a mailbox the plugin reads (:class:`Mailbox`, a numpy array shared with the
physics server, which runs in this process), then only calls ``stepSimulation``, and reads the
state after the step back from the mailbox with one command
(:meth:`torchdoor.backends.pybullet.world.World.after_step`). The arithmetic is numpy's in numpy's
order: the two paths give the same roll-outs bit for bit (``tests/test_stepplugin.py``).

``PhysicsSettings.inner_loop`` chooses: ``auto`` (the plugin where it loads, the Python loop
otherwise, said once), ``plugin`` (an error where it does not load), ``python``.
"""

from __future__ import annotations

import ctypes
import importlib.util
import logging
import os
from pathlib import Path

import numpy as np
import pybullet as pb

from torchdoor.backends.pybullet.layout import MAILBOX, READ, Command

log = logging.getLogger(__name__)

POSTFIX = "_torchdoor_step"
_said: set[str] = set()


def as_ints(values: np.ndarray | list[float]) -> list[int]:
    """Doubles as the two int32 halves of their bits: PyBullet passes a plugin's float
    arguments as float32, its int arguments exactly."""
    return np.ascontiguousarray(values, dtype=np.float64).view(np.int32).tolist()


class PluginError(RuntimeError):
    """The step plugin was asked for (``inner_loop: plugin``) and does not load."""


def plugin_path() -> Path | None:
    """The compiled plugin (``torchdoor/backends/pybullet/_stepplugin*.so``), or None where the
    install built none (no compiler)."""
    spec = importlib.util.find_spec("torchdoor.backends.pybullet._stepplugin")
    if spec is None or spec.origin is None:
        return None
    path = Path(spec.origin)
    return path if path.is_file() else None


def _say_once(message: str) -> None:
    if message not in _said:
        _said.add(message)
        log.warning(message)


def _pybullet_symbols_global() -> None:
    """Make PyBullet's C API visible to the plugin: Python loaded ``pybullet*.so`` with
    RTLD_LOCAL, and PyBullet opens plugins with RTLD_NOW, so their ``b3*`` calls must resolve
    against symbols already in the global scope (promoting the loaded library there)."""
    mode = getattr(os, "RTLD_NOLOAD", 4) | ctypes.RTLD_GLOBAL
    ctypes.CDLL(pb.__file__, mode=mode)


def load(client: int, mode: str) -> int | None:
    """Load the plugin into ``client`` for ``mode`` (``auto``/``plugin``/``python``); its id,
    or None for the Python inner loop (``auto`` says once why). Raises :class:`PluginError` for
    ``plugin`` when it does not load."""
    if mode == "python":
        return None
    path = plugin_path()
    if path is None:
        why = "the step plugin is not built (no C++ compiler at install time)"
    else:
        _pybullet_symbols_global()
        pid = pb.loadPlugin(str(path), POSTFIX, physicsClientId=client)
        if pid >= 0:
            return pid
        why = f"PyBullet did not load the step plugin {path}"
    if mode == "plugin":
        raise PluginError(f"{why}; set physics.inner_loop: python (or auto)")
    _say_once(f"{why}: the inner loop runs in Python (slower, the same roll-outs)")
    return None


def command(client: int, plugin: int, ints: list[int]) -> int:
    """One plugin command (see ``torchdoor_step.cpp``); its result (< 0: malformed)."""
    return pb.executePluginCommand(plugin, "", ints, [], client)


def box_doubles(n: int) -> int:
    """Length of the mailbox of an arm of ``n`` joints (:data:`~.layout.MAILBOX`)."""
    return MAILBOX.length(n)


class Mailbox:
    """One world's exchange with its plugin: a numpy array of doubles the plugin reads the law
    from and writes the state into (layout in ``torchdoor_step.cpp``). PyBullet's physics
    server runs in this process (DIRECT or GUI), so the plugin takes the array's address once;
    this object keeps the array alive for as long as the client lives.

    Args:
        client, plugin: the world's client and its loaded plugin (the arm already set).
        n: the arm's joints.
    """

    def __init__(self, client: int, plugin: int, n: int) -> None:
        self.client, self.plugin, self.n = client, plugin, n
        self._limits: tuple | None = None
        self.array = np.zeros(box_doubles(n))
        at = MAILBOX.slices(n)
        self._bias = self.array[at["bias"]]
        self._gain = self.array[at["gain"]].reshape(n, 2 * n)
        self.pre_q, self.pre_qd = self.array[at["pre_q"]], self.array[at["pre_qd"]]
        self.after = self.array[MAILBOX.offset(READ.names[0], n) :]  # what READ writes
        self.fields = {name: self.after[s] for name, s in READ.slices(n).items()}
        address = np.array([self.array.ctypes.data], dtype=np.uint64).view(np.int32).tolist()
        if command(client, plugin, [Command.BOX, *address, self.array.size]) < 0:
            raise PluginError("the step plugin refused the mailbox")

    def send_law(
        self,
        bias: np.ndarray,
        gain: np.ndarray,
        guard: tuple[np.ndarray, np.ndarray] | None,
        limit: np.ndarray,
        steps: int,
    ) -> None:
        """The law for the next ``steps`` ticks: ``bias`` (n,) N m, ``gain`` (n, 2n), the speed
        guard ``(onset (n,), damping (n,))`` or None, torque limits ``limit`` (n,) N m (the
        guard and the limits are sent only when they change)."""
        n = self.n
        onset, damping = guard if guard is not None else (np.zeros(n), np.zeros(n))
        key = (guard is not None, *np.concatenate([onset, damping, limit]).tolist())
        if key != self._limits:
            ints = [Command.LIMITS, int(guard is not None), *as_ints(np.concatenate([onset, damping,
                                                                             limit]))]  # fmt: skip
            if command(self.client, self.plugin, ints) < 0:
                raise PluginError("the step plugin refused the guard and torque limits")
            self._limits = key
        self._bias[:] = bias
        self._gain[:] = gain
        if command(self.client, self.plugin, [Command.LAW, steps]) < 0:
            raise PluginError("the step plugin refused the law")

    def read(self, tool_link: int, grip_link: int, constraint: int | None) -> dict[str, np.ndarray]:
        """The state after the latest step by :data:`~.layout.READ`'s names (views into the
        mailbox, overwritten by the next read): ``opening``, ``handle``, ``tool``,
        ``grip_origin``, ``grip_quat``, ``q``, ``qd``, ``reaction`` (zeros without a
        constraint), ``latched``."""
        ints = [Command.READ, tool_link, grip_link, -1 if constraint is None else constraint]
        if command(self.client, self.plugin, ints) < 0:
            raise PluginError("the step plugin could not read the state")
        return self.fields


__all__ = [
    "POSTFIX",
    "Mailbox",
    "PluginError",
    "as_ints",
    "box_doubles",
    "command",
    "load",
    "plugin_path",
]
