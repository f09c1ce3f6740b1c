"""``python -m torchdoor.report`` over seeds and task folders: statistics, reuse, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from torchdoor.apps.report import main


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
    # the sweep's layout and tables: one trial folder per seed, results.csv / results.md
    trials = sorted((out / "trials").iterdir())
    assert [t.name.split("-")[:2] for t in trials] == [["door", "s0"], ["door", "s1"]]
    for seed, folder in enumerate(trials):
        s = json.loads((folder / "summary.json").read_text())
        assert s["seed"] == seed and len(s["outcomes"]) == 1
        assert len(s["terminal_cost"]) == 1 and len(s["terminal_cost"][0]) == 1  # R x E
    csv_rows = (out / "results.csv").read_text().splitlines()
    assert len(csv_rows) == 3 and csv_rows[0].startswith("task,seed,")
    assert "| door |" in (out / "results.md").read_text()
    from PIL import Image

    for fig in ("fig_learned_fraction.png", "fig2_terminal_cost.png", "fig4_force_profiles.png"):
        with Image.open(out / fig) as image:  # readable at its own size, as a learn run's
            assert image.width >= 800, (fig, image.size)
    # the force columns: the final greedy roll-outs' figures, one value per experiment
    assert "peak force (N)" in table and "time to open (s)" in table
    # the median of both experiments' peak grip force (two values: their mean), from the trials
    peaks = [json.loads((t / "summary.json").read_text())["peak_force"][0] for t in trials]
    effort = row["final_greedy_effort"]
    assert effort["peak_force"]["median"] == pytest.approx(sum(peaks) / 2)
    assert 0.0 < effort["peak_force"]["median"] <= effort["peak_force"]["p90"] <= max(peaks)
    # the final greedy roll-outs' time to open, s (the episode's length where one did not)
    assert 0.0 < effort["time_to_open"]["median"] <= 6.0
    # the commanded wrench is capped at f_max = 40 N (the grip's force is not: the arm's own
    # inertia and damping act there too)
    assert effort["commanded_peak_force"]["p90"] <= 40.0 + 1e-3
    # a second call with the same protocol reuses both trials (no summary is rewritten), and
    # writes the page: command, commit, the table, the figure beside it
    stamp = (trials[0] / "summary.json").stat().st_mtime_ns
    page = tmp_path / "docs" / "results.md"
    assert main([*args, "--workers", "0", "--out", str(out), "--page", str(page)]) == 0
    assert (trials[0] / "summary.json").stat().st_mtime_ns == stamp
    text = page.read_text()
    assert "python -m torchdoor.report --tasks door --seeds 0 1" in text and "| door | " in text
    assert "](results_learned_fraction.png)" in text
    # the commit each trial recorded (None outside a git checkout of torchdoor's)
    commit = json.loads((trials[0] / "summary.json").read_text())["git_commit"]
    assert f"at torchdoor commit {str(commit)[:7]} " in text
    assert (page.parent / "results_learned_fraction.png").stat().st_size > 1000
    # another protocol (2 roll-outs) makes other trials, beside the first two
    assert main([*args[:-1], "2", "--workers", "0", "--out", str(out)]) == 0
    assert len(list((out / "trials").iterdir())) == 4


def test_report_rejects_an_empty_task_folder(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    empty = tmp_path / "none"
    empty.mkdir()
    assert main(["--tasks", str(empty), "--out", str(tmp_path / "o")]) == 2
    assert "no *.yaml task files" in capsys.readouterr().err


def test_report_records_a_failing_trial_and_tables_the_others(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """In-process trials (no Ray): a mechanism the arm cannot reach fails its trial with the
    grasp error; the report still tables the task that ran and exits 1."""
    from torchdoor.paths import TASKS_DIR

    far = tmp_path / "far_door.yaml"  # the door moved 3 m in front of the robot
    lines = (TASKS_DIR / "door.yaml").read_text().splitlines()
    far.write_text(
        "\n".join("position: [3.0, 0.0, 0.9]" if ln.startswith("position:") else ln for ln in lines)
    )
    out = tmp_path / "rep"
    args = ["--tasks", "door", str(far), "--experiments", "1", "--rollouts", "1", "--workers", "0"]
    assert main([*args, "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "failed: far_door-s0-" in err and "cannot reach the grip point" in err
    rows = json.loads((out / "paper_table.json").read_text())
    assert [r["task"] for r in rows] == ["door"]
    assert "failed" in (out / "results.csv").read_text()
