"""Sign of (44) by SMT (z3), and counterexamples where an assumption is dropped.

The chain's SymPy expressions are translated to z3, never retyped: each square
root becomes an auxiliary variable R >= 0 with R^2 = its argument (so E >= 1
comes out of E^2 = 1 + xe^2 + ye^2), each |S| an auxiliary equal to
If(S >= 0, S, -S), sat's Min/Max an If. Gains and masses are positive
symbols, so the proof is for all positive gains.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

import sympy as sp
import z3

from .checks import timed

__all__ = [
    "Z3Translation",
    "SmtResult",
    "prove_nonpositive",
    "prove_zero_only_at",
    "find_positive",
    "model_value",
    "exponential_rate_claim",
    "prove_implies_positive",
    "prove_nonpositive_given",
]


class Z3Translation:
    """SymPy -> z3 over the reals, collecting the side conditions of the auxiliary variables."""

    def __init__(self) -> None:
        self.vars: dict[str, z3.ArithRef] = {}
        self.side: list[Any] = []
        self.axioms: list[str] = []  # properties assumed, not proved by z3 (stated in the report)
        self._aux: dict[Any, z3.ArithRef] = {}

    def var(self, sym: sp.Symbol) -> z3.ArithRef:
        if sym.name not in self.vars:
            v = z3.Real(sym.name)
            self.vars[sym.name] = v
            if sym.is_positive:
                self.side.append(v > 0)
            elif sym.is_nonpositive:
                self.side.append(v <= 0)
        return self.vars[sym.name]

    def _aux_var(self, key: Any, name: str) -> tuple[z3.ArithRef, bool]:
        if key in self._aux:
            return self._aux[key], False
        v = z3.Real(f"{name}_{len(self._aux)}")
        self._aux[key] = v
        return v, True

    def __call__(self, e: Any) -> Any:
        e = sp.sympify(e)
        if e.is_Symbol:
            return self.var(e)
        if e.is_Integer:
            return z3.RealVal(int(e))
        if e.is_Rational:
            return z3.Q(int(e.p), int(e.q))
        if e.is_Float:
            return z3.RealVal(str(sp.Rational(e)))
        if e.is_Add:
            return z3.Sum([self(a) for a in e.args])
        if e.is_Mul:
            return z3.Product([self(a) for a in e.args])
        if e.is_Pow:
            b, x = e.args
            if x.is_Integer:
                n = int(x)
                pw = self(b) if abs(n) == 1 else z3.Product([self(b)] * abs(n))
                return pw if n > 0 else 1 / pw
            if x.is_Rational and x.q == 2:
                R, new = self._aux_var(("sqrt", b), "sqrt")
                if new:
                    self.side += [R >= 0, R * R == self(b)]
                return _pow(R, int(x.p))
        if isinstance(e, sp.Abs):
            A, new = self._aux_var(("abs", e.args[0]), "abs")
            if new:
                a = self(e.args[0])
                self.side.append(A == z3.If(a >= 0, a, -a))
            return A
        if isinstance(e, sp.tanh):
            # Not expressible in z3: an auxiliary with the properties (44) needs of a boundary layer.
            T, new = self._aux_var(("tanh", e.args[0]), "tanh")
            if new:
                a = self(e.args[0])
                self.side += [T > -1, T < 1, T * a >= 0, (T == 0) == (a == 0)]
                ax = "tanh(x): -1 < tanh x < 1, x tanh x >= 0, tanh x = 0 iff x = 0 (odd, increasing, bounded)"
                if ax not in self.axioms:
                    self.axioms.append(ax)
            return T
        if isinstance(e, (sp.Min, sp.Max)):
            args = [self(a) for a in e.args]
            acc = args[0]
            for a in args[1:]:
                acc = z3.If(acc <= a, acc, a) if isinstance(e, sp.Min) else z3.If(acc >= a, acc, a)
            return acc
        if isinstance(e, sp.Piecewise):
            # The guards' if_else (projection): nested If over the branches, the last one's condition True.
            acc = self(e.args[-1].expr)
            for branch in reversed(e.args[:-1]):
                acc = z3.If(self.boolean(branch.cond), self(branch.expr), acc)
            return acc
        raise NotImplementedError(f"no z3 translation for {type(e).__name__}: {e}")

    def boolean(self, c: Any) -> Any:
        """A SymPy condition (relations joined by And/Or/Not) as a z3 Boolean."""
        if c is sp.true:
            return z3.BoolVal(True)
        if c is sp.false:
            return z3.BoolVal(False)
        if isinstance(c, sp.And):
            return z3.And([self.boolean(a) for a in c.args])
        if isinstance(c, sp.Or):
            return z3.Or([self.boolean(a) for a in c.args])
        if isinstance(c, sp.Not):
            return z3.Not(self.boolean(c.args[0]))
        return _relation(self, c)


def _pow(R: z3.ArithRef, n: int) -> Any:
    pw = R if abs(n) == 1 else z3.Product([R] * abs(n))
    return pw if n > 0 else 1 / pw


@dataclass
class SmtResult:
    claim: str
    status: str  # "proved" | "counterexample" | "unknown"
    model: dict[str, float] = field(default_factory=dict)
    seconds: float = 0.0
    reason: str = ""
    must_prove: bool = False  # a claim of the paper that should hold: failure -> non-zero exit
    axioms: list[str] = field(default_factory=list)

    @property
    def proved(self) -> bool:
        return self.status == "proved"


def model_value(m: z3.ModelRef, v: z3.ArithRef) -> float:
    """A model's value as a float (algebraic numbers approximated to 20 digits)."""
    val = m.eval(v, model_completion=True)
    if z3.is_algebraic_value(val):
        val = val.approx(20)
    if z3.is_rational_value(val):
        return float(sp.Rational(val.numerator_as_long(), val.denominator_as_long()))
    return float(str(val).rstrip("?"))


