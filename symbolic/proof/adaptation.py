"""Adaptation gains, projection of the estimates, and what V6 cannot see: the reversed equilibrium.

Three results beyond the paper's chain, each computed on the law's own functions:

- **Gains.** The chain (12)-(44) runs with gamma_i positive symbols (the
  estimation errors enter V as (F_i - F_i_hat)^2/(2 gamma_i)); here: the
  functions and adaptive laws at gamma_i = 1 are the paper's, as printed.
- **Projection.** With F_i_hat_dot = raw_i + delta_i (delta_i = proj_i - raw_i,
  what :func:`symbolic.guards.project_rate` changes; T1, T2 hold the applied
  rate), V6_dot = (unprojected V6_dot) - sum (F_i - F_i_hat) delta_i/gamma_i,
  an identity on the chain; z3 proves each term <= 0 under |F_i| <= F_i_max
  (assumption ``estimate_bounds``) and that the Euler clamp never moves an
  estimate away from a true value inside its interval.
- **Zero set of V6.** V6 depends on psi_e only through cos(psi_e) in Q2 (S2):
  every error coordinate and every F_i - F_i_hat vanish on the reversed motion
  psi_e = pi, u = -vp too, an equilibrium of the error dynamics, so Theorem 1
  holds there as well and cannot exclude it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp

from symbolic import guards
from symbolic.config import Config
from symbolic.signals import DIAG

from . import sign as SG
from .assumptions import Configuration
from .checks import Check, reduce_rho, timed
from .coords import Coords, rho_law
from .lemmas import ChainResult, coordinate_rates, lyapunov_functions
from .numeric import CIRCLE_T0, RhsOf, law_rhs_function, rhs_name
from .rates import ErrorDynamics
from .setting import GENERIC_RATES, PROOF, ProofConfig, law_build

__all__ = [
    "ReversedEquilibrium",
    "AdaptationResult",
    "gain_checks",
    "projection_identity",
    "raw_rate_in_T",
    "projection_sign",
    "reversed_equilibrium",
    "run_adaptation",
    "PROJECTION_CONFIGS",
]

F_HAT_DOT = tuple(GENERIC_RATES[f"F{i}_hat"] for i in (1, 2, 3))
T1, T2 = GENERIC_RATES["tau_u"], GENERIC_RATES["tau_r"]
DELTA = tuple(sp.Symbol(f"delta{i}", real=True) for i in (1, 2, 3))  # proj_i - raw_i
#: Configurations whose (44) must hold: the projection identity is checked on both.
PROJECTION_CONFIGS = (Configuration("paper", True, True), Configuration("corrected", True, False))
COORDS = ("xe", "ye", "ue", "alpha_ve", "re", "S1", "S2")


@dataclass
class ReversedEquilibrium:
    """The raw state of the reversed motion, its coordinates (exact), its rates, the law's rhs Function's numbers."""

    state: dict[str, Any]
    coords: dict[str, Any]
    rates: dict[str, dict[str, Any]]  # configuration -> coordinate -> rate at the state
    V6: Any
    numeric: dict[str, float]
    checks: list[Check]
    function: str = rhs_name(law_rhs_function)  # the rhs Function ``numeric`` comes from


@dataclass
class AdaptationResult:
    checks: list[Check] = field(default_factory=list)
    smt: list[SG.SmtResult] = field(default_factory=list)
    reversed: ReversedEquilibrium | None = None


def _gammas(pcfg: ProofConfig) -> tuple[Any, Any, Any]:
    return (pcfg.gains.gamma1, pcfg.gains.gamma2, pcfg.gains.gamma3)


def gain_checks(pcfg: ProofConfig, c: Coords, s: Any, chains: dict[Configuration, ChainResult]) -> list[Check]:
    """(44) with gamma_i symbols; V6 and the adaptive laws at gamma_i = 1 are the paper's (14)-(43) as printed."""
    g, p = pcfg.gains, pcfg.vehicle
    one = {x: 1 for x in _gammas(pcfg)}
    V6 = lyapunov_functions(pcfg, c, s)["V6"]
    Ft = [F - Fh for F, Fh in zip(c.F, (s.F1_hat, s.F2_hat, s.F3_hat))]
    paper_V6 = (
        (c.xe**2 + c.ye**2) / 2
        + p.m11 * c.ue**2 / 2
        + Ft[0] ** 2 / 2
        + p.m11 * c.S1**2 / 2
        + p.m22 * c.alpha_ve**2 / 2
        + Ft[1] ** 2 / 2
        + p.m33 * c.re**2 / 2
        + Ft[2] ** 2 / 2
        + p.m33 * c.S2**2 / 2
    )
    rl = rho_law(pcfg, c, s)
    printed_laws = (c.ue + g.c1 * c.S1, c.alpha_ve, c.re + g.c2 * c.S2)  # (23), (31), (43); 'paper' variant
    out = []
    sym = set(_gammas(pcfg)) <= V6.free_symbols
    paper = chains[Configuration("paper", True, True)]
    ok = sym and all(r == 0 for r in paper.residuals.values())
    out.append(
        Check(
            "gamma",
            "(12)-(44) hold with gamma_i positive symbols (V weighted 1/gamma_i): for every gamma_i > 0",
            "V6 holds gamma1..3; every residual 0",
            ok,
            0,
            True,
            0.0,
            paper.config.name,
            "chain with symbols",
        )
    )
    res = sp.expand(V6.xreplace(one) - paper_V6)
    out.append(
        Check(
            "gamma",
            "V6 at gamma_i = 1 is the paper's (39) with (14), (29), (34) as printed",
            "V6(gamma=1) = V6 (39)",
            res == 0,
            res,
            True,
            0.0,
            "all",
            "exact",
        )
    )
    if pcfg.options.variant == "paper":
        for i, (law, printed) in enumerate(zip((rl.F1_hat_dot, rl.F2_hat_dot, rl.F3_hat_dot), printed_laws), 1):
            r = sp.expand(law.xreplace(one) - printed)
            eq = ("(23)", "(31)", "(43)")[i - 1]
            out.append(
                Check(
                    "gamma",
                    f"F{i}_hat_dot at gamma{i} = 1 is {eq} as printed",
                    f"F{i}_hat_dot(gamma=1) = {eq}",
                    r == 0,
                    r,
                    True,
                    0.0,
                    "paper",
                    "exact",
                )
            )
    return out


