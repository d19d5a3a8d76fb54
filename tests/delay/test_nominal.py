"""Issue 23's nominal test: nominal plant, no disturbance, no noise, delay N compensated by N against the
undelayed loop (N = 1, 2, 10), the difference bounded by the integration error; the predictor against the
plant's own integration; the first N steps and a dt that changes between calls."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from symbolic.backend import NUMPY
from symbolic.config import DELAY_STEPS_MAX, Config
from symbolic.predictor import AppliedPeriod, predict_state
from validation.delay.loop import BOX, controller_function, delay_loop
from validation.sim.plant import MATH, PlantSpec, plant_parameters, plant_step, plant_step_function
from validation.sim.references import circle
from validation.sim.simulate import Setup

pytestmark = pytest.mark.closedloop

CFG = Config()
NOMINAL = PlantSpec(CFG.vehicle, (0.0, 0.0, 0.0))  # the controller's own model (1), no disturbance bias
#: Substeps of the reference integration ("exact flow"): RK4's error falls by 64^4 = 1.7e7 against one step.
FINE = 64


@lru_cache(maxsize=None)
def _plant(substeps: int):
    """The plant's RK4 over one period as a CasADi Function (built once: 64 substeps take seconds to build)."""
    return plant_step_function(NOMINAL, substeps)


