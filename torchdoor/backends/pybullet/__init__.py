"""The PyBullet backend (:mod:`~torchdoor.backends.pybullet.engine`).

Importing this package loads PyBullet without the ``pybullet build time: ...`` line its C code
prints at its first connection (to standard output or error): the package connects once
(``DIRECT``) and disconnects while file descriptors 1 and 2 point at the null device, and
flushes C's buffer there, so that a command's first line is its own. ``pb`` is the module.
"""

from __future__ import annotations

import contextlib
import os
import sys


def _import_quietly():  # type: ignore[no-untyped-def]
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no standard streams to silence
        import pybullet

        return pybullet
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.dup2(null, 2)
        os.close(null)
        import pybullet

        with contextlib.suppress(Exception):  # the first connection prints the line
            pybullet.disconnect(pybullet.connect(pybullet.DIRECT))
        _flush_c_stdout()  # the line sits in C's buffer until flushed: to the null device
        return pybullet
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


def _flush_c_stdout() -> None:
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None).fflush(None)


pb = _import_quietly()

__all__ = ["pb"]
