"""Where slow and missed experiments lose their roll-outs, from protocol records.

Reads the per-(task, seed) records of ``benchmarks/protocol.py`` (those that keep
``explore_time_to_open`` and ``greedy_opening``) and splits every experiment that learned after
more than ``--slow`` roll-outs, or never, into two stages:

* ``search``: the roll-outs up to and including its first exploring success (exploration has not
  yet opened the mechanism);
* ``carry``: the roll-outs after it until the greedy policy has learned (exploration opened it,
  the greedy policy does not yet), R - first success where it never learned.

and, of the carry stage's failed greedy roll-outs, the share that ended within ``--close`` of the
target (a policy that does the motion but runs out of episode time) and the median time at which
the first exploring success reached the target. Per task, then one line per slow experiment:

    python benchmarks/slow_experiments.py /tmp/seeds --slow 6
"""

from __future__ import annotations

import argparse
import json
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("folders", type=Path, nargs="+", help="folders of protocol records")
    ap.add_argument("--slow", type=int, default=6, help="slow = learned after more roll-outs")
    ap.add_argument("--close", type=float, default=0.1, help="'close' = within this of target")
    args = ap.parse_args()
    from torchdoor.sim.task import load_task

    by_task: dict[str, list[dict[str, Any]]] = {}
    for folder in args.folders:
        for f in sorted(folder.glob("*.json")):
            rec = json.loads(f.read_text())
            if "greedy_opening" not in rec:
                raise SystemExit(f"{f}: a record without greedy_opening (rerun protocol.py)")
            by_task.setdefault(rec["task"], []).append(rec)
    print(
        f"| task | slow (> {args.slow}) or missed | search | carry | greedy fails within "
        f"{100 * args.close:.0f} % of target | first success reached target at (median) |"
    )
    print("|---|---|---|---|---|---|")
    detail = []
    for name, recs in by_task.items():
        target = load_task(name).target
        slow = [s for r in recs for s in slow_experiments(r, target, args.slow, args.close)]
        print(summary_row(name, slow, sum(len(r["kinds"]) for r in recs)))
        detail += [(name, s) for s in slow]
    for name, s in detail:
        t = "–" if s.first_open_time is None else f"{s.first_open_time:.1f} s"
        print(
            f"{name} s{s.seed} e{s.experiment}: learned at {s.learned_at}, first exploring "
            f"success {s.first_success} (target at {t}), search {s.search}, carry {s.carry}, "
            f"greedy fails {s.greedy_fail} ({s.greedy_close} within {100 * args.close:.0f} %)"
        )


if __name__ == "__main__":
    main()