def _projected_v6_dot_excess(
    pcfg: ProofConfig, c: Coords, s: Any, ed: ErrorDynamics, chain: ChainResult, t_hold_raw: bool
) -> Any:
    """V6_dot with F_i_hat_dot = raw_i + delta_i, minus (44), the chain's residual and -sum Ft_i delta_i/gamma_i.

    ``t_hold_raw``: T1 (21), T2 (41) hold the unprojected rates raw_i instead of the applied ones.
    """
    rl = rho_law(pcfg, c, s)
    rates, T1_law, T2_law = coordinate_rates(pcfg, c, s, ed, chain.config)
    V6 = lyapunov_functions(pcfg, c, s)["V6"]
    raw = (rl.F1_hat_dot, rl.F2_hat_dot, rl.F3_hat_dot)
    Ft = [F - Fh for F, Fh in zip(c.F, (s.F1_hat, s.F2_hat, s.F3_hat))]
    if t_hold_raw:
        held_raw = dict(zip(F_HAT_DOT, raw))
        T1_law, T2_law = T1_law.xreplace(held_raw), T2_law.xreplace(held_raw)
    # T1, T2 are substituted first, then the estimate rates (in T1, T2 too unless they hold raw_i).
    vd = PROOF.time_derivative(V6, rates).xreplace({T1: T1_law, T2: T2_law})
    vd = vd.xreplace({h: r + d for h, r, d in zip(F_HAT_DOT, raw, DELTA)})
    term = -sum(f * d / g for f, d, g in zip(Ft, DELTA, _gammas(pcfg)))
    return reduce_rho(vd - chain.rhs44 - chain.residuals["(44)"] - term)


def projection_identity(pcfg: ProofConfig, c: Coords, s: Any, ed: ErrorDynamics, chain: ChainResult) -> Check:
    """V6_dot with F_i_hat_dot = raw_i + delta_i equals the unprojected V6_dot - sum Ft_i delta_i/gamma_i, exactly."""
    res, sec = timed(lambda: _projected_v6_dot_excess(pcfg, c, s, ed, chain, t_hold_raw=False))
    return Check(
        "proj",
        "V6_dot with projected rates = V6_dot unprojected - sum (F_i - F_i_hat)(proj_i - raw_i)/gamma_i",
        "identity over the coordinates",
        res == 0,
        res,
        True,
        sec,
        chain.config.name,
        "chain rule with F_i_hat_dot = raw_i + delta_i, T1/T2 holding them",
    )


def raw_rate_in_T(pcfg: ProofConfig, c: Coords, s: Any, ed: ErrorDynamics, chain: ChainResult) -> Check:
    """Why T1 (21), T2 (41) must hold the projected rate: with the raw one, what V6_dot gains (a finding)."""
    res = _projected_v6_dot_excess(pcfg, c, s, ed, chain, t_hold_raw=True)
    return Check(
        "proj",
        "if T1, T2 held the unprojected rate instead: V6_dot gains this term (no sign)",
        "finding",
        res == 0,
        res,
        False,
        0.0,
        chain.config.name,
        "as above, T1/T2 with raw_i",
    )


