"""symbolic.predictor: the history's layout and ring, delay_steps = 0 is the law itself, the prediction's
structure (zero-length periods, each period its own dt, RK4 in psi, u, v, r), its box, the law at a prediction."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from codegen.domain import DOMAIN
from codegen.functions import step_function
from symbolic import guards
from symbolic.backend import CASADI, NUMPY
from symbolic.config import DELAY_STEPS_MAX, Config
from symbolic.law import controller_step, law_quantities
from symbolic.model import dynamics, kinematics
from symbolic.predictor import (
    DELTA_MAX,
    AppliedPeriod,
    PredictionBox,
    _rotate,
    _small_rotation,
    controller_signals,
    history_from_vector,
    history_size,
    history_state_names,
    history_vector,
    horizon,
    initial_history,
    predict_state,
    shifted_history,
)
from symbolic.sampling import random_inputs
from symbolic.signals import Signals

pytestmark = pytest.mark.symbolic

BOX = PredictionBox(DOMAIN.vel.limit, DOMAIN.yaw_rate.limit)
P = Config().vehicle


def _states(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(eta, nu) columns of n random physical states (speeds of a UUV, |r| <= 1 rad/s)."""
    U = rng.uniform
    eta = np.array([U(-50, 50, n), U(-50, 50, n), U(-6, 6, n)])
    nu = np.array([U(-2.5, 2.5, n), U(-1, 1, n), U(-1, 1, n)])
    return eta, nu


def _history(rng: np.random.Generator, n_periods: int, n: int, dt: float) -> list[AppliedPeriod]:
    """n_periods periods of random inputs inside the actuator limits and dt in [dt/2, 3 dt/2] (each its own)."""
    U = rng.uniform
    return [AppliedPeriod(U(-2000, 2000, n), U(-1000, 1000, n), dt * U(0.5, 1.5, n)) for _ in range(n_periods)]


@pytest.mark.parametrize("n", [0, 1, 2, DELAY_STEPS_MAX])
def test_history_layout_names_the_c_state_order(n):
    cfg = Config().with_options(delay_steps=n)
    names = history_state_names(cfg)
    assert len(names) == history_size(cfg) == 3 * n
    assert names[:3] == (("hist0_tau_u", "hist0_tau_r", "hist0_dt") if n else ())
    if n:  # newest last: the ring appends at the end
        assert names[-3:] == (f"hist{n - 1}_tau_u", f"hist{n - 1}_tau_r", f"hist{n - 1}_dt")
    vec = list(range(3 * n))
    assert history_vector(history_from_vector(vec, n)) == vec


def test_ring_drops_the_oldest_and_appends_what_was_applied():
    h = (AppliedPeriod(1, 2, 0.1), AppliedPeriod(3, 4, 0.2))
    assert shifted_history(h, 5, 6, 0.3) == (AppliedPeriod(3, 4, 0.2), AppliedPeriod(5, 6, 0.3))
    assert shifted_history((), 5, 6, 0.3) == ()
    assert horizon(h) == 0.1 + 0.2  # the sum of the stored dt, in storage order
    assert initial_history(3) == (AppliedPeriod(0.0, 0.0, 0.0),) * 3


def test_delay_off_is_the_law_and_step_of_codegen_bit_for_bit():
    # "Do not change law_quantities' results for delay_steps = 0": the signals are returned as they
    # are, and the step composed here is the Function codegen emits (generated/ is byte-identical).
    cfg = Config()
    s, vecs = Signals.casadi()
    assert controller_signals(CASADI, cfg, BOX, s, ()) is s
    dt = ca.SX.sym("dt")
    step = controller_step(CASADI, cfg, s, (), dt, box=BOX)
    assert step.signals is s and len(step.ctrl_next) == 5
    mine = ca.Function("mine", [vecs["eta"], vecs["nu"], vecs["ctrl"], vecs["ref"], dt], [ca.vertcat(*step.ctrl_next)])
    x = random_inputs(200, np.random.default_rng(23))
    args = (x.eta.T, x.nu.T, x.ctrl.T, x.ref.T, x.dt.T)
    # codegen rewrites divisions as reciprocal products: the same law within a few roundings, not bitwise;
    # against the plain CasADi graph of law_quantities + euler_step it must be bitwise.
    ref_q = law_quantities(CASADI, cfg, s)
    plain = guards.euler_step(
        CASADI,
        cfg.options,
        [vecs["ctrl"][i] for i in range(5)],
        [ref_q.T1, ref_q.T2, ref_q.F1_hat_dot, ref_q.F2_hat_dot, ref_q.F3_hat_dot],
        dt,
    )
    plain_f = ca.Function("plain", [vecs["eta"], vecs["nu"], vecs["ctrl"], vecs["ref"], dt], [ca.vertcat(*plain)])
    a = np.asarray(mine.map(200)(*args))
    assert np.array_equal(a, np.asarray(plain_f.map(200)(*args)))
    # and within 1e-9 relative of the emitted step (the reciprocal pass's extra roundings, a few ulps per
    # division on values of order 1e3, amplified by at most the step's own conditioning)
    b = np.asarray(step_function(cfg).map(200)(*args)[0])
    assert np.allclose(a, b, rtol=1e-9, atol=1e-9)


