"""The backends: one folder per engine (or real arm), each implementing
:class:`torchdoor.rollout.protocol.Backend`, found by name.

``pybullet`` (:mod:`torchdoor.backends.pybullet`, the default) and ``mujoco``
(:mod:`torchdoor.backends.mujoco`, ``pip install mujoco``). A backend is imported only when asked
for, so a command that uses one engine never loads another; :mod:`torchdoor.backends.workers`
runs any backend's worlds in worker processes.
"""

from __future__ import annotations

import importlib
from typing import Any

from torchdoor.config import ConfigError

BACKENDS: dict[str, str] = {
    "pybullet": "torchdoor.backends.pybullet.engine:PyBulletBackend",
    "mujoco": "torchdoor.backends.mujoco.engine:MuJoCoBackend",
}
"""Backend name -> ``module:class`` of its implementation."""


def get(name: str) -> Any:
    """The backend called ``name`` (a :class:`torchdoor.rollout.protocol.Backend`); a
    :class:`ConfigError` naming the known ones otherwise."""
    if name not in BACKENDS:
        raise ConfigError(f"unknown backend {name!r}; known: {', '.join(sorted(BACKENDS))}")
    module, cls = BACKENDS[name].split(":")
    try:
        return getattr(importlib.import_module(module), cls)()
    except ImportError as exc:
        raise ConfigError(
            f"the {name} backend needs a package that is not installed ({exc.name}): "
            f"pip install {exc.name}"
        ) from None


__all__ = ["BACKENDS", "get"]
