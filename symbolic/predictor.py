"""Measurement-delay compensation: the measured eta, nu predicted over the last N applied periods with model (1).

With ``options.delay_steps = N > 0`` the measurement the controller reads at
step k is the vehicle's state of step k - N. The controller knows what it
applied since: it keeps the last N periods (tau_u, tau_r, dt) in its own state
(:func:`history_state_names`, oldest first) and integrates the nominal model
(1) (:mod:`symbolic.model`) over them from the measurement, so the law runs on
a prediction of the state of now (:func:`compensated_step`, the one place
where prediction, law, Euler step and history update are composed).

Timing (the C API's contract, and the campaign loop's): the tau a step
returns is held over [t_k, t_k + dt_k], dt_k being the dt passed to that
step; so period j of the history is (tau_j, dt_j) as step j returned and
received them. After ``ctl_init`` every entry is zero: a period of dt = 0 is
the identity, so the first N steps predict over the periods applied so far.

Scheme (:func:`predict_period`), per stored period of length h, input held:
classical RK4 on (psi, u, v, r) (the body dynamics do not depend on the pose,
so this is exactly the RK4 of the full state in these four components, and it
needs no sin/cos), and the position by the corrected trapezoid (Hermite)
quadrature of p_dot = R(psi)(u, v): dp = h/2 (g0 + g1) + h^2/12 (g0_dot -
g1_dot), local error h^5/720 g'''' (order 4, like RK4). It needs sin/cos of
psi at the period's ends only: N + 1 evaluations for N periods, the last
shared with the law (CSE), where RK4 of the full state needs 4N.

Box: every period ends with |u|, |v| <= vel_max and |r| <= yaw_rate_max
(:class:`PredictionBox`, the C API's input domain), and the prediction moves
psi by at most yaw_rate_max T and x, y by at most sqrt(2) vel_max T each
(T = sum of the stored dt): bounds of the exact flow inside the box (|x_dot|
<= sqrt(u^2 + v^2)), so the clamps never move a prediction of a state in the
domain, and they bound the law's inputs for any history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Sequence

from . import guards
from .backend import Backend
from .config import Config, VehicleParams
from .law import LawQuantities, law_quantities
from .model import dynamics, kinematics
from .signals import Signals

__all__ = [
    "HISTORY_FIELDS", "AppliedPeriod", "PredictionBox", "history_state_names", "history_size",
    "history_from_vector", "history_vector", "initial_history", "shifted_history", "horizon",
    "predict_period", "predict_state", "predicted_signals", "controller_signals",
    "law_at", "CompensatedStep", "compensated_step", "ZERO_DISTURBANCE",
]  # fmt: skip

#: What one stored period holds, in the order of the controller state.
HISTORY_FIELDS = ("tau_u", "tau_r", "dt")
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


def history_state_names(cfg: Config) -> tuple[str, ...]:
    """``hist{j}_{tau_u,tau_r,dt}``, j = 0 (oldest) .. N-1 (newest): the history in the C state's order; () for N = 0."""
    return tuple(f"hist{j}_{f}" for j in range(cfg.options.delay_steps) for f in HISTORY_FIELDS)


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


def _position_rate(m: Backend, psi: Any, nu: Sequence[Any], nu_dot: Sequence[Any]) -> tuple[Any, Any, Any, Any]:
    """(x_dot, y_dot, x_ddot, y_ddot) of model (1): g = R(psi)(u, v) by the kinematics, and g_dot = R(psi)(u_dot - r v, v_dot + r u)."""
    u, v, r = nu
    x_dot, y_dot, _ = kinematics(m, psi, u, v, r)
    x_ddot, y_ddot, _ = kinematics(m, psi, nu_dot[0] - r * v, nu_dot[1] + r * u, 0)
    return (x_dot, y_dot, x_ddot, y_ddot)


def predict_period(
    m: Backend, p: VehicleParams, box: PredictionBox, eta: Sequence[Any], nu: Sequence[Any], period: AppliedPeriod,
    tau_w: Sequence[Any] = ZERO_DISTURBANCE, drift: Sequence[Any] | None = None,
) -> tuple[tuple, tuple, tuple]:  # fmt: skip
    """(eta, nu) after one stored period of model (1) with (tau_u, tau_r) and tau_w held, and the drift there.

    RK4 on (psi, u, v, r), the corrected trapezoid on (x, y) (module docstring);
    nu_next clamped into ``box``. ``drift``: the input-free body rates at
    ``nu`` where known (the previous period's end: its rates held the previous
    tau, so only the drift carries over). Returns (eta_next, nu_next, drift_next).
    """
    h, x, y, psi = period.dt, *eta
    b_u, b_r = period.tau_u / p.m11, period.tau_r / p.m33

    def rates(d: Sequence[Any]) -> tuple:
        return (d[0] + b_u, d[1], d[2] + b_r)

    def f(n: Sequence[Any]) -> tuple:
        return rates(_drift(m, p, n, tau_w))

    k1 = rates(_drift(m, p, nu, tau_w) if drift is None else drift)
    n2 = [a + h / 2 * k for a, k in zip(nu, k1)]
    k2 = f(n2)
    n3 = [a + h / 2 * k for a, k in zip(nu, k2)]
    k3 = f(n3)
    n4 = [a + h * k for a, k in zip(nu, k3)]
    k4 = f(n4)
    raw = [a + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4) for a, q1, q2, q3, q4 in zip(nu, k1, k2, k3, k4)]
    nu_next = (_clamp(m, raw[0], box.vel_max), _clamp(m, raw[1], box.vel_max), _clamp(m, raw[2], box.yaw_rate_max))
    # psi_dot = r: RK4's psi uses the r of its four stages.
    psi_next = psi + h / 6 * (nu[2] + 2 * n2[2] + 2 * n3[2] + n4[2])
    drift_next = _drift(m, p, nu_next, tau_w)
    nu_dot_next = rates(drift_next)
    g0 = _position_rate(m, psi, nu, k1)
    g1 = _position_rate(m, psi_next, nu_next, nu_dot_next)
    x_next = x + h / 2 * (g0[0] + g1[0]) + h * h / 12 * (g0[2] - g1[2])
    y_next = y + h / 2 * (g0[1] + g1[1]) + h * h / 12 * (g0[3] - g1[3])
    return (x_next, y_next, psi_next), nu_next, drift_next


