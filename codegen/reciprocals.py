"""A pass over the CasADi SX graph: divisions become multiplications by reciprocals, one per divisor.

A division costs 14 cycles on the Cortex-M4F's FPU (VDIV, TRM Table 7-1) and
about 13-20 on a host core, a multiplication 1 and 3-4. The law divides by
vehicle constants (m11, m22, m33) and, through the exact time derivatives,
several times by the same quantity (vp, E, 2 vp, 2 E, from d/dt sqrt). The
pass rewrites the graph the C is emitted from, so the generated C and the
CasADi Function still agree bit for bit: both evaluate the rewritten graph.
The law in :mod:`symbolic.law` stays as written (the proof reads it through
SymPy, unchanged).

Rules, for x / w:

* w a constant c (finite, nonzero, 1/c finite and normal): x * (1/c). Exact when
  c is a power of two, otherwise within one rounding of x / c (the 1/c rounded
  to the working precision, then the product).
* any other w = d, or w = c d with c such a constant: x * r, or x * ((1/c) r), with
  one reciprocal r = 1/d per divisor d, shared by all its divisions. Two roundings
  instead of one, or three for c d (exactly two when c is a power of two).

Every division is rewritten, also a divisor's only one (one multiplication more
than the division it replaces): the rule then depends on the division alone,
not on the other outputs of the Function, so the step and the step with its
status flags (whose flags divide by the same quantities) still agree bit for
bit, as the C loop (``uuv_dsmc_step``) and the FMU and C API
(``uuv_dsmc_step_status``) must.

For x / d and x * (1/d) the special values agree: d = +-0 gives +-inf (NaN
for x = 0), d = +-inf gives +-0 (NaN for x = +-inf), a NaN gives NaN. They
differ only where 1/d overflows or underflows (|d| < 2^-126 or > 2^126 in
float32): the divisors here are vp (>= vp_min with guards), E >= 1 and rd's
floored divisor, far from both.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from typing import Iterator

import casadi as ca

__all__ = ["reciprocal_divisions", "division_count"]


@contextmanager
def _as_written() -> Iterator[None]:
    """CasADi's on-the-fly simplification off: it would turn x * (1/d) back into x / d."""
    was = ca.GlobalOptions.getSimplificationOnTheFly()
    ca.GlobalOptions.setSimplificationOnTheFly(False)
    try:
        yield
    finally:
        ca.GlobalOptions.setSimplificationOnTheFly(was)


def _usable_reciprocal(c: float) -> float | None:
    """1/c if it is finite and normal in float32 (so no precision emits it as 0 or inf), else None."""
    if c == 0 or not math.isfinite(c):
        return None
    r = 1.0 / c
    return r if 2.0**-126 <= abs(r) <= 2.0**126 else None


def division_count(f: ca.Function) -> int:
    """Number of OP_DIV instructions in an SX Function."""
    return sum(f.instruction_id(k) == ca.OP_DIV for k in range(f.n_instructions()))


def reciprocal_divisions(inputs: list[ca.SX], outputs: list[ca.SX]) -> list[ca.SX]:
    """``outputs`` (SX over the symbols ``inputs``) with the divisions rewritten
    by the rules of the module docstring."""
    f = ca.Function("reciprocal_pass", inputs, outputs, {"live_variables": False, "cse": False})
    n = f.n_instructions()
    ops = [f.instruction_id(k) for k in range(n)]
    args = [f.instruction_input(k) for k in range(n)]
    res = [f.instruction_output(k) for k in range(n)]

    const: dict[int, float] = {}  # work index -> constant value
    scaled: dict[int, tuple[float, int]] = {}  # work index of c*d -> (c, work index of d)
    for k in range(n):
        if ops[k] == ca.OP_CONST:
            const[res[k][0]] = f.instruction_constant(k)
        elif ops[k] == ca.OP_TWICE:  # 2 d, as d/dt sqrt(u) = u_dot / (2 sqrt(u)) comes out
            scaled[res[k][0]] = (2.0, args[k][0])
        elif ops[k] == ca.OP_MUL:
            a, b = args[k]
            if a in const and b not in const:
                scaled[res[k][0]] = (const[a], b)
            elif b in const and a not in const:
                scaled[res[k][0]] = (const[b], a)

    def base(w: int) -> tuple[float, int]:
        c, d = scaled.get(w, (1.0, w))
        return (c, d) if _usable_reciprocal(c) is not None else (1.0, w)

    w: dict[int, ca.SX] = {}
    recip: dict[tuple[float, int], ca.SX] = {}

    def reciprocal(c: float, d: int) -> ca.SX:
        key = (c, d)
        if key not in recip:
            r = recip[(1.0, d)] if (1.0, d) in recip else ca.SX.unary(ca.OP_INV, w[d])
            recip[(1.0, d)] = r
            with _as_written():
                recip[key] = r if c == 1.0 else ca.SX(_usable_reciprocal(c)) * r
        return recip[key]

    out = [ca.SX.zeros(f.sparsity_out(i)) for i in range(f.n_out())]
    for k in range(n):
        op, a, o = ops[k], args[k], res[k]
        if op == ca.OP_INPUT:
            w[o[0]] = inputs[a[0]].nz[a[1]]
        elif op == ca.OP_OUTPUT:
            out[o[0]].nz[o[1]] = w[a[0]]
        elif op == ca.OP_CONST:
            w[o[0]] = ca.SX(const[o[0]])
        elif op == ca.OP_DIV and a[1] in const and _usable_reciprocal(const[a[1]]) is not None:
            w[o[0]] = w[a[0]] * ca.SX(_usable_reciprocal(const[a[1]]))
        elif op == ca.OP_DIV:
            r = reciprocal(*base(a[1]))
            with _as_written():
                w[o[0]] = w[a[0]] * r
        elif len(a) == 1:
            w[o[0]] = ca.SX.unary(op, w[a[0]])
        else:
            w[o[0]] = ca.SX.binary(op, w[a[0]], w[a[1]])
    return out
