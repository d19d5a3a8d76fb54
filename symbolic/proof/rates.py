"""The error dynamics (4)-(38), each proved as an identity on the raw closed loop.

Each claim is the paper's equation over the error coordinates (:mod:`.coords`);
it is checked by mapping the coordinates to the law's raw expressions and
comparing with the true time derivative along the closed loop (plant (1) with
disturbances, reference, controller states with generic rates T1, T2,
F_i_hat_dot), reduced exactly to 0. The proved claims are then the derivative
rules of the coordinates in the Lyapunov chain (:mod:`.lemmas`).

Two claims are established through the chain rule rather than by expanding
rd_dot, which is large: (33) from re = r - rd (27, checked on the law) with
rd_dot kept as a symbol, the very one F3's definition contains; (38) from
S2 = c2 re + (F3_hat + tau_r)/m33 + Q2 (35, the law's S2 function, anchored)
with (33) and Q2's true rate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from symbolic import law as L

from .checks import Check, reduce_raw, timed
from .coords import Coords
from .setting import GENERIC_RATES, PROOF, ProofConfig, RawLoop, lumped_F1, lumped_F2, lumped_F3

__all__ = ["ErrorDynamics", "error_dynamics", "claims"]

T1, T2 = GENERIC_RATES["tau_u"], GENERIC_RATES["tau_r"]
F1_hat_dot, F2_hat_dot, F3_hat_dot = (GENERIC_RATES[f"F{i}_hat"] for i in (1, 2, 3))


def claims(pcfg: ProofConfig, c: Coords, s: Any) -> dict[str, Any]:
    """The paper's error dynamics, as printed, over the coordinates (claims under test)."""
    p, g = pcfg.vehicle, pcfg.gains
    E = L.E(PROOF, c.xe, c.ye)
    Q2 = L.Q2(p.m22, p.m33, c.alpha_ve, c.vp, c.cos_e)
    return {
        "xe_dot (4)": s.u - c.vp * c.cos_e + s.r * c.ye,
        "ye_dot (4)": s.v + c.vp * c.sin_e - s.r * c.xe,
        "xe_dot (11)": c.ue - g.k1 * c.xe / E + s.r * c.ye,
        "ye_dot (11)": c.alpha_ve - g.k2 * c.ye / E - s.r * c.xe,
        "ue_dot (13)": (c.F1 + s.tau_u) / p.m11,
        "ue_dot (16)": c.S1 - g.c1 * c.ue - c.xe / p.m11 + (c.F1 - s.F1_hat) / p.m11,
        "S1_dot (18)": (g.c1 * (c.F1 + s.tau_u) + T1 + F1_hat_dot + c.xe_dot) / p.m11,
        "alpha_ve_dot (25)": c.vp_dot * c.sin_e + c.vp * c.cos_e * (s.r - c.psi_d_dot) + c.F2 / p.m22 + c.Q1,
        "alpha_ve_dot (28)": (c.re * c.vp * c.cos_e + (c.F2 - s.F2_hat) / p.m22 - g.k3 * c.alpha_ve - c.ye / p.m22),
        "re_dot (33)": (c.F3 + s.tau_r) / p.m33,
        "re_dot (36)": c.S2 - g.c2 * c.re - Q2 + (c.F3 - s.F3_hat) / p.m33,
        "S2_dot (38)": (g.c2 * (c.F3 + s.tau_r) + T2 + F3_hat_dot) / p.m33 + c.Q2_dot_true,
        # Q2_dot of (41) by certainty equivalence (v_dot -> F2_hat/m22) falls short of the true rate by:
        "Q2_dot gap (CE)": c.vp * c.cos_e * (c.F2 - s.F2_hat) / p.m33,
    }


@dataclass
class ErrorDynamics:
    """Proved derivative rules of the coordinates, and the checks that prove them."""

    rates: dict[sp.Symbol, Any]
    q2_gap: dict[str, Any]  # law's Q2_dot = Q2_dot_true - gap, per Q2_dot assumption name
    checks: list[Check]
    lumped: dict[str, Any]  # F1, F2, F3 on the raw closed loop (F3 with the rd_dot symbol)


