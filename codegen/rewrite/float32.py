"""Passes that make CasADi's ``casadi_real = float`` output single precision throughout, and fuse its sin/cos.

With ``casadi_real = float`` CasADi only renames the type, still calling sin,
cos, sqrt, ... and writing double constants, so on a single-precision FPU
every operation would go through software double arithmetic: math calls
become their float forms (sinf, ...) and every floating constant gets the
``f`` suffix. Then each function's ``cosf(a)`` and ``sinf(a)`` of one
argument become one call of a static inline ``NAME_sincos(a, &s, &c)``
(:mod:`codegen.sincos`: its C text and its NumPy model; one Cody-Waite
reduction, two minimax polynomials; fewer Cortex-M4F cycles than newlib's
pair: step 9 of docs/benchmarks-symforce-cycles.md).
"""

from __future__ import annotations

import re

from ..sincos import sincos_c
from .base import Mismatch, excerpt, named_pass

__all__ = ["MATH_CALL", "FLOAT_LITERAL", "float32_math", "fuse_sincos", "fused_sincos"]

#: A call of a <math.h> function CasADi emits, by its double name.
MATH_CALL = re.compile(
    r"\b(sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|log|sqrt|pow|fabs|fmin|fmax|floor|ceil|fmod|erf"
    r"|copysign)\("
)
#: A C floating literal: digits with a point and/or an exponent, not part of a name.
FLOAT_LITERAL = re.compile(r"(?<![\w.])((?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(?![\w.])")

_MATH_H = "#include <math.h>\n"


@named_pass
def float32_math(c_text: str) -> str:
    """After CasADi's ``#include <math.h>``: every math call in its float form (``sin(`` -> ``sinf(``) and
    every floating constant with the ``f`` suffix, so no double operation remains."""
    head, sep, body = c_text.partition(_MATH_H)
    if not sep:
        raise Mismatch(f"expected {_MATH_H.strip()!r}", excerpt(c_text, "#include"))
    body = MATH_CALL.sub(lambda mo: mo.group(1) + "f(", body)
    return head + sep + FLOAT_LITERAL.sub(lambda mo: mo.group(1) + "f", body)


#: One of CasADi's evaluation functions, ``static int casadi_fN(...) {`` to its closing ``}`` at column 0.
_FUNCTION = re.compile(r"^static int casadi_f\d+\(.*?^\}\n", re.M | re.S)
#: ``  aX=sinf(aY);`` or ``  aX=cosf(aY);``: CasADi's statement for a libm call of one slot.
_LIBM_CALL = re.compile(r"^  (a\d+)=(sinf|cosf)\((a\d+)\);$", re.M)
#: A function's head up to its last ``  casadi_real aN, ...;`` declaration line.
_DECLS = re.compile(r"\A(.*\n  casadi_real a\d+[^\n]*;\n(?:  casadi_real [^\n]*;\n)*)", re.S)


def _fuse_in_function(body: str, name: str) -> str:
    """One CasADi function's body with its first sinf/cosf pair of one unchanged argument as one helper call."""
    calls = list(_LIBM_CALL.finditer(body))
    for i, first in enumerate(calls):
        for second in calls[i + 1 :]:
            if first.group(2) == second.group(2) or first.group(3) != second.group(3):
                continue
            arg = first.group(3)
            between = body[first.end() : second.start()]
            if re.search(rf"^  {arg}=", between, re.M) or first.group(1) == arg:
                continue  # the argument changes between the two calls: not one value
            # sinf's result is read from sc_s, cosf's from sc_c, each where libm's call stood.
            fused = f"  {name}({arg}, &sc_s, &sc_c);\n  {first.group(1)}=sc_{first.group(2)[0]};"
            later = f"  {second.group(1)}=sc_{second.group(2)[0]};"
            body = body[: first.start()] + fused + between + later + body[second.end() :]
            m = _DECLS.match(body)
            if m is None:
                raise Mismatch("expected 'casadi_real aN' declarations at the head of the function", excerpt(body))
            decl = "  casadi_real sc_s, sc_c; /* sin and cos of one argument, from one call */\n"
            return m.group(1) + decl + body[m.end() :]
    return body


@named_pass
def fuse_sincos(c_text: str, name: str) -> tuple[str, int]:
    """(c_text with, in each CasADi function, the first pair ``aX=sinf(aY);`` ... ``aZ=cosf(aY);`` of one
    unchanged argument as one call ``name(aY, &sc_s, &sc_c)``; the number of functions changed)."""
    n = 0

    def one(mo: re.Match[str]) -> str:
        nonlocal n
        new = _fuse_in_function(mo.group(0), name)
        n += new != mo.group(0)
        return new

    return _FUNCTION.sub(one, c_text), n


_CONFIG_BLOCK = "\n/* Configuration this file was compiled with */\n"


@named_pass
def fused_sincos(c_text: str, name: str) -> str:
    """:func:`fuse_sincos`, and where it fused a pair, the helper ``name`` (codegen/sincos.py) defined before
    CasADi's ``/* Configuration this file was compiled with */`` block."""
    c_text, n = fuse_sincos(c_text, name)
    if n == 0:
        return c_text  # the functions take no sine and cosine of one value
    if c_text.count(_CONFIG_BLOCK) != 1:
        what = "expected 1 'Configuration this file was compiled with' block"
        raise Mismatch(what, excerpt(c_text, "/* Configuration"))
    return c_text.replace(_CONFIG_BLOCK, "\n" + sincos_c(name) + _CONFIG_BLOCK)
