"""The objective J: each term and penalty with its weight, hand-computed; and the figures of a real run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symbolic.config import Config
from validation.sim.closed_loop import build_closed_loop
from validation.sim.metrics import compute_metrics
from validation.sim.references import get_reference
from validation.sim.simulate import Setup, run_c
from validation.campaign.engine import evaluate
from validation.campaign.spec import load_spec
from validation.tune.figures import FIGURES, engine_figures
from validation.tune.training import paper_runs
from validation.tune.objective import objective, run_cost
from validation.tune.settings import Weights, load_settings

pytestmark = pytest.mark.tune

W = Weights(
    tracking=1.0,
    log_tracking=0.0,
    tracking_floor=0.005,
    effort=0.5,
    chattering_u=2.0,
    chattering_r=3.0,
    reversal=7.0,
    nonconvergence=11.0,
    nonfinite=13.0,
    saturation=17.0,
    saturation_allowed=0.1,
)
CLEAN = dict(
    e_rms_last_half=0.25,
    e_rms_last_quarter=0.2,
    converged=True,
    reversed=False,
    nonfinite=False,
    peak_tau_u=300.0,
    peak_tau_r=20.0,
    mean_abs_tau_u=200.0,
    mean_abs_tau_r=10.0,
    tv_tau_u_per_s=4.0,
    tv_tau_r_per_s=1.0,
    frac_saturated=0.05,
)
# J is a sum of a few doubles: exact up to rounding of that sum
SUM = 1e-12


def test_a_clean_run_costs_tracking_plus_effort_plus_chattering():
    expected = 0.25 + 0.5 * (200 / 2000 + 10 / 1000) + 2.0 * 4 / 2000 + 3.0 * 1 / 1000
    assert run_cost(CLEAN, W, 2000.0, 1000.0) == pytest.approx(expected, rel=SUM)


def test_the_log_tracking_term_is_log1p_of_e_over_the_floor_and_scales_with_its_weights():
    w = Weights(**{**W.__dict__, "tracking": 2.0, "log_tracking": 0.3, "tracking_floor": 0.05})
    # 2 e + 0.3 ln(1 + 0.25 / 0.05) on top of the effort and chattering terms of the clean run
    extra = 2.0 * 0.25 + 0.3 * math.log(6.0) - 0.25
    assert run_cost(CLEAN, w, 2000.0, 1000.0) - run_cost(CLEAN, W, 2000.0, 1000.0) == pytest.approx(extra, rel=1e-12)


def test_with_the_log_term_halving_e_pays_the_same_on_a_small_and_a_large_error():
    """What the log term is for: J ranks by the geometric mean of e, so a run tracking to 2 cm counts as much
    as one at 20 cm (the linear mean is dominated by the large ones)."""
    w = Weights(**{**W.__dict__, "tracking": 0.0, "log_tracking": 1.0, "tracking_floor": 1e-6})

    def gain(e: float) -> float:
        return run_cost({**CLEAN, "e_rms_last_half": e}, w, 2000.0, 1000.0) - run_cost(
            {**CLEAN, "e_rms_last_half": e / 2}, w, 2000.0, 1000.0
        )

    # ln(1 + e/f) - ln(1 + e/(2 f)) -> ln 2 for e >> f; with f = 1e-6 m the difference is below 1e-4
    assert gain(0.02) == pytest.approx(math.log(2.0), abs=1e-4)
    assert gain(0.2) == pytest.approx(math.log(2.0), abs=1e-4)


@pytest.mark.parametrize(
    "change, extra",
    [
        (dict(reversed=True), 7.0),
        (dict(converged=False), 11.0),
        (dict(frac_saturated=0.1), 0.0),  # at the allowed fraction: no penalty yet
        (dict(frac_saturated=0.3), 17.0 * 0.2),
    ],
)
def test_each_penalty_adds_its_weight(change, extra):
    base = run_cost(CLEAN, W, 2000.0, 1000.0)
    assert run_cost({**CLEAN, **change}, W, 2000.0, 1000.0) - base == pytest.approx(extra, rel=1e-9, abs=SUM)


def test_a_non_finite_run_costs_the_non_finite_and_non_convergence_weights_alone():
    for bad in (dict(nonfinite=True), dict(e_rms_last_half=math.nan)):
        assert run_cost({**CLEAN, **bad}, W, 2000.0, 1000.0) == 13.0 + 11.0


def test_objective_is_the_mean_over_runs_and_refuses_an_empty_set():
    rows = [CLEAN, {**CLEAN, "reversed": True}]
    assert objective(rows, W, 2000.0, 1000.0) == pytest.approx(run_cost(CLEAN, W, 2000.0, 1000.0) + 3.5, rel=SUM)
    with pytest.raises(ValueError, match="empty"):
        objective([], W, 2000.0, 1000.0)


def test_engine_figures_of_the_paper_circle_agree_with_the_simulation(tmp_path, monkeypatch):
    """The tuner's figures from the campaign engine against validation.sim (the reproduce loop and its metrics,
    an independent implementation) on the paper's circle from the paper's start."""
    monkeypatch.setenv("UUV_DSMC_CACHE", str(tmp_path / "cache"))
    cfg = Config()
    run = paper_runs(load_spec(None))[0]
    assert run.scenario == "circle"
    fig = engine_figures(evaluate([run], client=None, progress=False))[0]
    setup = Setup.paper(get_reference("circle"), cfg)  # reproduce's defaults: start, seed 2015, dt 0.01
    traj = run_c(setup, build_closed_loop(cfg, setup.plant, 1, tmp_path / "sim"))
    m = compute_metrics(traj, "circle", "default")
    e = np.hypot(traj.X[:, 0] - traj.ref[:, 0], traj.X[:, 1] - traj.ref[:, 1])
    assert set(fig) == set(FIGURES)
    # the two loops are the same C on the same inputs (bit-identical by tests/sim); the figures are the same
    # formulas summed in other orders: rounding only
    close = dict(rel=1e-12)
    assert fig["e_rms_last_quarter"] == pytest.approx(m.e_rms_last_quarter, **close)
    assert fig["e_rms_last_half"] == pytest.approx(np.sqrt(np.mean(e[traj.t >= 300.0] ** 2)), **close)
    assert fig["tv_tau_r_per_s"] == pytest.approx(m.tv_tau_r / 600.0, **close)
    assert fig["tv_tau_u_per_s"] == pytest.approx(m.tv_tau_u / 600.0, **close)
    assert fig["mean_abs_tau_u"] == pytest.approx(m.int_abs_tau_u / 600.0, **close)
    assert fig["mean_abs_tau_r"] == pytest.approx(m.int_abs_tau_r / 600.0, **close)
    assert fig["peak_tau_u"] == m.peak_tau_u and fig["peak_tau_r"] == m.peak_tau_r
    assert fig["nonfinite"] is False and fig["reversed"] is False and fig["converged"] is True
    assert fig["frac_saturated"] == 0.0 and m.peak_tau_u < 0.5 * cfg.options.tau_u_max


def test_default_weights_load():
    w = load_settings().weights
    assert w.nonfinite > w.reversal > 0 and 0 <= w.saturation_allowed < 1
