"""Statistics of learning experiments: intervals, percentiles, and how an experiment missed.

Python and numpy (no torch, no PyBullet): the report and the benchmarks summarise many experiments
over seeds with these.

* :func:`wilson` — 95 % Wilson score interval of a success proportion k / n;
* :func:`mean_interval` — 95 % Student-t interval of a mean;
* :func:`paired_difference` — the difference of two conditions' mean roll-outs to learn over
  matched experiments, with a 95 % paired bootstrap interval;
* :func:`percentile` — linear-interpolation percentile;
* :func:`miss_kind` — what became of one experiment: ``learned``, ``never opened``,
  ``opened, not learned`` or ``learned, lost``;
* :func:`learned_after` — roll-outs to learn: where the final all-success streak of an
  experiment's greedy evaluations began;
* :func:`markdown_table` — the one table writer of the reports and the CLIs.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Sequence

__all__ = [
    "MISS_KINDS",
    "learned_after",
    "markdown_table",
    "mean_interval",
    "miss_kind",
    "paired_difference",
    "percentile",
    "wilson",
]

MISS_KINDS = ("never opened", "opened, not learned", "learned, lost")

# two-sided 95 % quantiles of Student's t by degrees of freedom (normal beyond 30)
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
        9: 2.262, 10: 2.228, 12: 2.179, 15: 2.131, 20: 2.086, 25: 2.060, 30: 2.042}  # fmt: skip


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval (lower, upper) of the proportion ``k / n`` (95 % for z = 1.96).

    Unlike the normal approximation it stays inside [0, 1] and is informative at k = n:
    20 / 20 gives (0.839, 1.0), 100 / 100 gives (0.963, 1.0).
    """
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def mean_interval(xs: Sequence[float]) -> tuple[float, float]:
    """95 % Student-t interval (lower, upper) of the mean of ``xs``; NaNs below 2 samples."""
    n = len(xs)
    if n < 2:
        return (math.nan, math.nan)
    df = n - 1
    q = 1.96 if df > 30 else _T95[max(d for d in _T95 if d <= df)]
    m, s = statistics.fmean(xs), statistics.stdev(xs)
    half = q * s / math.sqrt(n)
    return (m - half, m + half)


def paired_difference(
    a: Sequence[float | None],
    b: Sequence[float | None],
    *,
    resamples: int = 10_000,
    seed: int = 0,
    level: float = 0.95,
) -> tuple[float, float, float]:
    """``mean(b) - mean(a)`` over matched units, with a percentile bootstrap interval.

    ``a[i]`` and ``b[i]`` are one unit (an experiment: a learner seed and experiment index, the
    same noise stream) under two conditions (two engines, two settings); ``None`` is a unit that
    never learned in that condition, left out of that condition's mean as in the reports' "mean
    roll-outs to learn". The bootstrap draws ``len(a)`` units with replacement, the pairs whole
    (so a correlation between the conditions narrows the interval as it should), and takes both
    conditions' means over the same draw. Deterministic for a given ``seed``.

    Returns ``(difference, lower, upper)``; NaN where a condition learned no unit.
    """
    import numpy as np

    if len(a) != len(b):
        raise ValueError(f"paired samples need the same length, got {len(a)} and {len(b)}")
    if not a:
        raise ValueError("paired_difference of no units")
    va = np.array([math.nan if x is None else float(x) for x in a])
    vb = np.array([math.nan if x is None else float(x) for x in b])
    if np.isnan(va).all() or np.isnan(vb).all():
        return (math.nan, math.nan, math.nan)
    diff = float(np.nanmean(vb) - np.nanmean(va))
    draws = np.random.default_rng(seed).integers(0, len(va), size=(resamples, len(va)))
    ra, rb = va[draws], vb[draws]
    ok_a, ok_b = ~np.isnan(ra), ~np.isnan(rb)
    keep = ok_a.any(axis=1) & ok_b.any(axis=1)  # draws where both conditions learned a unit
    ma = np.where(ok_a, ra, 0.0).sum(axis=1)[keep] / ok_a.sum(axis=1)[keep]
    mb = np.where(ok_b, rb, 0.0).sum(axis=1)[keep] / ok_b.sum(axis=1)[keep]
    tail = (1.0 - level) / 2.0
    lo, hi = np.quantile(mb - ma, [tail, 1.0 - tail])
    return (diff, float(lo), float(hi))


def percentile(xs: Sequence[float], p: float) -> float:
    """The ``p``-quantile (0..1) of ``xs`` with linear interpolation between order statistics."""
    if not xs:
        raise ValueError("percentile of no values")
    ys = sorted(xs)
    k = (len(ys) - 1) * p
    lo, hi = math.floor(k), math.ceil(k)
    return ys[lo] + (ys[hi] - ys[lo]) * (k - lo)


def miss_kind(
    rollouts_to_learn: int | None, greedy_success: Sequence[bool], explore_success: Sequence[bool]
) -> str:
    """What became of one experiment.

    Args:
        rollouts_to_learn: the roll-out after which every greedy evaluation succeeded, or None.
        greedy_success: its greedy evaluations, in order.
        explore_success: its exploration roll-outs, in order.

    Returns:
        ``learned``; ``learned, lost`` (a greedy evaluation succeeded, but not to the end);
        ``opened, not learned`` (an exploration roll-out opened the mechanism, no greedy one
        did); or ``never opened``.
    """
    if rollouts_to_learn is not None:
        return "learned"
    if any(greedy_success):
        return "learned, lost"
    if any(explore_success):
        return "opened, not learned"
    return "never opened"


def learned_after(evaluations: Iterable[tuple[int, bool]]) -> int | None:
    """The count (roll-outs or episodes) at the first evaluation of the final all-success streak
    of ``(count, success)`` pairs in order: "learned and stayed learned" (None if the last
    evaluation failed or there is none)."""
    first: int | None = None
    for count, ok in reversed(list(evaluations)):
        if not ok:
            break
        first = count
    return first


def markdown_table(head: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A GitHub markdown table: one header row, a rule, one line per row (cells as ``str``)."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)
