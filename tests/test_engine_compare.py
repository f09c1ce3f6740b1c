"""``benchmarks/engine_compare.py``: two folders of protocol records, experiment by experiment."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from engine_compare import compare, load_records, main


def _write(folder: Path, robot: str, task: str, seed: int, rtl: list[int | None]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    rec = {"task": task, "robot": robot, "seed": seed, "rollouts_to_learn": rtl}
    (folder / f"{task}-{robot}-s{seed}.json").write_text(json.dumps(rec))


def test_cells_are_paired_by_experiment_and_judged_against_the_tolerance(tmp_path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    base = [1, 2, 3, 4, 2, 1, 5, 2, 3, 1] * 4
    for s in (0, 1):
        _write(a, "iiwa", "door", s, base)
        _write(b, "iiwa", "door", s, [x + 1 for x in base])  # one roll-out slower, every time
        _write(a, "iiwa", "flap", s, base)
        _write(b, "iiwa", "flap", s, base)  # the same
        _write(a, "panda", "drawer", s, base)
        _write(b, "panda", "drawer", s, [x + (3 if i % 4 == 0 else 0) for i, x in enumerate(base)])
    _write(a, "panda", "drawer", 2, base)  # in one folder only
    rows, lonely = compare(load_records(a), load_records(b), resamples=2000)
    by = {(r.arm, r.task): r for r in rows}
    assert lonely == [("panda", "drawer", 2)]
    door = by[("iiwa", "door")]
    assert door.seeds == (0, 1) and door.units_a == door.units_b == 80
    assert (door.difference, door.lower, door.upper) == pytest.approx((1.0, 1.0, 1.0))
    assert door.verdict(0.5) == "beyond"
    assert by[("iiwa", "flap")].verdict(0.5) == "within"
    drawer = by[("panda", "drawer")]  # +3 on every fourth experiment: +0.75 on average, noisy
    assert drawer.difference == pytest.approx(0.75)
    assert drawer.lower < 0.5 < drawer.upper and drawer.verdict(0.5) == "undecided"


def test_the_cli_prints_the_table_and_refuses_unpairable_records(tmp_path, capsys) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    _write(a, "lwr4", "door", 0, [1, 2, None])
    _write(b, "lwr4", "door", 0, [1, 3, 2])
    main([str(a), str(b), "--names", "pybullet", "mujoco", "--resamples", "500"])
    out = capsys.readouterr().out
    assert "| lwr4 | door | 0 | 2/3, 1.50 | 3/3, 2.00 |" in out
    assert "learned pybullet 2/3, mujoco 3/3" in out
    _write(b, "lwr4", "door", 0, [1, 3])
    with pytest.raises(SystemExit, match="cannot be paired"):
        main([str(a), str(b)])
    with pytest.raises(SystemExit, match="not a folder"):
        main([str(a), str(tmp_path / "missing")])


def test_records_against_a_report_page_use_the_unpaired_interval(tmp_path, capsys) -> None:
    page = tmp_path / "results.md"
    page.write_text(
        "| robot | task | learned | 95 % CI | roll-outs to learn (95 % CI) | p90 |\n"
        "|---|---|---|---|---|---|\n"
        "| lwr4 | door | 4/4 | 51–100 % | 2.00 (1.02–2.98) | 3 |\n"
        "| panda | flap | 4/4 | 51–100 % | 1.50 (1.00–2.00) | 2 |\n"
    )
    b = tmp_path / "b"
    _write(b, "lwr4", "door", 5, [1, 2, 3, 2])
    _write(b, "lwr4", "door", 6, [4, None, 2, 2])
    _write(b, "iiwa", "door", 5, [1, 1, 1, 1])  # not on the page
    main(["--table", str(page), str(b), "--names", "table", "mujoco"])
    captured = capsys.readouterr()
    xs = [1, 2, 3, 2, 4, 2, 2]
    mean = sum(xs) / len(xs)
    se_b = (sum((x - mean) ** 2 for x in xs) / (len(xs) - 1)) ** 0.5 / len(xs) ** 0.5
    half = 1.96 * ((0.98 / 1.96) ** 2 + se_b**2) ** 0.5
    d = mean - 2.0
    assert f"| lwr4 | door | 5 6 | 4/4, 2.00 | 7/8, {mean:.2f} |" in captured.out
    assert f"{d:+.2f} ({d - half:+.2f} to {d + half:+.2f})" in captured.out
    assert "skipped iiwa door: not on" in captured.err
    with pytest.raises(SystemExit, match="as a folder of records or as --table"):
        main([str(b), str(b), "--table", str(page)])
