"""What delay compensation buys, measured on the loop of :mod:`.loop`: the figures of docs/delay.md.

* :func:`circle_stiff`: issue 23's case, the circle at dt 0.1 s with stiff gains
  (k1 4, k2 2, c1 2, ws1 20), paper plant and disturbances, delay 2:
  uncompensated against compensated.
* :func:`mismatch`: runs of the default campaign spec (``load_spec(None).draw``),
  each at true delay 0, 1, 2 x compensation 0, 1, 2 (paired: the same draw in
  every cell; the draw's own delay is replaced), e RMS over the last quarter as
  validation/campaign/metrics.py defines it.
* the predictor's disturbance model: nominal (1) alone, or with the tau_w
  implied by F_hat (:func:`validation.delay.loop.lumped_disturbance_estimate`).

Every run uses the campaign's random numbers (its counter-based generator,
keyed by the run's seeds), so a compensation-0 cell is the campaign's own run
up to the controller's C (CasADi's plain emission in double here; the
campaign's precision factor is not applied: every run is double).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from symbolic.config import Config, Gains
from validation.campaign.build_cache import loop_for
from validation.campaign.engine import setup_of
from validation.campaign.metrics import windows_of
from validation.campaign.spec import PLANT_FACTORS, SENSORS, RunSpec
from validation.sim.plant import plant_parameters
from validation.sim.references import circle
from validation.sim.simulate import Setup

from .loop import LoopRun, delay_loop

__all__ = [
    "STIFF",
    "CELLS",
    "REMOVALS",
    "breakdown",
    "horizon_growth",
    "RunInputs",
    "run_inputs",
    "e_rms",
    "CellResult",
    "run_cell",
    "circle_stiff",
    "mismatch",
    "progress_line",
]

#: The issue's hand-picked stiff gains: k1 4, k2 2, c1 2, ws1 20, the rest the paper's.
STIFF = dataclasses.replace(Gains(), k1=4.0, k2=2.0, c1=2.0, ws1=20.0)


@dataclass(frozen=True)
class RunInputs:
    """Everything one run of the loop reads but the controller: the campaign's setup of a RunSpec."""

    dt: float
    duration: float
    t: np.ndarray
    ref: np.ndarray
    p: np.ndarray
    x0: np.ndarray
    lam: np.ndarray  # (n, 3) disturbance noise of (45)
    noise: np.ndarray | None  # (n + 1, 6) measurement noise, None: none
    lag: float


def run_inputs(run: RunSpec) -> RunInputs:
    """The inputs the campaign loop gives ``run``: setup, reference samples, its drawn noise (the loop's generator)."""
    setup = setup_of(run)
    n = setup.n_steps
    t = np.arange(n + 1) * run.dt
    gen = loop_for(Config())  # the campaign's library: its generator, uuv_campaign_gaussian
    lam = np.zeros((n, 3))
    if run.disturbance_scale != 0.0:
        lam = np.column_stack([run.disturbance_scale * gen.gaussian(run.disturbance_seed, i, n) for i in range(3)])
    std = run.noise_std
    noise = None
    if any(s != 0.0 for s in std):
        noise = np.column_stack(
            [s * gen.gaussian(run.noise_seed, i, n + 1) if s != 0.0 else np.zeros(n + 1) for i, s in enumerate(std)]
        )
    return RunInputs(
        run.dt,
        run.duration,
        t,
        setup.reference.ref(t),
        np.array(plant_parameters(setup.plant)),
        np.array(setup.offset.plant_state(setup.reference), dtype=float),
        lam,
        noise,
        run.lag,
    )


def e_rms(res: LoopRun, ref: np.ndarray, t: np.ndarray, duration: float, which: str = "last") -> float:
    """e RMS over the last quarter (``which`` 'last') or half ('half') of the run, metrics.py's windows.

    A run that stopped early: over the last quarter (half) of what it reached, as the campaign's fallback.
    """
    w = windows_of(duration)
    k = res.completed
    start = w.last if which == "last" else w.half
    tk = t[: k + 1]
    if not np.any(tk >= start):
        start = (0.75 if which == "last" else 0.5) * tk[-1]
    sel = tk >= start
    e2 = (res.X[:, 0] - ref[: k + 1, 0]) ** 2 + (res.X[:, 1] - ref[: k + 1, 1]) ** 2
    return float(math.sqrt(e2[sel].mean()))


@dataclass(frozen=True)
class CellResult:
    """One run in one cell: true delay, compensation, its e RMS (last quarter), finite, the prediction's error."""

    run_id: int
    delay: int
    comp: int
    disturbance: str
    e_rms: float
    finite: bool
    # m, RMS over the run of |predicted (x, y) - true (x, y) - the position noise of the measurement|: what the
    # prediction adds to the sensor's own error (model error, integration, the velocity and heading noise carried)
    pred_pos_rms: float


def run_cell(
    run: RunSpec, inputs: RunInputs, delay: int, comp: int, controller: Config, disturbance: str = "none"
) -> CellResult:
    """``run`` with true delay ``delay`` and ``controller`` compensating ``comp`` periods."""
    cfg = controller.with_options(variant=run.variant, delay_steps=comp)
    res = delay_loop(cfg, disturbance).run(
        inputs.dt, inputs.t, inputs.ref, inputs.p, inputs.x0, inputs.lam, inputs.noise, delay=delay, lag=inputs.lag
    )
    n = len(inputs.t) - 1
    k = res.completed
    dpos = res.pred[:k, :2] - res.X[:k, :2]
    if inputs.noise is not None:  # the measurement of step j is X[j - delay] + noise[j]
        dpos = dpos - inputs.noise[:k, :2]
    pred = float(np.sqrt(np.mean(np.sum(dpos**2, axis=1)))) if k else math.nan
    return CellResult(
        run.run_id, delay, comp, disturbance, e_rms(res, inputs.ref, inputs.t, inputs.duration), k == n, pred
    )


