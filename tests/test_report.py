"""``python -m torchdoor.report`` over seeds and task folders: statistics, reuse, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from torchdoor.report import main


def test_report_over_two_seeds_writes_table_figure_and_reuses_runs(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    args = ["--tasks", "door", "--seeds", "0", "1", "--experiments", "1", "--rollouts", "1"]
    assert main([*args, "--workers", "0", "--out", str(out)]) == 0
    rows = json.loads((out / "paper_table.json").read_text())
    assert [r["task"] for r in rows] == ["door"]
    row = rows[0]
    assert row["experiments"] == 2 and row["seeds"] == [0, 1]
    lo, hi = row["learned_ci95"]
    assert 0.0 <= lo <= row["learned"] / 2 <= hi <= 1.0
    assert sum(row["misses"].values()) == 2 - row["learned"]
    table = (out / "paper_table.md").read_text()
    assert "| door | " in table and "seeds [0, 1]" in table
    assert (out / "fig_learned_fraction.png").stat().st_size > 1000
    for seed in (0, 1):
        s = json.loads((out / "runs" / f"door-s{seed}" / "summary.json").read_text())
        assert s["seed"] == seed and len(s["outcomes"]) == 1
    # a second call with the same protocol reuses both runs (no summary is rewritten)
    stamp = (out / "runs" / "door-s0" / "summary.json").stat().st_mtime_ns
    assert main([*args, "--workers", "0", "--out", str(out)]) == 0
    assert (out / "runs" / "door-s0" / "summary.json").stat().st_mtime_ns == stamp


def test_report_rejects_an_empty_task_folder(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    empty = tmp_path / "none"
    empty.mkdir()
    assert main(["--tasks", str(empty), "--out", str(tmp_path / "o")]) == 2
    assert "no *.yaml task files" in capsys.readouterr().err
