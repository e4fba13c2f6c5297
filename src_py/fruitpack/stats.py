"""Interval estimates for the rates fruitpack reports.

Every rate goes out with its denominator and a Wilson 95 % score interval (SPEC additions): it
stays inside [0, 1] and keeps a sensible width at the small counts of a banana row, where the
normal approximation collapses to [p, p] at p = 0 or 1."""

from __future__ import annotations

import math
from collections.abc import Sequence

Z95 = 1.959963984540054  # two-sided 95 % quantile of the standard normal


def wilson_interval(successes: float, n: float, z: float = Z95) -> list[float] | None:
    """[low, high] of the Wilson score interval for `successes` out of `n`; None when n is 0
    (no rate, so no interval)."""
    if n < 0 or successes < 0 or successes > n:
        raise ValueError(f"a rate needs 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return None
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return [max(0.0, centre - half), min(1.0, centre + half)]


def paired_difference(a: Sequence[float], b: Sequence[float], z: float = Z95) -> tuple[float, list[float]]:
    """Mean of a - b over paired units (the same seeds) and its normal 95 % interval: the
    comparison of two rows on the same scenes, per scene, so the scenes' own difficulty cancels."""
    if len(a) != len(b) or not a:
        raise ValueError("a paired difference needs two equally long, non-empty lists")
    d = [x - y for x, y in zip(a, b)]
    mean = sum(d) / len(d)
    if len(d) == 1:
        return mean, [mean, mean]
    var = sum((x - mean) ** 2 for x in d) / (len(d) - 1)
    half = z * math.sqrt(var / len(d))
    return mean, [mean - half, mean + half]


def difference_interval(s1: float, n1: float, s2: float, n2: float, z: float = Z95) -> tuple[float, list[float]] | None:
    """p1 - p2 of two independent rates (s1 of n1, s2 of n2) and Newcombe's 95 % interval for it
    (his method 10, from the two Wilson intervals): for two runs of a row on different code, where
    no scene pairs its attempts with the other run's. None when either rate has no denominator."""
    a, b = wilson_interval(s1, n1, z), wilson_interval(s2, n2, z)
    if a is None or b is None:
        return None
    p1, p2 = s1 / n1, s2 / n2
    d = p1 - p2
    low = d - math.sqrt((p1 - a[0]) ** 2 + (b[1] - p2) ** 2)
    high = d + math.sqrt((a[1] - p1) ** 2 + (p2 - b[0]) ** 2)
    return d, [low, high]
