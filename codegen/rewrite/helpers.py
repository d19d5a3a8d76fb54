"""Passes over CasADi's scalar helpers ``casadi_fmin``, ``casadi_fmax`` and ``casadi_sign``.

Its helpers cost more than they need to: fmin/fmax call libm, which compilers
keep as calls unless NaN handling is off (-ffinite-math-only): a call into
glibc on the host, newlib's fmaxf calling __fpclassifyf twice on the
Cortex-M4F (about 30 instructions per use, 7 uses per step); sign,
``x<0 ? -1 : x>0 ? 1 : x``, compiles to a branch on the sign of x, which
mispredicts about half the time where S1, S2 chatter around 0. They become
inline code (copysign(1, x) for nonzero x and x itself for 0 and NaN, for
sign). Measured by ``python -m validation.bench``: the host step faster by
about 10 % (fmin/fmax) and, on random inputs, another 10 % (sign).

fmin/fmax keep NaN and overflow: for two finite operands they give glibc's
result (a tie of +0 and -0 the first operand), but a NaN or infinite operand
gives NaN, where C99's fmin/fmax return the other operand. The actuator clamp
and the floors are built from them, and with C99's rule they turned a NaN rate
into +-limit and an accepted step (issue 12); now every non-finite value
reaches the outputs and the API's ERR_NUMERIC test. The finiteness test is
written ``-MAX <= x && x <= MAX`` (false for NaN) where ``__FRAMAC__`` is
defined: Frama-C/Eva decides it for a finite interval (``x == x`` it cannot:
it does not know both sides are one value). Compilers get the same predicate
as ``fabs(x) <= MAX`` in double (a branch a host core predicts, off the
dependency chain), and in float32, the Cortex-M4F's precision, the same values
without a branch: ``(x < y ? y : x) - (x - x) - (y - y)``, where each
subtracted term is +0 for a finite operand (and ``r - (+0)`` is r, -0
included) and NaN otherwise (tests/codegen/test_helpers.py runs the compiled
forms).
"""

from __future__ import annotations

import re

from .base import Mismatch, excerpt, named_pass, sub_once

__all__ = ["inline_min_max", "branch_free_sign"]


def _minmax_helper(fn: str) -> re.Pattern[str]:
    """CasADi's libm-calling helper casadi_fmin or casadi_fmax, exactly as it emits it."""
    cmp = "<" if fn == "fmin" else ">"
    return re.compile(
        rf"casadi_real casadi_{fn}\(casadi_real x, casadi_real y\) \{{\n"
        r"/\* Pre-c99 compatibility \*/\n"
        r"#if __STDC_VERSION__ < 199901L\n"
        rf"  return x{cmp}y \? x : y;\n"
        r"#else\n"
        rf"  return {fn}\(x, y\);\n"
        r"#endif\n"
        r"\}\n"
    )


#: Largest finite value per casadi_real, as a literal (float32: suffixed later with the other constants).
_REAL_MAX = {"double": "1.7976931348623157e+308", "float": "3.4028234663852886e+38"}


#: The compiled fmin/fmax per precision: the same values as the __FRAMAC__ spelling for every x, y.
_MINMAX_COMPILED = {
    # Host cores predict the finiteness test (always true) and keep it off the step's dependency chain.
    "double": "#else /* the same test (|x| is exact), one compare each */\n"
    "  if (fabs(x) <= {big} && fabs(y) <= {big}) {{\n"
    "    return x {cmp} y ? y : x;\n"
    "  }}\n"
    "  return (x + y) * 0.0;\n",
    # The Cortex-M4F has no branch predictor (GCC also laid the finite case out of line, a taken branch
    # each way): no branch. x - x is +0 for a finite x and NaN otherwise, and r - (+0) is r bit for bit.
    "float": "#else /* the same values without a branch: x - x is +0 for a finite x and NaN otherwise, and */\n"
    "  /* r - (+0) is r bit for bit (-0 included); a constant operand's term folds away. */\n"
    "  return (x {cmp} y ? y : x) - (x - x) - (y - y);\n",
}


