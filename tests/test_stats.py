"""torchdoor.stats against closed forms and published values."""

from __future__ import annotations

import math
import statistics

import pytest

from torchdoor.stats import markdown_table, mean_interval, miss_kind, percentile, wilson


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
