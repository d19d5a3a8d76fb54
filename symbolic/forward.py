"""Forward tracking (``options.forward``): approach the trajectory bow first, then hand over to the paper's law.

The paper's law (7)-(43) has a second equilibrium, the vehicle on the
reference point going astern (psi_e = pi, u = -vp; docs/proof_report.md,
"Zero set of V6"), and from about half the starts of the default campaign it
settles there. The supervisor here has two modes, held in the controller
state ``tracking`` (a real 0/1, :data:`symbolic.signals.FORWARD_STATE`):

* **approach** (tracking = 0): line-of-sight guidance (Breivik & Fossen 2005;
  Fossen 2021, sec. 12.4) towards the reference's course line at a forward
  speed that lets a vehicle ahead of the reference point wait for it and
  one behind catch up; speed and yaw rate loops with integral action,
  tau_u, tau_r following their commands as first-order lags;
* **track** (tracking = 1): the paper's law, unchanged.

Handover (approach -> track) inside a region near the reference point, facing
along its course, not ahead of it and at its speed; back to approach outside a larger
region (hysteresis), which lies inside |psi_e| < pi/2, so the paper's law is
never used where its divisor vp cos(psi_e) of (26) vanishes. tau_u, tau_r are
controller states integrated in both modes, so tau is continuous across a
switch. The approach's integral action (the lumped terms F1 of (13), F3 of
(33) at constant velocity) lives in two states of its own,
F1_approach and F3_approach, held while the paper's law tracks; the
estimates F_i_hat are held in approach, so the paper's law continues from
them (``[forward] warm_start``: the approach integrates into F1_hat, F3_hat
instead, and the paper's law starts from the lumped terms it measured).

Every quantity is a function over a backend ``m`` like the law's
(:mod:`symbolic.law` composes them into the step, :func:`symbolic.law.controller_step`).
Angles are never formed: headings are (sin, cos) pairs, as in the law.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from . import guards, reference
from .backend import Backend
from .config import Config, ForwardParams, VehicleParams
from .signals import Signals, measured_rates

__all__ = [
    "path_errors",
    "los_direction",
    "sideslip",
    "los_heading_error",
    "turn_direction",
    "approach_speed",
    "approach_yaw_rate",
    "signed_speed",
    "approach_commands",
    "approach_rates",
    "handover",
    "leaves_track",
    "in_track",
    "next_mode",
    "ApproachQuantities",
    "approach_quantities",
    "TRACKING_MIN",
]

#: A stored ``tracking`` at or above this is the track mode (the step writes exactly 0 or 1).
TRACKING_MIN = 0.5


def path_errors(xe: Any, ye: Any, sin_e: Any, cos_e: Any) -> tuple[Any, Any]:
    """(along, cross): the position error in the reference's course frame (+ ahead, + left).

    The body-frame errors (3) rotated by psi_e: R(psi_e) R(-psi) = R(-psi_d).
    """
    return (cos_e * xe - sin_e * ye, sin_e * xe + cos_e * ye)


def los_direction(m: Backend, fp: ForwardParams, cross: Any) -> tuple[Any, Any]:
    """(cos phi, sin phi) of the line-of-sight angle phi = atan(-cross/Delta) off the course (Breivik & Fossen 2005).

    The divisor sqrt(Delta^2 + cross^2) is at least the lookahead Delta > 0.
    """
    rho = m.sqrt(fp.lookahead**2 + cross**2)
    return (fp.lookahead / rho, -cross / rho)


def sideslip(m: Backend, u: Any, v: Any, u_floor: Any) -> tuple[Any, Any]:
    """(sin beta, cos beta) of the sideslip beta = atan2(v, max(u, u_floor)): course = heading + beta.

    u_floor > 0 keeps the angle defined at rest (beta = 0 there) and going astern;
    the divisor is at least u_floor.
    """
    uf = m.fmax(u, u_floor)
    n = m.sqrt(uf**2 + v**2)
    return (v / n, uf / n)


def los_heading_error(sin_e: Any, cos_e: Any, sin_b: Any, cos_b: Any, cos_phi: Any, sin_phi: Any) -> tuple[Any, Any]:
    """(sin chi, cos chi), chi = psi_e + beta - phi: the course (heading + sideslip)
    minus the line of sight psi_d + phi.

    Steering the course rather than the heading lets a steady sway (a current,
    the sway part of (45)) be crabbed against (Fossen 2021, sec. 12.4.2).
    """
    sc, cc = sin_e * cos_b + cos_e * sin_b, cos_e * cos_b - sin_e * sin_b
    return (sc * cos_phi - cc * sin_phi, cc * cos_phi + sc * sin_phi)


def turn_direction(m: Backend, sin_chi: Any, cos_chi: Any) -> Any:
    """sigma(chi): sin chi where |chi| <= pi/2, sgn(sin chi) beyond (continuous at +-pi/2, |sigma| <= 1).

    Beyond +-pi/2 the turn is at the full rate, and at chi = pi it is not zero
    (copysign(1, +-0) = +-1): facing away is no equilibrium of the approach.
    """
    return m.if_else(cos_chi >= 0, sin_chi, m.copysign(1, sin_chi))


def approach_speed(m: Backend, fp: ForwardParams, vp: Any, along: Any) -> Any:
    """Approach speed u_a = vp (1 - kappa along/sqrt(L^2 + along^2)), in [(1 - kappa) vp, (1 + kappa) vp].

    Forward always (kappa < 1): a vehicle ahead of the reference point slows
    down and lets it come, one behind speeds up (a timing law on the vehicle's
    side, the reference being a point in time the C API cannot move).
    """
    return vp * (1 - fp.speed_margin * along / m.sqrt(fp.speed_scale**2 + along**2))


def approach_yaw_rate(fp: ForwardParams, psi_d_dot: Any, phi_dot: Any, sigma: Any) -> Any:
    """Approach yaw rate r_a = psi_d_dot + phi_dot - turn_rate sigma: the course's rate plus a turn towards it."""
    return psi_d_dot + phi_dot - fp.turn_rate * sigma


