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

Where A has no records but a report page (``torchdoor.report --page``: the release table,
docs/results.md), ``--table PAGE`` compares B's records with the page's rows instead; the page
has no experiments to pair, so the interval is the unpaired one: B − A ± 1.96 √(se_A² + se_B²),
se_A from the page's 95 % t-interval of the mean, se_B from B's records (wider than a paired
interval: the shared noise streams' correlation is not used).

    python benchmarks/engine_compare.py PYBULLET_DIR MUJOCO_DIR --names pybullet mujoco
    python benchmarks/engine_compare.py base/ variant/ --tolerance 0.2
    python benchmarks/engine_compare.py --table docs/results.md MUJOCO_DIR --names table mujoco
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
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
    units_a: int  # experiments of A (the same ones as B's where paired)
    units_b: int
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
                units_a=len(xa),
                units_b=len(xb),
                mean_a=sum(la) / len(la) if la else float("nan"),
                mean_b=sum(lb) / len(lb) if lb else float("nan"),
                difference=d,
                lower=lo,
                upper=hi,
            )
        )
    return rows, lonely


_ROW = re.compile(
    r"^\| (?P<arm>[\w-]+) \| (?P<task>[\w./-]+) \| (?P<k>\d+)/(?P<n>\d+) \| [^|]+ \| "
    r"(?P<mean>[\d.]+) \((?P<lo>[\d.]+)–(?P<hi>[\d.]+)\)"
)


def load_table(page: Path) -> dict[Cell, tuple[int, int, float, float]]:
    """A report page's rows by (arm, task): (learned, experiments, mean, standard error)."""
    out: dict[Cell, tuple[int, int, float, float]] = {}
    for line in page.read_text().splitlines():
        m = _ROW.match(line)
        if m:
            se = (float(m["hi"]) - float(m["lo"])) / (2 * 1.96)
            out[(m["arm"], m["task"])] = (int(m["k"]), int(m["n"]), float(m["mean"]), se)
    if not out:
        raise SystemExit(f"engine_compare.py: no report rows (robot | task | k/n | ...) in {page}")
    return out


def compare_with_table(
    table: dict[Cell, tuple[int, int, float, float]],
    b: dict[tuple[str, str, int], dict[str, Any]],
) -> tuple[list[Comparison], list[Cell]]:
    """Per (arm, task) of ``b`` that the page has: the unpaired difference of means; and the
    cells of ``b`` the page lacks."""
    cells: dict[Cell, list[int]] = {}
    for arm, task, seed in sorted(b):
        cells.setdefault((arm, task), []).append(seed)
    rows, missing = [], []
    for cell, seeds in cells.items():
        if cell not in table:
            missing.append(cell)
            continue
        k, n, mean_a, se_a = table[cell]
        xb = [x for s in seeds for x in b[(*cell, s)]["rollouts_to_learn"]]
        lb = [float(x) for x in xb if x is not None]
        mean_b = statistics.fmean(lb) if lb else math.nan
        se_b = statistics.stdev(lb) / math.sqrt(len(lb)) if len(lb) > 1 else math.nan
        d, half = mean_b - mean_a, 1.96 * math.hypot(se_a, se_b)
        rows.append(
            Comparison(
                arm=cell[0],
                task=cell[1],
                seeds=tuple(seeds),
                learned_a=k,
                learned_b=len(lb),
                units_a=n,
                units_b=len(xb),
                mean_a=mean_a,
                mean_b=mean_b,
                difference=d,
                lower=d - half,
                upper=d + half,
            )
        )
    return rows, missing


def render(rows: Sequence[Comparison], names: Sequence[str], tolerance: float) -> str:
    na, nb = names
    head = ["arm", "task", "seeds", na, nb, f"{nb} − {na} (95 % CI)", f"vs +{tolerance:g}"]
    body = [
        [
            r.arm,
            r.task,
            " ".join(str(s) for s in r.seeds),
            f"{r.learned_a}/{r.units_a}, {r.mean_a:.2f}",
            f"{r.learned_b}/{r.units_b}, {r.mean_b:.2f}",
            f"{r.difference:+.2f} ({r.lower:+.2f} to {r.upper:+.2f})",
            r.verdict(tolerance),
        ]
        for r in rows
    ]
    verdicts = [r.verdict(tolerance) for r in rows]
    total_a = sum(r.learned_a for r in rows)
    total_b = sum(r.learned_b for r in rows)
    units_a, units_b = sum(r.units_a for r in rows), sum(r.units_b for r in rows)
    tail = (
        f"\n{len(rows)} cells: {verdicts.count('within')} within, {verdicts.count('beyond')} "
        f"beyond, {verdicts.count('undecided')} undecided; learned {na} {total_a}/{units_a}, "
        f"{nb} {total_b}/{units_b}"
    )
    return markdown_table(head, body) + tail


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("a", type=Path, nargs="?", help="records of the reference condition (A)")
    ap.add_argument("b", type=Path, help="records of the condition compared with it (B)")
    ap.add_argument("--table", type=Path, help="A as a report page instead of records (unpaired)")
    ap.add_argument("--names", nargs=2, default=("A", "B"), metavar=("A", "B"))
    ap.add_argument("--tolerance", type=float, default=0.5, help="roll-outs B may be slower by")
    ap.add_argument("--resamples", type=int, default=10_000)
    args = ap.parse_args(argv)
    if (args.a is None) == (args.table is None):
        raise SystemExit("engine_compare.py: give A as a folder of records or as --table PAGE")
    for folder in (args.b,) if args.a is None else (args.a, args.b):
        if not folder.is_dir():
            raise SystemExit(f"engine_compare.py: {folder} is not a folder of protocol records")
    if args.table is not None:
        if not args.table.is_file():
            raise SystemExit(f"engine_compare.py: no report page {args.table}")
        rows, missing = compare_with_table(load_table(args.table), load_records(args.b))
        for arm, task in missing:
            print(f"skipped {arm} {task}: not on {args.table}", file=sys.stderr)
        if not rows:
            raise SystemExit(f"engine_compare.py: {args.table} has none of B's cells")
        print(render(rows, args.names, args.tolerance) + " (unpaired: A is a report page)")
        return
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
