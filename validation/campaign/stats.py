"""Confidence intervals for the campaign's figures: one fraction (Wilson), and the paired comparisons of two
controllers on the same runs (a difference of paired fractions, Newcombe; a ratio of medians, paired bootstrap)."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

__all__ = ["Z95", "wilson", "paired_difference", "paired_bootstrap_ratio"]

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


def paired_difference(both: int, b_only: int, a_only: int, neither: int, z: float = Z95) -> tuple[float, float, float]:
    """(p_B - p_A, lower, upper) for a property of paired runs: Newcombe's (1998) method 10.

    ``both``, ``b_only``, ``a_only``, ``neither`` count the pairs where the
    property holds under both controllers, under B only, under A only, under
    neither. The interval combines the Wilson intervals of the two marginal
    fractions ("square and add") with their correlation phi, corrected as
    Newcombe does (phi = 0 for 0 <= ad - bc <= n/2, shrunk by n/2 above); it
    stays inside [-1, 1] and keeps its coverage where the fractions sit near
    0 or 1, unlike the Wald interval (b - c)/n +- z sqrt(...). nan for no pairs.
    """
    n = both + b_only + a_only + neither
    if n == 0:
        return (math.nan, math.nan, math.nan)
    kb, ka = both + b_only, both + a_only  # runs with the property under B, under A
    pb, lb, ub = wilson(kb, n, z)
    pa, la, ua = wilson(ka, n, z)
    margins = kb * (n - kb) * ka * (n - ka)
    phi = 0.0
    if margins > 0:
        cross = both * neither - b_only * a_only
        if cross > n / 2:
            phi = (cross - n / 2) / math.sqrt(margins)
        elif cross < 0:
            phi = cross / math.sqrt(margins)
    d = (b_only - a_only) / n
    lower = d - math.sqrt(max(0.0, (pb - lb) ** 2 - 2 * phi * (pb - lb) * (ua - pa) + (ua - pa) ** 2))
    upper = d + math.sqrt(max(0.0, (ub - pb) ** 2 - 2 * phi * (ub - pb) * (pa - la) + (pa - la) ** 2))
    return (d, max(-1.0, lower), min(1.0, upper))


def paired_bootstrap_ratio(
    a: np.ndarray,
    b: np.ndarray,
    seed: int,
    resamples: int = 2000,
    level: float = 0.95,
    statistic: Callable[..., np.ndarray] = np.median,
) -> tuple[float, float, float]:
    """(stat(b) / stat(a), lower, upper): a ratio of two controllers' statistics (median by default) over
    the same runs, with the percentile interval of the paired bootstrap.

    Each resample draws run indices with replacement and takes *both*
    controllers' values of those runs, so the interval carries the pairing
    (the runs' common difficulty cancels in the ratio). Seeded by ``seed``:
    the same inputs give the same interval. Infinite values (runs without a
    figure, counted as the worst) are allowed while the statistic stays finite.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired samples must be two 1-d arrays of one length, got {a.shape} and {b.shape}")
    n = len(a)
    if n == 0:
        return (math.nan, math.nan, math.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        est = float(statistic(b) / statistic(a))
        rng = np.random.default_rng(seed)
        ratios = np.empty(resamples)
        block = max(1, 2_000_000 // n)  # resamples per batch: ~16 MB of indices at a time
        for s in range(0, resamples, block):
            idx = rng.integers(0, n, size=(min(block, resamples - s), n))
            ratios[s : s + len(idx)] = statistic(b[idx], axis=1) / statistic(a[idx], axis=1)
    lo, hi = np.quantile(ratios, [(1 - level) / 2, (1 + level) / 2])
    return (est, float(lo), float(hi))
