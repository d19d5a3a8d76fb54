"""Measurement-delay compensation: the measured eta, nu predicted over the last N applied periods with model (1).

With ``options.delay_steps = N > 0`` the measurement the controller reads at
step k is the vehicle's state of step k - N. The controller knows what it
applied since: it keeps the last N periods (tau_u, tau_r, dt) in its own state
(:func:`history_state_names`, oldest first) and integrates the nominal model
(1) (:mod:`symbolic.model`) over them from the measurement, so the law runs on
a prediction of the state of now (:func:`controller_signals`; the one place
where prediction, supervisor and law, Euler step and history update are
composed is :func:`symbolic.law.controller_step`).

Timing (the C API's contract, and the campaign loop's): the tau a step
returns is held over [t_k, t_k + dt_k], dt_k being the dt passed to that
step; so period j of the history is (tau_j, dt_j) as step j returned and
received them. After ``ctl_init`` every entry is zero: a period of dt = 0 is
the identity, so the first N steps predict over the periods applied so far.

Scheme (:func:`predict_state`), per stored period of length h, input held:
classical RK4 on (psi, u, v, r): the body dynamics do not depend on the pose,
so these are exactly the four components of the RK4 of the full state (the
simulated plant's scheme, validation/sim/plant.py), with no sin/cos; and the
position by the corrected trapezoid (Hermite) quadrature of p_dot = R(psi)(u,
v): dp = h/2 (g0 + g1) + h^2/12 (g0_dot - g1_dot), local error h^5/720 g''''
(order 4, like RK4's). The position enters nothing else, so each period's two
shares are summed in the body frame per heading and rotated once.

Headings: the law takes sin/cos of the predicted psi anyway; the N earlier
headings' rotations are that one turned back by each period's increment,
with cos/sin of the increment from their Taylor polynomials (exact to float32
rounding for |r| dt <= 0.5 rad a period, where the RK4 of the yaw dynamics
is still accurate; see :func:`_small_rotation`). So the predictor calls no
sin/cos of its own (RK4 of the full state needs 4N pairs).

Box: every period ends with |u|, |v| <= vel_max and |r| <= yaw_rate_max
(:class:`PredictionBox`, the C API's input domain), and the prediction moves
psi by at most yaw_rate_max T and x, y by at most sqrt(2) vel_max T each
(T = sum of the stored dt): bounds of the exact flow inside the box (|x_dot|
<= sqrt(u^2 + v^2)), so the clamps never move a prediction of a state in the
domain, and they bound the law's inputs for any history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Sequence

from .backend import Backend
from .config import Config, VehicleParams
from .model import dynamics
from .signals import HISTORY_FIELDS, Signals, history_state_names

__all__ = [
    "HISTORY_FIELDS",
    "AppliedPeriod",
    "PredictionBox",
    "history_state_names",
    "history_size",
    "history_from_vector",
    "history_vector",
    "initial_history",
    "shifted_history",
    "horizon",
    "predict_state",
    "predicted_signals",
    "controller_signals",
    "ZERO_DISTURBANCE",
]

ZERO_DISTURBANCE = (0, 0, 0)


@dataclass(frozen=True)
class AppliedPeriod:
    """One period the controller applied: (tau_u [N], tau_r [N m]) held for dt [s]."""

    tau_u: Any
    tau_r: Any
    dt: Any


@dataclass(frozen=True)
class PredictionBox:
    """Where the prediction stays: |u|, |v| <= vel_max [m/s], |r| <= yaw_rate_max [rad/s] (the C API's domain)."""

    vel_max: float
    yaw_rate_max: float

    @property
    def speed_max(self) -> float:
        """sqrt(2) vel_max: the largest |x_dot| (and |y_dot|) of model (1) with |u|, |v| <= vel_max."""
        return math.sqrt(2.0) * self.vel_max


def history_size(cfg: Config) -> int:
    """Number of reals the history adds to the controller state: 3 per period of delay."""
    return len(HISTORY_FIELDS) * cfg.options.delay_steps


def history_from_vector(vec: Any, n: int) -> tuple[AppliedPeriod, ...]:
    """The n periods of an indexable ``vec`` laid out as :func:`history_state_names` (CasADi SX, NumPy, list)."""
    k = len(HISTORY_FIELDS)
    return tuple(AppliedPeriod(vec[k * j], vec[k * j + 1], vec[k * j + 2]) for j in range(n))


def history_vector(history: Sequence[AppliedPeriod]) -> list[Any]:
    """The history flattened in the order of :func:`history_state_names`."""
    return [x for h in history for x in (h.tau_u, h.tau_r, h.dt)]


def initial_history(n: int) -> tuple[AppliedPeriod, ...]:
    """The history after ctl_init: n periods of zero length (the prediction over them is the identity)."""
    return tuple(AppliedPeriod(0.0, 0.0, 0.0) for _ in range(n))


def shifted_history(history: Sequence[AppliedPeriod], tau_u: Any, tau_r: Any, dt: Any) -> tuple[AppliedPeriod, ...]:
    """The ring after a step: the oldest period dropped, (tau_u, tau_r, dt) just returned appended as the newest."""
    if not history:
        return ()
    return (*history[1:], AppliedPeriod(tau_u, tau_r, dt))


def horizon(history: Sequence[AppliedPeriod]) -> Any:
    """T = sum of the stored dt [s]: how far the prediction reaches."""
    total: Any = 0
    for h in history:
        total = total + h.dt
    return total


def _clamp(m: Backend, x: Any, lim: Any) -> Any:
    return m.fmin(lim, m.fmax(-lim, x))


def _drift(m: Backend, p: VehicleParams, nu: Sequence[Any], tau_w: Sequence[Any]) -> tuple:
    """Model (1)'s body rates without the inputs: (1) is affine in tau, rates = drift + (tau_u/m11, 0, tau_r/m33)."""
    return dynamics(m, p, nu[0], nu[1], nu[2], 0, 0, tuple(tau_w))


#: Largest heading increment of one period the rotation polynomials take [rad] (module docstring, "Headings").
DELTA_MAX = 1.0


def _rotate(c: Any, s: Any, a: Any, b: Any) -> tuple[Any, Any]:
    """R(psi)(a, b) for (cos psi, sin psi) = (c, s): model (1)'s kinematics x_dot = c u - s v, y_dot = s u + c v."""
    return (c * a - s * b, s * a + c * b)


def _small_rotation(m: Backend, delta: Any) -> tuple[Any, Any]:
    """(cos d, sin d) of d = delta clamped to +-DELTA_MAX by their Taylor polynomials (degree 8 and 7).

    Truncation below d^10/10! and d^9/9!: 5e-9 at |d| = 0.5 rad (float32's rounding), 2.8e-6 at DELTA_MAX;
    at |d| = |r| dt >= 0.5 rad the RK4 of the yaw dynamics itself is off by percents (docs/delay.md).
    """
    d = _clamp(m, delta, DELTA_MAX)
    z = d * d
    cos_d = 1 + z * (-1 / 2 + z * (1 / 24 + z * (-1 / 720 + z * (1 / 40320))))
    sin_d = d * (1 + z * (-1 / 6 + z * (1 / 120 + z * (-1 / 5040))))
    return cos_d, sin_d


def _body_increment(h: Any, nu: Sequence[Any], nu_dot: Sequence[Any], sign: int) -> tuple[Any, Any]:
    """One end's share of a period's displacement, in the body frame at that end: h/2 (u, v) +- h^2/12 a.

    a = (u_dot - r v, v_dot + r u) is the body-frame rate of (u, v) seen from the earth frame, so
    R(psi) a = d/dt R(psi)(u, v): the corrected trapezoid dp = h/2 (g0 + g1) + h^2/12 (g0_dot - g1_dot)
    with g = R(psi)(u, v) is R(psi0) (share at the start, +) + R(psi1) (share at the end, -).
    """
    u, v, r = nu
    c = sign * h * h / 12
    return (h / 2 * u + c * (nu_dot[0] - r * v), h / 2 * v + c * (nu_dot[1] + r * u))


def _period(
    m: Backend,
    p: VehicleParams,
    box: PredictionBox,
    nu: Sequence[Any],
    drift: Sequence[Any],
    period: AppliedPeriod,
    tau_w: Sequence[Any],
    last: bool,
) -> tuple[Any, tuple, tuple | None, tuple, tuple]:
    """One stored period: (psi increment, nu_next, drift at nu_next or None, start share,
    end share of the displacement).

    RK4 on (psi, u, v, r) with (tau_u, tau_r) and tau_w held; nu_next clamped into ``box``. ``drift``: the
    input-free body rates at ``nu`` (the previous period's end drift: only the inputs changed). The end
    share takes the body rates at nu_next, or for the last period RK4's fourth stage rates k4 (= the rates
    at the end to O(h^3), so the h^2/12 term keeps the local O(h^5)), saving the drift no period needs.
    """
    h = period.dt
    b_u, b_r = period.tau_u / p.m11, period.tau_r / p.m33

    def rates(d: Sequence[Any]) -> tuple:
        return (d[0] + b_u, d[1], d[2] + b_r)

    def f(n: Sequence[Any]) -> tuple:
        return rates(_drift(m, p, n, tau_w))

    k1 = rates(drift)
    n2 = [a + h / 2 * k for a, k in zip(nu, k1)]
    k2 = f(n2)
    n3 = [a + h / 2 * k for a, k in zip(nu, k2)]
    k3 = f(n3)
    n4 = [a + h * k for a, k in zip(nu, k3)]
    k4 = f(n4)
    raw = [a + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4) for a, q1, q2, q3, q4 in zip(nu, k1, k2, k3, k4)]
    nu_next = (_clamp(m, raw[0], box.vel_max), _clamp(m, raw[1], box.vel_max), _clamp(m, raw[2], box.yaw_rate_max))
    dpsi = h / 6 * (nu[2] + 2 * n2[2] + 2 * n3[2] + n4[2])  # psi_dot = r at RK4's four stages
    drift_next = None if last else _drift(m, p, nu_next, tau_w)
    end_rates = k4 if last else rates(drift_next)
    return dpsi, nu_next, drift_next, _body_increment(h, nu, k1, +1), _body_increment(h, nu_next, end_rates, -1)


