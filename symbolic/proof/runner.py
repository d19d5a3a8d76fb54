"""Run every check of the proof once and collect the results (the CLI and the tests share this)."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp

from symbolic import law as L
from symbolic import wellposed as W
from symbolic.backend import CASADI
from symbolic.config import VARIANTS, Config
from symbolic.signals import Signals

from . import numeric as N
from . import sign as SG
from .adaptation import AdaptationResult, run_adaptation
from .anchors import anchor_checks
from .assumptions import CONFIGURATIONS, Configuration
from .checks import Check
from .forward import ForwardResult, run_forward
from .coords import Coords
from .delay import DelayResult, run_delay
from .lemmas import ChainResult, lyapunov_chain, lyapunov_functions
from .rates import ErrorDynamics, error_dynamics
from .setting import PROOF, law_build, numeric_values, proof_config, proof_options, raw_loop
from .wellposed import WellPosedness, well_posedness, yaw_gain_closed_form

__all__ = ["ProofRun", "run_symbolic", "run_proof", "Counterexample"]


@dataclass
class Counterexample:
    """A concrete raw state where V6_dot > 0, verified on the numeric closed loop."""

    config: str
    how: str
    state: dict[str, list[float]]
    coords: dict[str, float]
    values: dict[str, float]  # V6_dot (numeric), RHS(44), residual terms
    verified: bool
    smt: SG.SmtResult | None = None


@dataclass
class ProofRun:
    cfg: Config
    switching: str
    rates: ErrorDynamics
    anchors: list[Check]
    chains: dict[Configuration, ChainResult]
    wellposed: WellPosedness | None = None
    smt: list[SG.SmtResult] = field(default_factory=list)
    counterexamples: list[Counterexample] = field(default_factory=list)
    cross: list[N.CrossCheck] = field(default_factory=list)
    rhs_anchor: list[N.CasadiAnchor] = field(default_factory=list)
    gain_points: list[dict[str, Any]] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    coords: Coords = field(default_factory=Coords)
    adaptation: AdaptationResult | None = None
    delay: DelayResult | None = None
    forward: ForwardResult | None = None

    def all_checks(self) -> list[Check]:
        out = list(self.rates.checks) + list(self.anchors)
        for ch in self.chains.values():
            out += ch.checks
        if self.wellposed:
            out += self.wellposed.checks
        if self.adaptation:
            out += self.adaptation.checks
        if self.delay:
            out += self.delay.checks
        if self.forward:
            out += self.forward.checks
        return out

    def failures(self) -> list[str]:
        """Everything that should hold and does not, first the lemmas in the paper's order."""
        bad = [f"{c.eq} {c.title} [{c.config}]" for c in self.all_checks() if c.failed]
        bad += [f"SMT: {r.claim}: {r.status}" for r in self.smt if r.must_prove and not r.proved]
        bad += [f"numeric cross-check {x.label}: {'; '.join(x.notes) or x.worst}" for x in self.cross if not x.passed]
        bad += [
            f"CasADi anchor {x.variant}: {x.worst:.1e} on {x.n_compared} rows" for x in self.rhs_anchor if not x.passed
        ]
        bad += [f"counterexample not verified: {x.config}" for x in self.counterexamples if not x.verified]
        return bad

    def failing_lemmas(self) -> list[str]:
        """Equation numbers of the failed must-hold checks, in the order checked."""
        seen: list[str] = []
        for c in self.all_checks():
            if c.failed and c.eq not in seen:
                seen.append(c.eq)
        return seen


