"""torchdoor.apps.sweep: the grid, trial ids, the tables, and a real (tiny) sweep on a local Ray."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import yaml

from torchdoor.apps.sweep import main
from torchdoor.apps.trials import Trial, TrialResult, aggregate, parse_grid, plan_trials
from torchdoor.config import ConfigError
from torchdoor.paths import TASKS_DIR


def test_grid_is_parsed_and_checked() -> None:
    assert parse_grid(["learner.sigma2=30,50", "learner.h=5"]) == [
        ("learner.sigma2", ["30", "50"]),
        ("learner.h", ["5"]),
    ]
    for bad in (["learner.sigma2"], ["=1,2"], ["a=1", "a=2"]):
        with pytest.raises(ConfigError, match="--grid"):
            parse_grid(bad)


def test_trials_are_the_cartesian_product_with_stable_distinct_ids() -> None:
    grid = parse_grid(["learner.sigma2=30,50", "learner.h=5,10"])
    trials = plan_trials(["door", "drawer"], [0, 1], grid, ["learner.decay=0.9"])
    assert len(trials) == 2 * 2 * 2 * 2
    ids = [t.trial_id for t in trials]
    assert len(set(ids)) == len(ids)
    assert ids == [t.trial_id for t in plan_trials(["door", "drawer"], [0, 1], grid,
                                                   ["learner.decay=0.9"])]  # fmt: skip
    assert all(i.startswith(("door-s", "drawer-s")) for i in ids)
    with pytest.raises(ConfigError, match="sigmaa"):
        plan_trials(["door"], [0], parse_grid(["learner.sigmaa=1"]), [])


def test_a_trial_is_named_by_the_settings_it_resolves_to(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """An override that restates a default names the same trial as none; another value, or
    an edited settings file, a new one (a rerun must never reuse a trial of other settings)."""
    from torchdoor.training.settings import DEFAULT_CONFIG, load_config

    default = load_config()
    restated = f"learner.sigma2={default.learner.sigma2}"
    (plain,) = plan_trials(["door"], [0], [], [])
    (same,) = plan_trials(["door"], [0], [], [restated])
    (other,) = plan_trials(["door"], [0], [], ["learner.sigma2=7"])
    assert plain.trial_id == same.trial_id != other.trial_id
    copy = tmp_path / "learn.yaml"
    copy.write_text(DEFAULT_CONFIG.read_text())
    assert plan_trials(["door"], [0], [], [], config=copy)[0].trial_id == plain.trial_id
    copy.write_text(DEFAULT_CONFIG.read_text().replace("sigma2: ", "sigma2: 7 #", 1))
    assert plan_trials(["door"], [0], [], [], config=copy)[0].trial_id == other.trial_id


def test_aggregate_names_the_worst_task_per_setting() -> None:
    def result(task: str, sigma: str, rtl: list[int | None]) -> TrialResult:
        t = Trial(task, task, 0, (("learner.sigma2", sigma),))
        return TrialResult(t, "done", {"rollouts_to_learn": rtl})

    table = aggregate(
        [
            result("door", "30", [1, 2, 3, 2]),
            result("drawer", "30", [1, None, 2, 2]),
            result("door", "50", [4, 5, 6, 5]),
            result("drawer", "50", [1, 1, 2, 1]),
        ],
        ["learner.sigma2"],
    )
    worst = table.split("| setting | worst task |")[1]
    assert "| learner.sigma2=30 | drawer | 75 % |" in worst
    assert "| learner.sigma2=50 | door | 100 % | 5.00 |" in worst


@pytest.mark.slow
@pytest.mark.xdist_group("ray")  # one Ray at a time (ports, sockets) under -n
def test_sweep_on_local_ray_records_failures_and_resumes(tmp_path: Path) -> None:
    """door + a door out of reach, 1 x 1 each, on a local Ray: the reachable trial finishes,
    the other is recorded as failed with its error (exit 1); a rerun skips the finished one."""
    pytest.importorskip("ray")
    far = yaml.safe_load((TASKS_DIR / "door.yaml").read_text())
    far["position"] = [2.5, -0.62, 0.45]
    far_path = tmp_path / "far_door.yaml"
    far_path.write_text(yaml.safe_dump(far))
    out = tmp_path / "sweep"
    args = ["--tasks", "door", str(far_path), "--seeds", "0", "-e", "1", "-r", "1",
            "--workers", "0", "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(args) == 1
    rows = list(csv.DictReader((out / "results.csv").open()))
    by_task = {r["task"]: r for r in rows}
    assert by_task["door"]["status"] == "done" and by_task["door"]["experiments"] == "1"
    assert by_task["far_door"]["status"] == "failed" and by_task["far_door"]["error"]
    assert (out / "trials").is_dir() and (out / "results.md").is_file()
    assert len(list((out / "trials").glob("door-s0-*/summary.json"))) == 1
    assert main(args) == 1  # the failed trial is tried again; the finished one is not
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert {r["task"]: r["node"] for r in rows}["door"] == "(earlier sweep)"


def test_search_space_is_checked_at_once(tmp_path: Path) -> None:
    from torchdoor.apps.search import load_space, score

    good = tmp_path / "space.yaml"
    good.write_text("learner.sigma2: {uniform: [30, 60]}\nlearner.decay: {choice: [0.95, 0.97]}\n")
    assert load_space(good) == {
        "learner.sigma2": ("uniform", [30, 60]),
        "learner.decay": ("choice", [0.95, 0.97]),
    }
    for text, match in (
        ("learner.sigmaa: {uniform: [30, 60]}\n", "sigmaa"),  # unknown key
        ("learner.sigma2: {normal: [30, 60]}\n", "expected one of"),
        ("learner.sigma2: {uniform: [60, 30]}\n", "low < high"),
        ("controller.v_on: {loguniform: [0, 0.1]}\n", "low < high"),
        ("learner.decay: {choice: [0.9, 2.0]}\n", "decay"),  # a value the settings refuse
    ):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(ConfigError, match=match):
            load_space(bad)
    # worst-task success decides; roll-outs only break ties; never learned counts as R + 1
    assert score(1.0, 6.0, 20) > score(0.95, 1.0, 20) > score(0.95, 2.0, 20)
    assert score(0.0, float("inf"), 20) < score(0.0, 20.0, 20)


@pytest.mark.slow
@pytest.mark.xdist_group("ray")  # one Ray at a time (ports, sockets) under -n
def test_search_on_local_ray_tune_writes_one_row_per_setting(tmp_path: Path) -> None:
    space = tmp_path / "space.yaml"
    space.write_text("learner.sigma2: {uniform: [30, 60]}\n")
    out = tmp_path / "search"
    args = ["--tasks", "door", "drawer", "--seeds", "0", "-e", "1", "-r", "1", "--workers", "0"]
    assert main([*args, "--search", str(space), "--samples", "2", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "search.csv").open()))
    assert len(rows) == 2 and {r["status"] for r in rows} <= {"done", "stopped early"}
    assert all(30 <= float(r["learner.sigma2"]) <= 60 for r in rows)
    assert 0 <= float(rows[0]["worst_success"]) <= 1
    assert float(rows[0]["score"]) >= float(rows[1]["score"])  # sorted, best first
    # every evaluated (setting, task, seed) is a normal sweep trial folder
    assert len(list((out / "trials").glob("*/summary.json"))) >= 3
    assert "worst-task success" in (out / "search.md").read_text()


def _scalar_steps(folder: Path) -> dict[str, list[int]]:
    """Every scalar tag's steps as TensorBoard shows them (purged events hidden)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(folder), size_guidance={"scalars": 0})
    acc.Reload()
    return {tag: [e.step for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


@pytest.mark.slow
def test_a_trial_left_by_a_killed_attempt_continues_and_leaves_no_duplicate_curve(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A trial killed after its second roll-out (its folder holds a checkpoint and a partial
    events file), run again: it continues from the checkpoint, ends with the summary of an
    uninterrupted trial, and TensorBoard shows each step once. A folder an attempt left
    before its first checkpoint is cleared."""
    from interrupting import interrupt_simulator_at

    from torchdoor.apps.trials import execute, run_trial

    (trial,) = plan_trials(["door"], [0], [], [], experiments=2, rollouts=3)
    straight = tmp_path / "straight"
    run_trial(trial, 0, str(straight))
    out = tmp_path / "sweep"
    interrupt_simulator_at(monkeypatch, 5)  # the third roll-out's exploration
    with pytest.raises(KeyboardInterrupt):
        run_trial(trial, 0, str(out))
    monkeypatch.undo()
    folder = out / "trials" / trial.trial_id
    assert (folder / "checkpoint.pt").is_file() and not (folder / "summary.json").exists()
    (result,) = execute([trial], out, 0, progress=False, use_ray=False)
    assert result.status == "done"
    expect = (straight / "trials" / trial.trial_id / "summary.json").read_text()
    import json

    got, want = json.loads((folder / "summary.json").read_text()), json.loads(expect)
    for key in ("rollouts_to_learn", "terminal_cost", "greedy_terminal_cost", "outcomes"):
        assert got[key] == want[key]
    steps = _scalar_steps(folder)
    assert steps and all(len(v) == len(set(v)) for v in steps.values()), steps
    # an attempt killed before its first checkpoint: its files go, the trial starts afresh
    stale = out / "trials" / "stale"
    stale.mkdir()
    (stale / "events.out.tfevents.0.stale").write_bytes(b"partial")
    from torchdoor.apps.trials import _clear_attempt

    _clear_attempt(stale)
    assert list(stale.iterdir()) == []


@pytest.mark.slow
@pytest.mark.xdist_group("ray")  # one Ray at a time (ports, sockets) under -n
def test_a_sweep_without_address_leaves_a_running_cluster_alone(tmp_path: Path) -> None:
    """With a cluster up on this machine (``ray start --head --block``, its own RAY_TMPDIR),
    ``torchdoor.apps.sweep`` without ``--address`` starts a local Ray of its own (it used to join
    that cluster and fail: 'num_cpus and num_gpus must not be provided'), and the sweep's
    results record Ray's node id beside the host."""
    import os
    import shutil
    import signal
    import subprocess
    import sys
    import time

    pytest.importorskip("ray")
    ray_bin = shutil.which("ray") or str(Path(sys.executable).parent / "ray")
    import tempfile

    ray_tmp = Path(tempfile.mkdtemp(prefix="rt", dir="/tmp"))  # Ray's sockets need a short path
    env = {**os.environ, "RAY_TMPDIR": str(ray_tmp)}
    cluster = subprocess.Popen(
        [ray_bin, "start", "--head", "--block", "--num-cpus", "1", "--include-dashboard=false"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not (ray_tmp / "ray" / "ray_current_cluster").is_file():
            assert cluster.poll() is None and time.monotonic() < deadline, "no cluster started"
            time.sleep(0.5)
        out = tmp_path / "sweep"
        args = ["--tasks", "door", "--seeds", "0", "-e", "1", "-r", "1", "--workers", "0",
                "--out", str(out), "--no-progress"]  # fmt: skip
        code = subprocess.run(
            [sys.executable, "-m", "torchdoor.sweep", *args], env=env, capture_output=True,
            text=True, timeout=300,
        )  # fmt: skip
        assert code.returncode == 0, code.stderr[-2000:]
        (row,) = list(csv.DictReader((out / "results.csv").open()))
        assert row["status"] == "done" and row["node"] and len(row["node_id"]) > 20
    finally:
        os.killpg(cluster.pid, signal.SIGTERM)
        try:
            cluster.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(cluster.pid, signal.SIGKILL)
        shutil.rmtree(ray_tmp, ignore_errors=True)
