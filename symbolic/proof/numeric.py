"""Numeric cross-check of V6_dot on the closed loop, in CasADi, at random states.

The closed loop is rebuilt numerically from the same code: law_quantities over
CasADi (what codegen exports), model (1), the reference moving with its
derivatives. V6 along it is differentiated two ways, both independent of the
SymPy chain: exactly by automatic differentiation (``jtimes``), and by central
finite differences of V6 along the vector field. Both are compared with the
symbolic result, RHS(44) plus the derived residual, under the paper's
assumptions (lumped terms held constant: the F_i in V6 are numbers, the values
of their definitions at the state) and outside them (the F_i in V6 are their
definitions, moving with the state; their rates come from AD as well).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import casadi as ca
import numpy as np
import sympy as sp

from symbolic import guards, model
from symbolic.backend import CASADI
from symbolic.config import VARIANTS, Config
from symbolic.law import law_quantities
from symbolic.sampling import random_inputs
from symbolic.signals import CTRL_DOT, DIAG, INPUTS, Signals

from .coords import Coords
from .setting import law_build, lumped_F1, lumped_F2, lumped_F3, numeric_values, proof_config, proof_options

__all__ = [
    "NumericLoop",
    "numeric_loop",
    "CrossCheck",
    "cross_check",
    "sample_states",
    "LAMBDIFY_MODULES",
    "to_casadi",
    "compile_function",
    "FD_STEP",
    "LoopInputs",
    "CIRCLE_T0",
    "realize",
    "evaluate",
    "RhsOf",
    "law_rhs_function",
    "rhs_name",
    "CasadiAnchor",
    "casadi_anchor",
    "RTOL_ANCHOR",
]

LAMBDIFY_MODULES = [{"Min": ca.fmin, "Max": ca.fmax, "Abs": ca.fabs, "sqrt": ca.sqrt, "tanh": ca.tanh}]

#: Finite-difference step along the vector field [s]. Central differences err
#: by truncation ~h^2 d3V/dt3 / 6 and rounding ~eps V / h. Measured on 10^5
#: states, relative to the size of the summed terms: h = 1e-5 gives 8e-10 with
#: the F_i held but 3e-6 with them moving (F3 holds rd_dot, whose own rates
#: are large near |cos psi_e| = 0.2); h = 1e-6 gives <= 3e-8 for both; h = 1e-7
#: is rounding-bound at 3e-7.
FD_STEP = 1e-6


@dataclass
class NumericLoop:
    """SX expressions of one law build on the raw closed loop (inputs in ``inputs``)."""

    inputs: list[ca.SX]
    names: list[str]
    q: Any
    s: Signals
    F: ca.SX  # lumped terms by their definitions
    F_dot: ca.SX  # their rates along the closed loop
    V6_const: ca.SX  # V6 with F_i numbers (their values at the state)
    V6_dot_const: ca.SX  # its rate by AD, F_i held: the paper's assumption
    V6_dot_true: ca.SX  # rate of V6 with the F_i moving with the state
    V6_dot_fd_const: ca.SX
    V6_dot_fd_true: ca.SX
    magnitude: ca.SX  # sum |dV6/dz_k z_k_dot|: the size of the terms the rate sums
    rho: dict[sp.Symbol, ca.SX]


@dataclass(frozen=True)
class LoopInputs:
    """The numeric closed loop's inputs, shared by every law build so that one Function evaluates all."""

    s: Signals
    vecs: dict[str, ca.SX]
    ref3: ca.SX
    ref4: ca.SX
    tau_w: ca.SX
    tau_w_dot: ca.SX

    @classmethod
    def make(cls) -> "LoopInputs":
        s, vecs = Signals.casadi()
        return cls(
            s, vecs, ca.SX.sym("ref3", 2), ca.SX.sym("ref4", 2), ca.SX.sym("tau_w", 3), ca.SX.sym("tau_w_dot", 3)
        )


