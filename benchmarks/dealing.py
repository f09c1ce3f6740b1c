"""How the simulator deals roll-outs to its workers: by predicted length against contiguous blocks.

:class:`torchdoor.sim.batched.BatchedSimulator` deals each call's E roll-outs to its workers so
that their predicted lengths (the same experiments' lengths in the last call of the same kind)
balance, instead of giving worker i the i-th contiguous block of experiments. This runs the
paper's protocol (E experiments x R roll-outs, 2 workers, the shipped ``learn.yaml``) for each
task at one seed twice, back to back in this process: dealt by predicted length (shipped) and in
contiguous blocks (the previous dealing, by overriding :meth:`BatchedSimulator.shares`), and
prints the wall time of each and their ratio. It also checks that both give the same
roll-outs to learn and the same exploration successes (a roll-out is a pure function of its
plan, whichever world runs it). Run it on an idle machine.

    python benchmarks/dealing.py                         # door and cabinet door, seed 0
    python benchmarks/dealing.py --tasks flap --seed 3 -e 20 -r 20
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np


def _contiguous(self, greedy: bool) -> list[np.ndarray]:
    """The previous dealing: worker i runs the i-th contiguous block of experiments."""
    bounds = np.cumsum([0, *self.sizes])
    return [np.arange(a, b) for a, b in itertools.pairwise(bounds)]


def run_once(task_name: str, seed: int, E: int, R: int, contiguous: bool) -> tuple[float, list]:
    """Wall time (s) of one E x R protocol run and its (roll-outs to learn, successes) record."""
    from torchdoor.learner import Learner, load_config
    from torchdoor.sim.batched import BatchedSimulator, SimSetup
    from torchdoor.sim.task import load_task

    task = load_task(task_name)
    cfg = load_config(overrides=[f"learner.rollouts={R}"])
    learner = Learner(cfg, task.target, E, n_dims=6 if task.learn_torques else 3, seed=seed)
    setup = SimSetup(task, cfg.physics, cfg.rollout, cfg.controller, cfg.policy)
    t0 = time.monotonic()
    with BatchedSimulator(setup, E, n_workers=2) as sim:
        if contiguous:
            sim.shares = _contiguous.__get__(sim)  # type: ignore[method-assign]
        learner.learn(sim)
    wall = time.monotonic() - t0
    record = [learner.rollouts_to_learn(), [r.success.tolist() for r in learner.history]]
    return wall, record


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["door", "cabinet_door"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("-e", "--experiments", type=int, default=20)
    ap.add_argument("-r", "--rollouts", type=int, default=20)
    args = ap.parse_args()
    import torchdoor.learner
    import torchdoor.sim.batched  # noqa: F401  (imports outside the timed runs)

    rows = []
    for name in args.tasks:
        dealt, rec_d = run_once(name, args.seed, args.experiments, args.rollouts, False)
        blocks, rec_b = run_once(name, args.seed, args.experiments, args.rollouts, True)
        rows.append((name, dealt, blocks, rec_d == rec_b))
    print(
        f"dealing, seed {args.seed}, {args.experiments} x {args.rollouts} per task, "
        "2 workers (wall time incl. worker start)\n"
    )
    print("| task | contiguous blocks | dealt by predicted length | ratio | same records |")
    print("|---|---|---|---|---|")
    for name, dealt, blocks, same in rows:
        print(f"| {name} | {blocks:.1f} s | {dealt:.1f} s | {dealt / blocks:.3f} | {same} |")
    total_d, total_b = sum(r[1] for r in rows), sum(r[2] for r in rows)
    print(f"| total | {total_b:.1f} s | {total_d:.1f} s | {total_d / total_b:.3f} | |")


if __name__ == "__main__":
    main()
