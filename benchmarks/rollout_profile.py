"""Where a roll-out's time goes: the shares of :func:`torchdoor.sim.rollout.run_rollouts`.

Runs one learning run in this process (``workers=0``: the E worlds lock-stepped in one batch, as
in a worker with K = E), under ``cProfile``, and prints the cumulative time of the parts of a
roll-out as shares of ``run_rollouts``' own cumulative time:

* the inner loop (``step_worlds``: 25 physics steps per outer step), and within it PyBullet's
  ``stepSimulation`` and its other calls (state reads, inverse dynamics, torque commands);
* the outer loop's torch work: pytorch-kinematics' FK and Jacobian, the direction filters and
  moving test (``OuterLoop.observe``), the agent (``Agent.act``), the null-space projector and
  the folding of the inner-loop law;
* the rest (the per-world state reads after each outer step, fault tests, recording).

cProfile's per-call overhead weighs on Python-heavy code, so the outer loop's shares come out
somewhat high; compare commits with this script on the same machine, not against wall times.

    python benchmarks/rollout_profile.py                    # door, 10 experiments x 3 roll-outs
    python benchmarks/rollout_profile.py --task cabinet_door -e 20 -r 2
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
import time
from pathlib import Path

PARTS = [  # indented rows are parts of (or overlap) the rows above and are not summed
    ("inner loop (step_worlds)", "world.py", "step_worlds"),
    ("  its stepSimulation calls", "~", "<built-in method pybullet.stepSimulation>"),
    ("  its Mechanism.pre_step (springs, latch, their state read)", "mechanism.py", "pre_step"),
    (
        "  calculateInverseDynamics (gravity)",
        "~",
        "<built-in method pybullet.calculateInverseDynamics>",
    ),
    (
        "  setJointMotorControlArray (torques)",
        "~",
        "<built-in method pybullet.setJointMotorControlArray>",
    ),
    ("  getJointStates, every caller", "~", "<built-in method pybullet.getJointStates>"),
    ("FK and Jacobian (pytorch-kinematics)", "kinematics.py", "forward_and_jacobian"),
    ("direction filters, moving test (observe)", "controller.py", "observe"),
    ("agent (act)", "agent.py", "act"),
    ("null-space projector", "kinematics.py", "nullspace_projector"),
    ("inner-loop law (inner_loop_law)", "world.py", "inner_loop_law"),
]


def _cumulative(stats: pstats.Stats, file_end: str, name: str) -> float:
    """Cumulative seconds of every profiled function called ``name`` in a file ending so."""
    total = 0.0
    for (file, _line, func), (_cc, _nc, _tt, ct, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        if func == name and file.endswith(file_end):
            total += ct
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--task", default="door")
    ap.add_argument("-e", "--experiments", type=int, default=10)
    ap.add_argument("-r", "--rollouts", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    import torch

    from torchdoor.learn import run
    from torchdoor.learner import load_config
    from torchdoor.sim.task import load_task

    torch.set_num_threads(1)  # as a simulation worker
    config = load_config(overrides=[f"learner.rollouts={args.rollouts}"])
    task = load_task(args.task)
    profile = cProfile.Profile()
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        profile.enable()
        kw = {"progress": False, "tensorboard": False}
        run(task, config, args.experiments, 0, args.seed, Path(out), **kw)
        profile.disable()
        wall = time.perf_counter() - t0
    stats = pstats.Stats(profile)
    whole = _cumulative(stats, "rollout.py", "run_rollouts")
    print(
        f"{task.name}, {args.experiments} experiments x {args.rollouts} roll-outs in one process,"
        f" seed {args.seed}: {wall:.1f} s under cProfile, run_rollouts {whole:.1f} s\n"
    )
    print("| part | seconds | share of run_rollouts |")
    print("|---|---:|---:|")
    named = 0.0
    for label, file_end, name in PARTS:
        sec = _cumulative(stats, file_end, name)
        if not label.startswith("  "):
            named += sec
        print(f"| {label} | {sec:.2f} | {100 * sec / whole:.1f} % |")
    rest = whole - named
    share = 100 * rest / whole
    print(f"| the rest (state reads, faults, recording) | {rest:.2f} | {share:.1f} % |")


if __name__ == "__main__":
    main()
