"""Run files are read back without executing code (``weights_only``), written atomically."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from torchdoor.apps.replay import load_policy
from torchdoor.config import ConfigError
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


@pytest.mark.parametrize(
    ("cut", "match"), [("half", "cannot be read"), ("empty", "cannot be read"), ("text", "refused")]
)
def test_truncated_or_foreign_file_is_refused_with_its_name(
    tmp_path: Path, cut: str, match: str
) -> None:
    path = tmp_path / "checkpoint.pt"
    atomic_save({"weights": torch.zeros(100)}, path)
    data = path.read_bytes()
    path.write_bytes({"half": data[: len(data) // 2], "empty": b"", "text": b"not torch"}[cut])
    with pytest.raises(ConfigError, match=match) as info:
        load_tensors(path)
    assert str(path) in str(info.value)


def test_provenance_names_only_torchdoors_own_commit(tmp_path: Path) -> None:
    """A copy of the package inside some other git repository (an installed torchdoor in a
    project's virtual environment) records no commit rather than that repository's."""
    import shutil
    import subprocess
    import sys

    import torchdoor

    site = tmp_path / "project" / "venv" / "site-packages"
    shutil.copytree(Path(torchdoor.__file__).parent, site / "torchdoor")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(["git", "init", "-q", str(tmp_path / "project")], check=True)
    subprocess.run([*git, "commit", "-q", "--allow-empty", "-m", "x"], cwd=tmp_path / "project",
                   check=True)  # fmt: skip
    code = "from torchdoor.storage import provenance; print(provenance()['git_commit'])"
    out = subprocess.run([sys.executable, "-c", code], cwd=site, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "None"


def test_replay_refuses_a_policy_file_of_another_format(tmp_path: Path) -> None:
    path = tmp_path / "policy.pt"
    atomic_save({"format": "torchdoor.policy/1", "weights": torch.zeros(1, 3, 10)}, path)
    with pytest.raises(ConfigError, match="policy/1") as info:
        load_policy(path)
    assert str(path) in str(info.value)
