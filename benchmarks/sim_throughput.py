"""Simulation throughput: bare PyBullet stepping against the full closed loop, with the inner
loop in Python and inside PyBullet (the step plugin), 1 and 2 processes.

For each number of processes P and worlds per process K this measures world-steps per second
(one world-step = one ``rollout.dt`` ``stepSimulation`` of one world, 2 ms by default) of

(a) **bare**: ``stepSimulation`` of the same worlds as the workers build (LWR4 + mechanism +
    grasp constraint, gravity on; no controller, no torques, no state reads), K separate DIRECT
    clients per process;
(b) **closed loop, Python inner loop** (``physics.inner_loop: python``):
    :func:`torchdoor.rollout.episode.run_rollouts` with the batched torch controller and
    pytorch-kinematics Jacobians, a zero-weight, zero-noise plan and the latched door, so every
    roll-out runs its full length;
(c) **closed loop, inner loop in PyBullet** (``physics.inner_loop: plugin``): the same roll-outs
    with torchdoor's step plugin running the inner loop (1)-(2), the springs and the latch inside
    each physics step (``torchdoor/backends/pybullet/stepplugin.py``);
(d) **closed loop, MuJoCo** (where ``mujoco`` is installed): the same roll-outs in K MuJoCo
    worlds of the task (``--backend mujoco``: the inner loop in C, the tool poses and Jacobians
    from MuJoCo's own kinematics), the same torch outer step; (d)/(c) is how much faster the
    closed loop runs on MuJoCo than on PyBullet's fastest path.

Every process is started with ``spawn`` (as the simulator's workers are), calls
``torch.set_num_threads(1)``, builds its K worlds, warms up, and waits at a barrier; each process
times its own worlds, and the aggregate is total world-steps / (last end - first start). The
table reports the ratios (b)/(a) and (c)/(a), (c)/(b), and the P-process scaling of (c) against
1 process at the same K. Targets: (c)/(a) >= 0.8 at 2 x 32, >= 0.6 at 1 x 8.

    python benchmarks/sim_throughput.py                  # 2 s simulated per measurement
    python benchmarks/sim_throughput.py --ks 8 --procs 1 --seconds 4
    python benchmarks/sim_throughput.py --profile 8      # cProfile of run_rollouts, K = 8
"""

from __future__ import annotations

import argparse
import cProfile
import io
import multiprocessing as mp
import os
import pstats
import time
from typing import Any


def _build(task_name: str, k: int, seconds: float, inner_loop: str = "python"):
    """K worlds, kinematics, configs and a zero plan (imports inside: spawn-safe)."""
    import torch

    from torchdoor.backends.pybullet.world import PhysicsSettings, World
    from torchdoor.interface import RolloutConfig
    from torchdoor.kinematics import ArmKinematics
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.algorithm import Learner
    from torchdoor.training.settings import Config, LearnerConfig

    torch.set_num_threads(1)
    task = load_task(task_name)
    cfg = Config(
        learner=LearnerConfig(sigma2=0.0),
        rollout=RolloutConfig(episode_length=seconds),
        physics=PhysicsSettings(inner_loop=inner_loop),
    )
    worlds = [World(task, cfg.physics, dt=cfg.rollout.dt) for _ in range(k)]
    plan = Learner(cfg, task.target, k, seed=0).plan()
    return worlds, ArmKinematics(), cfg, plan


def _bare(worlds: list, n_steps: int) -> tuple[int, float, float]:
    import pybullet as pb

    for w in worlds:
        w.reset()
    clients = [w.client for w in worlds]
    t0 = time.perf_counter()
    for _ in range(n_steps):
        for c in clients:
            pb.stepSimulation(physicsClientId=c)
    t1 = time.perf_counter()
    return n_steps * len(worlds), t0, t1


def _closed(worlds: list, kin: Any, cfg: Any, plan: Any) -> tuple[int, float, float, int]:
    from torchdoor.backends.pybullet.batch import WorldBatch
    from torchdoor.rollout.episode import run_rollouts

    rc = cfg.rollout
    t0 = time.perf_counter()
    res = run_rollouts(WorldBatch(worlds), kin, plan, rc, cfg.controller, cfg.policy)
    t1 = time.perf_counter()
    per_sample = rc.outer_per_learn * rc.inner_per_outer
    steps = int(res.length.sum()) * per_sample
    short = int((res.length < rc.n_learn).sum())  # roll-outs that ended early
    return steps, t0, t1, short