def _sym(name: str, **kw: Any) -> sp.Symbol:
    return sp.Symbol(name, **kw)


def projection_sign(pcfg: ProofConfig) -> list[SG.SmtResult]:
    """Per estimate: -(F - F_hat)(proj - raw)/gamma <= 0 given |F| <= F_max (must), and without it (a model).

    proj is :func:`symbolic.guards.project_rate` itself, over SymPy (a Piecewise
    translated to z3); F_max and gamma are positive symbols, so the claim holds
    for every bound and gain. Then the Euler step's clamp: for |F| <= F_max it
    never increases |F - F_hat| (clamping onto an interval that holds F is
    non-expansive towards F), so the discrete step keeps the same property.
    """
    out = []
    for i, gamma in enumerate(_gammas(pcfg), 1):
        F, Fh, raw = _sym(f"F{i}", real=True), _sym(f"F{i}_hat", real=True), _sym(f"raw{i}", real=True)
        b = _sym(f"F{i}_max", positive=True)
        proj = guards.project_rate(PROOF, Fh, raw, b)
        term = -(F - Fh) * (proj - raw) / gamma
        out.append(
            SG.prove_nonpositive_given(
                term,
                [F <= b, F >= -b],
                f"projection of F{i}_hat: -(F{i} - F{i}_hat)(proj - raw)/gamma{i} <= 0 given |F{i}| <= F{i}_max",
                must=True,
            )
        )
        out.append(SG.prove_nonpositive(term, f"projection of F{i}_hat, estimate_bounds dropped (|F{i}| unbounded)"))
        y = _sym(f"F{i}_hat_next_raw", real=True)
        clamped = guards.clamp_estimate(PROOF, y, b)
        out.append(
            SG.prove_nonpositive_given(
                (F - clamped) ** 2 - (F - y) ** 2,
                [F <= b, F >= -b],
                f"Euler clamp of F{i}_hat: |F{i} - clamp(y)| <= |F{i} - y| given |F{i}| <= F{i}_max",
                must=True,
            )
        )
    return out


def reversed_equilibrium(
    pcfg: ProofConfig, c: Coords, s: Any, ed: ErrorDynamics, cfg: Config, rhs_of: RhsOf = law_rhs_function
) -> ReversedEquilibrium:
    """psi = psi_d + pi, x = xd, y = yd, u = -vp, v = 0, r = rd, tau_u = -F1_hat, tau_r = -F3_hat:
    every coordinate 0."""
    q = law_build(pcfg, s)
    p = pcfg.vehicle
    state = _reversed_state(s, p.m22, sp.atan2(s.yd_dot, s.xd_dot), sp.sqrt(s.xd_dot**2 + s.yd_dot**2), q.psi_d_dot)
    checks: list[Check] = []
    coords: dict[str, Any] = {}
    for name in (*COORDS, "cos_e", "sin_e"):
        (val, sec) = timed(lambda name=name: sp.simplify(getattr(q, name).xreplace(state)))
        coords[name] = val
        want = {"cos_e": -1, "sin_e": 0}.get(name, 0)
        checks.append(
            Check(
                "V6=0",
                f"{name} = {want} on the reversed motion",
                f"{name} = {want}",
                sp.simplify(val - want) == 0,
                val - want,
                True,
                sec,
                "paper law, guards off",
                "law_quantities at the raw state, exact",
            )
        )
    V6 = lyapunov_functions(pcfg, c, s)["V6"]
    at = {getattr(c, n): 0 for n in COORDS}
    at.update({c.cos_e: -1, c.sin_e: 0, c.F1: s.F1_hat, c.F2: s.F2_hat, c.F3: s.F3_hat})
    V6_at = sp.simplify(V6.xreplace(at))
    checks.append(
        Check(
            "V6=0",
            "V6 = 0 there (with F_i = F_i_hat: the disturbances enter F_i additively)",
            "V6 = 0",
            V6_at == 0,
            V6_at,
            True,
            0.0,
            "all",
            "exact",
        )
    )
    rl = rho_law(pcfg, c, s)
    rates_at: dict[str, dict[str, Any]] = {}
    for conf in PROJECTION_CONFIGS:
        if conf.variant != pcfg.options.variant:
            continue
        rates, T1_law, T2_law = coordinate_rates(pcfg, c, s, ed, conf)
        laws = {T1: T1_law, T2: T2_law}
        adapt = dict(zip(F_HAT_DOT, (rl.F1_hat_dot, rl.F2_hat_dot, rl.F3_hat_dot)))
        row = {}
        for name in COORDS:
            rate = rates[getattr(c, name)].xreplace(laws).xreplace(adapt).xreplace(at)
            row[name] = sp.simplify(_sgn_at_zero(rate))
        for h, law in adapt.items():
            row[str(h)] = sp.simplify(_sgn_at_zero(law.xreplace(at)))
        rates_at[conf.short] = row
        bad = {k: v for k, v in row.items() if v != 0}
        checks.append(
            Check(
                "V6=0",
                "every coordinate and estimate rate is 0 there: an equilibrium of the error dynamics",
                "rates = 0",
                not bad,
                bad or 0,
                True,
                0.0,
                conf.name,
                "proved error dynamics at rho = 0",
            )
        )
    # For reading: the same state with psi_d, vp, psi_d_dot as names.
    shown = {str(k): v for k, v in _reversed_state(s, p.m22, _sym("psi_d", real=True), c.vp, c.psi_d_dot).items()}
    return ReversedEquilibrium(shown, coords, rates_at, V6_at, _numeric_reversed(cfg, rhs_of), checks, rhs_name(rhs_of))


