"""What a command prints is its own: no PyBullet banner before (or after) it."""

from __future__ import annotations

import subprocess
import sys

import pytest


@pytest.mark.parametrize(
    "args",
    [
        ["torchdoor.check", "--tasks", "door"],
        ["torchdoor.learn", "--task", "no_such_task"],  # a one-line error, nothing before it
    ],
)
def test_no_pybullet_banner(args: list[str]) -> None:
    res = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True)
    assert "build time" not in res.stdout + res.stderr
    first = (res.stdout or res.stderr).splitlines()[0]
    assert first.startswith(("lwr4:", "error:")), first