def test_controller_signals_refuses_a_history_of_the_wrong_length():
    s, _ = Signals.casadi()
    with pytest.raises(ValueError, match="history of 1 periods for options.delay_steps = 2"):
        controller_signals(CASADI, Config().with_options(delay_steps=2), BOX, s, initial_history(1))


@pytest.mark.parametrize("n", [1, 2, DELAY_STEPS_MAX])
def test_an_unfilled_history_predicts_over_the_periods_applied_so_far(n):
    # After ctl_init every period has dt = 0: the identity, exactly (every increment is h times a finite
    # number), and k of n periods filled predict exactly as a history of those k alone.
    rng = np.random.default_rng(n)
    eta, nu = _states(rng, 100)
    e, v = predict_state(NUMPY, P, BOX, eta, nu, initial_history(n))
    assert all(np.array_equal(a, b) for a, b in zip((*e, *v), (*eta, *nu)))
    filled = _history(rng, 1, 100, 0.1)
    e1, v1 = predict_state(NUMPY, P, BOX, eta, nu, filled)
    ek, vk = predict_state(NUMPY, P, BOX, eta, nu, (*initial_history(n - 1), *filled)) if n > 1 else (e1, v1)
    assert all(np.array_equal(a, b) for a, b in zip((*e1, *v1), (*ek, *vk)))


def _rk4_body(nu: np.ndarray, psi: np.ndarray, period: AppliedPeriod) -> tuple[np.ndarray, np.ndarray]:
    """Classical RK4 of (psi, u, v, r) under model (1), written out here (the reference the predictor must equal)."""

    def f(x):
        d = dynamics(NUMPY, P, x[1], x[2], x[3], period.tau_u, period.tau_r)
        return np.array([x[3], *d])

    h = period.dt
    x = np.array([psi, *nu])
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    y = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y[1:], y[0]


def test_each_period_has_its_own_dt_and_psi_u_v_r_are_rk4():
    # Two periods of different dt and inputs: (psi, u, v, r) is RK4 of (1) over each in turn. Tolerance
    # 1e-13: the predictor sums psi's increments apart from psi and factors the inputs out of the rates
    # (drift + tau/m), so its roundings differ from this RK4's; |values| <= 10, a few dozen operations.
    rng = np.random.default_rng(5)
    eta, nu = _states(rng, 200)
    hist = _history(rng, 2, 200, 0.1)
    e, v = predict_state(NUMPY, P, BOX, eta, nu, hist)
    ref_nu, ref_psi = nu, eta[2]
    for period in hist:
        ref_nu, ref_psi = _rk4_body(ref_nu, ref_psi, period)
    assert np.max(np.abs(np.array(v) - ref_nu)) < 1e-13
    assert np.max(np.abs(e[2] - ref_psi)) < 1e-13
    # the dt of each period matters: the same inputs with the two dt swapped predict another state
    swapped = [
        AppliedPeriod(hist[0].tau_u, hist[0].tau_r, hist[1].dt),
        AppliedPeriod(hist[1].tau_u, hist[1].tau_r, hist[0].dt),
    ]
    _, vs = predict_state(NUMPY, P, BOX, eta, nu, swapped)
    assert np.min(np.abs(np.array(vs) - np.array(v)).max(axis=0)) > 1e-6


