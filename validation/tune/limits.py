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

:func:`floor_table` measures the other limits: the held-out runs again with
the noise off, without delay and lag, at dt 0.01 s, ... (:data:`CONDITIONS`),
for the start and the tuned gains.

:func:`bound_search` measures how low the held-out median can go at all:
CMA-ES from the tuned gains, minimising the median of the held-out runs
themselves (:func:`median_evaluator`). A search that sees the test set is no
tuning; it gives the figure that a tuning could at best reach on that set, as
far as CMA-ES finds it.

The library of the floor measurement; its command is ``python -m
validation.tune.floor`` (:mod:`.floor`), the tuner's report uses
:func:`by_period_and_delay` and :func:`floor_count`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np

from symbolic.config import Config
from validation.campaign.cluster import WORKER_WAIT
from validation.campaign.spec import SENSORS, RunSpec
from validation.sim.references import get_reference

if TYPE_CHECKING:
    from .search import TuneResult
    from .settings import TuneSettings

__all__ = [
    "latency_floor",
    "by_period_and_delay",
    "floor_count",
    "CONDITIONS",
    "floor_table",
    "median_evaluator",
    "below_level",
    "Bound",
    "bound_search",
]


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


def by_period_and_delay(
    runs: Sequence[RunSpec], start: Sequence[Mapping[str, Any]], tuned: Sequence[Mapping[str, Any]]
) -> list[dict[str, float]]:
    """Per (dt, delay) group of ``runs``: count, median latency floor, median e RMS last 1/4 of start and tuned [m]."""
    if not len(runs) == len(start) == len(tuned):
        raise ValueError(f"{len(runs)} runs with {len(start)} and {len(tuned)} rows of figures")
    groups: dict[tuple[float, int], list[int]] = {}
    for i, r in enumerate(runs):
        groups.setdefault((r.dt, r.delay), []).append(i)
    e = lambda rows, idx: float(np.median([float(rows[i]["e_rms_last_quarter"]) for i in idx]))  # noqa: E731
    return [
        {
            "dt": dt,
            "delay": delay,
            "runs": len(idx),
            "floor": float(np.median([latency_floor(runs[i]) for i in idx])),
            "start": e(start, idx),
            "tuned": e(tuned, idx),
        }
        for (dt, delay), idx in sorted(groups.items())
    ]


# --- the floor measurement: the held-out runs again with one limit removed at a time -------------------------


def _quiet(r: RunSpec) -> RunSpec:
    return dataclasses.replace(r, noise_scale=0.0, **{f"noise_{s}": 0.0 for s in SENSORS})


#: name -> the held-out run with that limit removed (everything else, seeds included, as drawn)
CONDITIONS: dict[str, Callable[[RunSpec], RunSpec]] = {
    "as drawn": lambda r: r,
    "noise off": _quiet,
    "no delay, no lag": lambda r: dataclasses.replace(r, delay=0, lag=0.0),
    "dt 0.01 s": lambda r: dataclasses.replace(r, dt=0.01),
    "noise off, no delay, no lag": lambda r: dataclasses.replace(_quiet(r), delay=0, lag=0.0),
}


def floor_table(
    start: Config, tuned: Config, runs: Sequence[RunSpec], client: Any = None, worker_wait: float = WORKER_WAIT
) -> list[dict[str, float | str]]:
    """Per condition of :data:`CONDITIONS`: median e RMS last 1/4 of both gain sets on the held-out ``runs`` and how
    many runs each has below 1/3 of the start gains' median as drawn (the target's level)."""
    from .training import evaluate_figures  # the engine batch: imported here so the floor functions stay light

    rows, level = [], None
    for name, change in CONDITIONS.items():
        a, b = evaluate_figures(
            [start, tuned], [change(r) for r in runs], client, chunk_size=25, worker_wait=worker_wait
        )
        ea, eb = (np.array([float(x["e_rms_last_quarter"]) for x in rows_]) for rows_ in (a, b))
        level = float(np.median(ea)) / 3 if level is None else level
        rows.append(
            {
                "condition": name,
                "start": float(np.median(ea)),
                "tuned": float(np.median(eb)),
                "start_below": int(np.sum(ea <= level)),
                "tuned_below": int(np.sum(eb <= level)),
                "level": level,
            }
        )
    return rows


# --- the bound: the lowest held-out median a search that sees the held-out runs finds ----------------------------


def median_evaluator(
    runs: Sequence[RunSpec], client: Any = None, worker_wait: float = WORKER_WAIT
) -> Callable[[list[Config]], list[float]]:
    """``configs -> median e RMS last 1/4 over runs`` [m] (the target's figure, nothing else: no constraint on
    convergence or effort, so the bound is the most favourable to the target)."""
    from .training import evaluate_figures

    def evaluate_batch(configs: list[Config]) -> list[float]:
        per = evaluate_figures(configs, runs, client, worker_wait=worker_wait)
        return [float(np.median([float(x["e_rms_last_quarter"]) for x in rows])) for rows in per]

    return evaluate_batch


def below_level(runs: Sequence[RunSpec], rows: Sequence[Mapping[str, Any]], level: float) -> dict[str, int]:
    """How many ``runs`` end at or below ``level`` [m], in all and among those whose latency floor is not above it."""
    e = [float(x["e_rms_last_quarter"]) for x in rows]
    free = [latency_floor(r) <= level for r in runs]
    return {
        "below": int(sum(x <= level for x in e)),
        "free": int(sum(free)),
        "free_below": int(sum(x <= level and f for x, f in zip(e, free))),
    }


@dataclass(frozen=True)
class Bound:
    """What :func:`bound_search` found: the search's result and the runs at or below the level with its best gains."""

    result: TuneResult
    counts: dict[str, int]  # below_level of the best gains


def bound_search(
    tuned: Config,
    runs: Sequence[RunSpec],
    level: float,
    budget: int,
    settings: TuneSettings,
    out: Path,
    client: Any,
    worker_wait: float = WORKER_WAIT,
) -> Bound:
    """CMA-ES from ``tuned`` minimising the median of ``runs`` themselves, ``budget`` evaluations, state in ``out``
    (resumed if it holds one); :class:`~.search.ResumeError` if that state is not this search's."""
    from .search import STATE_FILE, tune
    from .training import evaluate_figures
    from .variables import active_variables

    variables = active_variables(tuned)
    # the tuner's own population and step (the spec's [tune] table): the start is already a tuned point
    res = tune(
        tuned,
        variables,
        median_evaluator(runs, client, worker_wait),
        budget,
        settings.popsize,
        settings.sigma0,
        0,
        out,
        resume=(out / STATE_FILE).exists(),
        tag="held-out median bound",
    )
    return Bound(res, below_level(runs, evaluate_figures([res.best], runs, client, worker_wait=worker_wait)[0], level))