@named_pass
def inline_min_max(c_text: str, real: str) -> str:
    """CasADi's helpers ``casadi_fmin``/``casadi_fmax`` (``return fmin(x, y);`` under a pre-C99 test), where
    the functions use them, without the libm call and NaN for a non-finite operand.

    For finite x, y: fmax(x, y) = x < y ? y : x, glibc's value (a tie of +0
    and -0 yields x); fmin likewise with >. A NaN or infinite operand gives
    NaN ((x + y) * 0), so no clamp or floor turns an overflow into a number.
    """
    big = _REAL_MAX[real]
    for fn, cmp in (("fmin", ">"), ("fmax", "<")):
        if f"casadi_real casadi_{fn}(" not in c_text:
            continue  # the functions do not use it
        inline = (
            f"casadi_real casadi_{fn}(casadi_real x, casadi_real y) {{\n"
            f"  /* {fn} of two finite values (no libm call); NaN if either is NaN or infinite, */\n"
            "  /* where C99 returns the other operand: no guard may hide an overflow. */\n"
            "#ifdef __FRAMAC__ /* range compares, which Frama-C/Eva decides for values it knows finite */\n"
            f"  if (x >= -{big} && x <= {big} && y >= -{big} && y <= {big}) {{ /* false for NaN, +-Inf */\n"
            f"    return x {cmp} y ? y : x;\n"
            "  }\n"
            "  return (x + y) * 0.0;\n" + _MINMAX_COMPILED[real].format(big=big, cmp=cmp) + "#endif\n"
            "}\n"
        )
        anchor = f"casadi_real casadi_{fn}("
        c_text = sub_once(_minmax_helper(fn), lambda _: inline, c_text, f"casadi_{fn} helper", anchor)
    return c_text


_SIGN_HELPER = "casadi_real casadi_sign(casadi_real x) { return x<0 ? -1 : x>0 ? 1 : x;}\n"
_SIGN_HOST = "  return (x < 0 || x > 0) ? copysign(1.0, x) : x;\n"
_SIGN_INLINE = {
    # An out-of-order host core predicts the x == 0 branch (never taken) and keeps the test off the
    # dependency chain of the step (chained latency); a select would put it on.
    "double": "casadi_real casadi_sign(casadi_real x) {\n"
    "  /* -1, 1, or x itself for 0 and NaN, without a branch on the sign of x. */\n" + _SIGN_HOST + "}\n",
    # The Cortex-M4F (float32) has no branch predictor: a taken branch costs 1 + P cycles, a select
    # (IT + VMOV) 2, so its compiled form has no branch at all.
    "float": "casadi_real casadi_sign(casadi_real x) {\n"
    "  /* -1, 1, or x itself for 0 and NaN, without a branch on the sign of x. */\n"
    "#ifdef __FRAMAC__ /* the spelling Frama-C/Eva's proofs were made on */\n"
    + _SIGN_HOST
    + "#else /* the same bits for every x: copysign(|x|, x) is x (0 and NaN included), and the select */\n"
    "  /* on |x| > 0 is a conditional move, where the test above is two branches on a Cortex-M4F */\n"
    "  return copysign(fabs(x) > 0 ? 1.0 : fabs(x), x);\n"
    "#endif\n"
    "}\n",
}


@named_pass
def branch_free_sign(c_text: str, real: str) -> str:
    """CasADi's one-line helper ``casadi_sign`` (``return x<0 ? -1 : x>0 ? 1 : x;``), where the functions use
    it, with the sign taken by copysign: the same values for every x, -0 and NaN included."""
    if "casadi_real casadi_sign(" not in c_text:
        return c_text  # the functions do not use it
    n = c_text.count(_SIGN_HELPER)
    if n != 1:
        raise Mismatch(f"expected 1 casadi_sign helper, found {n}", excerpt(c_text, "casadi_real casadi_sign("))
    return c_text.replace(_SIGN_HELPER, _SIGN_INLINE[real])
