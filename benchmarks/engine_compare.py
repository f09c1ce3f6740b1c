"""Two folders of protocol records side by side, experiment by experiment: is B within +T of A?

Reads the JSON records of ``benchmarks/protocol.py`` (one per task, arm and seed) from two
folders — two engines (``--out`` of a PyBullet and a MuJoCo run), or two settings — pairs them
by (arm, task, seed) and, within a record, by experiment: experiment e of seed s draws the same
noise stream in both, so the two outcomes of one experiment are a matched pair. Per (arm, task)
it prints both conditions' learned k / n and mean roll-outs to learn (over the experiments that
learned, as the reports), their difference B − A with a 95 % paired bootstrap interval
(:func:`torchdoor.stats.paired_difference`), and a verdict against the tolerance ``T``:

* ``within``: the whole interval is at or below +T;
* ``beyond``: the whole interval is above +T (B is slower by more than T, beyond the noise);
* ``undecided``: the interval straddles +T (more seeds would tell).

Cells present in one folder only are skipped (named on stderr).

    python benchmarks/engine_compare.py PYBULLET_DIR MUJOCO_DIR --names pybullet mujoco
    python benchmarks/engine_compare.py base/ variant/ --tolerance 0.2
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from torchdoor.stats import markdown_table, paired_difference

Cell = tuple[str, str]  # (arm, task)


@dataclass(frozen=True)
class Comparison:
    """One (arm, task) cell: both conditions over the same experiments."""

    arm: str
    task: str
    seeds: tuple[int, ...]
    learned_a: int
    learned_b: int
    units: int
    mean_a: float
    mean_b: float
    difference: float
    lower: float
    upper: float

    def verdict(self, tolerance: float) -> str:
        if self.upper <= tolerance:
            return "within"
        if self.lower > tolerance:
            return "beyond"
        return "undecided"


def load_records(folder: Path) -> dict[tuple[str, str, int], dict[str, Any]]:
    """The records of ``folder`` by (arm, task, seed)."""
    out: dict[tuple[str, str, int], dict[str, Any]] = {}
    for path in sorted(folder.glob("*.json")):
        rec = json.loads(path.read_text())
        if "rollouts_to_learn" not in rec:
            continue
        out[(rec.get("robot") or "lwr4", rec["task"], int(rec["seed"]))] = rec
    if not out:
        raise SystemExit(f"engine_compare.py: no protocol records (*.json) in {folder}")
    return out


def compare(
    a: dict[tuple[str, str, int], dict[str, Any]],
    b: dict[tuple[str, str, int], dict[str, Any]],
    *,
    resamples: int = 10_000,
) -> tuple[list[Comparison], list[tuple[str, str, int]]]:
    """Per (arm, task), the matched experiments of the records both ``a`` and ``b`` hold; and
    the (arm, task, seed) keys only one of them holds."""
    shared = sorted(set(a) & set(b))
    lonely = sorted(set(a) ^ set(b))
    cells: dict[Cell, list[int]] = {}
    for arm, task, seed in shared:
        cells.setdefault((arm, task), []).append(seed)
    rows = []
    for (arm, task), seeds in cells.items():
        xa: list[float | None] = []
        xb: list[float | None] = []
        for s in seeds:
            ra, rb = a[(arm, task, s)]["rollouts_to_learn"], b[(arm, task, s)]["rollouts_to_learn"]
            if len(ra) != len(rb):
                raise SystemExit(
                    f"engine_compare.py: {arm} {task} seed {s} has {len(ra)} experiments in one "
                    f"folder and {len(rb)} in the other; they cannot be paired"
                )
            xa += ra
            xb += rb
        d, lo, hi = paired_difference(xa, xb, resamples=resamples)
        la, lb = [x for x in xa if x is not None], [x for x in xb if x is not None]
        rows.append(
            Comparison(
                arm=arm,
                task=task,
                seeds=tuple(seeds),
                learned_a=len(la),
                learned_b=len(lb),
                units=len(xa),
                mean_a=sum(la) / len(la) if la else float("nan"),
                mean_b=sum(lb) / len(lb) if lb else float("nan"),
                difference=d,
                lower=lo,
                upper=hi,
            )
        )
    return rows, lonely


def render(rows: Sequence[Comparison], names: Sequence[str], tolerance: float) -> str:
    na, nb = names
    head = ["arm", "task", "seeds", na, nb, f"{nb} − {na} (95 % CI)", f"vs +{tolerance:g}"]
    body = [
        [
            r.arm,
            r.task,
            " ".join(str(s) for s in r.seeds),
            f"{r.learned_a}/{r.units}, {r.mean_a:.2f}",
            f"{r.learned_b}/{r.units}, {r.mean_b:.2f}",
            f"{r.difference:+.2f} ({r.lower:+.2f} to {r.upper:+.2f})",
            r.verdict(tolerance),
        ]
        for r in rows
    ]
    verdicts = [r.verdict(tolerance) for r in rows]
    total_a = sum(r.learned_a for r in rows)
    total_b = sum(r.learned_b for r in rows)
    units = sum(r.units for r in rows)
    tail = (
        f"\n{len(rows)} cells: {verdicts.count('within')} within, {verdicts.count('beyond')} "
        f"beyond, {verdicts.count('undecided')} undecided; learned {na} {total_a}/{units}, "
        f"{nb} {total_b}/{units}"
    )
    return markdown_table(head, body) + tail


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("a", type=Path, help="records of the reference condition (A)")
    ap.add_argument("b", type=Path, help="records of the condition compared with it (B)")
    ap.add_argument("--names", nargs=2, default=("A", "B"), metavar=("A", "B"))
    ap.add_argument("--tolerance", type=float, default=0.5, help="roll-outs B may be slower by")
    ap.add_argument("--resamples", type=int, default=10_000)
    args = ap.parse_args(argv)
    for folder in (args.a, args.b):
        if not folder.is_dir():
            raise SystemExit(f"engine_compare.py: {folder} is not a folder of protocol records")
    rows, lonely = compare(load_records(args.a), load_records(args.b), resamples=args.resamples)
    alone: dict[Cell, list[str]] = {}
    for arm, task, seed in lonely:
        alone.setdefault((arm, task), []).append(str(seed))
    for (arm, task), seeds in alone.items():
        print(f"skipped {arm} {task} seeds {' '.join(seeds)}: in one folder only", file=sys.stderr)
    if not rows:
        raise SystemExit("engine_compare.py: the two folders share no (arm, task, seed) record")
    print(render(rows, args.names, args.tolerance))


if __name__ == "__main__":
    main()