def test_position_is_the_corrected_trapezoid_of_the_kinematics():
    # One period: dx = h/2 (g0 + g1) + h^2/12 (g0_dot - g1_dot), g = R(psi)(u, v) from model (1)'s
    # kinematics; the end's rates are RK4's fourth stage (the last period's rule). Written out here
    # with the kinematics' own sin/cos; the predictor turns the end heading back by a Taylor rotation
    # (error < 1e-13 at |r h| <= 0.1 rad), so 1e-12 m on displacements of a few metres.
    rng = np.random.default_rng(6)
    eta, nu = _states(rng, 200)
    (period,) = _history(rng, 1, 200, 0.05)
    e, v = predict_state(NUMPY, P, BOX, eta, nu, [period])
    h = period.dt

    def rates(x):
        return np.array(dynamics(NUMPY, P, x[0], x[1], x[2], period.tau_u, period.tau_r))

    k1 = rates(nu)
    k2 = rates(nu + h / 2 * k1)
    k3 = rates(nu + h / 2 * k2)
    k4 = rates(nu + h * k3)
    g = [np.array(kinematics(NUMPY, ps, *n)[:2]) for ps, n in ((eta[2], nu), (e[2], np.array(v)))]
    gd = [
        np.array(kinematics(NUMPY, ps, a[0] - n[2] * n[1], a[1] + n[2] * n[0], 0)[:2])
        for ps, n, a in ((eta[2], nu, k1), (e[2], np.array(v), k4))
    ]
    dx = h / 2 * (g[0] + g[1]) + h * h / 12 * (gd[0] - gd[1])
    assert np.max(np.abs(np.array(e[:2]) - eta[:2] - dx)) < 1e-12


def test_rotation_is_the_kinematics_and_the_small_rotation_is_cos_sin():
    rng = np.random.default_rng(7)
    psi, a, b = rng.uniform(-7, 7, 50), rng.uniform(-3, 3, 50), rng.uniform(-3, 3, 50)
    x_dot, y_dot, _ = kinematics(NUMPY, psi, a, b, 0)
    assert np.allclose(_rotate(np.cos(psi), np.sin(psi), a, b), (x_dot, y_dot), rtol=0, atol=1e-15)
    # Taylor truncation: d^10/10! for cos, d^9/9! for sin, plus rounding (1e-16)
    for d in (1e-3, 0.1, 0.5, DELTA_MAX):
        c, s = _small_rotation(NUMPY, np.float64(d))
        assert abs(c - math.cos(d)) <= d**10 / math.factorial(10) + 1e-16
        assert abs(s - math.sin(d)) <= d**9 / math.factorial(9) + 1e-16
    c, s = _small_rotation(NUMPY, np.float64(5.0))  # beyond DELTA_MAX the argument is clamped: bounded
    assert (c, s) == _small_rotation(NUMPY, np.float64(DELTA_MAX))


def test_inside_the_domain_the_clamps_never_act():
    # Physical states and inputs: the prediction with the API's box equals the one with no box at all.
    rng = np.random.default_rng(8)
    eta, nu = _states(rng, 300)
    hist = _history(rng, 3, 300, 0.1)
    a = predict_state(NUMPY, P, BOX, eta, nu, hist)
    b = predict_state(NUMPY, P, PredictionBox(1e300, 1e300), eta, nu, hist)
    assert all(np.array_equal(x, y) for x, y in zip((*a[0], *a[1]), (*b[0], *b[1])))


@pytest.mark.parametrize("n", [1, 2, DELAY_STEPS_MAX])
def test_any_history_in_the_state_box_gives_a_prediction_in_the_stated_bounds(n):
    # The worst corners: velocities at the domain's edge, inputs at the actuator limits, dt up to dt_max.
    # Without the clamps RK4 of (1) overflows there (|r| = 10 rad/s, dt = 1 s); with them every output is
    # finite and |u|, |v| <= VEL_MAX, |r| <= YAW_RATE_MAX, |dx|, |dy| <= sqrt(2) VEL_MAX T, |dpsi| <= YAW_RATE_MAX T.
    rng = np.random.default_rng(100 + n)
    k = 2000
    o = Config().options
    corner = lambda lim: lim * rng.choice([-1.0, 1.0], k) * rng.choice([1.0, rng.uniform(0, 1)], k)  # noqa: E731
    eta = np.array([rng.uniform(-1e7, 1e7, k), rng.uniform(-1e7, 1e7, k), rng.uniform(-1e4, 1e4, k)])
    nu = np.array([corner(BOX.vel_max), corner(BOX.vel_max), corner(BOX.yaw_rate_max)])
    hist = [AppliedPeriod(corner(o.tau_u_max), corner(o.tau_r_max), rng.uniform(0, o.dt_max, k)) for _ in range(n)]
    with np.errstate(all="ignore"):  # intermediate stages may overflow to inf inside a period's RK4: caught below
        e, v = predict_state(NUMPY, P, BOX, eta, nu, hist)
    T = sum(h.dt for h in hist)
    for x in (*e, *v):
        assert np.all(np.isfinite(x))
    assert np.all(np.abs(v[0]) <= BOX.vel_max) and np.all(np.abs(v[1]) <= BOX.vel_max)
    assert np.all(np.abs(v[2]) <= BOX.yaw_rate_max)
    # the clamps' bounds, up to the rounding of eta + clamp(d) (ulp of 1e7 in double: 2e-9)
    assert np.all(np.abs(e[0] - eta[0]) <= BOX.speed_max * T + 1e-8)
    assert np.all(np.abs(e[1] - eta[1]) <= BOX.speed_max * T + 1e-8)
    assert np.all(np.abs(e[2] - eta[2]) <= BOX.yaw_rate_max * T + 1e-11)


