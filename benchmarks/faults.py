"""Fault injection during a short learning run; prints a markdown table.

Three runs of the same seeded learning job (``Learner`` + ``BatchedSimulator``, as
``torchdoor.apps.run.run`` drives them):

* **reference**: no faults, in process (``n_workers=0``; results do not depend on the worker
  count, see tests/test_sim.py);
* **process faults**: ``--workers`` processes; a seeded thread sends SIGKILL (``--kills``) or
  SIGSTOP (a hang, ``--hangs``) to a random worker at a random moment of a random roll-out, and
  the simulator's roll-out timeout is ``--timeout`` seconds;
* **non-finite states**: in process, a patched ``World.step_torque`` writes NaN joint states into
  a random world at a random time of ``--nonfinite`` random exploration roll-outs.

"Lost" roll-outs are (roll-out, experiment) records that differ from the reference: for process
faults every record must equal it; for non-finite states the faulted experiment's records from
the fault on are expected to differ (it failed and learned from that), the others must not.

    python benchmarks/faults.py --experiments 4 --rollouts 4 --workers 2 \\
        --set rollout.episode_length=2.0
"""

from __future__ import annotations

import argparse
import math
import os
import random
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import pybullet as pb
import torch

from torchdoor.apps.run import summarize
from torchdoor.backends.pybullet.world import World
from torchdoor.backends.workers import BatchedSimulator
from torchdoor.interface import FAULT_NONFINITE
from torchdoor.rollout.protocol import SimSetup
from torchdoor.tasks.schema import TaskSpec, load_task
from torchdoor.training.algorithm import CycleRecord, Learner
from torchdoor.training.settings import Config, load_config

FIELDS = ("terminal_cost", "total_cost", "success", "opening", "time_to_open", "fault")


@dataclass
class Outcome:
    learner: Learner
    summary: dict[str, Any]
    wall: float
    restarts: int = 0
    injected: list[str] = field(default_factory=list)
    error: str | None = None


def _learn(
    task: TaskSpec, cfg: Config, args: argparse.Namespace, sim: Any, before_call: Any = None
) -> Outcome:
    learner = Learner(
        cfg, task.target, args.experiments, n_dims=6 if task.learn_torques else 3, seed=args.seed
    )
    if before_call is not None:
        inner = sim.run

        def run(plan):
            before_call()
            return inner(plan)

        sim.run = run
    t0 = time.monotonic()
    error = None
    try:
        learner.learn(sim)
    except Exception as exc:  # a fault that was not survived
        error = f"{type(exc).__name__}: {str(exc).splitlines()[0]}"
    wall = time.monotonic() - t0
    summary = summarize(learner, task, args.seed, 0.0, 0)
    return Outcome(learner, summary, wall, getattr(sim, "restarts", 0), error=error)


def _record_equal(a: CycleRecord, b: CycleRecord, e: int) -> bool:
    if any(not torch.equal(getattr(a, f)[e], getattr(b, f)[e]) for f in FIELDS):
        return False
    if (a.greedy is None) != (b.greedy is None):
        return False
    return a.greedy is None or all(torch.equal(a.greedy[k][e], b.greedy[k][e]) for k in a.greedy)


def _lost(run: Outcome, ref: Outcome, excused: set[tuple[int, int]]) -> int:
    """(roll-out, experiment) records that differ from the reference or are missing."""
    E = ref.learner.E
    lost = 0
    for i, rb in enumerate(ref.learner.history):
        for e in range(E):
            if (i, e) in excused:
                continue
            if i >= len(run.learner.history) or not _record_equal(run.learner.history[i], rb, e):
                lost += 1
    return lost


def _same_summary(a: dict[str, Any], b: dict[str, Any]) -> bool:
    drop = {"wall_time_s", "workers"}
    return {k: v for k, v in a.items() if k not in drop} == {
        k: v for k, v in b.items() if k not in drop
    }


