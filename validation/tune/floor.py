"""What limits the held-out median: the latency floor of each run, and e RMS by control period and delay.

The controller of a run with ``delay`` periods of measurement delay sees the
vehicle where it was ``delay * dt`` seconds ago and compares it with the
reference *now* (``validation/sim/csrc/campaign_loop.c``: measurement
X[k - delay], reference at t_k). A law that drives its measured error to
zero therefore leaves the true vehicle ahead of the reference by the
distance the reference covers in ``delay * dt``: vp delay dt, 0.1 m at 1 m/s
with one period of 0.1 s. No gain can remove it, since the gains are the
same for every delay (the law has no delay compensation); this module
measures that distance per run, as the RMS over the last quarter of
``|p_d(t) - p_d(t - delay dt)|`` (the metric's window), from the reference alone.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from validation.campaign.spec import RunSpec
from validation.sim.references import get_reference

__all__ = ["latency_floor", "by_period_and_delay", "floor_count"]


def latency_floor(run: RunSpec) -> float:
    """RMS over the last quarter of |p_d(t) - p_d(t - delay dt)| [m]: the e RMS left by tracking the delayed
    measurement exactly (0 without delay)."""
    if run.delay == 0:
        return 0.0
    ref = get_reference(run.scenario)
    t = np.arange(round(run.duration / run.dt) + 1) * run.dt
    t = t[t >= 0.75 * run.duration]  # the samples of e_rms_last_quarter (validation.campaign.metrics)
    now, before = ref.ref(t), ref.ref(t - run.delay * run.dt)
    return float(np.sqrt(np.mean((now[:, 0] - before[:, 0]) ** 2 + (now[:, 1] - before[:, 1]) ** 2)))


def floor_count(runs: Sequence[RunSpec], level: float) -> int:
    """How many ``runs`` have a latency floor above ``level`` [m]."""
    return sum(latency_floor(r) > level for r in runs)


def by_period_and_delay(runs: Sequence[RunSpec], start: Sequence[Mapping[str, Any]],
                        tuned: Sequence[Mapping[str, Any]]) -> list[dict[str, float]]:
    """Per (dt, delay) group of ``runs``: count, median latency floor, median e RMS last 1/4 of start and tuned [m]."""
    if not len(runs) == len(start) == len(tuned):
        raise ValueError(f"{len(runs)} runs with {len(start)} and {len(tuned)} rows of figures")
    groups: dict[tuple[float, int], list[int]] = {}
    for i, r in enumerate(runs):
        groups.setdefault((r.dt, r.delay), []).append(i)
    e = lambda rows, idx: float(np.median([float(rows[i]["e_rms_last_quarter"]) for i in idx]))  # noqa: E731
    return [{"dt": dt, "delay": delay, "runs": len(idx), "floor": float(np.median([latency_floor(runs[i]) for i in idx])),
             "start": e(start, idx), "tuned": e(tuned, idx)} for (dt, delay), idx in sorted(groups.items())]