def predict_state(
    m: Backend, p: VehicleParams, box: PredictionBox, eta: Sequence[Any], nu: Sequence[Any],
    history: Sequence[AppliedPeriod], tau_w: Sequence[Any] = ZERO_DISTURBANCE,
) -> tuple[tuple, tuple]:  # fmt: skip
    """(eta, nu) predicted from the measured ones over ``history`` (oldest first), bounded as the module says."""
    e, n, d = tuple(eta), tuple(nu), None
    for period in history:
        e, n, d = predict_period(m, p, box, e, n, period, tau_w, d)
    if not history:
        return e, n
    T = horizon(history)
    reach = (box.speed_max * T, box.speed_max * T, box.yaw_rate_max * T)
    e = tuple(a + _clamp(m, b - a, lim) for a, b, lim in zip(eta, e, reach))
    return e, n


def predicted_signals(
    m: Backend, cfg: Config, box: PredictionBox, s: Signals, history: Sequence[AppliedPeriod],
    tau_w: Sequence[Any] = ZERO_DISTURBANCE,
) -> Signals:  # fmt: skip
    """``s`` with its measured eta, nu replaced by their prediction over ``history`` (controller state, reference kept)."""
    eta, nu = predict_state(m, cfg.vehicle, box, (s.x, s.y, s.psi), (s.u, s.v, s.r), history, tau_w)
    return replace(s, x=eta[0], y=eta[1], psi=eta[2], u=nu[0], v=nu[1], r=nu[2])


def controller_signals(
    m: Backend, cfg: Config, box: PredictionBox, s: Signals, history: Sequence[AppliedPeriod],
    tau_w: Sequence[Any] = ZERO_DISTURBANCE,
) -> Signals:  # fmt: skip
    """What the law (and anything else reading the vehicle's state, e.g. a supervisor) runs on: ``s`` itself
    for delay_steps = 0, else the prediction of now (:func:`predicted_signals`; ``tau_w``: lumped
    disturbances held over the horizon, none by default: the nominal model (1))."""
    if cfg.options.delay_steps == 0:
        return s
    if len(history) != cfg.options.delay_steps:
        raise ValueError(f"history of {len(history)} periods for options.delay_steps = {cfg.options.delay_steps}")
    return predicted_signals(m, cfg, box, s, history, tau_w)


def law_at(m: Backend, cfg: Config, s: Signals, sig: Signals) -> LawQuantities:
    """The law (7)-(43) at signals ``sig``: built, and differentiated, on the symbols ``s``, then evaluated at ``sig``.

    The law's derivatives are taken with respect to its input symbols
    (Backend.time_derivative), so a predicted state, an expression, enters by
    substitution; ``sig is s`` (delay_steps = 0) is law_quantities itself.
    """
    q = law_quantities(m, cfg, s)
    if sig is s:
        return q
    values = {getattr(s, f.name): getattr(sig, f.name) for f in fields(Signals)
              if getattr(sig, f.name) is not getattr(s, f.name)}  # fmt: skip
    d = q.as_dict()
    flags = d.pop("flags")
    keys = list(d)
    out = m.substitute([d[k] for k in keys] + list(flags), values)
    return LawQuantities(**dict(zip(keys, out[: len(keys)])), flags=tuple(out[len(keys):]))


@dataclass(frozen=True)
class CompensatedStep:
    """One controller step with delay compensation: the next state, the history after it, what the law saw."""

    ctrl_next: tuple[Any, ...]  # (tau_u, tau_r, F1_hat, F2_hat, F3_hat), clamped into the state box
    history_next: tuple[AppliedPeriod, ...]
    signals: Signals  # the law's input (the prediction where delay_steps > 0)
    q: LawQuantities  # the law at ``signals``


def compensated_step(
    m: Backend, cfg: Config, box: PredictionBox, s: Signals, history: Sequence[AppliedPeriod], dt: Any,
    tau_w: Sequence[Any] = ZERO_DISTURBANCE,
) -> CompensatedStep:  # fmt: skip
    """Predict (:func:`controller_signals`), run the law, take the Euler step, append (tau_next, dt) to the history.

    For delay_steps = 0 this is law_quantities and guards.euler_step at ``s`` exactly (history stays empty).
    """
    sig = controller_signals(m, cfg, box, s, history, tau_w)
    q = law_at(m, cfg, s, sig)
    ctrl = (s.tau_u, s.tau_r, s.F1_hat, s.F2_hat, s.F3_hat)
    rates = (q.T1, q.T2, q.F1_hat_dot, q.F2_hat_dot, q.F3_hat_dot)
    nxt = guards.euler_step(m, cfg.options, ctrl, rates, dt)
    return CompensatedStep(nxt, shifted_history(history, nxt[0], nxt[1], dt), sig, q)