def _plant_errors(X: np.ndarray, tau: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """|position| error of the plant's one-step RK4 per period, against FINE substeps, from each X[k] under tau[k]."""
    n = len(tau)
    args = (X[:n].T, tau.T, np.zeros((3, n)), np.zeros((1, n)), np.asarray(dt, float).reshape(1, -1))
    one = np.asarray(_plant(1).map(n)(*args)).T
    fine = np.asarray(_plant(FINE).map(n)(*args)).T
    return np.hypot(*(one - fine)[:, :2].T)


@pytest.mark.parametrize("n", [1, 2, DELAY_STEPS_MAX])
@pytest.mark.parametrize("dt", [0.01, 0.1])
def test_prediction_is_as_accurate_as_the_plants_own_integration(n, dt):
    # Random states and inputs (actuator range), each period its own dt: psi, u, v, r are the plant's RK4
    # (1e-13: same scheme, other rounding order); the position no worse than twice the plant's own RK4
    # position error against the exact flow (both order 4; measured ratio of the maxima 0.26-1.17 over
    # N = 1, 2, 10 and dt 0.01-0.1), plus 1e-12 m of rounding where both are near zero.
    rng = np.random.default_rng(1000 * n + int(100 * dt))
    k = 300
    U = rng.uniform
    X = np.array([U(-50, 50, k), U(-50, 50, k), U(-6, 6, k), U(-2.5, 2.5, k), U(-1, 1, k), U(-1, 1, k)])
    hist = [AppliedPeriod(U(-2000, 2000, k), U(-1000, 1000, k), dt * U(0.5, 1.5, k)) for _ in range(n)]
    e, v = predict_state(NUMPY, CFG.vehicle, BOX, X[:3], X[3:], hist)
    pred = np.array([*e, *v])
    one, fine = X.copy(), X.copy()
    for h in hist:
        args = (np.zeros((3, k)), np.zeros((1, k)), h.dt.reshape(1, -1))
        tau = np.array([h.tau_u, h.tau_r])
        one = np.asarray(_plant(1).map(k)(one, tau, *args))
        fine = np.asarray(_plant(FINE).map(k)(fine, tau, *args))
    assert np.max(np.abs(pred[2:] - one[2:])) < 1e-13 * max(1.0, n / 2)
    err_pred = np.hypot(*(pred[:2] - fine[:2]))
    err_plant = np.hypot(*(one[:2] - fine[:2]))
    assert err_pred.max() <= 2 * err_plant.max() + 1e-12


def test_the_position_quadrature_is_fourth_order():
    # One period from the same states and inputs at h and h/2: a local error ~h^5 falls 32-fold; >= 20
    # tells order 4 from order 3 (16-fold).
    rng = np.random.default_rng(4)
    k = 200
    U = rng.uniform
    X = np.array([U(-50, 50, k), U(-50, 50, k), U(-6, 6, k), U(-2.5, 2.5, k), U(-1, 1, k), U(-1, 1, k)])
    tau = np.array([U(-2000, 2000, k), U(-1000, 1000, k)])
    errs = []
    for h in (0.2, 0.1):
        e, _ = predict_state(NUMPY, CFG.vehicle, BOX, X[:3], X[3:], [AppliedPeriod(tau[0], tau[1], np.full(k, h))])
        fine = np.asarray(_plant(FINE).map(k)(X, tau, np.zeros((3, k)), np.zeros((1, k)), np.full((1, k), h)))
        errs.append(np.hypot(*(np.array(e[:2]) - fine[:2])).max())
    assert errs[0] / errs[1] >= 20


def _nominal_run(dt: float, seconds: float):
    s = Setup(circle(), NOMINAL, dt=dt, duration=seconds, noise_std=0.0)
    t = s.times()
    return (
        dt,
        t,
        s.reference.ref(t),
        np.array(plant_parameters(s.plant)),
        np.array(s.offset.plant_state(s.reference), dtype=float),
        np.zeros((s.n_steps, 3)),
    )


@pytest.mark.parametrize("n", [1, 2, DELAY_STEPS_MAX])
def test_compensating_the_true_delay_is_the_undelayed_loop_up_to_the_integration_error(n):
    """Circle from the paper's start, dt 0.1 s, 60 s (the transient: saturation, the turn onto the path)."""
    run = _nominal_run(0.1, 60.0)
    base = delay_loop(CFG).run(*run, delay=0)
    comp = delay_loop(CFG.with_options(delay_steps=n)).run(*run, delay=n)
    assert base.completed == comp.completed == len(run[1]) - 1
    delta = comp.pred - comp.X[:-1]  # what the law saw minus the state of now, every step (k < n included)
    # psi, u, v, r: the plant's own RK4, so rounding only (n periods of a dozen operations on values <= 10)
    assert np.max(np.abs(delta[:, 2:])) <= n * 1e-14
    # position: the predictor's and the plant's integration errors over n periods, each period's no more
    # than the plant's worst one-step error along this run (the test above: predictor <= 2x plant)
    e_loc = _plant_errors(base.X, base.tau, np.full(len(base.tau), 0.1)).max()
    assert np.max(np.hypot(*delta[:, :2].T)) <= n * 3 * e_loc + 1e-12
    # The compensated loop *is* the undelayed loop with the measurement perturbed by delta: fed back as
    # measurement noise, delta reproduces it bit for bit. So the difference between the two loops is the
    # undelayed loop's response to a perturbation of the size of the integration error.
    noise = np.vstack([delta, np.zeros((1, 6))])
    replay = delay_loop(CFG).run(*run, noise=noise, delay=0)
    assert np.array_equal(replay.X, comp.X)
    # ... whose gain this loop measures: a constant offset of 1e-6 m in x or y moves it by K <= 1.1e-6 m
    # (measured 1.09, 1.04); twice K (a varying perturbation) times the largest position error bounds the loops'
    # difference, and with it |e RMS(comp) - e RMS(base)| (a norm's difference is at most the norm of the difference).
    gains = []
    for i in (0, 1):
        off = np.zeros((len(run[1]), 6))
        off[:, i] = 1e-6
        gains.append(np.abs(delay_loop(CFG).run(*run, noise=off, delay=0).X - base.X).max() / 1e-6)
    assert np.abs(comp.X - base.X).max() <= 2 * max(gains) * np.max(np.abs(delta[:, :2])) + 1e-12


def test_first_steps_and_a_dt_that_changes_between_calls():
    # A Python loop with the controller Function and the plant's RK4 at a different dt every call
    # (0.02-0.08 s): delay 2 compensated by 2, from the first step on (unfilled ring: zero-length periods).
    # Each prediction is the plant's state of now to the plant's own integration error (bounds as above).
    n = 2
    f = controller_function(CFG.with_options(delay_steps=n))
    s = Setup(circle(), NOMINAL, dt=0.05, duration=10.0, noise_std=0.0)
    X = [np.array(s.offset.plant_state(s.reference), dtype=float)]
    ctrl, hist, t = np.zeros(5), np.zeros(3 * n), 0.0
    dts = 0.05 + 0.03 * np.sin(np.arange(120) * 0.7)
    errs, e_loc = [], []
    for k, dt in enumerate(dts):
        meas = X[max(k - n, 0)]
        ref = s.reference.ref(t)[0]
        ctrl, hist, pred = (np.asarray(a).ravel() for a in f(meas[:3], meas[3:], ctrl, hist, ref, dt))
        errs.append(pred - X[k])
        tau = ctrl[:2]
        X.append(np.array(plant_step(MATH, NOMINAL, X[k], tau, (0, 0, 0), t, dt)))
        fine = np.array(plant_step(MATH, NOMINAL, X[k], tau, (0, 0, 0), t, dt, substeps=FINE))
        e_loc.append(np.hypot(*(X[-1] - fine)[:2]))
        t += dt
    errs = np.array(errs)
    assert np.array_equal(errs[0], np.zeros(6))  # step 0: nothing applied yet, the measurement is the state
    assert np.all(hist[2::3] == dts[-n:])  # the ring holds each period's own dt, newest last
    assert np.max(np.abs(errs[:, 2:])) <= n * 1e-14
    assert np.max(np.hypot(*errs[:, :2].T)) <= n * 3 * max(e_loc) + 1e-12
    # without compensation the same loop sees the state of two calls ago: the errors above are not trivial
    assert np.max(np.hypot(*np.diff(np.array(X)[:, :2], axis=0).T)) > 1e3 * np.max(np.hypot(*errs[:, :2].T))