@pytest.mark.parametrize("forward", [False, True])
def test_the_step_at_a_prediction_is_the_step_evaluated_there(forward):
    # The law (and the supervisor) differentiate with respect to their input symbols, so a prediction (an
    # expression) enters by substitution; it must equal law_quantities evaluated at the predicted numbers.
    # Tolerance: the two graphs are one law evaluated in two orders, values of order 1e3: 1e-9 relative.
    cfg = Config().with_options(delay_steps=2, forward=forward)
    s, vecs = Signals.casadi()
    hv = ca.SX.sym("h", 6)
    fwd = [0.0, 0.0, 0.0] if forward else []  # approach mode, integrals at 0 (the law's quantities do not read them)
    step = controller_step(CASADI, cfg, s, [*fwd, *(hv[i] for i in range(6))], ca.SX.sym("dt"), box=BOX)
    sig, q = step.signals, step.law
    assert sig is not s
    ins = [vecs["eta"], vecs["nu"], vecs["ctrl"], vecs["ref"], hv]
    at_pred = ca.Function("a", ins, [ca.vertcat(q.T1, q.T2, q.F2_hat_dot, q.S2, q.flags[2])])
    pred = ca.Function("p", ins, [ca.vertcat(sig.x, sig.y, sig.psi), ca.vertcat(sig.u, sig.v, sig.r)])
    q0 = law_quantities(CASADI, cfg, s)
    plain = ca.Function(
        "l",
        [vecs["eta"], vecs["nu"], vecs["ctrl"], vecs["ref"]],
        [ca.vertcat(q0.T1, q0.T2, q0.F2_hat_dot, q0.S2, q0.flags[2])],
    )
    x = random_inputs(100, np.random.default_rng(9))
    hist = np.column_stack([x.ctrl[:, 0], x.ctrl[:, 1], x.dt[:, 0]] * 2).T
    args = (x.eta.T, x.nu.T, x.ctrl.T, x.ref.T, hist)
    eta_p, nu_p = pred.map(100)(*args)
    a = np.asarray(at_pred.map(100)(*args))
    b = np.asarray(plain.map(100)(eta_p, nu_p, x.ctrl.T, x.ref.T))
    assert np.allclose(a, b, rtol=1e-9, atol=1e-9)
    assert not np.allclose(a, np.asarray(plain.map(100)(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T)), rtol=1e-6)


def test_the_maximum_delay_builds_and_steps():
    cfg = Config().with_options(delay_steps=DELAY_STEPS_MAX)
    s, vecs = Signals.casadi()
    hv, dt = ca.SX.sym("h", history_size(cfg)), ca.SX.sym("dt")
    step = controller_step(CASADI, cfg, s, [hv[i] for i in range(history_size(cfg))], dt, box=BOX)
    f = ca.Function(
        "f",
        [vecs["eta"], vecs["nu"], vecs["ctrl"], vecs["ref"], hv, dt],
        [ca.vertcat(*step.ctrl_next[:5]), ca.vertcat(*step.ctrl_next[5:])],
    )
    x = random_inputs(10, np.random.default_rng(10))
    hist = np.tile(np.column_stack([x.ctrl[:, 0], x.ctrl[:, 1], x.dt[:, 0]]), DELAY_STEPS_MAX).T
    ctrl_next, hist_next = f.map(10)(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T, hist, x.dt.T)
    assert np.all(np.isfinite(np.asarray(ctrl_next)))
    # the newest period is what the step applies, with the dt it was given; the oldest is gone
    hn = np.asarray(hist_next)
    assert np.array_equal(hn[-3:-1], np.asarray(ctrl_next)[:2]) and np.array_equal(hn[-1], x.dt[:, 0])
    assert np.array_equal(hn[:-3], hist[3:])
