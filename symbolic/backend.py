"""Math namespaces the law is written over: the same code builds SymPy, CasADi or NumPy values.

A backend offers the elementary functions the law uses and, for the two
symbolic backends, ``time_derivative``: the exact total derivative of an
expression along given signal rates. That is the only way a derivative enters
the law; nothing is differentiated by hand or by finite differences.
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol, Sequence

import casadi as ca
import numpy as np
import sympy as sp

__all__ = ["Backend", "SYMPY", "CASADI", "NUMPY", "UnavailableRate"]


class UnavailableRate(ValueError):
    """An expression depends on a signal whose rate the controller cannot know."""


class Backend(Protocol):
    name: str

    def sin(self, x: Any) -> Any: ...
    def cos(self, x: Any) -> Any: ...
    def tanh(self, x: Any) -> Any: ...
    def atan2(self, y: Any, x: Any) -> Any: ...
    def sqrt(self, x: Any) -> Any: ...
    def abs(self, x: Any) -> Any: ...
    def sign(self, x: Any) -> Any: ...
    def copysign(self, a: Any, b: Any) -> Any: ...
    def fmin(self, a: Any, b: Any) -> Any: ...
    def fmax(self, a: Any, b: Any) -> Any: ...
    def if_else(self, cond: Any, a: Any, b: Any) -> Any: ...
    def logic_and(self, a: Any, b: Any) -> Any: ...
    def logic_or(self, a: Any, b: Any) -> Any: ...

    def partial(self, expr: Any, sig: Any) -> Any:
        """d(expr)/d(sig), a partial derivative (symbolic backends only)."""
        ...

    def time_derivative(self, expr: Any, rates: Mapping[Any, Any]) -> Any:
        """d(expr)/dt = sum_s d(expr)/ds * rate(s) over the signals s in ``rates``.

        A rate of ``None`` marks a signal whose derivative is not available to
        the controller (an acceleration, an input rate, a third reference
        derivative); depending on one raises :class:`UnavailableRate`.
        Signals absent from ``rates`` are constants.
        """
        ...

    def substitute(self, exprs: Sequence[Any], values: Mapping[Any, Any]) -> list[Any]:
        """``exprs`` with each signal symbol in ``values`` replaced by its value (symbolic backends only).

        How a quantity built (and differentiated) on signal symbols is evaluated
        at other signals, e.g. the law at a predicted state (symbolic.predictor).
        """
        ...


class _Sympy:
    name = "sympy"
    sin, cos, tanh = staticmethod(sp.sin), staticmethod(sp.cos), staticmethod(sp.tanh)
    atan2, sqrt = staticmethod(sp.atan2), staticmethod(sp.sqrt)
    abs, sign = staticmethod(sp.Abs), staticmethod(sp.sign)
    fmin, fmax = staticmethod(sp.Min), staticmethod(sp.Max)
    logic_and, logic_or = staticmethod(sp.And), staticmethod(sp.Or)

    @staticmethod
    def copysign(a: Any, b: Any) -> Any:
        return sp.Piecewise((sp.Abs(a), b >= 0), (-sp.Abs(a), True))

    @staticmethod
    def if_else(cond: Any, a: Any, b: Any) -> Any:
        return sp.Piecewise((a, cond), (b, True))

    @staticmethod
    def partial(expr: Any, sig: Any) -> Any:
        return sp.diff(expr, sig)

    def time_derivative(self, expr: Any, rates: Mapping[Any, Any]) -> Any:
        expr = sp.sympify(expr)
        total = sp.Integer(0)
        for sig, rate in rates.items():
            if not expr.has(sig):
                continue
            if rate is None:
                raise UnavailableRate(f"expression depends on {sig}, whose rate is not available")
            total += sp.diff(expr, sig) * rate
        return total

    @staticmethod
    def substitute(exprs: Sequence[Any], values: Mapping[Any, Any]) -> list[Any]:
        return [sp.sympify(e).xreplace(dict(values)) for e in exprs]


class _Casadi:
    name = "casadi"
    sin, cos, tanh = staticmethod(ca.sin), staticmethod(ca.cos), staticmethod(ca.tanh)
    atan2, sqrt = staticmethod(ca.atan2), staticmethod(ca.sqrt)
    abs, sign = staticmethod(ca.fabs), staticmethod(ca.sign)
    fmin, fmax, copysign = staticmethod(ca.fmin), staticmethod(ca.fmax), staticmethod(ca.copysign)
    logic_and, logic_or = staticmethod(ca.logic_and), staticmethod(ca.logic_or)
    if_else = staticmethod(ca.if_else)

    @staticmethod
    def partial(expr: Any, sig: Any) -> Any:
        return ca.jacobian(expr, sig)

    def time_derivative(self, expr: Any, rates: Mapping[Any, Any]) -> Any:
        used_sigs, used_rates = [], []
        for sig, rate in rates.items():
            if not ca.depends_on(expr, sig):
                continue
            if rate is None:
                raise UnavailableRate(f"expression depends on {sig}, whose rate is not available")
            used_sigs.append(sig)
            used_rates.append(rate)
        if not used_sigs:
            return ca.SX(0)
        return ca.jtimes(expr, ca.vertcat(*used_sigs), ca.vertcat(*used_rates))

    @staticmethod
    def substitute(exprs: Sequence[Any], values: Mapping[Any, Any]) -> list[Any]:
        if not values:
            return list(exprs)
        syms, vals = ca.vertcat(*values.keys()), ca.vertcat(*values.values())
        return ca.substitute([ca.SX(e) for e in exprs], [syms], [vals])


class _Numpy:
    name = "numpy"
    sin, cos, tanh = staticmethod(np.sin), staticmethod(np.cos), staticmethod(np.tanh)
    atan2, sqrt = staticmethod(np.arctan2), staticmethod(np.sqrt)
    abs, sign = staticmethod(np.abs), staticmethod(np.sign)
    fmin, fmax, copysign = staticmethod(np.fmin), staticmethod(np.fmax), staticmethod(np.copysign)
    logic_and, logic_or = staticmethod(np.logical_and), staticmethod(np.logical_or)
    if_else = staticmethod(np.where)

    def partial(self, expr: Any, sig: Any) -> Any:
        raise TypeError("the numpy backend evaluates numbers; derivatives need the sympy or casadi backend")

    def time_derivative(self, expr: Any, rates: Mapping[Any, Any]) -> Any:
        raise TypeError("the numpy backend evaluates numbers; derivatives need the sympy or casadi backend")

    def substitute(self, exprs: Sequence[Any], values: Mapping[Any, Any]) -> list[Any]:
        raise TypeError("the numpy backend evaluates numbers; substitution needs the sympy or casadi backend")


SYMPY: Backend = _Sympy()
CASADI: Backend = _Casadi()
NUMPY: Backend = _Numpy()
