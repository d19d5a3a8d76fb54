"""The forward supervisor (options.forward, symbolic/forward.py): what is proven about it,
on the expressions the C comes from.

Every statement is computed from the functions of :mod:`symbolic.forward` and
the step :func:`symbolic.law.controller_step` builds from them; nothing of the
supervisor is retyped here. Proven:

- **No jump of tau at a switch.** The step's continuous states at dt = 0 are
  the states themselves (clamped into their box) for every stored mode and
  every state: a switch changes which rates are integrated, never a value.
- **Hysteresis.** The handover region and the region where track is left
  are disjoint (z3 on the predicates themselves); a switch and a switch back
  in consecutive periods need psi_e to move by more than psi_off - psi_on or
  e by more than e_off - e_on within the period (z3): the stated bounds.
- **The approach law's own Lyapunov functions** (with ideal inner loops:
  r = r_a, u and v constant): V = 1 - cos(chi) has V_dot = -turn_rate
  sin(chi) sigma(chi) <= 0, zero only at chi = 0 (sigma = +-1 at chi = pi);
  on a straight reference with the course on the line of sight, cross^2/2
  decreases at -U cross^2/sqrt(Delta^2 + cross^2) and, at cross = 0 and
  U = u_a, along^2/2 at -kappa vp along^2/sqrt(L^2 + along^2). The path-frame
  kinematics these use are checked on the raw signals.
- **The reversed motion leaves the zero set.** At psi_e = pi on the reference
  point, from track the supervisor switches to approach and from approach it
  stays; the approach there commands a turn at turn_rate (sigma = 1) and a
  forward speed vp where the motion has -vp: not an equilibrium of the loop.

Only measured (docs/forward.md): that the inner loops track u_a, r_a under
model error, disturbances, noise, delay and lag; that the paper's law, once
handed over inside the region, keeps the vehicle forward; the convergence of
the switched closed loop and its number of switches.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp
import z3

from symbolic import forward as FW
from symbolic import guards, reference
from symbolic.backend import CASADI, SYMPY
from symbolic.config import Config
from symbolic.law import controller_step, law_quantities
from symbolic.signals import (
    CTRL,
    Signals,
    controller_state,
    measured_rates,
)

from . import sign as SG
from .adaptation import _reversed_state
from .checks import Check, reduce_raw, timed
from .numeric import CIRCLE_T0

__all__ = ["ForwardResult", "forward_config", "run_forward"]


def forward_config(cfg: Config) -> Config:
    """The configuration whose supervisor is checked: ``cfg`` with options.forward on (its [forward] as given)."""
    return cfg.with_options(forward=True)


@dataclass
class ForwardResult:
    """The checks, the SMT claims, the one-period margins and the emitted step at the reversed motion."""

    checks: list[Check] = field(default_factory=list)
    smt: list[SG.SmtResult] = field(default_factory=list)
    margins: dict[str, float] = field(default_factory=dict)
    numeric: dict[str, float] = field(default_factory=dict)


def _check(eq: str, title: str, residual: Any, seconds: float, config: str, method: str) -> Check:
    return Check(eq, title, title, residual == 0, residual, True, seconds, config, method)


def continuity_checks(cfg: Config) -> list[Check]:
    """Every continuous state after the step, at dt = 0, is the state (clamped), whatever the stored mode.

    On the CasADi graph the C is emitted from (guards on): dt substituted by 0,
    the graph of each continuous state no longer depends on the stored mode
    and is the graph of the state's clamp (CasADi's structural equality).
    """
    fc = forward_config(cfg)
    o = fc.options
    names = controller_state(fc)
    n = len(names)
    eta, nu, ctrl, ref, dt = (
        ca.SX.sym("eta", 3),
        ca.SX.sym("nu", 3),
        ca.SX.sym("ctrl", n),
        ca.SX.sym("ref", 6),
        ca.SX.sym("dt"),
    )
    s = Signals.from_vectors(eta, nu, ctrl, ref)
    extra = [ctrl[len(CTRL) + i] for i in range(n - len(CTRL))]
    st, sec = timed(lambda: controller_step(CASADI, fc, s, extra, dt))
    box = (
        *guards.clamp_inputs(CASADI, o, ctrl[0], ctrl[1]),
        *guards.clamp_estimates(CASADI, o, [ctrl[2], ctrl[3], ctrl[4]]),
    )
    box += guards.euler_step_estimates(CASADI, o, extra[1:], [0] * (len(extra) - 1), 0, (o.F1_hat_max, o.F3_hat_max))
    mode = names.index("tracking")
    out = []
    for i, want in zip([i for i in range(n) if i != mode], box, strict=True):
        at0 = ca.substitute(st.ctrl_next[i], dt, ca.SX(0))
        ok = not ca.depends_on(at0, ctrl[mode]) and ca.is_equal(at0, want, 100)
        title = f"{names[i]}_next at dt = 0 is {names[i]} clamped into its box, for either stored mode"
        out.append(
            Check(
                "fwd-jump",
                title,
                title,
                ok,
                0 if ok else str(at0),
                True,
                sec,
                "forward, guards on",
                "controller_step over CasADi (the C's graph), dt := 0, structural equality",
            )
        )
    return out


def hysteresis_claims(cfg: Config) -> tuple[list[SG.SmtResult], dict[str, float]]:
    """z3: the two regions are disjoint; no switch back within a period whose changes stay below the margins."""
    fp = forward_config(cfg).forward
    C, E2, A, U, VP = sp.symbols("cos_e e2 along U vp", real=True)
    enters = FW.handover(SYMPY, fp, C, E2, A, U, VP)
    leaves = FW.leaves_track(SYMPY, fp, C, E2)
    out = [
        SG._run_smt(
            "handover region and track's exit region are disjoint (forward.handover, forward.leaves_track)",
            lambda tr: [tr.boolean(enters), tr.boolean(leaves), tr(E2) >= 0, tr(VP) > 0],
            10000,
            must=True,
        )
    ]
    dpsi, de = fp.psi_off - fp.psi_on, fp.e_off - fp.e_on
    p0, p1, e0, e1 = (z3.Real(n) for n in ("abs_psi_e_k", "abs_psi_e_k1", "e_k", "e_k1"))
    q = z3.Q  # exact rationals of the configured margins

    def frac(x: float) -> Any:
        r = sp.Rational(x)
        return q(int(r.p), int(r.q))

    def moved(a: Any, b: Any, bound: float) -> Any:
        return z3.And(b - a < frac(bound), a - b < frac(bound))

    common = [p0 >= 0, p1 >= 0, e0 >= 0, e1 >= 0, moved(p0, p1, dpsi), moved(e0, e1, de)]
    handed = z3.And(p0 <= frac(fp.psi_on), e0 <= frac(fp.e_on))
    left_next = z3.Or(p1 > frac(fp.psi_off), e1 > frac(fp.e_off))
    left = z3.Or(p0 > frac(fp.psi_off), e0 > frac(fp.e_off))
    handed_next = z3.And(p1 <= frac(fp.psi_on), e1 <= frac(fp.e_on))
    for claim, cons in (
        (
            "handed over at k, psi_e and e moving less than the margins in a period: still in track's region at k+1",
            [handed, left_next],
        ),
        (
            "left track at k, psi_e and e moving less than the margins in a period: not handed over at k+1",
            [left, handed_next],
        ),
    ):
        out.append(SG._run_smt(claim, lambda tr, cons=cons: [*common, *cons], 10000, must=True))
        out[-1].axioms.append(
            "cos(psi_e) >= cos(a) exactly where abs(psi_e) <= a, for psi_e in [-pi, pi] and a in (0, pi/2) "
            "(cos is even and decreasing on [0, pi]); e^2 <= b^2 exactly where e <= b"
        )
    margins = {
        "psi_off - psi_on [rad]": dpsi,
        "e_off - e_on [m]": de,
        "largest |r - psi_d_dot| with no switch back at dt_max [rad/s]": dpsi / cfg.options.dt_max,
        "largest |relative velocity| with no switch back at dt_max [m/s]": de / cfg.options.dt_max,
    }
    return out, margins


def _path_frame(a: Any, c: Any, sin_e: Any, cos_e: Any, u: Any, v: Any, vp: Any, w: Any) -> tuple[Any, Any]:
    """(along_dot, cross_dot) of a point moving at (u, v) in the body frame, seen from the reference point."""
    return (u * cos_e - v * sin_e - vp + w * c, u * sin_e + v * cos_e - w * a)


def kinematics_checks(cfg: Config) -> list[Check]:
    """The path-frame kinematics the Lyapunov functions use, on forward.path_errors of the raw signals."""
    fc = forward_config(cfg).with_options(guards=False)
    s = Signals.sympy()
    q = law_quantities(SYMPY, fc, s)
    along, cross = FW.path_errors(q.xe, q.ye, q.sin_e, q.cos_e)
    rates = measured_rates(SYMPY, s)
    a_dot, c_dot = _path_frame(along, cross, q.sin_e, q.cos_e, s.u, s.v, q.vp, q.psi_d_dot)
    out = []
    for name, expr, want in (("along", along, a_dot), ("cross", cross, c_dot)):
        res, sec = timed(lambda expr=expr, want=want: reduce_raw(SYMPY.time_derivative(expr, rates) - want))
        out.append(
            _check(
                "fwd-kin",
                f"d({name})/dt on the raw signals = the path-frame kinematics",
                res,
                sec,
                "forward, guards off",
                "raw closed loop, exact",
            )
        )
    return out


def lyapunov_checks(cfg: Config) -> tuple[list[Check], list[SG.SmtResult]]:
    """The approach law's Lyapunov functions, over path-frame coordinates (kinematics checked by kinematics_checks)."""
    fp = forward_config(cfg).forward
    a, c, pe, v, w = sp.symbols("along cross psi_e v psi_d_dot", real=True)
    u, vp = sp.symbols("u vp", positive=True)
    Sig, S, Cc = sp.symbols("sigma sin_chi cos_chi", real=True)
    a_dot, c_dot = _path_frame(a, c, sp.sin(pe), sp.cos(pe), u, v, vp, w)
    cos_phi, sin_phi = FW.los_direction(SYMPY, fp, c)
    # Where u >= the sideslip's floor (the approach's speeds, >= (1 - kappa) vp): its max(u, floor) is u.
    sin_b, cos_b = (e.replace(lambda x: isinstance(x, sp.Max), lambda x: u) for e in FW.sideslip(SYMPY, u, v, 0))
    sin_chi, cos_chi = FW.los_heading_error(sp.sin(pe), sp.cos(pe), sin_b, cos_b, cos_phi, sin_phi)
    phi_dot = reference.psi_d_dot(SYMPY, cos_phi, sin_phi, {c: c_dot})
    r_a = FW.approach_yaw_rate(fp, w, phi_dot, Sig)
    out = []
    V = 1 - cos_chi

    def vdot() -> Any:
        return sp.simplify(sp.diff(V, pe) * (r_a - w) + sp.diff(V, c) * c_dot + fp.turn_rate * Sig * sin_chi)

    res, sec = timed(vdot)
    out.append(
        _check(
            "fwd-V",
            "approach heading: d(1 - cos chi)/dt = -turn_rate sin(chi) sigma at r = r_a, u, v constant",
            res,
            sec,
            "forward",
            "path-frame coordinates, exact",
        )
    )
    U = FW.signed_speed(SYMPY, u, v)
    straight = {w: 0}
    for name, rate, want in (
        ("cross", c_dot, U * (sin_chi * cos_phi + cos_chi * sin_phi)),
        ("along", a_dot, U * (cos_chi * cos_phi - sin_chi * sin_phi) - vp),
    ):
        res, sec = timed(lambda rate=rate, want=want: sp.simplify(rate.xreplace(straight) - want))
        out.append(
            _check(
                "fwd-V",
                f"straight reference: d({name})/dt in terms of chi and the line of sight",
                res,
                sec,
                "forward",
                "path-frame coordinates, exact",
            )
        )
    # Course on the line of sight (chi = 0: sin_chi = 0, cos_chi = 1).
    res, sec = timed(lambda: sp.simplify(c * U * sin_phi + U * c**2 / sp.sqrt(fp.lookahead**2 + c**2)))
    out.append(
        _check(
            "fwd-V",
            "chi = 0: d(cross^2/2)/dt = -U cross^2/sqrt(Delta^2 + cross^2) (<= 0 for U > 0)",
            res,
            sec,
            "forward",
            "exact",
        )
    )
    u_a = FW.approach_speed(SYMPY, fp, vp, a)
    res, sec = timed(
        lambda: sp.simplify(a * (u_a - vp) + fp.speed_margin * vp * a**2 / sp.sqrt(fp.speed_scale**2 + a**2))
    )
    out.append(
        _check(
            "fwd-V",
            "chi = 0, cross = 0, U = u_a: d(along^2/2)/dt = -kappa vp along^2/sqrt(L^2 + along^2) (<= 0)",
            res,
            sec,
            "forward",
            "exact",
        )
    )
    sigma = FW.turn_direction(SYMPY, S, Cc)
    unit = sp.Eq(S**2 + Cc**2, 1)
    nonneg = "approach heading: sin(chi) sigma(chi) >= 0 (forward.turn_direction)"
    only0 = "approach heading: sigma(chi) = 0 only at chi = 0 (sin chi = 0, cos chi = 1)"
    smt = [
        SG.prove_nonpositive_given(-S * sigma, [unit], nonneg, must=True),
        SG._run_smt(
            only0,
            lambda tr: [tr(sigma) == 0, tr.boolean(unit), z3.Not(z3.And(tr(S) == 0, tr(Cc) == 1))],
            10000,
            must=True,
        ),
    ]
    return out, smt


