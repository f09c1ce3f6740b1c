"""Test helper: a simulator that is interrupted (Ctrl-C) at its n-th call, for resume tests."""

from __future__ import annotations

import pytest

from torchdoor.backends.workers import BatchedSimulator


def interrupt_simulator_at(monkeypatch: pytest.MonkeyPatch, call: int) -> None:
    """Make ``BatchedSimulator.run`` raise KeyboardInterrupt at its ``call``-th call (1-based,
    counted from now); ``monkeypatch.undo()`` or the test's end restores it."""
    original, calls = BatchedSimulator.run, {"n": 0}

    def interrupting(self, plan):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] == call:
            raise KeyboardInterrupt
        return original(self, plan)

    monkeypatch.setattr(BatchedSimulator, "run", interrupting)