def process_faults(
    task: TaskSpec, cfg: Config, args: argparse.Namespace, rng: random.Random
) -> Outcome:
    """SIGKILL / SIGSTOP random workers at random moments of random roll-outs."""
    setup = SimSetup(task, cfg.physics, cfg.rollout, cfg.controller, cfg.policy)
    n_calls = cfg.learner.rollouts * (1 + 1 // cfg.learner.greedy_every)  # explore + greedy
    kinds = ["SIGKILL"] * args.kills + ["SIGSTOP"] * args.hangs
    rng.shuffle(kinds)
    calls = sorted(rng.sample(range(n_calls), k=min(len(kinds), n_calls)))
    plan = {
        c: (k, rng.randrange(args.workers), rng.uniform(0.0, args.max_delay))
        for c, k in zip(calls, kinds, strict=False)
    }
    injected: list[str] = []
    started = threading.Semaphore(0)
    counter = {"call": -1}
    # workers start and restart under a generous timeout; a roll-out answer is due in --timeout
    sim = BatchedSimulator(setup, args.experiments, n_workers=args.workers, timeout=120.0)
    sim.timeout = args.timeout

    def before_call() -> None:
        counter["call"] += 1
        started.release()

    def injector() -> None:
        for call in range(n_calls):
            if not started.acquire(timeout=600):
                return
            if call in plan:
                kind, worker, delay = plan[call]
                time.sleep(delay)
                pid = sim.worker_pids()[worker]
                os.kill(pid, getattr(signal, kind))
                injected.append(
                    f"{kind} worker {worker} (pid {pid}) {delay:.2f} s into call {call}"
                )

    thread = threading.Thread(target=injector, daemon=True)
    thread.start()
    try:
        out = _learn(task, cfg, args, sim, before_call)
    finally:
        sim.close()
    thread.join(timeout=5)
    out.restarts = sim.restarts
    out.injected = injected
    return out


class _NanInjector:
    """``World.step_torque`` that writes NaN joint states into a chosen world at a chosen time."""

    def __init__(self, schedule: dict[int, tuple[int, float]]) -> None:
        self.schedule = schedule  # exploration roll-out index -> (world index, time s)
        self.original = World.step_torque
        self.worlds: list[World] = []
        self.rollout = -1
        self.injected: list[tuple[int, int]] = []

    def step(self, world: World, *args: Any, **kwargs: Any) -> Any:
        out = self.original(world, *args, **kwargs)
        if self.rollout in self.schedule:
            e, t = self.schedule[self.rollout]
            hit = (self.rollout, e)
            if world is self.worlds[e] and world.time >= t and hit not in self.injected:
                r = world.robot
                for j in r.joints:
                    pb.resetJointState(r.body, j, math.nan, math.nan, physicsClientId=world.client)
                self.injected.append(hit)
        return out


def nonfinite_faults(
    task: TaskSpec, cfg: Config, args: argparse.Namespace, rng: random.Random
) -> tuple[Outcome, list[tuple[int, int]], int]:
    setup = SimSetup(task, cfg.physics, cfg.rollout, cfg.controller, cfg.policy)
    R = cfg.learner.rollouts
    n_steps = round(cfg.rollout.episode_length / cfg.rollout.dt)
    schedule = {
        r: (rng.randrange(args.experiments), rng.randrange(10, n_steps // 2) * cfg.rollout.dt)
        for r in rng.sample(range(R), k=min(args.nonfinite, R))
    }
    inj = _NanInjector(schedule)
    World.step_torque = lambda self, *a, **k: inj.step(self, *a, **k)  # type: ignore[method-assign]
    try:
        sim = BatchedSimulator(setup, args.experiments, n_workers=0)
        inj.worlds = sim._local.worlds if sim._local is not None else []
        calls = {"n": -1}

        def before_call() -> None:  # exploration roll-outs are the even calls (greedy_every=1)
            calls["n"] += 1
            per = 1 + 1 // cfg.learner.greedy_every
            inj.rollout = calls["n"] // per if calls["n"] % per == 0 else -1

        try:
            out = _learn(task, cfg, args, sim, before_call)
        finally:
            sim.close()
    finally:
        World.step_torque = inj.original  # type: ignore[method-assign]
    detected = sum(
        int(out.learner.history[r].fault[e]) == FAULT_NONFINITE
        for r, e in inj.injected
        if r < len(out.learner.history)
    )
    out.injected = [f"NaN state, roll-out {r + 1}, experiment {e}" for r, e in inj.injected]
    # later exploration roll-outs of a NaN-faulted experiment that fault again without injection
    hist = out.learner.history
    later = [(i, e) for r, e in inj.injected for i in range(r + 1, len(hist))]
    out.refaulted = (  # type: ignore[attr-defined]
        sum(int(hist[i].fault[e]) != 0 and (i, e) not in inj.injected for i, e in later),
        len(later),
    )
    return out, inj.injected, detected


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", default="door")
    p.add_argument("--experiments", type=int, default=4)
    p.add_argument("--rollouts", type=int, default=4)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0, help="learner seed")
    p.add_argument("--fault-seed", type=int, default=1, help="seed of the fault schedule")
    p.add_argument("--kills", type=int, default=2, help="SIGKILLs of a worker mid roll-out")
    p.add_argument("--hangs", type=int, default=1, help="SIGSTOPs (hangs) of a worker")
    p.add_argument("--nonfinite", type=int, default=2, help="roll-outs with a NaN state")
    p.add_argument("--timeout", type=float, default=3.0, help="roll-out answer timeout, s")
    p.add_argument("--max-delay", type=float, default=0.3, help="latest fault after a call, s")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args(argv)
    overrides = ["rollout.episode_length=2.0", *args.overrides]
    overrides.append(f"learner.rollouts={args.rollouts}")
    cfg = load_config(overrides=overrides)
    task = load_task(args.task)
    rng = random.Random(args.fault_seed)
    setup = SimSetup(task, cfg.physics, cfg.rollout, cfg.controller, cfg.policy)

    with BatchedSimulator(setup, args.experiments, n_workers=0) as sim:
        ref = _learn(task, cfg, args, sim)
    proc = process_faults(task, cfg, args, rng)
    nan, nan_hits, nan_detected = nonfinite_faults(task, cfg, args, rng)
    # a NaN roll-out and everything its experiment learns afterwards differ by design
    excused = {(i, e) for r, e in nan_hits for i in range(r, args.rollouts)}

    def row(name: str, out: Outcome, survived: int, lost: int, same: str) -> str:
        n = len(out.injected)
        return (
            f"| {name} | {n} | {survived}/{n} | {out.restarts} | {lost} | {same} | "
            f"{out.wall:.1f} | {out.error or '-'} |"
        )

    n_proc = len(proc.injected)
    proc_survived = n_proc if proc.error is None and proc.restarts >= n_proc else proc.restarts
    nan_survived = nan_detected if nan.error is None else 0
    lines = [
        f"task {task.name}, {args.experiments} experiments x {args.rollouts} roll-outs, "
        f"episode {cfg.rollout.episode_length:g} s, seed {args.seed}, fault seed "
        f"{args.fault_seed}, roll-out timeout {args.timeout:g} s",
        "",
        "| run | faults injected | survived | worker restarts | roll-outs lost | "
        "summary == reference | wall (s) | error |",
        "|---|---|---|---|---|---|---|---|",
        row("reference (no faults, in process)", ref, 0, 0, "-"),
        row(
            f"SIGKILL x{args.kills} + SIGSTOP x{args.hangs}, {args.workers} workers",
            proc,
            proc_survived,
            _lost(proc, ref, set()),
            "yes" if _same_summary(proc.summary, ref.summary) and proc.error is None else "NO",
        ),
        row(
            f"non-finite state x{args.nonfinite}, in process",
            nan,
            nan_survived,
            _lost(nan, ref, excused),
            "yes" if _same_summary(nan.summary, ref.summary) else "no (faulted roll-outs differ)",
        ),
        "",
        "injected: " + "; ".join(proc.injected + nan.injected),
        f"reference rollouts_to_learn {ref.summary['rollouts_to_learn']}; with process faults "
        f"{proc.summary['rollouts_to_learn']}; with NaN states {nan.summary['rollouts_to_learn']}"
        f"; exploration faults recorded: reference {ref.summary['exploration_faults']}, "
        f"process faults {proc.summary['exploration_faults']}, "
        f"NaN states {nan.summary['exploration_faults']}",
    ]
    refaulted, later = nan.refaulted  # type: ignore[attr-defined]
    lines.append(
        f"after a NaN roll-out, later exploration roll-outs of that experiment that faulted "
        f"again without injection: {refaulted}/{later}"
    )
    print("\n".join(lines))
    ok = proc.error is None and nan.error is None and _lost(proc, ref, set()) == 0
    ok = ok and _lost(nan, ref, excused) == 0 and nan_detected == len(nan_hits)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
