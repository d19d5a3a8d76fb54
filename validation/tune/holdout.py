"""The held-out check: start gains (the paper's) and tuned gains on runs the tuner never saw, compared run for run.

Two sets, both on the campaign engine (:mod:`validation.tune.training`): the
validation runs of the campaign spec (another seed, so other parameter
errors, disturbances, noise and starts) and the paper's three scenarios from
the paper's start. This module summarises and compares their figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["Summary", "summarise", "paired", "Target", "targets", "enforced_limit", "PLANT_MEDIAN_FRACTION"]

#: Issue 25's target on an external plant (--plant): the tuned held-out median at most this fraction of the start's.
PLANT_MEDIAN_FRACTION = 0.6

Rows = Sequence[Mapping[str, Any]]


@dataclass(frozen=True)
class Summary:
    """The comparison figures of one configuration over one set of runs."""

    runs: int
    e_median: float  # [m] e RMS over the last quarter, median over runs (non-finite runs count as +inf)
    e_p95: float  # [m] 95th percentile
    converged: float  # fraction
    reversed: float  # fraction
    nonfinite: float  # fraction
    peak_tau_u: float  # [N] over all runs
    peak_tau_r: float  # [N m]
    tv_tau_u_per_s: float  # [N/s] median over runs
    tv_tau_r_per_s: float  # [N m/s] median
    saturated: float  # mean fraction of time at a limit


def _e(rows: Rows) -> np.ndarray:
    return np.array(
        [
            math.inf if r["nonfinite"] or not math.isfinite(r["e_rms_last_quarter"]) else r["e_rms_last_quarter"]
            for r in rows
        ],
        dtype=float,
    )


def _finite_max(values: list[float]) -> float:
    v = [x for x in values if math.isfinite(x)]
    return max(v) if v else math.nan


def summarise(rows: Rows) -> Summary:
    """:class:`Summary` of ``rows`` (figures per run, :data:`validation.tune.figures.FIGURES`)."""
    if not rows:
        raise ValueError("no runs to summarise")
    e = _e(rows)
    frac = lambda key: float(np.mean([bool(r[key]) for r in rows]))  # noqa: E731
    return Summary(
        runs=len(rows),
        e_median=float(np.percentile(e, 50, method="inverted_cdf")) if np.any(np.isinf(e)) else float(np.median(e)),
        e_p95=float(np.percentile(e, 95, method="inverted_cdf"))
        if np.any(np.isinf(e))
        else float(np.percentile(e, 95)),
        converged=frac("converged"),
        reversed=frac("reversed"),
        nonfinite=frac("nonfinite"),
        peak_tau_u=_finite_max([float(r["peak_tau_u"]) for r in rows]),
        peak_tau_r=_finite_max([float(r["peak_tau_r"]) for r in rows]),
        tv_tau_u_per_s=float(np.nanmedian([float(r["tv_tau_u_per_s"]) for r in rows])),
        tv_tau_r_per_s=float(np.nanmedian([float(r["tv_tau_r_per_s"]) for r in rows])),
        saturated=float(np.nanmean([float(r["frac_saturated"]) for r in rows])),
    )


def paired(start: Rows, tuned: Rows) -> dict[str, float]:
    """Run for run on the same runs: fraction where tuned has the lower e RMS, median ratio tuned/start."""
    if len(start) != len(tuned):
        raise ValueError(f"paired comparison of {len(start)} against {len(tuned)} runs")
    a, b = _e(start), _e(tuned)
    both = np.isfinite(a) & np.isfinite(b) & (a > 0)
    return {
        "tuned_better": float(np.mean(b < a)),
        "median_ratio": float(np.median(b[both] / a[both])) if np.any(both) else math.nan,
    }


@dataclass(frozen=True)
class Target:
    name: str
    start: float
    tuned: float
    goal: str
    met: bool


def enforced_limit(limit: float) -> float:
    """The largest |tau| the C of either precision may output at ``limit``: the double limit, or its float32
    rounding where that is larger (the float32 C clamps at the float nearest 52.7, 52.700000763)."""
    return max(float(limit), float(np.float32(limit)))


def targets(
    start: Summary, tuned: Summary, tau_u_max: float, tau_r_max: float, median_fraction: float = 1 / 3
) -> list[Target]:
    """The issue's held-out targets, each with both values and whether tuned meets it (the median at most
    ``median_fraction`` of the start's: issue 11's 1/3, or issue 25's 0.6 on an external plant)."""
    goal = "<= 1/3 of start" if abs(median_fraction - 1 / 3) < 1e-12 else f"<= {median_fraction:g} x start"
    return [
        Target(
            "median e RMS last 1/4 [m]",
            start.e_median,
            tuned.e_median,
            goal,
            tuned.e_median <= start.e_median * median_fraction,
        ),
        Target("p95 e RMS last 1/4 [m]", start.e_p95, tuned.e_p95, "<= start", tuned.e_p95 <= start.e_p95),
        Target("converged fraction", start.converged, tuned.converged, ">= start", tuned.converged >= start.converged),
        Target(
            "median TV tau_r per s [N m/s]",
            start.tv_tau_r_per_s,
            tuned.tv_tau_r_per_s,
            "<= start",
            tuned.tv_tau_r_per_s <= start.tv_tau_r_per_s,
        ),
        # a run's peak is compared with the limit its precision's C holds, not the double value
        Target(
            "peak abs(tau_u) [N]",
            start.peak_tau_u,
            tuned.peak_tau_u,
            f"<= {tau_u_max:g}",
            tuned.peak_tau_u <= enforced_limit(tau_u_max),
        ),
        Target(
            "peak abs(tau_r) [N m]",
            start.peak_tau_r,
            tuned.peak_tau_r,
            f"<= {tau_r_max:g}",
            tuned.peak_tau_r <= enforced_limit(tau_r_max),
        ),
    ]