def error_dynamics(
    pcfg: ProofConfig, c: Coords, loop: RawLoop, q: L.LawQuantities, q_true_f2: L.LawQuantities
) -> ErrorDynamics:
    """Prove (4), (11), (13), (16), (18), (25), (27), (28), (33), (36), (38) and the Q2_dot gap.

    ``q`` is the implemented law (certainty-equivalent Q2_dot); ``q_true_f2`` the
    law evaluated with the true sway acceleration F2/m22 (F2 the symbol ``c.F2``).
    """
    s, p = loop.s, pcfg.vehicle
    cl = claims(pcfg, c, s)
    F1, F2 = lumped_F1(PROOF, p, s, loop.tau_w, q, loop.D), lumped_F2(PROOF, p, s, loop.tau_w)
    F3 = lumped_F3(PROOF, p, s, loop.tau_w, q, rd_dot=c.rd_dot)
    raw = c.to_raw(q)
    raw_F = {**raw, c.F1: F1, c.F2: F2, c.F3: F3}
    D = loop.D
    checks: list[Check] = []

    def check(eq: str, title: str, lhs: Any, rhs_name: str | None, rhs: Any, subs: dict, method: str) -> None:
        rhs_expr = cl[rhs_name] if rhs_name is not None else rhs
        stmt = title
        res, sec = timed(lambda: reduce_raw(lhs - rhs_expr.xreplace(subs)))
        checks.append(Check(eq, title, stmt, res == 0, res, True, sec, "all", method))

    direct = "raw closed loop, expanded to 0"
    Dxe, Dye, Due, Dave = D(q.xe), D(q.ye), D(q.ue), D(q.alpha_ve)
    check("(4)", "xe_dot = u - vp cos(psi_e) + r ye, from (1) and (3)", Dxe, "xe_dot (4)", None, raw, direct)
    check("(4)", "ye_dot = v + vp sin(psi_e) - r xe, from (1) and (3)", Dye, "ye_dot (4)", None, raw, direct)
    check("(4)", "the law's xe_dot (measured rates) is the true rate", q.xe_dot, None, Dxe, {}, direct)
    check("(4)", "the law's ye_dot (measured rates) is the true rate", q.ye_dot, None, Dye, {}, direct)
    check("(11)", "xe_dot = ue - k1 xe/E + r ye", Dxe, "xe_dot (11)", None, raw, direct)
    check("(11)", "ye_dot = alpha_ve - k2 ye/E - r xe", Dye, "ye_dot (11)", None, raw, direct)
    check(
        "(13)",
        "ue_dot = (F1 + tau_u)/m11, F1 = m22 v r - d11 u + tau_w1 - m11 ud_dot",
        Due,
        "ue_dot (13)",
        None,
        raw_F,
        direct,
    )
    check("(16)", "ue_dot = S1 - c1 ue - xe/m11 + (F1 - F1_hat)/m11", Due, "ue_dot (16)", None, raw_F, direct)
    check(
        "(18)", "S1_dot = (c1 (F1 + tau_u) + T1 + F1_hat_dot + xe_dot)/m11", D(q.S1), "S1_dot (18)", None, raw_F, direct
    )
    check(
        "(25)",
        "alpha_ve_dot = vp_dot sin + vp cos (r - psi_d_dot) + F2/m22 + Q1",
        Dave,
        "alpha_ve_dot (25)",
        None,
        raw_F,
        direct,
    )
    check(
        "(28)",
        "alpha_ve_dot = re vp cos + (F2 - F2_hat)/m22 - k3 alpha_ve - ye/m22",
        Dave,
        "alpha_ve_dot (28)",
        None,
        raw_F,
        direct,
    )
    # (27) on the law, then re_dot = r_dot - rd_dot by linearity, rd_dot being the symbol in F3.
    check("(27)", "the law's re is r - rd", q.re, None, s.r - q.rd, {}, direct)
    check(
        "(33)",
        "re_dot = (F3 + tau_r)/m33, F3 = (m11 - m22) u v - d33 r + tau_w3 - m33 rd_dot",
        loop.rates[s.r] - c.rd_dot,
        "re_dot (33)",
        None,
        {c.F3: F3},
        "re_dot = r_dot - rd_dot by (27); r_dot from (1)",
    )
    check(
        "(36)",
        "re_dot = S2 - c2 re - Q2 + (F3 - F3_hat)/m33",
        cl["re_dot (33)"].xreplace(raw),
        "re_dot (36)",
        None,
        raw,
        "against (33); S2, re, Q2 the law's",
    )
    # (38): S2 by the law's own function of (re, F3_hat, tau_r, Q2), differentiated by the chain rule.
    Q2s = sp.Symbol("Q2", real=True)
    S2_of = L.S2(pcfg.gains, p.m33, c.re, s.F3_hat, s.tau_r, Q2s)
    check(
        "(35)",
        "the law's S2 is S2(re, F3_hat, tau_r, Q2) of (35) at the law's re, Q2",
        q.S2,
        None,
        S2_of.xreplace({c.re: q.re, Q2s: q.Q2}),
        {},
        direct,
    )
    S2_dot = PROOF.time_derivative(
        S2_of, {c.re: cl["re_dot (33)"], s.F3_hat: F3_hat_dot, s.tau_r: T2, Q2s: c.Q2_dot_true}
    )
    check(
        "(38)",
        "S2_dot = (c2 (F3 + tau_r) + T2 + F3_hat_dot)/m33 + Q2_dot",
        S2_dot,
        "S2_dot (38)",
        None,
        {},
        "chain rule on (35) with (33) and Q2_dot_true = dQ2/dt",
    )
    DQ2 = D(q.Q2)
    check(
        "(41)",
        "certainty equivalence: Q2_dot_true - Q2_dot = vp cos(psi_e) (F2 - F2_hat)/m33",
        DQ2 - q.Q2_dot,
        "Q2_dot gap (CE)",
        None,
        {**raw_F},
        direct,
    )
    check(
        "(41)",
        "with the true F2 in Q2_dot (unimplementable): Q2_dot = Q2_dot_true",
        DQ2 - q_true_f2.Q2_dot.xreplace({c.F2: F2}),
        None,
        sp.Integer(0),
        {},
        direct,
    )

    rates = {
        c.xe: cl["xe_dot (11)"],
        c.ye: cl["ye_dot (11)"],
        c.ue: cl["ue_dot (16)"],
        c.S1: cl["S1_dot (18)"],
        c.alpha_ve: cl["alpha_ve_dot (28)"],
        c.re: cl["re_dot (36)"],
        c.S2: cl["S2_dot (38)"],
    }
    gap = {"certainty_equivalent": cl["Q2_dot gap (CE)"], "true_F2": sp.Integer(0)}
    return ErrorDynamics(rates, gap, checks, {"F1": F1, "F2": F2, "F3": F3})
