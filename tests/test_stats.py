"""torchdoor.stats against closed forms and published values."""

from __future__ import annotations

import math
import statistics

import pytest

from torchdoor.stats import (
    markdown_table,
    mean_interval,
    miss_kind,
    paired_difference,
    percentile,
    wilson,
)


def test_wilson_matches_published_values() -> None:
    # Newcombe (1998), Table I: 81/263 -> 0.2553-0.3662; 15/148 -> 0.0624-0.1605
    assert wilson(81, 263) == pytest.approx((0.2553, 0.3662), abs=5e-4)
    assert wilson(15, 148) == pytest.approx((0.0624, 0.1605), abs=5e-4)
    # all successes: the upper bound is 1, the lower n / (n + z^2)
    lo, hi = wilson(20, 20)
    assert hi == 1.0 and lo == pytest.approx(20 / (20 + 1.96**2))
    assert wilson(0, 10)[0] == 0.0
    with pytest.raises(ValueError):
        wilson(3, 2)


def test_mean_interval_is_the_t_interval() -> None:
    xs = [2.0, 4.0, 4.0, 5.0, 7.0]
    lo, hi = mean_interval(xs)
    half = 2.776 * statistics.stdev(xs) / math.sqrt(5)  # t(0.975, 4) = 2.776
    assert (lo, hi) == pytest.approx((4.4 - half, 4.4 + half))
    big = [float(i % 7) for i in range(100)]
    lo, hi = mean_interval(big)
    assert hi - lo == pytest.approx(2 * 1.96 * statistics.stdev(big) / 10)
    assert all(math.isnan(v) for v in mean_interval([1.0]))


def test_percentile_interpolates() -> None:
    assert percentile([1, 2, 3, 4, 5], 0.9) == pytest.approx(4.6)
    assert percentile([3.0], 0.9) == 3.0
    assert percentile(list(range(11)), 0.5) == 5


def test_miss_kinds() -> None:
    assert miss_kind(3, [False, True, True], [True, False, False]) == "learned"
    assert miss_kind(None, [False, True, False], [True, True, True]) == "learned, lost"
    assert miss_kind(None, [False, False], [False, True]) == "opened, not learned"
    assert miss_kind(None, [False, False], [False, False]) == "never opened"


def test_markdown_table_rows_and_rule():
    table = markdown_table(["a", "b"], [[1, "x"], ["–", 2.5]])
    assert table.splitlines() == ["| a | b |", "|---|---|", "| 1 | x |", "| – | 2.5 |"]


def test_paired_difference_of_a_constant_shift_is_that_shift() -> None:
    a = [1.0, 2.0, 5.0, 3.0, None, 8.0]
    b = [None if x is None else x + 0.75 for x in a]
    d, lo, hi = paired_difference(a, b, resamples=2000)
    assert (d, lo, hi) == pytest.approx((0.75, 0.75, 0.75))


def test_paired_difference_matches_the_normal_interval_of_paired_differences() -> None:
    # no unit missing: the bootstrap of paired means is the bootstrap of the mean of the
    # differences, whose 95 % interval tends to mean +- 1.96 sd / sqrt(n) (central limit)
    import numpy as np

    rng = np.random.default_rng(3)
    a = rng.integers(1, 9, size=400).astype(float)
    b = a + rng.integers(-2, 4, size=400)  # correlated with a: the pairing narrows the interval
    d, lo, hi = paired_difference(list(a), list(b), resamples=20_000, seed=1)
    diffs = b - a
    half = 1.96 * diffs.std(ddof=1) / math.sqrt(len(diffs))
    assert d == pytest.approx(diffs.mean())
    assert lo == pytest.approx(diffs.mean() - half, abs=0.02)
    assert hi == pytest.approx(diffs.mean() + half, abs=0.02)
    # unpaired (the two samples' spreads added) it would be much wider
    unpaired = 1.96 * math.sqrt(a.var(ddof=1) / 400 + b.var(ddof=1) / 400)
    assert hi - lo < 0.6 * 2 * unpaired


def test_paired_difference_leaves_units_that_never_learned_out_of_that_mean() -> None:
    a = [2.0, 2.0, 2.0, 2.0]
    b = [3.0, None, 3.0, 3.0]
    d, lo, hi = paired_difference(a, b, resamples=500)
    assert (d, lo, hi) == pytest.approx((1.0, 1.0, 1.0))
    assert all(math.isnan(x) for x in paired_difference(a, [None] * 4))
    with pytest.raises(ValueError, match="same length"):
        paired_difference(a, b[:3])
