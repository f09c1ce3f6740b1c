"""The paper's protocol over seeds without TensorBoard or run folders (the numbers of
``torchdoor.apps.report``, faster): learned k / n, roll-outs to learn, misses by kind, per task.

Runs every task (names of ``configs/tasks``, YAML files, or folders of them) at every seed with
E experiments x R roll-outs through :func:`torchdoor.apps.run.run` (no TensorBoard), keeps one
JSON record per (task, seed) in ``--out`` (a rerun skips finished ones), and prints per task:

* learned k / n with its 95 % Wilson interval ("learned" = the greedy policy succeeds after some
  roll-out and in every greedy evaluation after it, the README's "roll-outs to learn");
* mean roll-outs to learn with a 95 % t-interval, and the 90th percentile, where an experiment
  that never learned counts as R + 1 in the percentile;
* misses by kind: ``never opened`` (no roll-out, exploring or greedy, reached the target),
  ``opened, not learned`` (exploration succeeded, greedy never did), ``learned, lost`` (greedy
  succeeded at some point but not to the end);
* wall time per (task, seed);
* how hard the learned policies push: median and 90th percentile over experiments of the final
  greedy roll-out's peak and RMS force, force against the motion, force rate (smoothness) and
  peak torque (:mod:`torchdoor.effort`).

Each record also keeps, per roll-out and experiment, the exploring roll-out's success, final
opening and time to the target, and the greedy roll-out's success and final opening: what the
README's diagnoses of slow and missed experiments are read from.

With ``--diagnose N`` it then splits every experiment that learned after more than N
roll-outs, or never, into two stages: ``search`` (the roll-outs up to and including its first
exploring success: exploration has not yet opened the mechanism) and ``carry`` (the roll-outs
after it until the greedy policy has learned), and counts the carry stage's failed greedy
roll-outs that ended within 10 % of the target (a policy that does the motion but runs out of
time) — per task, then one line per such experiment.

    python benchmarks/protocol.py --tasks door cabinet_door --seeds 0 1 2 3 4 --out /tmp/p
    python benchmarks/protocol.py --tasks configs/tasks/variants --seeds 0 1 -e 10
    python benchmarks/protocol.py --robot iiwa --tasks knob_door --out /tmp/p --diagnose 6
    python benchmarks/protocol.py --backend mujoco --jobs 2 --workers 0 --out /tmp/p

With ``--jobs N`` the (task, seed) records run N at a time, each in a process of its own (with
``--workers 0``, its E worlds batched in that process: one torch outer step for all of them,
what MuJoCo's cheap physics step is fastest with). Every record is the same whatever runs
beside it (each experiment has its own noise stream; the worker layout changes no bit).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any


def classify(learner: Any) -> list[str]:
    """Per experiment: ``learned`` or its miss kind (:func:`torchdoor.stats.miss_kind`)."""
    import torch

    from torchdoor.stats import miss_kind

    _, greedy = learner.greedy_success_matrix()
    explore = torch.stack([h.success for h in learner.history])  # (R, E)
    return [
        miss_kind(r, greedy[:, e].tolist(), explore[:, e].tolist())
        for e, r in enumerate(learner.rollouts_to_learn())
    ]


def run_one(
    task_arg: str, seed: int, args: argparse.Namespace, out: Path, shared: Any = None
) -> dict[str, Any]:
    """One (task, seed) record, or the one already in ``out``. ``shared``: a
    :class:`torchdoor.backends.workers.SharedSimulator` whose workers every record
    reuses."""
    import tempfile

    from torchdoor.apps.run import run
    from torchdoor.robots import DEFAULT_ROBOT, load_robot
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.settings import DEFAULT_CONFIG, load_config

    task = load_task(task_arg)
    robot = load_robot(args.robot)
    arm = "" if robot.name == DEFAULT_ROBOT else f"-{robot.name}"
    path = out / f"{task.name}{arm}-s{seed}.json"
    if path.is_file():
        return json.loads(path.read_text())
    config = load_config(
        args.config or DEFAULT_CONFIG, [*args.set, f"learner.rollouts={args.rollouts}"]
    )
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        res = run(
            task,
            config,
            args.experiments,
            args.workers,
            seed,
            Path(tmp),
            progress=False,
            tensorboard=False,
            figures=False,  # the folder is discarded
            simulator=shared,
            robot=robot,
            **({"backend": args.backend} if args.backend != "pybullet" else {}),
        )
    kinds = classify(res.learner)
    h = res.learner.history
    record = {
        "task": task.name,
        "robot": robot.name,
        "backend": args.backend,
        "seed": seed,
        "rollouts_to_learn": res.learner.rollouts_to_learn(),
        "kinds": kinds,
        "explore_success_rate": [float(r.success.float().mean()) for r in h],
        # (R, E) per roll-out and experiment, for diagnosis
        "explore_success": [r.success.int().tolist() for r in h],
        "explore_opening": [[round(float(x), 4) for x in r.opening] for r in h],
        # s from the roll-out's start to the target (the episode length where not reached)
        "explore_time_to_open": [[round(float(x), 2) for x in r.time_to_open] for r in h],
        "greedy_success": [
            r.greedy["success"].int().tolist() if r.greedy is not None else None for r in h
        ],
        # the greedy roll-out's final opening (rad or m): how close a failed one came
        "greedy_opening": [
            [round(float(x), 4) for x in r.greedy["opening"]] if r.greedy is not None else None
            for r in h
        ],
        # the mechanism's own largest opening (its joint), for the arm-only progress's check
        "explore_mechanism_opening": [[round(float(x), 4) for x in r.mechanism_opening] for r in h],
        "greedy_mechanism_opening": [
            [round(float(x), 4) for x in r.greedy["mechanism_opening"]]
            if r.greedy is not None
            else None
            for r in h
        ],
        "target": task.target,
        "explore_faults": int(sum(int((r.fault != 0).sum()) for r in h)),
        # the same by kind (torchdoor.interface.FAULT_NAMES): {name: count}
        "explore_fault_kinds": fault_kinds(h),
        # each experiment's final greedy roll-out: peak / RMS force, ... (torchdoor.effort)
        "final_greedy_effort": res.summary["final_greedy_effort"],
        "wall_time_s": time.monotonic() - t0,
    }
    path.write_text(json.dumps(record))
    return record


def fault_kinds(history: list[Any]) -> dict[str, int]:
    """How many exploration roll-outs of ``history`` (the learner's cycles) ended in each kind
    of fault, by :data:`torchdoor.interface.FAULT_NAMES` (kinds that never occurred left out)."""
    from torchdoor.interface import FAULT_NAMES

    counts: dict[str, int] = {}
    for r in history:
        for code in r.fault.tolist():
            if code != 0:
                name = FAULT_NAMES.get(int(code), f"fault {int(code)}")
                counts[name] = counts.get(name, 0) + 1
    return counts


@dataclass(frozen=True)
class SlowExperiment:
    """One slow or missed experiment, read from its record's per-roll-out rows.

    Attributes:
        seed, experiment: where it is.
        learned_at: roll-outs to learn (None: never).
        first_success: 1-based roll-out of its first exploring success (None: none).
        search, carry: roll-outs in each stage (see the module docstring).
        greedy_fail: failed greedy roll-outs in the carry stage.
        greedy_close: of those, the ones that ended within ``close`` of the target.
        first_open_time: s at which the first exploring success reached the target.
    """

    seed: int
    experiment: int
    learned_at: int | None
    first_success: int | None
    search: int
    carry: int
    greedy_fail: int
    greedy_close: int
    first_open_time: float | None


def slow_experiments(
    record: dict[str, Any], target: float, slow: int, close: float
) -> list[SlowExperiment]:
    """The experiments of one record that learned after more than ``slow`` roll-outs or never.

    ``target`` is the task's success opening (rad or m); ``close`` a fraction of it.
    """
    R = len(record["explore_success"])
    out = []
    for e, learned_at in enumerate(record["rollouts_to_learn"]):
        if learned_at is not None and learned_at <= slow:
            continue
        explore = [row[e] for row in record["explore_success"]]
        first = next((i + 1 for i, ok in enumerate(explore) if ok), None)
        end = R if learned_at is None else learned_at
        search = end if first is None else min(first, end)
        carry = end - search
        fails = close_ = 0
        if first is not None:
            for i in range(first - 1, end):  # the greedy after roll-outs first .. end
                ok = record["greedy_success"][i]
                if ok is None or ok[e]:
                    continue
                fails += 1
                close_ += record["greedy_opening"][i][e] >= (1.0 - close) * target
        t_open = None if first is None else record["explore_time_to_open"][first - 1][e]
        out.append(
            SlowExperiment(
                record["seed"], e, learned_at, first, search, carry, fails, close_, t_open
            )
        )
    return out


def summary_row(name: str, slow: list[SlowExperiment], n: int) -> str:
    """One markdown row: counts, mean stages, close share, median first-open time."""
    if not slow:
        return f"| {name} | 0/{n} | | | | |"
    fails = sum(s.greedy_fail for s in slow)
    close = sum(s.greedy_close for s in slow)
    times = [s.first_open_time for s in slow if s.first_open_time is not None]
    med = f"{statistics.median(times):.1f} s" if times else "–"
    share = f"{close}/{fails}" if fails else "–"
    return (
        f"| {name} | {len(slow)}/{n} | {statistics.fmean(s.search for s in slow):.1f} | "
        f"{statistics.fmean(s.carry for s in slow):.1f} | {share} | {med} |"
    )


def diagnose(records: list[dict[str, Any]], slow: int, close: float = 0.1) -> str:
    """The ``--diagnose`` report: per task a row of :func:`summary_row`, then one line per slow
    or missed experiment."""
    from torchdoor.tasks.schema import load_task

    by_task: dict[str, list[dict[str, Any]]] = {}
    for rec in records:
        by_task.setdefault(rec["task"], []).append(rec)
    lines = [
        f"| task | slow (> {slow}) or missed | search | carry | greedy fails within "
        f"{100 * close:.0f} % of target | first success reached target at (median) |",
        "|---|---|---|---|---|---|",
    ]
    detail = []
    for name, recs in by_task.items():
        target = load_task(name).target
        found = [s for r in recs for s in slow_experiments(r, target, slow, close)]
        lines.append(summary_row(name, found, sum(len(r["kinds"]) for r in recs)))
        detail += [(name, s) for s in found]
    for name, s in detail:
        t = "–" if s.first_open_time is None else f"{s.first_open_time:.1f} s"
        lines.append(
            f"{name} s{s.seed} e{s.experiment}: learned at {s.learned_at}, first exploring "
            f"success {s.first_success} (target at {t}), search {s.search}, carry {s.carry}, "
            f"greedy fails {s.greedy_fail} ({s.greedy_close} within {100 * close:.0f} %)"
        )
    return "\n".join(lines)


def expand(tasks: list[str]) -> list[str]:
    out: list[str] = []
    for t in tasks:
        p = Path(t)
        out += sorted(str(f) for f in p.glob("*.yaml")) if p.is_dir() else [t]
    return out


def table(records: list[dict[str, Any]], R: int) -> str:
    from torchdoor.stats import mean_interval, percentile, wilson

    by_task: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by_task.setdefault(r["task"], []).append(r)
    lines = [
        "| task | learned | 95 % CI | roll-outs to learn (95 % CI) | p90 | never opened | "
        "opened, not learned | learned, lost | faults | time |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, rs in by_task.items():
        rtl = [x for r in rs for x in r["rollouts_to_learn"]]
        kinds = [k for r in rs for k in r["kinds"]]
        learned = [x for x in rtl if x is not None]
        n, k = len(rtl), len(learned)
        lo, hi = wilson(k, n)
        m = statistics.fmean(learned) if learned else float("nan")
        mlo, mhi = mean_interval([float(x) for x in learned])
        p90 = percentile([float(x) if x is not None else R + 1.0 for x in rtl], 0.9)
        p90s = f"{p90:.0f}" if p90 <= R else f">{R}"
        wall = sum(r["wall_time_s"] for r in rs)
        faults = sum(r["explore_faults"] for r in rs)
        by_kind: dict[str, int] = {}
        for r in rs:
            for kind, count in r.get("explore_fault_kinds", {}).items():
                by_kind[kind] = by_kind.get(kind, 0) + count
        fault_cell = f"{faults}" + (
            " (" + ", ".join(f"{v} {k}" for k, v in sorted(by_kind.items())) + ")"
            if by_kind
            else ""
        )
        lines.append(
            f"| {name} | {k}/{n} | {100 * lo:.0f}–{100 * hi:.0f} % | {m:.2f} ({mlo:.2f}–{mhi:.2f})"
            f" | {p90s} | {kinds.count('never opened')} | {kinds.count('opened, not learned')} | "
            f"{kinds.count('learned, lost')} | {fault_cell} | {wall:.0f} s |"
        )
    return "\n".join(lines)


def effort_table(records: list[dict[str, Any]]) -> str:
    """Per task: median and 90th percentile over experiments of the final greedy roll-out's
    wrench figures (:mod:`torchdoor.effort`). Records without them are skipped."""
    from torchdoor.effort import UNITS
    from torchdoor.stats import percentile

    names = ("peak_force", "rms_force", "against_motion", "force_rate", "peak_torque",
             "commanded_peak_force")  # fmt: skip
    by_task: dict[str, list[dict[str, float]]] = {}
    for r in records:
        eff = r.get("final_greedy_effort") or {}
        if eff:
            n = len(next(iter(eff.values())))
            rows = by_task.setdefault(r["task"], [])
            rows += [{k: eff[k][e] for k in names} for e in range(n)]
    head = " | ".join(f"{k} ({UNITS[k]}) median / p90" for k in names)
    lines = [f"| task | {head} |", "|---" * (len(names) + 1) + "|"]
    for task, rows in by_task.items():
        cells = []
        for k in names:
            v = [row[k] for row in rows]
            cells.append(f"{statistics.median(v):.1f} / {percentile(v, 0.9):.1f}")
        lines.append(f"| {task} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _start_job() -> None:
    """A ``--jobs`` process: one torch thread, as the CLIs (the cores to the other jobs)."""
    import torch

    torch.set_num_threads(1)


def _report(rec: dict[str, Any]) -> None:
    print(
        f"{rec['task']} s{rec['seed']}: {sum(x is not None for x in rec['rollouts_to_learn'])}"
        f"/{len(rec['kinds'])} learned, {rec['wall_time_s']:.0f} s",
        flush=True,
    )


def run_records(cells: list[tuple[str, int]], args: argparse.Namespace) -> list[dict[str, Any]]:
    """The records of ``cells`` ((task, seed) pairs) in their order: in this process with its
    worker processes started once for all (``--jobs 1``), or ``args.jobs`` cells at a time in
    processes of their own. Each record is written to ``args.out`` as it finishes, so a failed
    or interrupted run keeps them (a rerun skips them)."""
    if args.jobs <= 1:
        from torchdoor.backends.workers import SharedSimulator

        factory = None
        if args.backend != "pybullet":
            from torchdoor.backends import get

            factory = get(args.backend).factory
        shared = SharedSimulator(args.workers, worlds=factory)  # started once, for every record
        records = []
        try:
            for task, seed in cells:
                records.append(run_one(task, seed, args, args.out, shared))
                _report(records[-1])
        finally:
            shared.close()
        return records
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    done: dict[int, dict[str, Any]] = {}
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(args.jobs, mp_context=context, initializer=_start_job) as pool:
        futures = {pool.submit(run_one, t, s, args, args.out): i for i, (t, s) in enumerate(cells)}
        for fut in as_completed(futures):
            task, seed = cells[futures[fut]]
            try:
                done[futures[fut]] = fut.result()
            except BrokenProcessPool as err:
                raise SystemExit(
                    f"protocol.py: the job process running {task} seed {seed} died ({err}); "
                    f"the {len(done)} records finished are in {args.out}, a rerun skips them"
                ) from err
            _report(done[futures[fut]])
    return [done[i] for i in range(len(cells))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument(
        "--tasks", nargs="+", default=["door", "sliding_door", "cabinet_door", "drawer", "flap"]
    )
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("-e", "--experiments", type=int, default=20)
    ap.add_argument("-r", "--rollouts", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--jobs", type=int, default=1, help="records run at once, each in its own process"
    )
    ap.add_argument("--config", type=Path, default=None)
    ap.add_argument("--robot", default=None, help="the arm (configs/robots name or YAML; lwr4)")
    ap.add_argument("--backend", default="pybullet", help="the engine (pybullet, mujoco)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", type=Path, required=True, help="folder of per-(task, seed) records")
    ap.add_argument(
        "--diagnose",
        type=int,
        metavar="N",
        default=None,
        help="then split the experiments slower than N roll-outs into stages",
    )
    args = ap.parse_args()
    import torch

    torch.set_num_threads(1)  # as the CLIs: the learner's small tensors, the cores to the workers
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    records = run_records([(t, s) for t in expand(args.tasks) for s in args.seeds], args)
    print(
        f"\nrobot {args.robot or 'lwr4'}, seeds {args.seeds}, {args.experiments} x "
        f"{args.rollouts}, settings {args.set}\n"
    )
    print(table(records, args.rollouts))
    print("\nfinal greedy roll-outs' wrench figures over experiments (torchdoor.effort)\n")
    print(effort_table(records))
    if args.diagnose is not None:
        print("\n" + diagnose(records, args.diagnose))
    print(f"\ntotal wall time {time.monotonic() - t0:.0f} s")


if __name__ == "__main__":
    main()
