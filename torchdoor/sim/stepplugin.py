"""The inner loop inside PyBullet: torchdoor's step plugin (``plugin/torchdoor_step.cpp``).

The install compiles the plugin (a setuptools extension, ``torchdoor.sim._stepplugin``, built
where a C++ compiler is found). Loaded into a world's client, its pre-tick callback runs what
:func:`torchdoor.sim.world.step_worlds` and :meth:`torchdoor.sim.mechanism.Mechanism.pre_step`
do in Python, before every simulation step: the affine torque law of the inner loop (1)-(2) with
gravity compensation, the speed guard and the torque limits, the mechanism's springs and latch.
Python sends the law once per outer step (:func:`send_law`) and then only calls
``stepSimulation``. The arithmetic is numpy's in numpy's order: the two paths give the same
roll-outs bit for bit (``tests/test_stepplugin.py``).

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

log = logging.getLogger(__name__)

POSTFIX = "_torchdoor_step"
ARM, MECHANISM, LAW, LATCH, QUERY, OFF, LIMITS = 1, 2, 3, 4, 5, 6, 7
MAX_INTS = 128  # PyBullet's B3_MAX_PLUGIN_ARG_SIZE
_said: set[str] = set()


def as_ints(values: np.ndarray | list[float]) -> list[int]:
    """Doubles as the two int32 halves of their bits: PyBullet passes a plugin's float
    arguments as float32, its int arguments exactly."""
    return np.ascontiguousarray(values, dtype=np.float64).view(np.int32).tolist()


class PluginError(RuntimeError):
    """The step plugin was asked for (``inner_loop: plugin``) and does not load."""


def plugin_path() -> Path | None:
    """The compiled plugin (``torchdoor/sim/_stepplugin*.so``), or None where the install
    built none (no compiler)."""
    spec = importlib.util.find_spec("torchdoor.sim._stepplugin")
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


class LawSender:
    """Sends one world's inner-loop law to its plugin (:meth:`send`): the rows of the affine
    law every outer step, the guard and the torque limits only when they change."""

    def __init__(self, client: int, plugin: int) -> None:
        self.client, self.plugin = client, plugin
        self._limits: tuple | None = None

    def send(
        self,
        bias: np.ndarray,
        gain: np.ndarray,
        guard: tuple[np.ndarray, np.ndarray] | None,
        limit: np.ndarray,
        steps: int,
    ) -> None:
        """The law for the next ``steps`` ticks: ``bias`` (n,) N m, ``gain`` (n, 2n), the speed
        guard ``(onset (n,), damping (n,))`` or None, torque limits ``limit`` (n,) N m."""
        n = bias.shape[0]
        onset, damping = guard if guard is not None else (np.zeros(n), np.zeros(n))
        key = (guard is not None, *np.concatenate([onset, damping, limit]).tolist())
        if key != self._limits:
            ints = [LIMITS, int(guard is not None), *as_ints(np.concatenate([onset, damping,
                                                                             limit]))]  # fmt: skip
            if command(self.client, self.plugin, ints) < 0:
                raise PluginError("the step plugin refused the guard and torque limits")
            self._limits = key
        rows = np.concatenate([bias[:, None], gain], axis=1)  # (n, 1 + 2n)
        chunk = max(1, (MAX_INTS - 4) // (2 * rows.shape[1]))
        for first in range(0, n, chunk):
            part = rows[first : first + chunk]
            ints = [LAW, first, part.shape[0], steps, *as_ints(part.ravel())]
            if command(self.client, self.plugin, ints) < 0:
                raise PluginError(f"the step plugin refused the law (rows {first}..)")


__all__ = ["POSTFIX", "LawSender", "PluginError", "as_ints", "command", "load", "plugin_path"]
