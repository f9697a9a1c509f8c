"""Comparing two cells from their summary statistics: Welch's t-test (scipy).

A cell of our tables is a mean and sample std over a few seeds; the paper's are over 10. Welch's
test does not assume equal variances, which matters here: a cell whose seeds all reach 100.0 has
no spread at all. With 3 seeds a side the test has few degrees of freedom (2 to 4), so only large
differences come out significant, and a non-significant one is no evidence of equality
(docs/reproduction.md, "What 3 seeds can show").
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import stats


class Welch(NamedTuple):
    difference: float  # mean1 - mean2
    t: float           # nan where neither side has any spread
    df: float          # Welch-Satterthwaite degrees of freedom
    p: float           # two-sided


def welch(mean1: float, std1: float, n1: int, mean2: float, std2: float, n2: int) -> Welch:
    """Welch's two-sided t-test from each side's mean, sample std (ddof = 1) and count."""
    if n1 < 2 or n2 < 2:
        raise ValueError(f"Welch's test needs at least 2 values a side, got {n1} and {n2}")
    difference = mean1 - mean2
    if std1 == 0 and std2 == 0:  # scipy would divide by zero: no spread, no test
        return Welch(difference, float("nan"), float("nan"), float("nan"))
    result = stats.ttest_ind_from_stats(mean1, std1, n1, mean2, std2, n2, equal_var=False)
    return Welch(difference, float(result.statistic), welch_df(std1, n1, std2, n2), float(result.pvalue))


def welch_df(std1: float, n1: int, std2: float, n2: int) -> float:
    """Welch-Satterthwaite: (v1 + v2)^2 / (v1^2 / (n1 - 1) + v2^2 / (n2 - 1)), v = std^2 / n
    (the degrees of freedom scipy's test uses, which its result does not return)."""
    v1, v2 = std1 ** 2 / n1, std2 ** 2 / n2
    return (v1 + v2) ** 2 / (v1 ** 2 / (n1 - 1) + v2 ** 2 / (n2 - 1))


def summary(values) -> tuple[float, float, int]:
    """(mean, sample std, n) of a cell's per-seed values."""
    values = np.asarray(values, float)
    return float(values.mean()), float(values.std(ddof=1)) if len(values) > 1 else 0.0, len(values)


def statistic(result: Welch) -> str:
    """t, degrees of freedom and p, or why there is no test."""
    if np.isnan(result.t):
        return "no spread on either side, so no test"
    p = "p < 0.001" if result.p < 0.001 else f"p = {result.p:.3f}"
    return f"t = {result.t:.2f} (df {result.df:.1f}), {p}"


def describe(result: Welch) -> str:
    """One line: the difference, t, degrees of freedom and p."""
    return f"difference {result.difference:+.2f}, Welch's {statistic(result)}" if not np.isnan(result.t) else \
        f"difference {result.difference:+.2f}; {statistic(result)}"
