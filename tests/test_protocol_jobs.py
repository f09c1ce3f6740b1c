"""``benchmarks/protocol.py --jobs``: records run side by side in processes of their own are
the records run one after another (each experiment's noise is its own; the layout changes no
bit), and the table lists them in the order asked."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

PROTOCOL = Path(__file__).resolve().parents[1] / "benchmarks" / "protocol.py"


def _records(out: Path, *layout: str) -> tuple[dict[str, dict], str]:
    cmd = [sys.executable, str(PROTOCOL), "--backend", "mujoco", "--tasks", "door", "drawer",
           "--seeds", "0", "-e", "2", "-r", "2", "--out", str(out), *layout]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    records = {}
    for path in sorted(out.glob("*.json")):
        rec = json.loads(path.read_text())
        rec.pop("wall_time_s")
        records[path.name] = rec
    return records, done.stdout


def test_records_run_as_jobs_are_the_records_run_in_turn(tmp_path: Path) -> None:
    in_turn, _ = _records(tmp_path / "turn", "--workers", "1")
    as_jobs, log = _records(tmp_path / "jobs", "--workers", "0", "--jobs", "2")
    assert sorted(in_turn) == ["door-s0.json", "drawer-s0.json"]
    assert as_jobs == in_turn
    learned = log.split("final greedy")[0]  # the learning table, before the wrench figures'
    rows = [line.split("|")[1].strip() for line in learned.splitlines() if line.startswith("| d")]
    assert rows == ["door", "drawer"]