def reversed_checks(cfg: Config) -> list[Check]:
    """At the reversed motion (psi_e = pi on the reference point, u = -vp): the supervisor leaves it,
    the approach turns."""
    fc = forward_config(cfg).with_options(guards=False)
    s = Signals.sympy()
    q = law_quantities(SYMPY, fc, s)
    I1, I3 = sp.symbols("F1_approach F3_approach", real=True)
    aq = FW.approach_quantities(SYMPY, fc, s, q, I1, I3)
    state = _reversed_state(
        s, fc.vehicle.m22, sp.atan2(s.yd_dot, s.xd_dot), sp.sqrt(s.xd_dot**2 + s.yd_dot**2), q.psi_d_dot
    )

    def at(expr: Any) -> Any:
        return sp.simplify(sp.sympify(expr).xreplace(state))

    enters, leaves = at(aq.enters), at(aq.leaves)
    out = []
    for stored, want in ((1, 0), (0, 0)):
        got, sec = timed(lambda stored=stored: at(FW.next_mode(SYMPY, stored, enters, leaves)))
        out.append(
            _check(
                "fwd-pi",
                f"reversed motion, stored mode {stored}: the supervisor's mode is {want} (approach)",
                sp.simplify(got - want),
                sec,
                "forward, guards off",
                "exact, at the raw state",
            )
        )
    got, sec = timed(lambda: at(aq.sigma))
    out.append(
        _check(
            "fwd-pi",
            "reversed motion: the approach's turn sigma = 1 (chi = pi, sin chi = +0)",
            sp.simplify(got - 1),
            sec,
            "forward, guards off",
            "exact",
        )
    )
    got, sec = timed(lambda: at(aq.r_a - q.psi_d_dot - aq.phi_dot))
    out.append(
        _check(
            "fwd-pi",
            "reversed motion: r_a - psi_d_dot - phi_dot = -turn_rate (a turn, where the motion needs 0)",
            sp.simplify(got + fc.forward.turn_rate),
            sec,
            "forward, guards off",
            "exact",
        )
    )
    vp, Vp = sp.sqrt(s.xd_dot**2 + s.yd_dot**2), sp.Symbol("vp", positive=True)  # Assumption 1: vp > 0
    got, sec = timed(lambda: sp.simplify(at(aq.u_a - aq.U).xreplace({vp: Vp})))
    out.append(
        _check(
            "fwd-pi",
            "reversed motion: u_a - U = 2 vp (the approach drives forward where the motion goes astern)",
            sp.simplify(got - 2 * Vp),
            sec,
            "forward, guards off",
            "exact, vp > 0",
        )
    )
    return out


