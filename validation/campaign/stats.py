"""Binomial confidence intervals for the campaign's fractions."""

from __future__ import annotations

import math

__all__ = ["Z95", "wilson"]

#: Two-sided 95 % normal quantile.
Z95 = 1.959963984540054


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float, float]:
    """(fraction, lower, upper): the Wilson score interval of ``successes`` out of ``n`` (nan for n = 0).

    Wilson rather than the normal approximation because campaign fractions
    sit near 0 or 1, where p +- z sqrt(p(1-p)/n) collapses to a point.
    """
    if n == 0:
        return (math.nan, math.nan, math.nan)
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # at k = 0 or k = n the bound is exactly 0 or 1; the closed form only misses it by a rounding
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (p, lo, hi)
