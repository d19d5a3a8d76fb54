"""The simulated vehicle: model (1) 10 % heavier, disturbances (45), RK4, the start, the C plant = the Python plant."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symbolic.backend import NUMPY
from validation.sim.closed_loop import build_closed_loop
from validation.sim.disturbances import draw_lambda, tau_w
from validation.sim.metrics import engine_difference
from validation.sim.plant import MATH, PlantSpec, plant_step, plant_step_function
from validation.sim.references import REFERENCES, get_reference
from validation.sim.simulate import InitialOffset, Setup, run_c, run_python

pytestmark = pytest.mark.closedloop


def test_plant_is_ten_percent_heavier_disturbance_bias_nominal(cfg):
    plant = PlantSpec.paper(cfg.vehicle)
    p, n = plant.params, cfg.vehicle
    for a, b in ((p.m11, n.m11), (p.m22, n.m22), (p.m33, n.m33), (p.X_u, n.X_u), (p.N_rr, n.N_rr)):
        assert a == pytest.approx(1.1 * b, rel=1e-15)
    assert plant.disturbance_bias == pytest.approx((21.5, 26.5, 8.0))


def test_disturbance_formula_and_noise():
    lam = np.array([1.0, -2.0, 0.5])
    t = 100 * math.pi / 2  # sin(0.01 t) = 1: only the bias remains
    assert tau_w(MATH, (21.5, 26.5, 8.0), lam, t) == pytest.approx((21.5, 26.5, 8.0))
    t = 300 * math.pi / 2  # sin = -1: bias - 2 lambda
    assert tau_w(MATH, (21.5, 26.5, 8.0), lam, t) == pytest.approx((19.5, 30.5, 7.0))
    a, b = draw_lambda(60_000, 1), draw_lambda(60_000, 1)
    assert np.array_equal(a, b), "seeded: both engines must see the same sequence"
    assert not np.array_equal(a, draw_lambda(60_000, 2))
    # 180,000 standard normal draws: the standard error of the mean is 0.0024 and of
    # the standard deviation 0.0017; 0.015 is > 6 of either, and a wrong scale (e.g. variance 0.1) fails.
    assert abs(a.mean()) < 0.015 and abs(a.std() - 1) < 0.015


def test_plant_step_same_over_math_numpy_casadi(cfg, rng):
    # The same lines over three backends; CasADi may reorder constant folding,
    # so agreement is to rounding: 1e-13 relative to the state's size.
    plant = PlantSpec.paper(cfg.vehicle)
    f = plant_step_function(plant, substeps=2)
    for _ in range(20):
        X = rng.uniform(-2, 2, 6) * [50, 50, 1, 1, 0.5, 0.3]
        tau, lam, t = rng.uniform(-300, 300, 2), rng.normal(size=3), rng.uniform(0, 800)
        a = np.array(plant_step(MATH, plant, X.tolist(), tau.tolist(), lam.tolist(), t, 0.01, 2))
        b = np.array(plant_step(NUMPY, plant, X, tau, lam, t, 0.01, 2))
        c = np.asarray(f(X, tau, lam, t, 0.01)).ravel()
        scale = np.abs(X) + 1
        assert np.max(np.abs(a - b) / scale) < 1e-13 and np.max(np.abs(a - c) / scale) < 1e-13


def test_rk4_has_the_fourth_order_error():
    # Sanity of the integrator on the plant itself: halving h divides the
    # one-period error (against 64 substeps) by about 2^5 = 32 (local error h^5).
    from symbolic.config import VehicleParams

    plant = PlantSpec.paper(VehicleParams())
    X, tau, lam = [1.0, 2.0, 0.3, 1.2, 0.3, 0.2], [300.0, 50.0], [0.5, -1.0, 2.0]
    exact = np.array(plant_step(MATH, plant, X, tau, lam, 10.0, 1.0, 64))
    e1 = np.abs(np.array(plant_step(MATH, plant, X, tau, lam, 10.0, 1.0, 2)) - exact).max()
    e2 = np.abs(np.array(plant_step(MATH, plant, X, tau, lam, 10.0, 1.0, 4)) - exact).max()
    assert 16 < e1 / e2 < 64


def test_initial_condition_is_behind_and_left():
    c = InitialOffset().plant_state(get_reference("circle"))  # reference starts at (0, 100) heading east
    assert np.allclose(c, [-15, 110, -0.3, 0, 0, 0])
    s = InitialOffset(15, 10, 0.3).plant_state(get_reference("sinusoid"))  # starts at 0 heading pi/4
    r2 = math.sqrt(0.5)
    assert np.allclose(s[:2], [-15 * r2 - 10 * r2, -15 * r2 + 10 * r2]) and s[2] == pytest.approx(math.pi / 4 + 0.3)


def test_c_plant_is_the_python_plant(cfg, compiled, loop):
    # Same compiled controller in both loops, so only the plants differ: the
    # CasADi-emitted C of symbolic.model vs the same lines over Python's math.
    # Measured: bit-identical over full runs; 1e-12 m allows a libm ulp.
    s = Setup.paper(get_reference("sinusoid"), cfg, duration=100.0)
    d = engine_difference(run_c(s, loop), run_python(s, compiled.step, "sil"))
    assert d.samples == s.n_steps and d.within(1e-12, 1e-12, 1e-12, 1e-12), d


@pytest.mark.parametrize("name", list(REFERENCES))
def test_one_rk4_step_per_period_is_converged(cfg, loop, tmp_path, name):
    # 4 RK4 substeps per period against 1, full runs: measured <= 6.5e-7 m
    # (sinusoid), <= 8e-10 m (circle, Dubins). 1e-5 m bound: the integration
    # error is at least four orders below the 0.1 m tracking errors it reports.
    s = Setup.paper(get_reference(name), cfg)
    fine = build_closed_loop(cfg, s.plant, 4, tmp_path)
    d = engine_difference(run_c(s, loop), run_c(s.with_(substeps=4), fine))
    assert d.position < 1e-5, d
