"""One checked statement, and the exact zero tests the proof reduces every identity to."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import sympy as sp

from .setting import sgn

__all__ = ["Check", "timed", "reduce_raw", "reduce_rho", "apply_sign_rule"]


@dataclass
class Check:
    """A statement the tool checked: its equation number, what it says, whether it holds.

    ``residual`` is (computed - claimed), reduced; 0 where the statement holds.
    ``must_hold`` marks statements whose failure makes ``symbolic.prove`` exit non-zero.
    """

    eq: str
    title: str
    statement: str
    holds: bool
    residual: Any = 0
    must_hold: bool = True
    seconds: float = 0.0
    config: str = ""
    method: str = ""
    notes: list[str] = field(default_factory=list)

    @property
    def failed(self) -> bool:
        return self.must_hold and not self.holds


def timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _trig_reduce(expr: Any) -> Any:
    """cos(a)^n -> cos(a)^(n mod 2) (1 - sin(a)^2)^(n div 2), so sin^2 + cos^2 = 1 is applied."""

    def is_cos_pow(e: Any) -> bool:
        return e.is_Pow and isinstance(e.base, sp.cos) and e.exp.is_Integer and e.exp >= 2

    def rewrite(e: Any) -> Any:
        n = int(e.exp)
        return e.base ** (n % 2) * (1 - sp.sin(e.base.args[0]) ** 2) ** (n // 2)

    return sp.expand(expr.replace(is_cos_pow, rewrite))


def reduce_raw(expr: Any) -> Any:
    """Exact normal form of a difference of raw-signal expressions; 0 iff it vanishes identically.

    Rational in the signals, sin/cos of psi and square roots (as atoms): put over
    a common denominator, expand the numerator and reduce it with sin^2 + cos^2 = 1.
    """
    # Common denominator first, on the compact form: expanding the raw sum first is far slower.
    num = sp.numer(sp.together(expr))
    red = _trig_reduce(sp.expand(num))
    return red if red == 0 else sp.factor_terms(red)


def apply_sign_rule(expr: Any) -> Any:
    """Rewrite S sgn(S) as |S| in every term of the expanded ``expr`` (the only property of sgn used)."""
    out = []
    for term in sp.Add.make_args(sp.expand(expr)):
        factors = list(sp.Mul.make_args(term))
        changed = True
        while changed:
            changed = False
            for i, f in enumerate(factors):
                if isinstance(f, sgn):
                    S = f.args[0]
                    for j, h in enumerate(factors):
                        base, exp = h.as_base_exp()
                        if j != i and base == S and exp.is_Integer and exp >= 1:
                            factors[j] = S ** (exp - 1)
                            factors[i] = sp.Abs(S)
                            changed = True
                            break
                if changed:
                    break
        out.append(sp.Mul(*factors))
    return sp.Add(*out)


def reduce_rho(expr: Any) -> Any:
    """Normal form at the level of error coordinates: S sgn(S) = |S|, then a common denominator."""
    e = apply_sign_rule(expr)
    if e == 0:
        return e
    e = sp.cancel(sp.together(e))
    return e if e == 0 else sp.factor(e)
