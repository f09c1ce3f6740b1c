"""The backends: one folder per engine (or real arm), each implementing
:class:`torchdoor.rollout.protocol.Backend`, found by name.

``pybullet`` (:mod:`torchdoor.backends.pybullet`) is the one this release ships. A backend is
imported only when asked for, so a command that uses one engine never loads another.
"""

from __future__ import annotations

import importlib
from typing import Any

from torchdoor.config import ConfigError

BACKENDS: dict[str, str] = {"pybullet": "torchdoor.backends.pybullet.engine:PyBulletBackend"}
"""Backend name -> ``module:class`` of its implementation."""


def get(name: str) -> Any:
    """The backend called ``name`` (a :class:`torchdoor.rollout.protocol.Backend`); a
    :class:`ConfigError` naming the known ones otherwise."""
    if name not in BACKENDS:
        raise ConfigError(f"unknown backend {name!r}; known: {', '.join(sorted(BACKENDS))}")
    module, cls = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module), cls)()


__all__ = ["BACKENDS", "get"]