def signed_speed(m: Backend, u: Any, v: Any) -> Any:
    """U = sgn(u) sqrt(u^2 + v^2): the speed through the water, negative going astern.

    The approach controls U rather than u: crabbing against a steady sway
    (u cos(psi_e) - v sin(psi_e) = vp needs u < vp) then leaves no lag behind
    the reference point, which a surge-speed loop would.
    """
    return m.copysign(m.sqrt(u**2 + v**2), u)


def approach_commands(
    p: VehicleParams, fp: ForwardParams, s: Signals, U: Any, u_a: Any, r_a: Any, F1_int: Any, F3_int: Any
) -> tuple[Any, Any]:
    """(tau_u, tau_r) in approach: m11 k_u (u_a - U) - F1_int and m33 k_r (r_a - r) - (m11 - m22) u v - F3_int.

    F1_int, F3_int are the approach's integral action (:func:`approach_rates`),
    estimates of the lumped terms F1 of (13) and F3 of (33) at constant
    velocity. The Munk moment (m11 - m22) u v of model (1), which destabilises
    yaw at speed (m11 < m22), is cancelled with the nominal masses from the
    measured u, v. Model (1) then becomes U_dot ~ k_u (u_a - U), r_dot = k_r (r_a - r)
    where the integrals have settled.
    """
    tau_u = p.m11 * fp.k_u * (u_a - U) - F1_int
    tau_r = p.m33 * fp.k_r * (r_a - s.r) - (p.m11 - p.m22) * s.u * s.v - F3_int
    return (tau_u, tau_r)


def approach_rates(
    p: VehicleParams, fp: ForwardParams, s: Signals, U: Any, u_a: Any, r_a: Any, tau_u_cmd: Any, tau_r_cmd: Any
) -> tuple[Any, Any, Any, Any]:
    """(tau_u_dot, tau_r_dot, F1_int_dot, F3_int_dot) in approach, before anti-windup and projection.

    The inputs follow their commands as first-order lags (input_lag); the
    integrals integrate the speed and yaw rate errors. At rest in the loop
    F1_int = -tau_u and F3_int = -tau_r: the lumped terms of (13), (33) at
    constant velocity.
    """
    return (
        (tau_u_cmd - s.tau_u) / fp.input_lag,
        (tau_r_cmd - s.tau_r) / fp.input_lag,
        -fp.ki_u * p.m11 * (u_a - U),
        -fp.ki_r * p.m33 * (r_a - s.r),
    )


def handover(m: Backend, fp: ForwardParams, cos_e: Any, e2: Any, along: Any, U: Any, vp: Any) -> Any:
    """Approach -> track: |psi_e| <= psi_on, e <= e_on, at most lead_on ahead of the reference point,
    |U - vp| <= speed_on."""
    near = m.logic_and(m.logic_and(cos_e >= math.cos(fp.psi_on), e2 <= fp.e_on**2), along <= fp.lead_on)
    return m.logic_and(near, m.abs(U - vp) <= fp.speed_on)