def _solve(constraints: list[Any], tr: Z3Translation, timeout_ms: int) -> tuple[str, dict[str, float], str]:
    solver = z3.Solver()
    solver.set("timeout", timeout_ms)
    solver.add(*tr.side, *constraints)
    res = solver.check()
    if res == z3.unsat:
        return "unsat", {}, ""
    if res == z3.sat:
        m = solver.model()
        return "sat", {k: model_value(m, v) for k, v in sorted(tr.vars.items())}, ""
    return "unknown", {}, solver.reason_unknown()


_STATUS = {"unsat": "proved", "sat": "counterexample", "unknown": "unknown"}


def _run_smt(
    claim: str,
    constraints: Callable[[Z3Translation], list[Any]],
    timeout_ms: int,
    must: bool = False,
    axioms: bool = True,
) -> SmtResult:
    """Translate and solve ``constraints(tr)`` (unsat: the claim is proved), timed; ``axioms``: record tr's axioms."""

    def solve() -> tuple[Z3Translation, tuple[str, dict[str, float], str]]:
        tr = Z3Translation()
        return tr, _solve(constraints(tr), tr, timeout_ms)

    (tr, (st, model, why)), seconds = timed(solve)
    return SmtResult(claim, _STATUS[st], model, seconds, why, must, list(tr.axioms) if axioms else [])


def prove_nonpositive(expr: Any, claim: str, timeout_ms: int = 20000, must: bool = False) -> SmtResult:
    """expr <= 0 for every real assignment (positive symbols > 0): unsat of expr > 0."""
    return _run_smt(claim, lambda tr: [tr(expr) > 0], timeout_ms, must)


def prove_implies_positive(
    expr: Any, hypotheses: Iterable[Any], claim: str, timeout_ms: int = 20000, must: bool = False
) -> SmtResult:
    """hypotheses (SymPy relations) imply expr > 0: unsat of hypotheses and expr <= 0."""

    def constraints(tr: Z3Translation) -> list[Any]:
        z = tr(expr)
        return [z <= 0, *[_relation(tr, h) for h in hypotheses]]

    return _run_smt(claim, constraints, timeout_ms, must)


def prove_nonpositive_given(
    expr: Any, hypotheses: Iterable[Any], claim: str, timeout_ms: int = 20000, must: bool = False
) -> SmtResult:
    """hypotheses (SymPy relations) imply expr <= 0: unsat of hypotheses and expr > 0."""
    return _run_smt(claim, lambda tr: [tr(expr) > 0, *[tr.boolean(h) for h in hypotheses]], timeout_ms, must)


def _relation(tr: Z3Translation, h: Any) -> Any:
    ops = {
        sp.GreaterThan: lambda a, b: a >= b,
        sp.StrictGreaterThan: lambda a, b: a > b,
        sp.LessThan: lambda a, b: a <= b,
        sp.StrictLessThan: lambda a, b: a < b,
        sp.Eq: lambda a, b: a == b,
        sp.Ne: lambda a, b: a != b,
    }
    return ops[type(h)](tr(h.lhs), tr(h.rhs))


def prove_zero_only_at(
    expr: Any, coords: Iterable[sp.Symbol], claim: str, timeout_ms: int = 20000, must: bool = False
) -> SmtResult:
    """expr = 0 implies every coordinate = 0: unsat of expr = 0 and some coordinate != 0."""

    def constraints(tr: Z3Translation) -> list[Any]:
        z = tr(expr)
        return [z == 0, z3.Or([tr(x) != 0 for x in coords])]

    return _run_smt(claim, constraints, timeout_ms, must)


def find_positive(
    expr: Any,
    claim: str,
    bounds: dict[sp.Symbol, tuple[float, float]],
    margin: float,
    fixed: dict[sp.Symbol, Any] | None = None,
    timeout_ms: int = 20000,
) -> SmtResult:
    """A model of expr > margin within ``bounds`` (symbols in ``fixed`` set to values): a counterexample to <= 0."""

    def constraints(tr: Z3Translation) -> list[Any]:
        z = tr(sp.sympify(expr).xreplace(fixed or {}))
        cons = [z > z3.RealVal(str(sp.Rational(margin)))]
        for sym, (lo, hi) in bounds.items():
            v = tr(sym)
            cons += [v >= z3.RealVal(str(sp.Rational(lo))), v <= z3.RealVal(str(sp.Rational(hi)))]
        return cons

    return _run_smt(claim, constraints, timeout_ms, axioms=False)


def exponential_rate_claim(rhs44: Any, V6: Any, claim: str, timeout_ms: int = 20000) -> SmtResult:
    """Theorem 1's proof uses V6_dot <= -2 gamma V6 with gamma > 0. A state with RHS(44) >= 0 < V6
    violates it for every gamma at once: search one."""
    return _run_smt(claim, lambda tr: [tr(rhs44) >= 0, tr(V6) > 0], timeout_ms, axioms=False)
