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
from validation.tune.figures import FIGURES, figures_from_trajectory
from validation.tune.objective import objective, run_cost
from validation.tune.settings import Weights, load_settings

pytestmark = pytest.mark.tune

W = Weights(effort=0.5, chattering_u=2.0, chattering_r=3.0, reversal=7.0, nonconvergence=11.0, nonfinite=13.0,
            saturation=17.0, saturation_allowed=0.1)
CLEAN = dict(e_rms_last_half=0.25, e_rms_last_quarter=0.2, converged=True, reversed=False, nonfinite=False,
             peak_tau_u=300.0, peak_tau_r=20.0, mean_abs_tau_u=200.0, mean_abs_tau_r=10.0,
             tv_tau_u_per_s=4.0, tv_tau_r_per_s=1.0, frac_saturated=0.05)
# J is a sum of a few doubles: exact up to rounding of that sum
SUM = 1e-12


def test_a_clean_run_costs_tracking_plus_effort_plus_chattering():
    expected = 0.25 + 0.5 * (200 / 2000 + 10 / 1000) + 2.0 * 4 / 2000 + 3.0 * 1 / 1000
    assert run_cost(CLEAN, W, 2000.0, 1000.0) == pytest.approx(expected, rel=SUM)


@pytest.mark.parametrize("change, extra", [
    (dict(reversed=True), 7.0),
    (dict(converged=False), 11.0),
    (dict(frac_saturated=0.1), 0.0),  # at the allowed fraction: no penalty yet
    (dict(frac_saturated=0.3), 17.0 * 0.2),
])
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


def test_figures_of_a_real_run_agree_with_the_simulation_metrics(tmp_path):
    """The tuner's figures against validation.sim.metrics, an independent implementation, on a 150 s circle."""
    cfg = Config()
    setup = Setup.paper(get_reference("circle"), cfg, duration=150.0)
    traj = run_c(setup, build_closed_loop(cfg, setup.plant, 1, tmp_path))
    fig = figures_from_trajectory(traj, cfg)
    m = compute_metrics(traj, "circle", "default")
    assert set(fig) == set(FIGURES)
    # same samples, same formula, summed in another order: rounding only
    assert fig["e_rms_last_quarter"] == pytest.approx(m.e_rms_last_quarter, rel=1e-12)
    assert fig["tv_tau_r_per_s"] == pytest.approx(m.tv_tau_r / 150.0, rel=1e-12)
    assert fig["peak_tau_u"] == m.peak_tau_u and fig["peak_tau_r"] == m.peak_tau_r
    assert fig["mean_abs_tau_u"] == pytest.approx(m.int_abs_tau_u / 150.0, rel=1e-12)
    assert fig["reversed"] == m.reverse and fig["nonfinite"] is False
    # the last half starts at 75 s, while e still falls from the 18 m start: its RMS is larger
    assert fig["e_rms_last_half"] > fig["e_rms_last_quarter"]
    assert fig["frac_saturated"] == 0.0  # peak |tau| well below the limits on the paper's circle
    assert m.peak_tau_u < 0.5 * cfg.options.tau_u_max


def test_default_weights_load():
    w = load_settings().weights
    assert w.nonfinite > w.reversal > 0 and 0 <= w.saturation_allowed < 1