def _reversed_state(s: Any, m22: Any, psi_d: Any, vp: Any, psi_d_dot: Any) -> dict[Any, Any]:
    """The reversed motion's raw signals; rd there is psi_d_dot + F2_hat/(m22 vp) (Q1 = 0, divisor vp cos = -vp)."""
    return {
        s.x: s.xd,
        s.y: s.yd,
        s.psi: psi_d + sp.pi,
        s.u: -vp,
        s.v: sp.Integer(0),
        s.r: psi_d_dot + s.F2_hat / (m22 * vp),
        s.tau_u: -s.F1_hat,
        s.tau_r: -s.F3_hat,
    }


def _sgn_at_zero(expr: Any) -> Any:
    """sgn(0) -> 0 (the switching term at S = 0; sat and tanh vanish there by themselves)."""
    return expr.replace(lambda e: e.func.__name__ == "sgn" and e.args[0] == 0, lambda e: sp.Integer(0))


def _numeric_reversed(cfg: Config, rhs_of: RhsOf) -> dict[str, float]:
    """The law's rhs Function ``rhs_of(cfg)`` (guards on) at the reversed state on the circle at t = 0."""
    ref = np.array(CIRCLE_T0["ref"])
    F_hat = (40.0, 5.0, -3.0)
    vp = float(np.hypot(ref[2], ref[3]))
    psi_d = float(np.arctan2(ref[3], ref[2]))
    psi_d_dot = (ref[2] * ref[5] - ref[3] * ref[4]) / vp**2
    r = psi_d_dot + F_hat[1] / (cfg.vehicle.m22 * vp)
    eta = [ref[0], ref[1], psi_d + np.pi]
    nu = [-vp, 0.0, r]
    ctrl = [-F_hat[0], -F_hat[2], *F_hat]
    ctrl_dot, diag = rhs_of(cfg)(eta, nu, ctrl, ref)
    d = dict(zip(DIAG, np.asarray(ca.DM(diag)).ravel()))
    out = {k: float(d[k]) for k in COORDS}
    out["psi_e [rad]"] = float(d["psi_e"])
    rates = np.asarray(ca.DM(ctrl_dot)).ravel()
    # T1, T2 = -ks sgn(S) + ...: sgn of a rounding residual of S (~1e-16) gives +-ks; the estimates' rates are ~0.
    out["T1"], out["T2"] = float(rates[0]), float(rates[1])
    out["max |F_i_hat_dot|"] = float(np.max(np.abs(rates[2:])))
    return out


def run_adaptation(
    cfg: Config,
    pcfgs: dict[str, ProofConfig],
    c: Coords,
    s: Any,
    ed: ErrorDynamics,
    chains: dict[Configuration, ChainResult],
    rhs_of: RhsOf = law_rhs_function,
) -> AdaptationResult:
    """Every check of this module, on the paper and corrected builds."""
    out = AdaptationResult()
    out.checks += gain_checks(pcfgs["paper"], c, s, chains)
    for conf in PROJECTION_CONFIGS:
        out.checks.append(projection_identity(pcfgs[conf.variant], c, s, ed, chains[conf]))
    paper = Configuration("paper", True, True)
    out.checks.append(raw_rate_in_T(pcfgs["paper"], c, s, ed, chains[paper]))
    out.smt += projection_sign(pcfgs["paper"])
    out.reversed = reversed_equilibrium(pcfgs["paper"], c, s, ed, cfg, rhs_of)
    out.checks += out.reversed.checks
    return out
