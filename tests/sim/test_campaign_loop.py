"""The campaign's C loop (csrc/campaign_loop.c): with nothing varied it is the existing loop bit for bit;
each addition acts."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.precision import by_name
from validation.host.api import STATUS, CompiledApi, compile_api
from validation.host.sil import GENERATED
from validation.sim.campaign_loop import build_campaign_loop
from validation.sim.disturbances import tau_w
from validation.sim.plant import MATH, PlantSpec, lagged_plant_step_function, plant_parameters, state_derivative
from validation.sim.references import REFERENCES, get_reference
from validation.sim.simulate import Setup, run_c

pytestmark = pytest.mark.closedloop


@pytest.fixture(scope="module")
def campaign_loop(tmp_path_factory):
    return build_campaign_loop(GENERATED, tmp_path_factory.mktemp("campaign_loop"))


def _inputs(setup: Setup):
    t = setup.times()
    return (
        t,
        setup.reference.ref(t),
        setup.noise(),
        setup.offset.plant_state(setup.reference),
        np.array(plant_parameters(setup.plant)),
    )


@pytest.mark.parametrize("name", list(REFERENCES))
def test_nothing_varied_is_the_existing_loop_exactly(name, cfg, loop, campaign_loop):
    """Paper plant as run-time parameters, double API, no noise, delay or lag: X, tau and ctrl bit-identical."""
    setup = Setup.paper(get_reference(name), cfg)
    old = run_c(setup, loop)
    t, ref, lam, x0, p = _inputs(setup)
    new = campaign_loop.run("double", setup.dt, t, ref, lam, x0, p, record_ctrl=True)
    assert new.completed == old.completed == setup.n_steps
    # exact: the campaign's baseline must be the reproduce results, not an approximation of them
    assert np.array_equal(new.X, old.X) and np.array_equal(new.tau, old.tau) and np.array_equal(new.ctrl, old.ctrl)
    assert not np.any(new.status & (STATUS["ERR_INPUT"] | STATUS["ERR_NUMERIC"]))


@pytest.fixture(scope="module")
def circle(cfg):
    setup = Setup.paper(get_reference("circle"), cfg, duration=100.0)
    return setup, _inputs(setup)


def test_float32_controller_tracks_like_double_but_not_identically(circle, campaign_loop):
    setup, (t, ref, lam, x0, p) = circle
    d = campaign_loop.run("double", setup.dt, t, ref, lam, x0, p)
    f = campaign_loop.run("float32", setup.dt, t, ref, lam, x0, p)
    diff = np.max(np.abs(d.X[:, :2] - f.X[:, :2]))
    # float32 rounds the measurement to ~1e-5 m at 100 m: the paths differ, but by far less than the 0.5 m
    # convergence threshold of the campaign (a bigger gap would mean the f32 build is not the same law)
    assert 0 < diff < 0.05


def test_delay_and_noise_and_lag_change_the_run(circle, campaign_loop):
    setup, (t, ref, lam, x0, p) = circle
    base = campaign_loop.run("double", setup.dt, t, ref, lam, x0, p)
    noise = np.random.default_rng(3).standard_normal((len(t), 6)) * [0.1, 0.1, 0.01, 0.02, 0.02, 0.005]
    for kw in ({"delay": 1}, {"noise": noise}, {"lag": 0.3}):
        other = campaign_loop.run("double", setup.dt, t, ref, lam, x0, p, **kw)
        assert other.completed == base.completed and not np.array_equal(other.X, base.X), kw
    # zero noise passed as an array is the same loop as no noise (x + 0.0 is exact)
    same = campaign_loop.run("double", setup.dt, t, ref, lam, x0, p, noise=np.zeros((len(t), 6)))
    assert np.array_equal(same.X, base.X)


@pytest.fixture(scope="module")
def api_lib(tmp_path_factory):
    return compile_api(GENERATED, tmp_path_factory.mktemp("api"))


@pytest.mark.parametrize("precision,delay,noisy", [("double", 2, False), ("double", 1, True), ("float32", 2, True)])
def test_controller_reads_the_delayed_noisy_measurement(precision, delay, noisy, circle, campaign_loop, api_lib):
    """The loop's outputs equal the C API stepped from Python on X[k - delay] + noise[k], step by step, exactly."""
    setup, (t, ref, lam, x0, p) = circle
    noise = (
        np.random.default_rng(5).standard_normal((len(t), 6)) * [0.1, 0.1, 0.01, 0.02, 0.02, 0.005] if noisy else None
    )
    run = campaign_loop.run(precision, setup.dt, t, ref, lam, x0, p, noise=noise, delay=delay)
    api = CompiledApi(api_lib, by_name(precision))
    for k in range(200):
        y = run.X[max(k - delay, 0)] + (noise[k] if noisy else 0.0)
        step = api.step(y[:3], y[3:], ref[k], setup.dt)
        assert step.status == run.status[k] and np.array_equal(step.tau, run.tau[k]), k


def _augmented_reference(plant, x8, tau_cmd, lam, t, dt, T, n=2000):
    """The lagged plant as the 8-state ODE (tau_a a state, T tau_a' = tau_cmd - tau_a), RK4 with n tiny steps."""

    def F(s, y):
        d = state_derivative(MATH, plant.params, y[:6], y[6:], tau_w(MATH, plant.disturbance_bias, lam, s))
        return np.array([*d, *((tau_cmd - y[6:]) / T)])

    y, h = np.array(x8, dtype=float), dt / n
    for i in range(n):
        s = t + i * h
        k1 = F(s, y)
        k2 = F(s + h / 2, y + h / 2 * k1)
        k3 = F(s + h / 2, y + h / 2 * k2)
        k4 = F(s + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def test_lagged_plant_step_matches_the_augmented_ode(cfg):
    """The emitted lag step (closed-form lag at the RK4 stages) against the lag integrated as a state."""
    plant = PlantSpec.paper(cfg.vehicle)
    f = lagged_plant_step_function()
    x8 = np.array([1.0, 2.0, 0.3, 0.8, 0.1, 0.05, 100.0, -20.0])
    tau_cmd, lam, t, T = np.array([300.0, 40.0]), np.array([0.5, -1.0, 0.3]), 10.0, 0.2
    err = {}
    for dt in (0.01, 0.1):
        got = np.array(f(x8, tau_cmd, lam, t, dt, plant_parameters(plant), 1 / T)).ravel()
        ref = _augmented_reference(plant, x8, tau_cmd, lam, t, dt, T)
        err[dt] = np.abs(got - ref)
        # the applied force is the exact solution of the lag: equal up to rounding of ~100 N values
        assert np.all(err[dt][6:] < 1e-9), err[dt]
    # one RK4 step of 0.01 s: local error O(h^5) ~ 1e-10 times the state's derivatives (O(1..10) here)
    assert np.all(err[0.01][:6] < 1e-9), err[0.01]
    # and it is fifth order: ten times the step, ~10^5 times the error (>= 10^4 allows the constant to vary)
    assert np.max(err[0.1][:6]) > 1e4 * np.max(err[0.01][:6])


def test_run_time_plant_parameters_act(cfg, campaign_loop):
    setup = Setup.paper(get_reference("circle"), cfg, duration=50.0)
    t, ref, lam, x0, p = _inputs(setup)
    heavy = np.array(plant_parameters(PlantSpec(cfg.vehicle.scaled(1.3), setup.plant.disturbance_bias)))
    a = campaign_loop.run("double", setup.dt, t, ref, lam, x0, p)
    b = campaign_loop.run("double", setup.dt, t, ref, lam, x0, heavy)
    assert not np.array_equal(a.X, b.X)