def leaves_track(m: Backend, fp: ForwardParams, cos_e: Any, e2: Any) -> Any:
    """Track -> approach: |psi_e| > psi_off or e > e_off (outside a region that holds the handover region)."""
    return m.logic_or(cos_e < math.cos(fp.psi_off), e2 > fp.e_off**2)


def in_track(tracking: Any) -> Any:
    """The stored mode read as a predicate: track where tracking >= TRACKING_MIN."""
    return tracking >= TRACKING_MIN


def next_mode(m: Backend, tracking: Any, enters: Any, leaves: Any) -> Any:
    """The supervisor's mode for this step, 1 (track) or 0 (approach), from the stored one and the two predicates."""
    return m.if_else(in_track(tracking), m.if_else(leaves, 0, 1), m.if_else(enters, 1, 0))


@dataclass(frozen=True)
class ApproachQuantities:
    """The approach law's named quantities and the supervisor's predicates at one set of signals."""

    along: Any
    cross: Any
    e2: Any
    cos_phi: Any
    sin_phi: Any
    phi_dot: Any
    sin_b: Any
    cos_b: Any
    sin_chi: Any
    cos_chi: Any
    sigma: Any
    U: Any
    u_a: Any
    r_a: Any
    tau_u_cmd: Any
    tau_r_cmd: Any
    #: (tau_u_dot, tau_r_dot, F1_int_dot, F3_int_dot) applied in approach: anti-windup and projection included.
    rates: tuple[Any, Any, Any, Any]
    enters: Any
    leaves: Any

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def approach_quantities(m: Backend, cfg: Config, s: Signals, q: Any, F1_int: Any, F3_int: Any) -> ApproachQuantities:
    """The approach law and the predicates at signals ``s``, from the paper law's quantities ``q`` (LawQuantities).

    ``F1_int``, ``F3_int``: the approach's integral states (F1_hat, F3_hat
    themselves with forward.warm_start; FORWARD_INTEGRALS otherwise). Their
    rates stop where the input they act through is saturated and pushes out
    (as the paper law's F1_hat, F3_hat: :func:`symbolic.guards.anti_windup_rates`)
    and, with options.projection, at the estimates' bounds.
    """
    p, o, fp = cfg.vehicle, cfg.options, cfg.forward
    along, cross = path_errors(q.xe, q.ye, q.sin_e, q.cos_e)
    cos_phi, sin_phi = los_direction(m, fp, cross)
    # The rate of the angle of the unit vector (cos phi, sin phi), as for psi_d: exact, no atan.
    phi_dot = reference.psi_d_dot(m, cos_phi, sin_phi, measured_rates(m, s))
    u_a = approach_speed(m, fp, q.vp, along)
    sin_b, cos_b = sideslip(m, s.u, s.v, (1 - fp.speed_margin) * q.vp)
    sin_chi, cos_chi = los_heading_error(q.sin_e, q.cos_e, sin_b, cos_b, cos_phi, sin_phi)
    sigma = turn_direction(m, sin_chi, cos_chi)
    r_a = approach_yaw_rate(fp, q.psi_d_dot, phi_dot, sigma)
    U = signed_speed(m, s.u, s.v)
    tau_u_cmd, tau_r_cmd = guards.clamp_inputs(m, o, *approach_commands(p, fp, s, U, u_a, r_a, F1_int, F3_int))
    T1, T2, I1, I3 = approach_rates(p, fp, s, U, u_a, r_a, tau_u_cmd, tau_r_cmd)
    if guards.projects(o):
        I1, I3 = guards.project_rate(m, F1_int, I1, o.F1_hat_max), guards.project_rate(m, F3_int, I3, o.F3_hat_max)
    T1, T2, I1, _, I3 = guards.anti_windup_rates(m, o, s.tau_u, s.tau_r, (T1, T2, I1, 0, I3))
    e2 = q.xe**2 + q.ye**2
    return ApproachQuantities(
        along=along,
        cross=cross,
        e2=e2,
        cos_phi=cos_phi,
        sin_phi=sin_phi,
        phi_dot=phi_dot,
        sin_b=sin_b,
        cos_b=cos_b,
        sin_chi=sin_chi,
        cos_chi=cos_chi,
        sigma=sigma,
        U=U,
        u_a=u_a,
        r_a=r_a,
        tau_u_cmd=tau_u_cmd,
        tau_r_cmd=tau_r_cmd,
        rates=(T1, T2, I1, I3),
        enters=handover(m, fp, q.cos_e, e2, along, U, q.vp),
        leaves=leaves_track(m, fp, q.cos_e, e2),
    )
