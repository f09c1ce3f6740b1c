"""The learner on a Franka over libfranka's protocol, against its twin (franky-sim).

For each task: a twin of the FR3 holding the task's mechanism on a loopback address of its own
(:class:`torchdoor.backends.franka.twin.Twin`), then ``python -m torchdoor.learn --backend
franka`` as a user runs it (E experiments x R roll-outs, one arm: the roll-outs run one after
another, each from a reset along the recorded path; progress measured by the arm alone), then
each experiment's learned policy replayed once greedily on the twin, the door's opening read
from the twin's process (for this check only: the learner never sees it). Printed: learned,
roll-outs to learn, faults, the replay's opening against the target, the 1 kHz callback's
timing (``franka_timing.json`` of the run) and the wall time.

    python benchmarks/franka_twin.py --tasks door drawer --experiments 3 --rollouts 20 \\
        --out /tmp/franka_twin
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch


def replay_on_twin(run_dir: Path, host: str, twin, experiments: int) -> list[float]:
    """Each experiment's greedy policy once on the twin: the twin's largest opening (rad or m)
    during it."""
    from torchdoor.apps.replay import greedy_plan, load_policy
    from torchdoor.backends.franka.engine import FrankaBackend
    from torchdoor.rollout.episode import run_rollouts
    from torchdoor.rollout.protocol import SimSetup

    data, task, config, robot = load_policy(run_dir / "policy.pt")
    setup = SimSetup(task, config.physics, config.rollout, config.controller, config.policy, robot)
    worlds = FrankaBackend(host=host, grasp=run_dir / "grasp.json").worlds(setup, 1)
    out = []
    try:
        for e in range(experiments):
            plan = greedy_plan(data, config, e)
            worlds.reset()
            peak = {"v": -np.inf}

            def watch(step: int, t: float, peak: dict = peak) -> None:
                peak["v"] = max(peak["v"], twin.state()["opening"])

            with torch.inference_mode():
                run_rollouts(
                    worlds,
                    worlds.kin,
                    plan,
                    config.rollout,
                    config.controller,
                    config.policy,
                    on_outer_step=watch,
                )
            out.append(float(peak["v"]))
        worlds.reset()  # the door closed again for whoever comes next
    finally:
        worlds.close()
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tasks", nargs="+", default=["door", "drawer"])
    p.add_argument("--experiments", type=int, default=3)
    p.add_argument("--rollouts", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("/tmp/franka_twin"))
    args = p.parse_args()

    from torchdoor.apps.run import run
    from torchdoor.backends.franka.engine import arm_overrides
    from torchdoor.backends.franka.twin import Twin, free_loopback
    from torchdoor.robots import load_robot
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.settings import DEFAULT_CONFIG, load_config

    torch.set_num_threads(1)
    robot = load_robot("fr3")
    rows = []
    for name in args.tasks:
        task = load_task(name)
        config = load_config(DEFAULT_CONFIG, arm_overrides([f"learner.rollouts={args.rollouts}"]))
        folder = args.out / f"{name}-s{args.seed}"
        host = free_loopback()
        t0 = time.perf_counter()
        with Twin(name, host) as twin:
            result = run(
                task,
                config,
                args.experiments,
                0,
                args.seed,
                folder,
                progress=False,
                robot=robot,
                backend="franka",
                backend_options={"host": host},
            )
            wall = time.perf_counter() - t0
            timing = json.loads((folder / "franka_timing.json").read_text())
            replay = replay_on_twin(folder, host, twin, args.experiments)
        s = result.summary
        rows.append((name, s, timing, replay, task.target, wall))
        print(
            f"{name}: learned {s['success_rate'] * 100:.0f} %, roll-outs to learn "
            f"{s['rollouts_to_learn']}, exploration faults {s['exploration_faults']}, replay "
            f"openings {[round(v, 3) for v in replay]} (target {task.target:g}), "
            f"{wall:.0f} s",
            flush=True,
        )
    print()
    print(
        "| task | learned | roll-outs to learn (mean) | per experiment | exploration faults "
        "| replay opens (twin's joint) | callback p50 / p99 / max µs | late ticks | gaps > 2 ms "
        "| wall |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, s, t, replay, target, wall in rows:
        mean = s["mean_rollouts_to_learn"]
        opened = sum(v >= target for v in replay)
        print(
            f"| {name} | {s['success_rate'] * 100:.0f} % | "
            f"{'never' if mean is None else f'{mean:.2f}'} | {s['rollouts_to_learn']} | "
            f"{s['exploration_faults']} | {opened}/{len(replay)} "
            f"(max {max(replay):.3f} of {target:g}) | {t['callback_p50_us']:.0f} / "
            f"{t['callback_p99_us']:.0f} / {t['callback_max_us']:.0f} | {t['late_ticks']} | "
            f"{t['gaps_over_2ms']} of {t['ticks']} | {wall:.0f} s |"
        )


if __name__ == "__main__":
    main()