def numeric_loop(
    cfg: Config, variant: str, q2_true_f2: bool, V6_sym: Any, c: Coords, li: LoopInputs, h: float | None = None
) -> NumericLoop:
    """Closed loop of the law (guards off) with plant = controller model, disturbances tau_w moving with tau_w_dot."""
    cfg = dataclasses.replace(cfg, options=proof_options(cfg.options, variant))
    s, vecs = li.s, li.vecs
    eta, nu, ctrl, ref = (vecs[k] for k in ("eta", "nu", "ctrl", "ref"))
    ref3, ref4, tw, twd = li.ref3, li.ref4, li.tau_w, li.tau_w_dot
    p = cfg.vehicle
    kin = model.kinematics(CASADI, s.psi, s.u, s.v, s.r)
    dyn = model.dynamics(CASADI, p, s.u, s.v, s.r, s.tau_u, s.tau_r, (tw[0], tw[1], tw[2]))
    q = law_quantities(CASADI, cfg, s, v_dot=dyn[1] if q2_true_f2 else None)
    z = ca.vertcat(eta, nu, ctrl, ref)
    f = ca.vertcat(*kin, *dyn, q.T1, q.T2, q.F1_hat_dot, q.F2_hat_dot, q.F3_hat_dot, ref[2:6], ref3)
    X, Xdot = ca.vertcat(z, ref3, tw), ca.vertcat(f, ref4, twd)

    def D(e: ca.SX) -> ca.SX:
        return ca.jtimes(e, X, Xdot)

    F = ca.vertcat(lumped_F1(CASADI, p, s, tw, q, D), lumped_F2(CASADI, p, s, tw), lumped_F3(CASADI, p, s, tw, q, D))

    # V6 from the chain's own (SymPy) Lyapunov function, at the law's coordinates.
    P = ca.SX.sym("P", 3)
    rho = {
        c.xe: q.xe,
        c.ye: q.ye,
        c.ue: q.ue,
        c.alpha_ve: q.alpha_ve,
        c.re: q.re,
        c.S1: q.S1,
        c.S2: q.S2,
        c.vp: q.vp,
        c.cos_e: q.cos_e,
        c.sin_e: q.sin_e,
    }
    sig = {
        sp.Symbol(n, real=True): getattr(s, n) for n in ("F1_hat", "F2_hat", "F3_hat", "tau_u", "tau_r", "u", "v", "r")
    }
    V6_P = to_casadi(V6_sym, {**rho, **sig, c.F1: P[0], c.F2: P[1], c.F3: P[2]}, cfg)
    V6_of = ca.Function("V6", [z, P], [V6_P])
    V6_const = ca.substitute(V6_P, P, F)
    V6_dot_const = ca.substitute(ca.jtimes(V6_P, z, f), P, F)
    V6_true = V6_of(z, F)
    V6_dot_true = D(V6_true)
    h = FD_STEP if h is None else h
    fd_const = (V6_of(z + h * f, F) - V6_of(z - h * f, F)) / (2 * h)
    F_shift = ca.Function("F", [X], [F])
    fd_true = (V6_of(z + h * f, F_shift(X + h * Xdot)) - V6_of(z - h * f, F_shift(X - h * Xdot))) / (2 * h)
    grad = ca.jacobian(V6_P, z).T
    gam = ca.DM([cfg.gains.gamma1, cfg.gains.gamma2, cfg.gains.gamma3])
    magnitude = ca.substitute(ca.sum1(ca.fabs(grad * f)), P, F) + ca.fabs(ca.dot(F - ctrl[2:5], D(F) / gam))
    inputs = [eta, nu, ctrl, ref, ref3, ref4, tw, twd]
    names = ["eta", "nu", "ctrl", "ref", "ref3", "ref4", "tau_w", "tau_w_dot"]
    return NumericLoop(
        inputs, names, q, s, F, D(F), V6_const, V6_dot_const, V6_dot_true, fd_const, fd_true, magnitude, rho
    )