def circle_stiff(delay: int = 2, gains: Gains = STIFF, disturbance: str = "none") -> dict[str, float]:
    """Issue 23's measurement: circle, dt 0.1 s, default start, paper plant (+10 %) and (45) (seed 2015).

    e RMS over the last quarter [m]: no delay; ``delay`` uncompensated; ``delay`` compensated.
    """
    base = dataclasses.replace(Config(), gains=gains)
    s = Setup.paper(circle(), base, dt=0.1)
    t = s.times()
    ref, lam = s.reference.ref(t), s.noise()
    x0, p = s.offset.plant_state(s.reference), np.array(plant_parameters(s.plant))

    def one(d: int, n: int) -> float:
        res = delay_loop(base.with_options(delay_steps=n), disturbance).run(0.1, t, ref, p, x0, lam, delay=d)
        return e_rms(res, ref, t, s.horizon)

    return {
        "no delay": one(0, 0),
        f"delay {delay}, uncompensated": one(delay, 0),
        f"delay {delay}, compensated {delay}": one(delay, delay),
    }


#: The cells of :func:`mismatch`: (true delay, compensation, disturbance model) for delays and compensations
#: 0, 1, 2 with the nominal predictor, and the matched cells again with the F_hat model.
CELLS: tuple[tuple[int, int, str], ...] = (
    *((d, c, "none") for d in (0, 1, 2) for c in (0, 1, 2)),
    (1, 1, "F_hat"),
    (2, 2, "F_hat"),
)


def mismatch(
    runs: Sequence[RunSpec],
    controller: Config,
    cells: Sequence[tuple[int, int, str]] = CELLS,
    on_run: Callable[[int, list[CellResult]], None] | None = None,
) -> list[CellResult]:
    """Every run in every (true delay, compensation, disturbance model) cell, the draw's own delay replaced.

    ``on_run(i, results)`` after each run (progress, saving): a KeyboardInterrupt then loses only the run
    in progress.
    """
    out: list[CellResult] = []
    for i, run in enumerate(runs):
        inputs = run_inputs(run)
        res = [run_cell(run, inputs, d, c, controller, dist) for d, c, dist in cells]
        out += res
        if on_run is not None:
            on_run(i, res)
    return out


#: One factor of the default spec set to its nominal value at a time (what limits matched compensation).
REMOVALS: dict[str, dict[str, float]] = {
    "as drawn": {},
    "plant nominal (all f_* = 1)": {f"f_{n}": 1.0 for n in PLANT_FACTORS},
    "no actuator lag": {"lag": 0.0},
    "no measurement noise": {"noise_scale": 0.0, **{f"noise_{x}": 0.0 for x in SENSORS}},
    "no disturbance": {"disturbance_scale": 0.0},
}
REMOVALS["all four"] = {k: v for d in list(REMOVALS.values())[1:] for k, v in d.items()}


def breakdown(runs: Sequence[RunSpec], controller: Config) -> list[tuple[str, float, float, float]]:
    """Per :data:`REMOVALS` row: median e RMS of (delay 0, comp 0), (delay 2, comp 2), (delay 2, comp 0) on ``runs``."""
    out = []
    for label, change in REMOVALS.items():
        cells = {k: [] for k in ("00", "22", "20")}
        for run in runs:
            r = dataclasses.replace(run, **change)
            inputs = run_inputs(r)
            for key, (d, c) in (("00", (0, 0)), ("22", (2, 2)), ("20", (2, 0))):
                cells[key].append(run_cell(r, inputs, d, c, controller).e_rms)
        out.append((label, *(float(np.median(cells[k])) for k in ("00", "22", "20"))))
    return out


def horizon_growth(
    runs: Sequence[RunSpec], controller: Config, ns: Sequence[int] = (1, 2, 5, 10), dt: float = 0.1
) -> list[tuple[int, float, float, float, float]]:
    """Per N, ``runs`` at ``dt``: median e RMS undelayed, delay N compensated, delay N uncompensated, and the
    median RMS error of the predicted position (the sensor's own noise taken out)."""
    out = []
    runs = [dataclasses.replace(r, dt=dt) for r in runs]
    inputs = [run_inputs(r) for r in runs]
    base = float(np.median([run_cell(r, i, 0, 0, controller).e_rms for r, i in zip(runs, inputs)]))
    for n in ns:
        comp = [run_cell(r, i, n, n, controller) for r, i in zip(runs, inputs)]
        unc = [run_cell(r, i, n, 0, controller).e_rms for r, i in zip(runs, inputs)]
        out.append(
            (
                n,
                base,
                float(np.median([c.e_rms for c in comp])),
                float(np.median(unc)),
                float(np.median([c.pred_pos_rms for c in comp])),
            )
        )
    return out


def progress_line(done: int, total: int, t0: float) -> str:
    """'done/total runs, rate, ETA' for long studies."""
    el = time.perf_counter() - t0
    rate = done / el if el > 0 else 0.0
    eta = (total - done) / rate if rate > 0 else math.inf
    return f"{done}/{total} runs, {rate:.2f} runs/s, ETA {eta:.0f} s"
