"""How well the opening measured by the arm alone agrees with the mechanism's own joint.

Reads the per-(task, seed) records of ``benchmarks/protocol.py`` run with
``--set rollout.progress=arm`` (success and the terminal cost judged from the tool's path,
:mod:`torchdoor.arm_progress`), in which every roll-out also kept the mechanism's own largest
opening (PyBullet's or MuJoCo's joint; the learner never saw it), and prints per task:

* roll-outs: exploration and greedy roll-outs judged;
* agree: the share whose success by the arm equals success by the joint (its largest opening
  at or past the task's target); within 10 %: the same with an arm's call at a joint within 10 %
  of the target counted as agreeing (a measurement from the tool's path, the grasp's give in it);
* arm early: the arm said open, the joint had not reached the target (how far short, at most);
* arm late: the joint reached the target, the arm never said open;
* and, with ``--compare DIR`` (records of the same tasks and seeds with the mechanism's joint
  judging), roll-outs to learn side by side.

    python benchmarks/protocol.py --tasks door sliding_door cabinet_door drawer flap \\
        drawer_knob knob_door --seeds 0 1 2 3 4 --set rollout.progress=arm --out /tmp/arm
    python benchmarks/protocol.py --tasks ... --seeds 0 1 2 3 4 --out /tmp/joint
    python benchmarks/arm_progress.py /tmp/arm --compare /tmp/joint
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any


def _records(folder: Path) -> dict[tuple[str, str, int], dict[str, Any]]:
    out = {}
    for path in sorted(folder.glob("*.json")):
        r = json.loads(path.read_text())
        out[(r["task"], r["robot"], r["seed"])] = r
    return out


def _pairs(rec: dict[str, Any]) -> list[tuple[bool, float]]:
    """(success by the arm, the joint's largest opening) of every roll-out of a record."""
    pairs = []
    for ok, joint in zip(rec["explore_success"], rec["explore_mechanism_opening"], strict=True):
        pairs += list(zip(map(bool, ok), joint, strict=True))
    for ok, joint in zip(rec["greedy_success"], rec["greedy_mechanism_opening"], strict=True):
        if ok is not None:
            pairs += list(zip(map(bool, ok), joint, strict=True))
    return pairs


def _mean_learned(recs: list[dict[str, Any]]) -> tuple[int, int, float]:
    rtl = [x for r in recs for x in r["rollouts_to_learn"]]
    got = [x for x in rtl if x is not None]
    return len(got), len(rtl), (sum(got) / len(got) if got else math.nan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("records", type=Path, help="protocol.py records, rollout.progress=arm")
    ap.add_argument("--compare", type=Path, default=None, help="records judged by the joint")
    args = ap.parse_args()
    arm = _records(args.records)
    joint = _records(args.compare) if args.compare else {}
    by_task: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for key, rec in arm.items():
        by_task.setdefault(key[:2], []).append(rec)
    head = "| task | robot | roll-outs | agree | within 10 % | arm early (max short) | arm late"
    head += " | learned; mean"
    head += " (arm)" + (" | learned; mean (joint) |" if joint else " |")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    total = agree_all = close_all = 0
    for (task, robot), recs in sorted(by_task.items()):
        target = recs[0]["target"]
        pairs = [p for r in recs for p in _pairs(r)]
        agree = sum(ok == (j >= target) for ok, j in pairs)
        close = sum(ok == (j >= target) or (ok and j >= 0.9 * target) for ok, j in pairs)
        close_all += close
        early = [target - j for ok, j in pairs if ok and j < target]
        late = sum((not ok) and j >= target for ok, j in pairs)
        total += len(pairs)
        agree_all += agree
        n, e, mean = _mean_learned(recs)
        short = max(early, default=0.0)
        row = (f"| {task} | {robot} | {len(pairs)} | {100 * agree / len(pairs):.1f} % | "
               f"{100 * close / len(pairs):.1f} % | "
               f"{len(early)} ({short:.3f}) | {late} | {n}/{e}; {mean:.2f} |")  # fmt: skip
        if joint:
            keys = [(task, robot, r["seed"]) for r in recs]
            same = [joint[k] for k in keys if k in joint]
            n2, e2, mean2 = _mean_learned(same)
            row += f" {n2}/{e2}; {mean2:.2f} |"
        print(row)
    print(
        f"\nevery roll-out: {agree_all}/{total} = {100 * agree_all / max(total, 1):.2f} % agree, "
        f"{100 * close_all / max(total, 1):.2f} % within 10 % of the target"
    )


if __name__ == "__main__":
    main()
