"""Run files are read back without executing code (``weights_only``), written atomically."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from torchdoor.config import ConfigError
from torchdoor.replay import load_policy
from torchdoor.storage import atomic_save, load_tensors

RAN: list[str] = []


def _mark_ran(tag: str) -> None:
    RAN.append(tag)


class _Smuggled:
    """An object whose unpickling calls a function: what a hostile policy file would carry."""

    def __reduce__(self):  # type: ignore[no-untyped-def]
        return (_mark_ran, ("smuggled code ran",))


def test_plain_run_file_round_trips(tmp_path: Path) -> None:
    data = {"format": "torchdoor.policy/2", "weights": torch.randn(2, 3, 4), "rtl": [1, None]}
    atomic_save(data, tmp_path / "policy.pt")
    back = load_tensors(tmp_path / "policy.pt")
    assert torch.equal(back["weights"], data["weights"]) and back["rtl"] == [1, None]
    assert not (tmp_path / "policy.pt.tmp").exists()


def test_policy_file_with_a_smuggled_object_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "policy.pt"
    torch.save({"weights": torch.zeros(1, 3, 10), "task": _Smuggled()}, path)
    RAN.clear()
    with pytest.raises(ConfigError, match="refused") as info:
        load_policy(path)
    assert str(path) in str(info.value)
    assert RAN == []  # nothing in the file was executed
    # the same file, loaded the unsafe way, does run it: the test would catch a regression
    torch.load(path, weights_only=False)
    assert RAN == ["smuggled code ran"]
