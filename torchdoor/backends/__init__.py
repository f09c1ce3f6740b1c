"""The backends: one folder per engine (or real arm), each implementing
:class:`torchdoor.rollout.protocol.Backend`, found by name.

``pybullet`` (:mod:`torchdoor.backends.pybullet`, the default), ``mujoco``
(:mod:`torchdoor.backends.mujoco`, ``pip install mujoco``) and ``franka`` (a real FR3 over
libfranka's protocol, or its twin in franky-sim: :mod:`torchdoor.backends.franka`,
``pip install "torchdoor[franka]"``). A backend is imported only when asked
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
    "franka": "torchdoor.backends.franka.engine:FrankaBackend",
}
"""Backend name -> ``module:class`` of its implementation."""


def get(name: str, **options: Any) -> Any:
    """The backend called ``name`` (a :class:`torchdoor.rollout.protocol.Backend`), built with
    its ``options`` (a real arm's address, say); a :class:`ConfigError` naming the known ones
    otherwise."""
    if name not in BACKENDS:
        raise ConfigError(f"unknown backend {name!r}; known: {', '.join(sorted(BACKENDS))}")
    module, cls = BACKENDS[name].split(":")
    try:
        cls_ = getattr(importlib.import_module(module), cls)
    except ImportError as exc:
        raise ConfigError(
            f"the {name} backend needs a package that is not installed ({exc.name}): "
            f"pip install {exc.name}"
        ) from None
    return cls_(**options)


__all__ = ["BACKENDS", "get"]