def numeric_reversed(cfg: Config) -> dict[str, float]:
    """The emitted step (guards on) at the reversed motion on the circle at t = 0, stored mode track."""
    fc = forward_config(cfg)
    n = len(controller_state(fc))
    eta, nu, ctrl, ref, dt = (
        ca.SX.sym("eta", 3),
        ca.SX.sym("nu", 3),
        ca.SX.sym("ctrl", n),
        ca.SX.sym("ref", 6),
        ca.SX.sym("dt"),
    )
    s = Signals.from_vectors(eta, nu, ctrl, ref)
    st = controller_step(CASADI, fc, s, [ctrl[len(CTRL) + i] for i in range(n - len(CTRL))], dt)
    f = ca.Function(
        "step",
        [eta, nu, ctrl, ref, dt],
        [ca.vertcat(*st.ctrl_next), ca.vertcat(*st.flags), st.approach.r_a, st.approach.sigma],
    )
    r0 = np.array(CIRCLE_T0["ref"])
    vp, psi_d = float(np.hypot(r0[2], r0[3])), float(np.arctan2(r0[3], r0[2]))
    psi_d_dot = (r0[2] * r0[5] - r0[3] * r0[4]) / vp**2
    x0 = [40.0, 5.0, -3.0]
    nxt, flags, r_a, sigma = (
        np.asarray(v).ravel()
        for v in f(
            [r0[0], r0[1], psi_d + np.pi],
            [-vp, 0.0, psi_d_dot],
            [-x0[0], -x0[2], *x0, 1.0, *([0.0] * (n - 6))],
            r0,
            0.01,
        )
    )
    names = guards.status_flag_names(fc.options)
    return {
        "mode after the step (stored 1)": float(nxt[len(CTRL)]),
        "APPROACH flag": float(flags[names.index("approach")]),
        "sigma": float(sigma[0]),
        "r_a - psi_d_dot [rad/s]": float(r_a[0] - psi_d_dot),
    }


def run_forward(cfg: Config) -> ForwardResult:
    """Every check of this module for the [forward] parameters of ``cfg``."""
    out = ForwardResult()
    out.checks += continuity_checks(cfg)
    smt, out.margins = hysteresis_claims(cfg)
    out.smt += smt
    out.checks += kinematics_checks(cfg)
    checks, smt = lyapunov_checks(cfg)
    out.checks += checks
    out.smt += smt
    out.checks += reversed_checks(cfg)
    out.numeric = numeric_reversed(cfg)
    return out