def predict_state(
    m: Backend,
    p: VehicleParams,
    box: PredictionBox,
    eta: Sequence[Any],
    nu: Sequence[Any],
    history: Sequence[AppliedPeriod],
    tau_w: Sequence[Any] = ZERO_DISTURBANCE,
) -> tuple[tuple, tuple]:
    """(eta, nu) predicted from the measured ones over ``history`` (oldest first), bounded as the module says.

    The position is only needed at the end (model (1)'s dynamics do not depend on it), so the period
    shares meeting at a heading psi_j are summed in the body frame and rotated once: N + 1 rotations.
    """
    if not history:
        return tuple(eta), tuple(nu)
    n, d = tuple(nu), _drift(m, p, nu, tau_w)
    dpsis: list[Any] = []
    shares: list[list[Any]] = [[0, 0] for _ in range(len(history) + 1)]
    for j, period in enumerate(history):
        dpsi, n, d, start, end = _period(m, p, box, n, d, period, tau_w, j == len(history) - 1)
        dpsis.append(dpsi)
        shares[j] = [shares[j][0] + start[0], shares[j][1] + start[1]]
        shares[j + 1] = [end[0], end[1]]
    T = horizon(history)
    reach = (box.speed_max * T, box.speed_max * T, box.yaw_rate_max * T)
    turned: Any = 0
    for dpsi in dpsis:  # the heading's increments, summed apart from psi (whose ulp may be far coarser)
        turned = turned + dpsi
    psi_hat = eta[2] + _clamp(m, turned, reach[2])
    # Headings from the end backwards: cos/sin of psi_hat (the law's own, shared), then each period's
    # rotation by its increment (_small_rotation): no sin/cos call for the N earlier headings.
    c, s_ = m.cos(psi_hat), m.sin(psi_hat)
    dx, dy = _rotate(c, s_, *shares[-1])
    for j in range(len(history) - 1, -1, -1):
        cd, sd = _small_rotation(m, dpsis[j])
        c, s_ = c * cd + s_ * sd, s_ * cd - c * sd  # R(psi_j) = R(psi_{j+1}) R(-delta_j)
        x_dot, y_dot = _rotate(c, s_, *shares[j])
        dx, dy = dx + x_dot, dy + y_dot
    moved = (_clamp(m, dx, reach[0]), _clamp(m, dy, reach[1]))
    return (eta[0] + moved[0], eta[1] + moved[1], psi_hat), n