def _mujoco_worlds(task_name: str, k: int, cfg: Any) -> Any:
    """K MuJoCo worlds of the task, or None without mujoco."""
    try:
        from torchdoor.backends.mujoco.world import MuJoCoWorlds
    except ImportError:
        return None
    from torchdoor.robots import load_robot
    from torchdoor.tasks.schema import load_task

    return MuJoCoWorlds(load_task(task_name), load_robot(), cfg.physics, cfg.rollout.dt, k)


def _closed_worlds(worlds: Any, kin: Any, cfg: Any, plan: Any) -> tuple[int, float, float, int]:
    from torchdoor.rollout.episode import run_rollouts

    rc = cfg.rollout
    t0 = time.perf_counter()
    res = run_rollouts(worlds, kin, plan, rc, cfg.controller, cfg.policy)
    t1 = time.perf_counter()
    steps = int(res.length.sum()) * rc.outer_per_learn * rc.inner_per_outer
    return steps, t0, t1, int((res.length < rc.n_learn).sum())


def _measure_process(
    rank: int, task_name: str, ks: list[int], seconds: float, barrier: Any, queue: Any
) -> None:
    """One benchmark process: for every K, (a) then (b), each started at a common barrier."""
    import dataclasses

    from torchdoor.interface import RolloutConfig

    for k in ks:
        worlds, kin, cfg, plan = _build(task_name, k, seconds, "python")
        plugged, _, cfg_c, _ = _build(task_name, k, seconds, "plugin")
        # warm-up: a short closed-loop roll-out (first pytorch-kinematics calls, allocations)
        warm = dataclasses.replace(cfg, rollout=RolloutConfig(episode_length=0.2))
        _closed(worlds, kin, warm, plan)  # (its noise table is longer than needed: fine)
        _closed(plugged, kin, dataclasses.replace(warm, physics=cfg_c.physics), plan)
        n_steps = round(seconds / cfg.rollout.dt)
        barrier.wait()
        steps_a, a0, a1 = _bare(worlds, n_steps)
        barrier.wait()
        steps_b, b0, b1, short = _closed(worlds, kin, cfg, plan)
        barrier.wait()
        steps_c, c0, c1, short_c = _closed(plugged, kin, cfg_c, plan)
        mj = _mujoco_worlds(task_name, k, cfg_c)
        d = (0, 0.0, 1.0, 0)
        if mj is not None:
            _closed_worlds(mj, kin, dataclasses.replace(warm, physics=cfg_c.physics), plan)
        barrier.wait()
        if mj is not None:
            d = _closed_worlds(mj, kin, cfg_c, plan)
            mj.close()
        queue.put((rank, k, steps_a, a0, a1, steps_b, b0, b1, short, steps_c, c0, c1, short_c,
                   *d))  # fmt: skip
        for w in worlds + plugged:
            w.close()


def _spin(n: int, barrier: Any, queue: Any) -> None:
    barrier.wait()
    t0 = time.perf_counter()
    x = 0
    for i in range(n):
        x += i & 7
    queue.put((t0, time.perf_counter()))


def cpu_scaling(procs: int, n: int = 3_000_000) -> float:
    """Throughput of a pure-Python loop in ``procs`` processes relative to one: the parallelism
    this machine gives right now (other load on the cores shows up here, not only in PyBullet)."""
    ctx = mp.get_context("spawn")
    rates = []
    for p in (1, procs):
        barrier, queue = ctx.Barrier(p), ctx.Queue()
        ps = [ctx.Process(target=_spin, args=(n, barrier, queue)) for _ in range(p)]
        for proc in ps:
            proc.start()
        spans = [queue.get(timeout=120) for _ in range(p)]
        for proc in ps:
            proc.join()
        rates.append(p * n / (max(e for _, e in spans) - min(s for s, _ in spans)))
    return rates[1] / rates[0]


