"""Guards around the paper's law: singularity floors, actuator limits with anti-windup, status flags.

They are part of the symbolic law, so the proof (which switches them off with
``options.guards = False`` and concerns the region where they are inactive),
the simulation and the generated C all run the same thing.

Anti-windup: tau_u, tau_r are controller states integrated from T1, T2. When
an input sits at its limit and its rate points further out, the rate is set
to zero, and so is the rate of the estimate that adapts through that input's
sliding surface (F1_hat for surge, F3_hat for yaw): with the input clamped,
S1 (or S2) can no longer be driven to zero, and integrating F_hat against it
would only wind the estimate up. F2_hat, which acts through rd, keeps adapting.
The Euler step is clamped to the limits afterwards (conditional integration).

Projection (``options.projection``, with the guards): each estimate F_i_hat
lives in [-F_i_hat_max, F_i_hat_max]. Its rate is zeroed where the estimate
is at (or beyond) a bound and the rate points outward, the discontinuous
projection of Ioannou & Sun (1996, sec. 8.5.3): inside the interval and on a
bound pointing inward the law is the paper's, bit for bit, so a run that
never reaches a bound is unchanged. The Euler step then clamps the estimate
into its interval, as it clamps the inputs. In V6_dot the projection adds
-(F_i - F_i_hat)(proj_i - raw_i)/gamma_i, <= 0 whenever |F_i| <= F_i_hat_max
(``symbolic.prove`` proves it).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .backend import Backend
from .config import Options

__all__ = [
    "signed_floor",
    "pushes_out",
    "held",
    "anti_windup_rates",
    "projects",
    "estimate_bounds",
    "project_rate",
    "clamp_inputs",
    "clamp_estimates",
    "clamp_estimate",
    "euler_step",
    "euler_step_estimates",
    "STATUS_FLAGS",
    "FORWARD_FLAGS",
    "status_flag_names",
    "status_flags",
    "supervised_flags",
    "vp_below_min",
]

STATUS_FLAGS = ("singular_guard", "yaw_gain_low", "reverse", "saturated")
#: The flag options.forward adds after STATUS_FLAGS: the supervisor is in its approach mode.
FORWARD_FLAGS = ("approach",)


def status_flag_names(o: Options) -> tuple[str, ...]:
    """The status flags of the step for options ``o``: STATUS_FLAGS, then FORWARD_FLAGS where options.forward."""
    return STATUS_FLAGS + (FORWARD_FLAGS if o.forward else ())


def signed_floor(m: Backend, x: Any, eps: float) -> Any:
    """x with |x| raised to at least eps, keeping its sign (0, also -0, counts as positive).

    One expression, copysign(fmax(|x|, eps), (x >= 0) - 1/2), rather than the
    sum of two conditionals if_else(x >= 0, fmax(x, eps), fmin(x, -eps)): the
    same value for every x (the sign comes from the comparison, so -0 still
    gives +eps), and an analyser (Frama-C/Eva) sees |result| >= eps at once,
    where it could not correlate the two branches of the sum and feared a 0.
    """
    return m.copysign(m.fmax(m.abs(x), eps), m.if_else(x >= 0, 0.5, -0.5))


def pushes_out(m: Backend, tau: Any, rate: Any, limit: float, lower: float | None = None) -> Any:
    """True where tau is at or beyond a limit and rate drives it further out: [-limit, limit], or [lower, limit]."""
    lo = -limit if lower is None else lower
    return m.logic_or(m.logic_and(tau >= limit, rate > 0), m.logic_and(tau <= lo, rate < 0))


def anti_windup_rates(
    m: Backend, o: Options, tau_u: Any, tau_r: Any, ctrl_dot: tuple[Any, Any, Any, Any, Any]
) -> tuple[Any, Any, Any, Any, Any]:
    """(T1, T2, F1_hat_dot, F2_hat_dot, F3_hat_dot) with integration stopped per saturated axis."""
    T1, T2, F1d, F2d, F3d = ctrl_dot
    if not o.guards:
        return ctrl_dot
    hold_u = pushes_out(m, tau_u, T1, o.tau_u_max, o.tau_u_lo)
    hold_r = pushes_out(m, tau_r, T2, o.tau_r_max)
    return (held(m, hold_u, T1), held(m, hold_r, T2), held(m, hold_u, F1d), F2d, held(m, hold_r, F3d))


def held(m: Backend, hold: Any, rate: Any) -> Any:
    """rate, or 0 where ``hold``: written rate - (hold ? rate : 0), so that a held NaN or infinite rate stays NaN.

    The plain if_else(hold, 0, rate) replaced an overflowed rate by an exact 0
    and the step was accepted (issue 12). For every finite rate the value is
    that of the plain form, bit for bit (rate - rate = +0, rate - 0 = rate).
    """
    return rate - m.if_else(hold, rate, 0)


def projects(o: Options) -> bool:
    """True where the estimates are projected onto their intervals (projection needs the guards on)."""
    return o.guards and o.projection


def estimate_bounds(o: Options) -> tuple[float, float, float]:
    """(F1_hat_max, F2_hat_max, F3_hat_max)."""
    return (o.F1_hat_max, o.F2_hat_max, o.F3_hat_max)


def project_rate(m: Backend, F_hat: Any, rate: Any, bound: Any) -> Any:
    """Proj(rate): 0 where F_hat is at or beyond +-bound and rate points outward, else rate (a NaN rate stays NaN)."""
    return held(m, pushes_out(m, F_hat, rate, bound), rate)


def clamp_inputs(m: Backend, o: Options, tau_u: Any, tau_r: Any) -> tuple[Any, Any]:
    """(tau_u, tau_r) clamped to the actuator limits: [tau_u_min, tau_u_max] (tau_u_min = -tau_u_max unless set)."""
    if not o.guards:
        return (tau_u, tau_r)
    return (
        m.fmin(o.tau_u_max, m.fmax(o.tau_u_lo, tau_u)),
        m.fmin(o.tau_r_max, m.fmax(-o.tau_r_max, tau_r)),
    )


def clamp_estimates(m: Backend, o: Options, F_hats: Sequence[Any]) -> tuple[Any, ...]:
    """(F1_hat, F2_hat, F3_hat) clamped into their projection intervals (unchanged without projection)."""
    if not projects(o):
        return tuple(F_hats)
    return tuple(clamp_estimate(m, F, b) for F, b in zip(F_hats, estimate_bounds(o), strict=True))


def clamp_estimate(m: Backend, F_hat: Any, bound: Any) -> Any:
    """F_hat clamped into [-bound, bound]; NaN stays NaN.

    Comparisons, not fmin/fmax: C99's fmax(-b, NaN) is -b, which would turn a
    non-finite estimate into a bound the C API accepts; NaN passes through
    here, so the API reports ERR_NUMERIC and keeps the state.
    """
    return m.if_else(F_hat > bound, bound, m.if_else(F_hat < -bound, -bound, F_hat))


def euler_step(m: Backend, o: Options, ctrl: Sequence[Any], ctrl_dot: Sequence[Any], dt: Any) -> tuple[Any, ...]:
    """ctrl_next = ctrl + dt ctrl_dot (explicit Euler, the generated step), clamped into the state's box.

    Inputs to their actuator limits, estimates (with projection) to their
    intervals. Component-wise over the five controller states, so the same
    lines serve CasADi elements, SymPy symbols and NumPy columns.
    """
    raw = [c + dt * d for c, d in zip(ctrl, ctrl_dot, strict=True)]
    return (*clamp_inputs(m, o, raw[0], raw[1]), *clamp_estimates(m, o, raw[2:]))


def euler_step_estimates(
    m: Backend, o: Options, values: Sequence[Any], rates: Sequence[Any], dt: Any, bounds: Sequence[float]
) -> tuple[Any, ...]:
    """value + dt rate for estimates other than the F_i_hat, clamped into [-bound, bound] as they are (projection)."""
    raw = [v + dt * r for v, r in zip(values, rates, strict=True)]
    if not projects(o):
        return tuple(raw)
    return tuple(clamp_estimate(m, x, b) for x, b in zip(raw, bounds, strict=True))


def status_flags(
    m: Backend, o: Options, vp_sq: Any, rd_den_raw: Any, yaw_gain: Any, cos_e: Any, tau_u: Any, tau_r: Any
) -> tuple[Any, Any, Any, Any]:
    """1/0 indicators, in the order of STATUS_FLAGS.

    singular_guard: vp < vp_min (from vp_sq = vp^2, vp_below_min) or |vp cos(psi_e)| < rd_den_min;
    yaw_gain_low:   effective yaw input gain 1 - d rd/d r below yaw_gain_min (or negative);
    reverse:        cos(psi_e) < 0, i.e. |psi_e| > pi/2: the vehicle tracks backwards;
    saturated:      tau_u or tau_r at a limit (tau_u at tau_u_max or at tau_u_min, where that is set).
    """
    one, zero = 1, 0
    singular = m.logic_or(vp_below_min(m, vp_sq, o.vp_min), m.abs(rd_den_raw) < o.rd_den_min)
    sat_u = m.abs(tau_u) >= o.tau_u_max if o.tau_u_symmetric else m.logic_or(tau_u >= o.tau_u_max, tau_u <= o.tau_u_lo)
    sat = m.logic_or(sat_u, m.abs(tau_r) >= o.tau_r_max)
    return (
        m.if_else(singular, one, zero),
        m.if_else(yaw_gain < o.yaw_gain_min, one, zero),
        m.if_else(cos_e < 0, one, zero),
        m.if_else(sat, one, zero),
    )


def supervised_flags(m: Backend, flags: tuple[Any, Any, Any, Any], tracking: Any) -> tuple[Any, ...]:
    """The flags of :func:`status_flags` under the forward supervisor, in the order of :func:`status_flag_names`.

    singular_guard and yaw_gain_low describe the paper's law, so they are
    raised only where it tracks (``tracking`` true); reverse and saturated
    describe the vehicle and the inputs in either mode; approach: not tracking.
    """
    singular, yaw_low, reverse, sat = flags
    return (m.if_else(tracking, singular, 0), m.if_else(tracking, yaw_low, 0), reverse, sat, m.if_else(tracking, 0, 1))


def vp_sq_threshold(vp_min: float) -> float | None:
    """T with sqrt(q) < vp_min exactly when q < T, for every q >= 0, in double and in float32 alike; else None.

    sqrt is correctly rounded, hence monotone, so {q >= 0: sqrt(q) < vp_min}
    is [0, T) with T the least q whose sqrt reaches vp_min: found next to
    vp_min^2 in double. The float32 C reads the same constant rounded to
    float32 and compares with sqrtf and fl32(vp_min): T serves only if that is
    float32's least such q too (true for the default 0.05, whose T is the
    double 0.0025 and not 0.05^2 = 0.0025000000000000005).
    """
    t = vp_min * vp_min
    while math.sqrt(math.nextafter(t, 0.0)) >= vp_min:
        t = math.nextafter(t, 0.0)
    while math.sqrt(t) < vp_min:
        t = math.nextafter(t, math.inf)
    c32, t32 = np.float32(vp_min), np.float32(t)
    below = np.nextafter(t32, np.float32(0.0))
    return t if (np.sqrt(t32) >= c32 and np.sqrt(below) < c32) else None


def vp_below_min(m: Backend, vp_sq: Any, vp_min: float) -> Any:
    """vp < vp_min, tested on vp_sq = xd_dot^2 + yd_dot^2 (no square root: one VSQRT less on a Cortex-M4F).

    vp_sq < T (:func:`vp_sq_threshold`) is the predicate sqrt(vp_sq) < vp_min
    for every vp_sq >= 0 (a sum of squares is never negative), +Inf and NaN
    (false both ways); where no such T exists, the square root is kept.
    """
    t = vp_sq_threshold(vp_min)
    return m.sqrt(vp_sq) < vp_min if t is None else vp_sq < t