def predicted_signals(
    m: Backend,
    cfg: Config,
    box: PredictionBox,
    s: Signals,
    history: Sequence[AppliedPeriod],
    tau_w: Sequence[Any] = ZERO_DISTURBANCE,
) -> Signals:
    """``s`` with its measured eta, nu replaced by their prediction over ``history`` (controller state,
    reference kept)."""
    eta, nu = predict_state(m, cfg.vehicle, box, (s.x, s.y, s.psi), (s.u, s.v, s.r), history, tau_w)
    return replace(s, x=eta[0], y=eta[1], psi=eta[2], u=nu[0], v=nu[1], r=nu[2])


def controller_signals(
    m: Backend,
    cfg: Config,
    box: PredictionBox,
    s: Signals,
    history: Sequence[AppliedPeriod],
    tau_w: Sequence[Any] = ZERO_DISTURBANCE,
) -> Signals:
    """What the law (and anything else reading the vehicle's state, e.g. a supervisor) runs on: ``s`` itself
    for delay_steps = 0, else the prediction of now (:func:`predicted_signals`; ``tau_w``: lumped
    disturbances held over the horizon, none by default: the nominal model (1))."""
    if cfg.options.delay_steps == 0:
        return s
    if len(history) != cfg.options.delay_steps:
        raise ValueError(f"history of {len(history)} periods for options.delay_steps = {cfg.options.delay_steps}")
    return predicted_signals(m, cfg, box, s, history, tau_w)