def to_casadi(expr: Any, values: dict[sp.Symbol, Any], cfg: Config) -> ca.SX:
    """A SymPy expression of the chain as CasADi, symbols -> ``values``, gains/masses -> ``cfg``'s numbers."""
    expr = sp.sympify(expr).xreplace(numeric_values(cfg))
    syms = sorted(expr.free_symbols, key=lambda x: x.name)
    missing = [x for x in syms if x not in values]
    if missing:
        raise KeyError(f"no numeric value for {missing}")
    fn = sp.lambdify(syms, expr, modules=LAMBDIFY_MODULES)
    return ca.SX(fn(*[values[x] for x in syms])) if syms else ca.SX(float(expr))


def compile_function(name: str, ins: list[ca.SX], outs: list[ca.SX], names: Sequence[str]) -> tuple[ca.Function, str]:
    """A Function, compiled to C by CasADi's JIT where a C compiler works (10x faster on 10^5 rows)."""
    try:
        fn = ca.Function(
            name,
            ins,
            outs,
            list(names),
            [f"o{i}" for i in range(len(outs))],
            {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"], "verbose": False}},
        )
        fn(*[np.zeros(i.shape) for i in ins])
        return fn, "jit"
    except Exception:  # noqa: BLE001 - no working compiler: the interpreter is exact too, only slower
        return ca.Function(name, ins, outs, list(names), [f"o{i}" for i in range(len(outs))]), "interpreted"


def sample_states(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Controller inputs of symbolic.sampling (|cos psi_e| >= 0.2) plus reference and disturbance extras."""
    x = random_inputs(n, rng)
    U = rng.uniform
    return {
        "eta": x.eta,
        "nu": x.nu,
        "ctrl": x.ctrl,
        "ref": x.ref,
        "ref3": U(-0.01, 0.01, (n, 2)),
        "ref4": U(-1e-3, 1e-3, (n, 2)),
        "tau_w": U(-50, 50, (n, 3)),
        "tau_w_dot": U(-1, 1, (n, 3)),
    }


@dataclass
class CrossCheck:
    label: str
    n: int
    rtol_ad: float
    rtol_fd: float
    worst: dict[str, float]  # measure -> max relative error
    passed: bool
    printed_gap: float  # max |V6_dot - RHS(44)| / magnitude: how far the printed claim alone is
    seconds: float
    engine: str
    notes: list[str] = field(default_factory=list)


#: AD and the symbolic result are the same real number computed along two
#: operation orders (~4000 double operations): their difference is rounding
#: of the summed terms, a few 1e-15 of ``magnitude`` (measured <= 3e-14 on
#: 10^5 states). 1e-11 leaves 300x margin and is still 9 orders below a
#: single missing term of the residual.
RTOL_AD = 1e-11
#: Central differences with FD_STEP: measured <= 3e-8 of ``magnitude``; 1e-6
#: gives 30x margin and is still 5 orders below the residuals (the printed
#: (44) alone misses V6_dot by ~0.3 of ``magnitude`` where they matter).
RTOL_FD = 1e-6


_MEASURES = (
    "AD vs symbolic, F_dot = 0",
    "AD vs symbolic, F moving",
    "FD vs symbolic, F_dot = 0",
    "FD vs symbolic, F moving",
)


def cross_check(
    loops: dict[str, NumericLoop],
    predictions: dict[str, dict[str, Any]],
    c: Coords,
    cfg: Config,
    n: int,
    seed: int = 20150622,
) -> list[CrossCheck]:
    """Per law build: AD and FD of V6 vs RHS(44) + residual, held and dropped lumped-constant assumption.

    ``predictions[label] = {"const": V6_dot with F_dot = 0, "true": with F_dot free, "rhs44": RHS(44)}``,
    SymPy over the coordinates, from the chain.
    """
    t0 = time.perf_counter()
    ins, outs, keys, unevaluable = None, [], [], {}
    for label, nl in loops.items():
        ins = ins or nl.inputs
        sig = {
            sp.Symbol(k, real=True): getattr(nl.s, k)
            for k in ("F1_hat", "F2_hat", "F3_hat", "tau_u", "tau_r", "u", "v", "r")
        }
        vals = {
            **nl.rho,
            **sig,
            c.F1: nl.F[0],
            c.F2: nl.F[1],
            c.F3: nl.F[2],
            c.F1_dot: nl.F_dot[0],
            c.F2_dot: nl.F_dot[1],
            c.F3_dot: nl.F_dot[2],
        }
        pr = predictions[label]
        try:
            predicted = [to_casadi(pr[k], vals, cfg) for k in ("const", "true", "rhs44")]
        except KeyError as exc:
            # A broken law leaves a chain the coordinates cannot express (e.g. a
            # Q2_dot placeholder that no longer cancels): the build fails its
            # cross-check, and the failing lemmas are named by the chain.
            unevaluable[label] = f"cannot evaluate the chain's prediction: {exc.args[0]}"
            continue
        outs += [nl.V6_dot_const, nl.V6_dot_true, nl.V6_dot_fd_const, nl.V6_dot_fd_true, nl.magnitude, *predicted]
        keys.append(label)
    out = [
        CrossCheck(label, n, RTOL_AD, RTOL_FD, dict.fromkeys(_MEASURES, math.nan), False, math.nan, 0.0, "none", [why])
        for label, why in unevaluable.items()
    ]
    if not keys:
        return out
    fn, engine = compile_function("uuv_dsmc_v6dot", ins, outs, loops[keys[0]].names)
    rng = np.random.default_rng(seed)
    X = sample_states(n, rng)
    res = fn.map(n)(*[X[k].T for k in loops[keys[0]].names])
    res = [np.asarray(r).ravel() for r in res]
    for i, label in enumerate(keys):
        ad_c, ad_t, fd_c, fd_t, mag, pc, pt, p44 = res[8 * i : 8 * i + 8]
        scale = mag + np.abs(pt) + np.abs(pc)
        worst = dict(
            zip(
                _MEASURES,
                (float(np.max(np.abs(a - p) / scale)) for a, p in ((ad_c, pc), (ad_t, pt), (fd_c, pc), (fd_t, pt))),
            )
        )
        finite = all(np.all(np.isfinite(a)) for a in (ad_c, ad_t, pc, pt))
        passed = finite and all(w <= (RTOL_AD if k.startswith("AD") else RTOL_FD) for k, w in worst.items())
        gap = float(np.max(np.abs(ad_c - p44) / scale))
        out.append(CrossCheck(label, n, RTOL_AD, RTOL_FD, worst, passed, gap, 0.0, engine))
    dt = time.perf_counter() - t0
    for cc in out:
        cc.seconds = dt / len(out)
    return out


#: The paper's circle (scenario 1) xd = 100 sin(0.01 t), yd = 100 cos(0.01 t) at t = 0:
#: (xd, yd, xd', yd', xd'', yd''), (xd''', yd'''), (xd'''', yd''''). vp = 1 m/s, psi_d = 0.
CIRCLE_T0 = {"ref": (0.0, 100.0, 1.0, 0.0, 0.0, -0.01), "ref3": (-1e-4, 0.0), "ref4": (0.0, 1e-6)}


def _fn(nl: NumericLoop, expr: Any) -> ca.Function:
    return ca.Function("f", nl.inputs, [expr])


def realize(
    nl: NumericLoop,
    target: dict[str, float],
    F_hat: tuple[float, float, float] = (0.0, 0.0, 0.0),
    tau_w_dot: tuple[float, float, float] = (0.0, 0.0, 0.0),
    lumped: bool = True,
    solve: tuple[str, ...] = ("ue", "alpha_ve", "re", "S1", "S2"),
    nu: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> dict[str, np.ndarray]:
    """A raw state on the circle at t = 0 whose coordinates are ``target``.

    ``target`` holds xe, ye, cos_e, ue, alpha_ve, re, S1, S2 and F1..F3 (the
    lumped terms' values). Each raw signal is solved from one coordinate it
    enters affinely, in an order where the later ones do not feed back: psi
    from cos_e (psi_d = 0), x, y from xe, ye, u from ue, v from alpha_ve, r
    from re, tau_u from S1, tau_r from S2, then the disturbances from F1..F3
    (F is affine in tau_w; skipped with ``lumped=False``: where the yaw gain
    vanishes, tau_w3 has no effect on F3 and cannot be solved for). Only the
    coordinates in ``solve`` are solved for; the other velocities are ``nu``.
    """
    ce = target["cos_e"]
    psi = float(np.arctan2(np.sqrt(max(0.0, 1 - ce * ce)), ce))
    ref = np.array(CIRCLE_T0["ref"])
    xd, yd = ref[0], ref[1]
    c, s_ = np.cos(psi), np.sin(psi)
    xe, ye = target["xe"], target["ye"]
    X = {
        "eta": np.array([xd + c * xe - s_ * ye, yd + s_ * xe + c * ye, psi]),
        "nu": np.array(nu, dtype=float),
        "ctrl": np.array([0.0, 0.0, *F_hat]),
        "ref": ref,
        "ref3": np.array(CIRCLE_T0["ref3"]),
        "ref4": np.array(CIRCLE_T0["ref4"]),
        "tau_w": np.zeros(3),
        "tau_w_dot": np.array(tau_w_dot),
    }

    def ev(expr: Any) -> np.ndarray:
        return np.asarray(_fn(nl, expr)(*[X[k] for k in nl.names])).ravel()

    def solve_affine(expr: Any, vec: str, i: int, goal: float) -> None:
        X[vec][i] = 0.0
        a = float(ev(expr)[0])
        X[vec][i] = 1.0
        b = float(ev(expr)[0])
        X[vec][i] = (goal - a) / (b - a)

    q = nl.q
    where = {
        "ue": (q.ue, "nu", 0),
        "alpha_ve": (q.alpha_ve, "nu", 1),
        "re": (q.re, "nu", 2),
        "S1": (q.S1, "ctrl", 0),
        "S2": (q.S2, "ctrl", 1),
    }
    for name in ("ue", "alpha_ve", "re", "S1", "S2"):
        if name in solve:
            solve_affine(*where[name], target[name])
    if not lumped:
        return X
    F0 = ev(nl.F)
    J = np.asarray(_fn(nl, ca.jacobian(nl.F, nl.inputs[6]))(*[X[k] for k in nl.names]))
    X["tau_w"] = np.linalg.solve(J, np.array([target["F1"], target["F2"], target["F3"]]) - F0)
    return X


def evaluate(nl: NumericLoop, X: dict[str, np.ndarray], exprs: dict[str, Any]) -> dict[str, float]:
    """Values of named SX expressions of ``nl`` at the raw state ``X``."""
    fn = ca.Function("f", nl.inputs, list(exprs.values()))
    vals = fn(*[X[k] for k in nl.names])
    vals = vals if isinstance(vals, (list, tuple)) else [vals]
    return {k: float(np.asarray(v).ravel()[0]) for k, v in zip(exprs, vals)}


#: A builder of the law's rhs as a CasADi Function of (eta, nu, ctrl, ref) -> (ctrl_dot, diag), for a configuration:
#: :func:`law_rhs_function` here, ``codegen.functions.rhs_function`` (the Function the C is emitted from) in its test.
RhsOf = Callable[[Config], ca.Function]


def law_rhs_function(cfg: Config) -> ca.Function:
    """(ctrl_dot, diag) of law_quantities over CasADi as one Function: the expressions codegen compiles, before its
    common-subexpression elimination and reciprocal rewrites (codegen's own Function is checked in tests/codegen)."""
    s, vecs = Signals.casadi()
    q = law_quantities(CASADI, cfg, s).as_dict()
    outs = [ca.vertcat(*[q[n] for n in CTRL_DOT]), ca.vertcat(*[q[n] for n in DIAG])]
    return ca.Function("law_rhs", [vecs[n] for n in INPUTS], outs, list(INPUTS), ["ctrl_dot", "diag"])


def rhs_name(rhs_of: RhsOf) -> str:
    """The dotted name of a builder, as the report shows it (``codegen.functions.rhs_function``)."""
    return f"{rhs_of.__module__}.{rhs_of.__qualname__}"


@dataclass
class CasadiAnchor:
    """The proof's SymPy law (symbolic gains at the configured values) against a CasADi rhs Function of the law."""

    variant: str
    n: int
    n_compared: int  # rows where no guard of the law is active
    worst: float
    rtol: float
    passed: bool
    function: str = "symbolic.proof.numeric.law_rhs_function"  # the builder compared (rhs_name)


#: Same formulas, two evaluation orders (SymPy lambdified vs CasADi, after CSE in codegen's Function):
#: measured <= 1.3e-15 relative to the outputs' RMS on 2x10^4 states; 1e-11
#: leaves 4 orders of margin and still catches any differing term (>= 1e-3).
RTOL_ANCHOR = 1e-11


def casadi_anchor(cfg: Config, rhs_of: RhsOf = law_rhs_function, n: int = 20000, seed: int = 1) -> list[CasadiAnchor]:
    """``rhs_of(cfg)``'s ctrl_dot (guards as configured) == the proof's law where no guard acts, for both variants."""
    out = []
    rng = np.random.default_rng(seed)
    x = random_inputs(n, rng)
    for variant in VARIANTS:
        cfg_v = cfg.with_options(variant=variant)
        rhs = rhs_of(cfg_v)
        emitted = np.asarray(rhs.map(n)(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T)[0]).T
        s, vecs = Signals.casadi()
        flags = law_quantities(CASADI, cfg_v, s).flags
        fl = ca.Function("fl", [vecs[k] for k in INPUTS], [ca.vertcat(*flags)])
        active = np.asarray(fl.map(n)(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T)).T
        # singular_guard and saturated change the law; yaw_gain_low and reverse only report.
        idx = [i for i, name in enumerate(_flag_names()) if name in ("singular_guard", "saturated")]
        keep = ~np.any(active[:, idx] > 0.5, axis=1)
        pc = proof_config(cfg, variant)
        ss = Signals.sympy()
        q = law_build(pc, ss)
        nv = numeric_values(cfg)
        args = [getattr(ss, f.name) for f in dataclasses.fields(ss)]
        fn = sp.lambdify(args, [getattr(q, k).xreplace(nv) for k in CTRL_DOT], modules=[{"sgn": np.sign}, "numpy"])
        cols = {
            "x": x.eta[:, 0],
            "y": x.eta[:, 1],
            "psi": x.eta[:, 2],
            "u": x.nu[:, 0],
            "v": x.nu[:, 1],
            "r": x.nu[:, 2],
            "tau_u": x.ctrl[:, 0],
            "tau_r": x.ctrl[:, 1],
            "F1_hat": x.ctrl[:, 2],
            "F2_hat": x.ctrl[:, 3],
            "F3_hat": x.ctrl[:, 4],
            "xd": x.ref[:, 0],
            "yd": x.ref[:, 1],
            "xd_dot": x.ref[:, 2],
            "yd_dot": x.ref[:, 3],
            "xd_ddot": x.ref[:, 4],
            "yd_ddot": x.ref[:, 5],
        }
        proof = np.column_stack([np.broadcast_to(v, (n,)) for v in fn(*[cols[a.name] for a in args])])
        a, b = emitted[keep], proof[keep]
        scale = np.sqrt(np.mean(b**2, axis=0))
        worst = float(np.max(np.abs(a - b) / (np.abs(b) + scale))) if len(a) else float("nan")
        out.append(
            CasadiAnchor(
                variant, n, int(keep.sum()), worst, RTOL_ANCHOR, bool(len(a)) and worst <= RTOL_ANCHOR, rhs_name(rhs_of)
            )
        )
    return out


def _flag_names() -> tuple[str, ...]:
    return tuple(guards.STATUS_FLAGS)
