"""The Lyapunov chain (12)-(44): each V_k_dot derived by the chain rule and compared with the paper.

V1..V6 are the paper's Lyapunov functions (claims under test), over the error
coordinates. Their time derivatives are computed, never typed: the chain rule
over the coordinates, whose rates are the error dynamics proved on the raw
closed loop (:mod:`.rates`), with the law's T1, T2 and adaptive laws
substituted step by step as the paper does. Each printed right-hand side is
then compared exactly; the difference is the residual of that step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from .assumptions import Configuration
from .checks import Check, apply_sign_rule, reduce_rho, timed
from .coords import Coords, rho_law
from .rates import ErrorDynamics
from .setting import GENERIC_RATES, PROOF, ProofConfig

__all__ = ["ChainResult", "lyapunov_functions", "printed_steps", "coordinate_rates", "lyapunov_chain"]

T1, T2 = GENERIC_RATES["tau_u"], GENERIC_RATES["tau_r"]
F1_hat_dot, F2_hat_dot, F3_hat_dot = (GENERIC_RATES[f"F{i}_hat"] for i in (1, 2, 3))


def lyapunov_functions(pcfg: ProofConfig, c: Coords, s: Any) -> dict[str, Any]:
    """V1 (5), V2 (14), V3 (19), V4 (29), V5 (34), V6 (39), the estimation errors weighted 1/gamma_i.

    The paper's functions are these at gamma_i = 1.
    """
    p, gm = pcfg.vehicle, _gammas(pcfg)
    Ft = [F - Fh for F, Fh in zip(c.F, (s.F1_hat, s.F2_hat, s.F3_hat))]
    V1 = (c.xe**2 + c.ye**2) / 2
    V2 = V1 + p.m11 * c.ue**2 / 2 + Ft[0] ** 2 / (2 * gm[0])
    V3 = V2 + p.m11 * c.S1**2 / 2
    V4 = V3 + p.m22 * c.alpha_ve**2 / 2 + Ft[1] ** 2 / (2 * gm[1])
    V5 = V4 + p.m33 * c.re**2 / 2 + Ft[2] ** 2 / (2 * gm[2])
    V6 = V5 + p.m33 * c.S2**2 / 2
    return {"V1": V1, "V2": V2, "V3": V3, "V4": V4, "V5": V5, "V6": V6}


def _gammas(pcfg: ProofConfig) -> tuple[Any, Any, Any]:
    g = pcfg.gains
    return (g.gamma1, g.gamma2, g.gamma3)


def switching_term(pcfg: ProofConfig, S: Any, switch: Any) -> Any:
    """|S| as printed for sgn (S sgn(S) = |S|); S sat(S/phi) or S tanh(S/phi) for a boundary layer."""
    return sp.Abs(S) if pcfg.options.switching == "sign" else S * switch


def printed_steps(pcfg: ProofConfig, c: Coords, s: Any) -> dict[str, Any]:
    """The right-hand sides of (12)-(44) as printed (with F_hat_dot generic until its law is chosen).

    With adaptation gains, each F_i_hat_dot of the paper's text reads F_i_hat_dot/gamma_i
    (the estimation error enters V as (F_i - F_i_hat)^2/(2 gamma_i)); gamma_i = 1 is the print.
    """
    p, g = pcfg.vehicle, pcfg.gains
    gm = _gammas(pcfg)
    rl = rho_law(pcfg, c, s)
    E = rl.E
    Ft = [F - Fh for F, Fh in zip(c.F, (s.F1_hat, s.F2_hat, s.F3_hat))]
    a1, a2 = switching_term(pcfg, c.S1, rl.switch1), switching_term(pcfg, c.S2, rl.switch2)
    W = -(g.k1 * c.xe**2 + g.k2 * c.ye**2) / E
    s1 = -g.ks1 * a1 - g.ws1 * c.S1**2
    s2 = -g.ks2 * a2 - g.ws2 * c.S2**2
    u1 = -g.c1 * p.m11 * c.ue**2
    v3 = -g.k3 * p.m22 * c.alpha_ve**2
    w3 = -g.c2 * p.m33 * c.re**2
    cross = p.m22 * c.alpha_ve * c.re * c.vp * c.cos_e
    st: dict[str, Any] = {
        "(12)": W + c.ue * c.xe + c.alpha_ve * c.ye,
        "(17)": W + c.alpha_ve * c.ye + p.m11 * c.ue * c.S1 + u1 + (c.ue - F1_hat_dot / gm[0]) * Ft[0],
        "(22)": W + c.alpha_ve * c.ye + u1 + s1 + (c.ue - F1_hat_dot / gm[0] + g.c1 * c.S1) * Ft[0],
        "(24)": W + u1 + s1 + c.alpha_ve * c.ye,
        "(30)": W + u1 + v3 + s1 + (c.alpha_ve - F2_hat_dot / gm[1]) * Ft[1] + cross,
        "(32)": W + u1 + v3 + s1 + cross,
        "(37)": W + u1 + s1 + v3 + p.m33 * c.re * c.S2 + w3 + (c.re - F3_hat_dot / gm[2]) * Ft[2],
    }
    st["(40)"] = st["(37)"] + p.m33 * c.S2 * ((g.c2 * (c.F3 + s.tau_r) + T2 + F3_hat_dot) / p.m33 + c.Q2_dot_true)
    st["(42)"] = W + u1 + s1 + v3 + w3 + s2 + (c.re - F3_hat_dot / gm[2] + g.c2 * c.S2) * Ft[2]
    st["(44)"] = W + v3 + u1 + w3 + s1 + s2
    return st


@dataclass
class ChainResult:
    config: Configuration
    checks: list[Check]
    residuals: dict[str, Any]  # step -> V_k_dot - printed RHS, reduced
    V6_dot: Any  # the closed-loop V6_dot over the coordinates (S sgn S = |S| applied)
    rhs44: Any


_TITLES = {
    "(12)": "V1_dot after the virtual controls (8), (9)",
    "(17)": "V2_dot with (16)",
    "(22)": "V3_dot after T1 (21)",
    "(24)": "V3_dot after the F1 adaptive law (23)",
    "(30)": "V4_dot with (28)",
    "(32)": "V4_dot after the F2 adaptive law (31)",
    "(37)": "V5_dot with (36)",
    "(40)": "V6_dot with (38), before T2",
    "(42)": "V6_dot after T2 (41)",
    "(44)": "V6_dot after the F3 adaptive law (43): Theorem 1",
}


def coordinate_rates(
    pcfg: ProofConfig, c: Coords, s: Any, ed: ErrorDynamics, conf: Configuration
) -> tuple[dict, Any, Any]:
    """Rates of the coordinates (the proved error dynamics) under ``conf``, and the law's T1, T2 over them.

    The estimates keep their generic rates F_i_hat_dot (T1, T2 hold them too), for the caller to substitute.
    """
    rl = rho_law(pcfg, c, s)
    gap = ed.q2_gap["true_F2" if conf.q2_true_f2 else "certainty_equivalent"]
    # The law's xe_dot is the true one ((4)), = (11)'s right-hand side.
    rates = {k: v.xreplace({c.xe_dot: ed.rates[c.xe]}) for k, v in ed.rates.items()}
    for F, Fd in zip(c.F, c.F_dot):
        rates[F] = sp.Integer(0) if conf.lumped_constant else Fd
    rates.update({s.F1_hat: F1_hat_dot, s.F2_hat: F2_hat_dot, s.F3_hat: F3_hat_dot})
    T1_law = rl.T1_generic.xreplace({c.xe_dot: ed.rates[c.xe]})
    T2_law = rl.T2_generic.xreplace({c.Q2_dot: c.Q2_dot_true - gap})
    return rates, T1_law, T2_law


def lyapunov_chain(pcfg: ProofConfig, c: Coords, s: Any, ed: ErrorDynamics, conf: Configuration) -> ChainResult:
    """Run (12)-(44) for ``pcfg`` (whose variant must be ``conf.variant``) under ``conf``'s assumptions."""
    assert pcfg.options.variant == conf.variant, (pcfg.options.variant, conf.variant)
    rl = rho_law(pcfg, c, s)
    V = lyapunov_functions(pcfg, c, s)
    printed = printed_steps(pcfg, c, s)

    rates, T1_law, T2_law = coordinate_rates(pcfg, c, s, ed, conf)
    stages = [
        ("(12)", "V1", {}),
        ("(17)", "V2", {}),
        ("(22)", "V3", {T1: T1_law}),
        ("(24)", "V3", {T1: T1_law, F1_hat_dot: rl.F1_hat_dot}),
        ("(30)", "V4", {T1: T1_law, F1_hat_dot: rl.F1_hat_dot}),
        ("(32)", "V4", {T1: T1_law, F1_hat_dot: rl.F1_hat_dot, F2_hat_dot: rl.F2_hat_dot}),
        ("(37)", "V5", {T1: T1_law, F1_hat_dot: rl.F1_hat_dot, F2_hat_dot: rl.F2_hat_dot}),
        ("(40)", "V6", {T1: T1_law, F1_hat_dot: rl.F1_hat_dot, F2_hat_dot: rl.F2_hat_dot}),
        ("(42)", "V6", {T1: T1_law, F1_hat_dot: rl.F1_hat_dot, F2_hat_dot: rl.F2_hat_dot, T2: T2_law}),
        (
            "(44)",
            "V6",
            {T1: T1_law, F1_hat_dot: rl.F1_hat_dot, F2_hat_dot: rl.F2_hat_dot, T2: T2_law, F3_hat_dot: rl.F3_hat_dot},
        ),
    ]
    must = conf.must_hold
    checks, residuals = [], {}
    Vdot = {name: PROOF.time_derivative(V[name], rates) for name in V}
    computed_last = None
    for eq, vname, subs in stages:

        def step(vname: str = vname, subs: dict = subs, eq: str = eq) -> tuple[Any, Any]:
            computed = Vdot[vname]
            for k, v in subs.items():  # in order: T before the F_hat_dot it contains
                computed = computed.xreplace({k: v})
            return computed, reduce_rho(computed - printed[eq])

        (computed, res), sec = timed(step)
        computed_last = computed
        residuals[eq] = res
        checks.append(
            Check(
                eq,
                _TITLES[eq],
                f"{vname}_dot = RHS{eq}",
                res == 0,
                res,
                must is not None and eq in must,
                sec,
                conf.name,
                "chain rule over the proved error dynamics",
            )
        )
    return ChainResult(conf, checks, residuals, apply_sign_rule(computed_last), printed["(44)"])
