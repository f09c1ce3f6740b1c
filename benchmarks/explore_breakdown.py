"""Where exploration succeeds: unlatching against completing the opening, from protocol records.

Reads the per-(task, seed) records of ``benchmarks/protocol.py`` from two or more folders (for
example the shipped learner and ``--set policy.explore_with_controller=false``) and prints, per
task and folder, over the exploration roll-outs of the first ``--first`` roll-outs of every
experiment (where the policy has learned little and exploration does the work):

* ``started``: the fraction of roll-outs whose mechanism ended open by at least ``--frac`` of
  its target (it unlatched and moved: a latched mechanism ends within its play);
* ``opened``: the fraction that reached the target;
* ``opened | started``: of those that started, the fraction carried to the target;

and the ratio of the two folders' mean roll-outs to learn (an experiment that never learned
counts as R + 1), over the seeds every folder has for that task. It splits the controller's
advantage into its two parts: starting the unlatching motion, and carrying a started motion to
the target.

    python benchmarks/explore_breakdown.py /tmp/with /tmp/noise_only
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from torchdoor.sim.task import load_task


def breakdown(record: dict, target: float, first: int, frac: float) -> tuple[float, float, int]:
    """(started, opened) fractions and the roll-out count over the first ``first`` roll-outs."""
    opening = np.asarray(record["explore_opening"])[:first]  # (R, E)
    success = np.asarray(record["explore_success"])[:first].astype(bool)
    started = opening >= frac * target
    return float(started.mean()), float(success.mean()), int(opening.size)


def mean_to_learn(records: list[dict]) -> float:
    """Mean roll-outs to learn over the records' experiments, a miss counted as R + 1."""
    out = []
    for r in records:
        R = len(r["explore_success"])
        out += [
            n if k == "learned" else R + 1
            for n, k in zip(r["rollouts_to_learn"], r["kinds"], strict=True)
        ]
    return float(np.mean(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("folders", type=Path, nargs="+", help="protocol record folders")
    ap.add_argument("--first", type=int, default=5, help="roll-outs of each experiment counted")
    ap.add_argument("--frac", type=float, default=0.1, help="'started' threshold, of the target")
    args = ap.parse_args()

    by_folder: dict[Path, dict[str, list[dict]]] = {}
    for folder in args.folders:
        records = by_folder[folder] = {}
        for path in sorted(folder.glob("*.json")):
            rec = json.loads(path.read_text())
            records.setdefault(rec["task"], []).append(rec)
    tasks = sorted(set.intersection(*(set(v) for v in by_folder.values())))
    if not tasks:
        raise SystemExit("no task has records in every folder")

    names = [f.name for f in args.folders]
    print(
        f"exploration roll-outs 1-{args.first} of every experiment; started = opened >= "
        f"{args.frac:g} of the target\n"
    )
    print("| task | records | started | opened | opened \\| started | roll-outs to learn |")
    print("|---|---|---|---|---|---|")
    for task in tasks:
        target = load_task(task).target
        means = []
        common = set.intersection(*({r["seed"] for r in v[task]} for v in by_folder.values()))
        if not common:
            print(f"| {task} | no seed in every folder | | | | |")
            continue
        for folder, name in zip(args.folders, names, strict=True):
            recs = [r for r in by_folder[folder][task] if r["seed"] in common]
            parts = [breakdown(r, target, args.first, args.frac) for r in recs]
            n = sum(p[2] for p in parts)
            started = sum(p[0] * p[2] for p in parts) / n
            opened = sum(p[1] * p[2] for p in parts) / n
            given = opened / started if started > 0 else float("nan")
            means.append(mean_to_learn(recs))
            seeds = ",".join(str(r["seed"]) for r in recs)
            print(
                f"| {task} | {name} (seeds {seeds}) | {started:.2f} | {opened:.2f} | "
                f"{given:.2f} | {means[-1]:.2f} |"
            )
        ratio = " / ".join(f"{m / means[0]:.2f}" for m in means[1:])
        print(f"| {task} | ratio to {names[0]} | | | | {ratio} |")


if __name__ == "__main__":
    main()