def run_config(task_name: str, procs: int, ks: list[int], seconds: float) -> dict[int, dict]:
    """Aggregate world-steps/s for ``procs`` processes at every K."""
    ctx = mp.get_context("spawn")
    barrier = ctx.Barrier(procs)
    queue = ctx.Queue()
    ps = [
        ctx.Process(target=_measure_process, args=(r, task_name, ks, seconds, barrier, queue))
        for r in range(procs)
    ]
    for p in ps:
        p.start()
    rows: dict[int, list] = {k: [] for k in ks}
    for _ in range(procs * len(ks)):
        _rank, k, *rest = queue.get(timeout=1200)
        rows[k].append(rest)
    for p in ps:
        p.join()
        if p.exitcode != 0:
            raise RuntimeError(f"benchmark process failed with exit code {p.exitcode}")
    out = {}
    for k, rs in rows.items():
        sa = sum(r[0] for r in rs)
        ta = max(r[2] for r in rs) - min(r[1] for r in rs)
        sb = sum(r[3] for r in rs)
        tb = max(r[5] for r in rs) - min(r[4] for r in rs)
        sc = sum(r[7] for r in rs)
        tc = max(r[9] for r in rs) - min(r[8] for r in rs)
        sd = sum(r[11] for r in rs)
        td = max(r[13] for r in rs) - min(r[12] for r in rs)
        out[k] = {"bare": sa / ta, "closed": sb / tb, "plugin": sc / tc, "mujoco": sd / td,
                  "short": sum(r[6] + r[10] + r[14] for r in rs)}  # fmt: skip
    return out


def profile(task_name: str, k: int, seconds: float, top: int) -> None:
    """cProfile one closed-loop run_rollouts call with K worlds in this process."""
    worlds, kin, cfg, plan = _build(task_name, k, seconds)
    _closed(worlds, kin, cfg, plan)  # warm-up
    prof = cProfile.Profile()
    prof.enable()
    steps, t0, t1, _ = _closed(worlds, kin, cfg, plan)
    prof.disable()
    print(f"\nprofile: K={k}, {seconds} s simulated, {steps / (t1 - t0):.0f} world-steps/s\n")
    buf = io.StringIO()
    stats = pstats.Stats(prof, stream=buf).sort_stats("tottime")
    stats.print_stats(top)
    print(buf.getvalue())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--task", default="door", help="task name (configs/tasks) [door]")
    ap.add_argument("--ks", type=int, nargs="+", default=[1, 8, 32], help="worlds per process")
    ap.add_argument("--procs", type=int, nargs="+", default=[1, 2], help="process counts")
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated s per measurement [2]")
    ap.add_argument("--profile", type=int, metavar="K", help="only cProfile run_rollouts with K")
    ap.add_argument("--top", type=int, default=25, help="profile rows [25]")
    args = ap.parse_args()

    if args.profile:
        import torch

        torch.set_num_threads(1)
        profile(args.task, args.profile, args.seconds, args.top)
        return

    from torchdoor.interface import RolloutConfig

    t_start = time.perf_counter()
    load0 = os.getloadavg()[0]
    spin = {p: cpu_scaling(p) for p in args.procs if p > 1}
    results = {p: run_config(args.task, p, args.ks, args.seconds) for p in args.procs}
    base = results.get(1)
    print(
        f"\nSimulation throughput, task `{args.task}`, {args.seconds:g} s simulated per "
        f"measurement, {os.cpu_count()} CPUs (world-steps/s, 1 step = "
        f"{1000 * RolloutConfig().dt:g} ms)\n"
    )
    print(
        "| processes | K | (a) bare | (b) closed loop, Python | (b)/(a) | (c) closed loop, plugin "
        "| (c)/(a) | (c)/(b) | scaling of (c) | (d) closed loop, MuJoCo | (d)/(c) |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for p, res in results.items():
        for k in args.ks:
            r = res[k]
            scale = f"{r['plugin'] / base[k]['plugin']:.2f}x" if base and p != 1 else "-"
            note = f" ({r['short']} ended early)" if r["short"] else ""
            mj = (
                f"{r['mujoco']:,.0f} | {r['mujoco'] / r['plugin']:.2f} |"
                if r["mujoco"]
                else "- | - |"
            )
            print(
                f"| {p} | {k} | {r['bare']:,.0f} | {r['closed']:,.0f}{note} | "
                f"{r['closed'] / r['bare']:.2f} | {r['plugin']:,.0f} | "
                f"{r['plugin'] / r['bare']:.2f} | {r['plugin'] / r['closed']:.2f} | {scale} | " + mj
            )
    for p, sc in spin.items():
        print(f"\nCPU check: a pure-Python loop in {p} processes ran {sc:.2f}x one process", end="")
    print(
        f"\n1-min load average {load0:.2f} before, {os.getloadavg()[0]:.2f} after; "
        f"total wall time {time.perf_counter() - t_start:.0f} s"
    )


if __name__ == "__main__":
    main()