def run_symbolic(cfg: Config | None = None, rhs_of: N.RhsOf = N.law_rhs_function) -> ProofRun:
    """Error dynamics, anchors and the Lyapunov chain for every configuration (the exact part).

    ``rhs_of``: the builder of the law's rhs CasADi Function the numeric checks evaluate (see :func:`run_proof`).
    """
    cfg = cfg or Config()
    t = {}
    t0 = time.perf_counter()
    s, c = Signals.sympy(), Coords()
    pcfgs = {v: proof_config(cfg, v) for v in VARIANTS}
    loop = raw_loop(pcfgs["paper"], s)
    builds = {(v, q2): law_build(pcfgs[v], s, F2=c.F2 if q2 else None) for v in VARIANTS for q2 in (False, True)}
    t["law builds"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    ed = error_dynamics(pcfgs["paper"], c, loop, builds[("paper", False)], builds[("paper", True)])
    t["error dynamics (4)-(41)"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    anchors: list[Check] = []
    for (v, q2), q in builds.items():
        anchors += anchor_checks(
            pcfgs[v], c, s, q, builds[("paper", False)], f"{v}, {'true F2' if q2 else 'F2_hat'} in Q2_dot"
        )
    t["anchors"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    chains = {conf: lyapunov_chain(pcfgs[conf.variant], c, s, ed, conf) for conf in CONFIGURATIONS}
    t["Lyapunov chain (12)-(44), 8 configurations"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    adaptation = run_adaptation(cfg, pcfgs, c, s, ed, chains, rhs_of)
    t["gains, projection (with z3), zero set of V6"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    delay = run_delay(cfg, pcfgs, c, s, ed)
    t["measurement delay: V6_dot's controller-state coefficients, predictor order, law Lipschitz"] = (
        time.perf_counter() - t0
    )
    run = ProofRun(
        cfg,
        pcfgs["paper"].options.switching,
        ed,
        anchors,
        chains,
        timings=t,
        coords=c,
        adaptation=adaptation,
        delay=delay,
    )
    run.smt += adaptation.smt
    t0 = time.perf_counter()
    run.forward = run_forward(cfg)
    run.smt += run.forward.smt
    t["forward supervisor (options.forward)"] = time.perf_counter() - t0
    return run


def _smt(run: ProofRun) -> None:
    c = run.coords
    s = Signals.sympy()
    pc = proof_config(run.cfg, "paper")
    paper = run.chains[Configuration("paper", True, True)]
    errs = [c.xe, c.ye, c.ue, c.alpha_ve, c.re, c.S1, c.S2]
    run.smt.append(SG.prove_nonpositive(paper.rhs44, "(44) RHS <= 0 for all positive gains and masses", must=True))
    run.smt.append(
        SG.prove_zero_only_at(
            paper.rhs44, errs, "(44) RHS = 0 only where xe = ye = ue = alpha_ve = re = S1 = S2 = 0", must=True
        )
    )
    V6 = lyapunov_functions(pc, c, s)["V6"]
    run.smt.append(SG.exponential_rate_claim(paper.rhs44, V6, "Theorem 1's V6_dot <= -2 gamma V6 (some gamma > 0)"))
    if run.switching != "sign":
        S = sp.Symbol("S", real=True)
        run.smt.append(
            SG.prove_nonpositive(
                -S * L.switch(PROOF, pc.options, S), f"boundary layer: S {run.switching}(S/phi) >= 0", must=True
            )
        )
    # Where the yaw gain ratio is positive for sure: vp |cos psi_e| (1 + delta) >= k2, since |xe| < E.
    for v in VARIANTS:
        pcv = proof_config(run.cfg, v)
        delta = pcv.gains.gamma2 / pcv.vehicle.m22 if v == "corrected" else 0
        cond = sp.Abs(c.vp * c.cos_e) * (1 + delta) - pcv.gains.k2
        run.smt.append(
            SG.prove_implies_positive(
                yaw_gain_closed_form(pcv, c),
                [cond >= 0],
                f"yaw gain ratio > 0 wherever vp |cos psi_e| (1 + delta) >= k2 [{v}]",
                must=True,
            )
        )


def run_proof(
    cfg: Config | None = None, samples: int = 100_000, seed: int = 20150622, rhs_of: N.RhsOf = N.law_rhs_function
) -> ProofRun:
    """Everything: the exact chain, well-posedness, SMT, counterexamples, numeric cross-check.

    ``rhs_of(cfg)`` is the CasADi rhs Function the SymPy law is anchored to (and the reversed equilibrium evaluated
    on): by default law_quantities over CasADi; a caller above symbolic/ passes codegen's own
    (``codegen.functions.rhs_function``), which the proof does not import.
    """
    run = run_symbolic(cfg, rhs_of)
    cfg, c, t = run.cfg, run.coords, run.timings
    t0 = time.perf_counter()
    run.wellposed = well_posedness({v: proof_config(cfg, v) for v in VARIANTS}, c)
    t["well-posedness"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    _smt(run)
    t["SMT (z3)"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    s = Signals.sympy()
    V6 = lyapunov_functions(proof_config(cfg, "paper"), c, s)["V6"]
    li = N.LoopInputs.make()
    loops, preds = {}, {}
    for v in VARIANTS:
        for q2 in (True, False):
            label = f"{v}, {'true F2' if q2 else 'F2_hat'} in Q2_dot"
            loops[label] = N.numeric_loop(cfg, v, q2, V6, c, li)
            held, free = run.chains[Configuration(v, True, q2)], run.chains[Configuration(v, False, q2)]
            preds[label] = {"const": held.V6_dot, "true": free.V6_dot, "rhs44": held.rhs44}
    run.cross = N.cross_check(loops, preds, c, cfg, samples, seed)
    t[f"numeric cross-check ({samples} states x 4 laws)"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    run.rhs_anchor = N.casadi_anchor(cfg, rhs_of)
    t["CasADi anchor (rhs Function == proof law)"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if not run.failures():
        # Counterexamples refute the printed claim where an assumption is dropped; for a law whose
        # must-hold steps already fail they would refute nothing of the paper's, so none are sought.
        _counterexamples(run, loops)
    _gain_zero(run, loops)
    t["counterexamples"] = time.perf_counter() - t0
    return run


def _coords_of(nl: N.NumericLoop) -> dict[str, Any]:
    q = nl.q
    return {
        "xe": q.xe,
        "ye": q.ye,
        "cos_e": q.cos_e,
        "ue": q.ue,
        "alpha_ve": q.alpha_ve,
        "re": q.re,
        "S1": q.S1,
        "S2": q.S2,
        "F1": nl.F[0],
        "F2": nl.F[1],
        "F3": nl.F[2],
    }


def _counterexamples(run: ProofRun, loops: dict[str, N.NumericLoop]) -> None:
    c, cfg = run.coords, run.cfg
    nv = numeric_values(cfg)
    s = Signals.sympy()
    bounds = {
        c.xe: (-5, 5),
        c.ye: (-5, 5),
        c.ue: (-2, 2),
        c.alpha_ve: (-2, 2),
        c.re: (-1, 1),
        c.S1: (-5, 5),
        c.S2: (-5, 5),
        c.cos_e: (0.2, 1),
        s.F2_hat: (-50, 50),
        c.F2: (-50, 50),
    }
    for conf, ch in run.chains.items():
        if not conf.lumped_constant or ch.residuals["(44)"] == 0:
            continue
        label = f"{conf.variant}, {'true F2' if conf.q2_true_f2 else 'F2_hat'} in Q2_dot"
        smt = SG.find_positive(
            ch.V6_dot.xreplace(nv), f"V6_dot > 1 [{conf.short}]", bounds, 1.0, {c.vp: 1}, timeout_ms=10000
        )
        nl = loops[label]
        if smt.status != "counterexample":
            run.counterexamples.append(Counterexample(conf.short, "SMT found no model", {}, {}, {}, False, smt))
            continue
        m = smt.model
        tgt = {k: m.get(k, 0.0) for k in ("xe", "ye", "ue", "alpha_ve", "re", "S1", "S2", "F1", "F2", "F3")}
        tgt["cos_e"] = m["cos_e"]
        X = N.realize(nl, tgt, F_hat=(0.0, m.get("F2_hat", 0.0), 0.0))
        vals = N.evaluate(nl, X, {"V6_dot (AD, F held)": nl.V6_dot_const, **_coords_of(nl)})
        pred = float(
            ch.V6_dot.xreplace(nv).xreplace(
                {sp.Symbol(k, real=True) if k != "vp" else c.vp: v for k, v in {**m, "vp": 1.0}.items()}
            )
        )
        vals["V6_dot (symbolic, at the SMT model)"] = pred
        ok = vals["V6_dot (AD, F held)"] > 0 and abs(vals["V6_dot (AD, F held)"] - pred) <= 1e-9 * (1 + abs(pred))
        run.counterexamples.append(
            Counterexample(
                conf.short,
                "SMT model over the coordinates, realised on the circle at t = 0",
                {k: v.tolist() for k, v in X.items()},
                tgt,
                vals,
                ok,
                smt,
            )
        )
    # Lumped terms moving (constant disturbances, the paper's bias 0.1 m_ii): random search near the origin.
    rng = np.random.default_rng(7)
    n = 4000
    for v in VARIANTS:
        label = f"{v}, F2_hat in Q2_dot"
        nl = loops[label]
        best = _search_moving(nl, rng, n, cfg)
        if best is None:
            run.counterexamples.append(
                Counterexample(f"{v}, F moving, F2_hat in Q2_dot", "random search found none", {}, {}, {}, False)
            )
            continue
        X, vals = best
        run.counterexamples.append(
            Counterexample(
                f"{v}, F moving (constant disturbances 0.1 m_ii), F2_hat in Q2_dot",
                f"best of {n} random states near the error origin on the circle at t = 0",
                {k: np.asarray(x).tolist() for k, x in X.items()},
                {},
                vals,
                vals["V6_dot (AD, F moving)"] > 0,
            )
        )


def _search_moving(nl: N.NumericLoop, rng: np.random.Generator, n: int, cfg: Config):
    U = rng.uniform
    p = cfg.vehicle
    ref = np.tile(N.CIRCLE_T0["ref"], (n, 1))
    psi = U(-0.3, 0.3, n)
    X = {
        "eta": np.column_stack([U(-0.5, 0.5, n), 100 + U(-0.5, 0.5, n), psi]),
        "nu": np.column_stack([1 + U(-0.3, 0.3, n), U(-0.2, 0.2, n), U(-0.05, 0.05, n)]),
        "ctrl": np.column_stack([U(-100, 100, n), U(-20, 20, n), U(-50, 50, n), U(-50, 50, n), U(-20, 20, n)]),
        "ref": ref,
        "ref3": np.tile(N.CIRCLE_T0["ref3"], (n, 1)),
        "ref4": np.tile(N.CIRCLE_T0["ref4"], (n, 1)),
        "tau_w": np.tile([0.1 * p.m11, 0.1 * p.m22, 0.1 * p.m33], (n, 1)),
        "tau_w_dot": np.zeros((n, 3)),
    }
    q = nl.q
    rhs44_terms = nl.V6_dot_true  # evaluated below with its decomposition
    Ft = nl.F - ca.vertcat(nl.s.F1_hat, nl.s.F2_hat, nl.s.F3_hat)
    exprs = {
        "V6_dot (AD, F moving)": rhs44_terms,
        "V6_dot (AD, F held)": nl.V6_dot_const,
        "sum (F_i - F_i_hat) F_i_dot / gamma_i": ca.dot(
            Ft, nl.F_dot / ca.DM([cfg.gains.gamma1, cfg.gains.gamma2, cfg.gains.gamma3])
        ),
        "F1_dot": nl.F_dot[0],
        "F2_dot": nl.F_dot[1],
        "F3_dot": nl.F_dot[2],
        "xe": q.xe,
        "ye": q.ye,
        "re": q.re,
        "S2": q.S2,
    }
    fn = ca.Function("f", nl.inputs, list(exprs.values())).map(n)
    vals = [np.asarray(v).ravel() for v in fn(*[X[k].T for k in nl.names])]
    i = int(np.argmax(vals[0]))
    if not vals[0][i] > 0:
        return None
    out = {k: float(v[i]) for k, v in zip(exprs, vals)}
    out["fraction of sampled states with V6_dot > 0"] = float(np.mean(vals[0] > 0))
    return {k: x[i] for k, x in X.items()}, out


def _gain_zero(run: ProofRun, loops: dict[str, N.NumericLoop]) -> None:
    """A state on the circle (vp = 1) where the yaw input gain vanishes, from the closed form, checked in CasADi."""
    cfg = run.cfg
    k2 = cfg.gains.k2
    for v in VARIANTS:
        nl = loops[f"{v}, F2_hat in Q2_dot"]
        delta = cfg.gains.gamma2 / cfg.vehicle.m22 if v == "corrected" else 0.0
        for psi_e in (0.5, 0.3):
            a = (1 + delta) * 1.0 * np.cos(psi_e) / k2  # xe/E at the zero with ye = 0
            if not a < 1:
                continue
            xe = a / np.sqrt(1 - a * a)
            tgt = {
                "xe": xe,
                "ye": 0.0,
                "cos_e": np.cos(psi_e),
                "ue": 0.0,
                "alpha_ve": 0.0,
                "re": 0.0,
                "S1": 0.0,
                "S2": 0.0,
                "F1": 0.0,
                "F2": 0.0,
                "F3": 0.0,
            }
            cfg_v = cfg.with_options(variant=v)
            cfg_v = dataclasses.replace(cfg_v, options=proof_options(cfg_v.options, v))
            ratio = W.yaw_input_gain_ratio(CASADI, cfg_v, nl.s)
            X = N.realize(nl, tgt, lumped=False, solve=(), nu=(1.0, 0.0, 0.0))
            X_after = {k: x.copy() for k, x in X.items()}
            X_after["eta"][0] += 0.05 * np.cos(X["eta"][2])  # xe + 0.05 m along the body x axis
            X_after["eta"][1] += 0.05 * np.sin(X["eta"][2])
            r0 = N.evaluate(nl, X, {"ratio": ratio})["ratio"]
            r1 = N.evaluate(nl, X_after, {"ratio": ratio})["ratio"]
            run.gain_points.append(
                {
                    "variant": v,
                    "psi_e": psi_e,
                    "xe": xe,
                    "ye": 0.0,
                    "vp": 1.0,
                    "ratio at the point": r0,
                    "ratio at xe + 0.05 m": r1,
                    "state": {k: np.asarray(x).tolist() for k, x in X.items() if k in ("eta", "nu", "ref")},
                }
            )
