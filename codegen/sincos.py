"""One fused float32 sin/cos for the generated float32 C: the helper's C text, its NumPy model, the rewrite.

The float32 step calls ``cosf(a)`` and ``sinf(a)`` of the same argument (psi)
in each of its functions. On a Cortex-M4F newlib's pair costs about 224
cycles a call (two wrappers, two kernels, and on |psi| > pi/4 two argument
reductions, ``__ieee754_rem_pio2f``). The helper computes both at once:

1. k = the integer nearest to x / (pi/2) (ties to even), by adding and
   subtracting 1.5 * 2^23 to x * fl(2/pi): exact for |x * 2/pi| < 2^22;
2. Cody-Waite reduction r = x - k (P1 + P2 + P3) with three ``fmaf``
   (VFMS on the M4F's FPU, 3 cycles each): P1 + P2 + P3 is pi/2 to 2^-96,
   each part truncated, so all three are positive and -0 stays -0. The first
   step is exact for every k (|r| < 1, r a multiple of 2^-24: 24 bits); the
   second is exact whenever |r| < 2^-24, and the third leaves an error of
   at most half an ulp of r, so r is within about one ulp of x - k pi/2 even
   next to a multiple of pi/2 (|k| <= 6367 over |x| <= PSI_MAX);
3. minimax polynomials on |r| <= pi/4 (Cephes' sinf/cosf coefficients,
   S. L. Moshier, Cephes Math Library 2.x, minimax for |r| <= pi/4); r can
   exceed pi/4 by rounding in k (at most 7e-4 over the domain), which the
   exhaustive sweep covers. sin(r) = r + r (z S1 + z^2 (S2 + z S3)), with
   z = r^2: that order keeps sin(-0) = -0 (a Horner form would round
   -0 + (+0) to +0);
4. the quadrant k mod 4 swaps and negates the two.

For |x| > PSI_MAX (the C API refuses such a psi before the step; the bare
CasADi functions do not), +-Inf and NaN the helper calls libm's sinf/cosf.

Accuracy, measured by the exhaustive sweep of every float32 |x| <= PSI_MAX
(``tests/generated_c/test_sincos.py``, ``-DEXHAUSTIVE=1``): see
:data:`ULP_BOUND`. The model :func:`sincos_f32` reproduces the C bit for bit
(float32 NumPy arithmetic, each fmaf rounded once from its exact value), so
the float32 replay of :mod:`validation.host.trace` uses the same numbers as
the C. The double C keeps libm's sin/cos (it must agree with CasADi bit for bit).
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

import numpy as np

from .domain import DOMAIN

__all__ = ["PSI_LIMIT", "R_MAX", "ULP_BOUND", "sincos_c", "sincos_f32", "fmaf", "fuse_sincos"]

_F = np.float32

#: Where the helper stops reducing and calls libm: the API's PSI_MAX [rad].
PSI_LIMIT = float(DOMAIN.psi.limit)
#: |r| after the reduction, bound for every float32 |x| <= PSI_LIMIT (exhaustive sweep: max 0.78608);
#: Frama-C/Eva reads the reduction through a clamp to this bound (the identity for the compiled code).
R_MAX = 0.7862
#: Max error of the helper in ulps of float32 against double libm, over every float32 |x| <= PSI_LIMIT
#: (the exhaustive sweep measured 1.50 for sin and 1.48 for cos; newlib's sinf/cosf: up to 1).
ULP_BOUND = 1.51

# hex literals: exact in C and in Python alike.
_INV_PIO2 = "0x1.45f306p-1"  # fl32(2/pi)
_ROUNDER = "0x1.8p+23"  # 1.5 * 2^23: x + it - it rounds x to an integer for |x| < 2^22
_PIO2 = ("0x1.921fb4p+0", "0x1.4442d0p-24", "0x1.84698ap-48")  # pi/2 = P1 + P2 + P3 + 9.5e-23, all > 0
_SIN = ("-1.6666654611e-1", "8.3321608736e-3", "-1.9515295891e-4")  # S1, S2, S3
_COS = ("4.166664568298827e-2", "-1.388731625493765e-3", "2.443315711809948e-5")  # C1, C2, C3


def _f32(lit: str) -> np.float32:
    return _F(float.fromhex(lit)) if lit.startswith(("0x", "-0x")) else _F(lit)


def _round_f32(q: Fraction) -> float:
    """The float32 nearest to the exact rational q (ties to even), as a Python float."""
    neg, q = q < 0, abs(q)
    e = q.numerator.bit_length() - q.denominator.bit_length()
    if Fraction(2) ** e > q:
        e -= 1
    e = max(e, -126)  # subnormals: fixed spacing 2^-149
    m = round(q * Fraction(2) ** (23 - e))  # round half to even
    v = m * 2.0 ** (e - 23)
    if v > float(np.finfo(np.float32).max):
        v = float("inf")
    return -v if neg else v


def fmaf(a: np.float32, b: np.float32, c: np.float32) -> np.float32:
    """C99 fmaf: a * b + c rounded once to float32 (exact rational arithmetic, so no double rounding)."""
    a, b, c = float(a), float(b), float(c)
    if not all(np.isfinite((a, b, c))):
        return _F(a * b + c)
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact == 0:
        # IEEE 754: an exact zero sum is -0 only when both terms are -0 (round to nearest).
        prod_neg = np.signbit(a) != np.signbit(b)
        return _F(-0.0) if (a * b == 0 and c == 0 and prod_neg and np.signbit(c)) else _F(0.0)
    return _F(_round_f32(exact))


def sincos_f32(x: float) -> tuple[np.float32, np.float32]:
    """(sin x, cos x) exactly as the generated helper computes them in float32, for |x| <= PSI_LIMIT.

    Beyond, where the helper calls the target's libm, the double values rounded to float32 (a libm's
    sinf/cosf may differ from those by an ulp; NaN and +-Inf give NaN as libm's do).
    """
    x = _F(x)
    if not abs(x) <= PSI_LIMIT:
        if not np.isfinite(x):
            return _F(np.nan), _F(np.nan)
        return _F(math.sin(float(x))), _F(math.cos(float(x)))
    k = (x * _f32(_INV_PIO2) + _f32(_ROUNDER)) - _f32(_ROUNDER)
    q = int(k)
    r = x
    for p in _PIO2:
        r = fmaf(-k, _f32(p), r)
    s1, s2, s3 = (_f32(c) for c in _SIN)
    c1, c2, c3 = (_f32(c) for c in _COS)
    z = r * r
    z2 = z * z
    ps = r + r * (z * s1 + z2 * (s2 + z * s3))
    pc = (z2 * (c1 + z * (c2 + z * c3)) - _F(0.5) * z) + _F(1.0)
    a, b = (pc, ps) if q & 1 else (ps, pc)
    return (-a if q & 2 else a), (-b if (q + 1) & 2 else b)


def _c_float(lit: str) -> str:
    return lit + "f"


def sincos_c(name: str) -> str:
    """The helper ``static inline void NAME(casadi_real x, casadi_real* s, casadi_real* c)`` as C text."""
    p1, p2, p3 = (_c_float(p) for p in _PIO2)
    s1, s2, s3 = (_c_float(c) for c in _SIN)
    c1, c2, c3 = (_c_float(c) for c in _COS)
    lim = f"{PSI_LIMIT:.1e}f"
    rmax = f"{R_MAX}f"
    return f"""\
/* {name}: sin x and cos x in one pass, in float32 (codegen/sincos.py; the double C calls libm):
 * k = nearest integer to x/(pi/2), r = x - k pi/2 by three fmaf (pi/2 = P1 + P2 + P3 to 2^-96),
 * Cephes' minimax polynomials on |r| <= pi/4, then the quadrant k mod 4. Within {ULP_BOUND} ulp of the
 * exact values for every float32 |x| <= {PSI_LIMIT:g} (exhaustive sweep); libm beyond, and for +-Inf, NaN. */
static inline void {name}(casadi_real x, casadi_real* s, casadi_real* c) {{
  casadi_real k, r, z, z2, ps, pc, a, b;
  int q;
#ifdef __FRAMAC__ /* range compares, which Frama-C/Eva narrows x by */
  if (!(x >= -{lim} && x <= {lim})) {{
#else /* the same test (|x| is exact, NaN fails both): one compare */
  if (!(fabsf(x) <= {lim})) {{
#endif
    *s = sinf(x);
    *c = cosf(x);
    return;
  }}
  k = (x * {_c_float(_INV_PIO2)} + {_c_float(_ROUNDER)}) - {_c_float(_ROUNDER)}; /* |x 2/pi| < 2^22: rounds to an integer */
  q = (int)k;
  r = fmaf(-k, {p1}, x); /* exact */
  r = fmaf(-k, {p2}, r);
  r = fmaf(-k, {p3}, r);
#ifdef __FRAMAC__
  /* Eva does not relate r to x and k; |r| <= {rmax} for every x above (exhaustive sweep), so this is the identity. */
  r = r < -{rmax} ? -{rmax} : (r > {rmax} ? {rmax} : r);
#endif
  z = r * r;
  z2 = z * z;
  ps = r + r * (z * {s1} + z2 * ({s2} + z * {s3}));
  pc = (z2 * ({c1} + z * ({c2} + z * {c3})) - 0.5f * z) + 1.0f;
  a = (q & 1) ? pc : ps;
  b = (q & 1) ? ps : pc;
  *s = (q & 2) ? -a : a;
  *c = ((q + 1) & 2) ? -b : b;
}}
"""


_FUNCTION = re.compile(r"^static int casadi_f\d+\(.*?^\}\n", re.M | re.S)
_LIBM_CALL = re.compile(r"^  (a\d+)=(sinf|cosf)\((a\d+)\);$", re.M)
_DECLS = re.compile(r"\A(.*\n  casadi_real a\d+[^\n]*;\n(?:  casadi_real [^\n]*;\n)*)", re.S)


def _fuse_in_function(body: str, name: str) -> str:
    calls = list(_LIBM_CALL.finditer(body))
    for i, first in enumerate(calls):
        for second in calls[i + 1:]:
            if first.group(2) == second.group(2) or first.group(3) != second.group(3):
                continue
            arg = first.group(3)
            between = body[first.end():second.start()]
            if re.search(rf"^  {arg}=", between, re.M) or first.group(1) == arg:
                continue  # the argument changes between the two calls: not one value
            cs = {first.group(2): first.group(1), second.group(2): second.group(1)}
            head = body[: first.start()]
            fused = f"  {name}({arg}, &sc_s, &sc_c);\n  {first.group(1)}=sc_{first.group(2)[0]};"
            body = head + fused + between + f"  {cs[second.group(2)]}=sc_{second.group(2)[0]};" + body[second.end():]
            m = _DECLS.match(body)
            if m is None:
                raise ValueError("no casadi_real declarations in a CasADi function")
            return m.group(1) + "  casadi_real sc_s, sc_c; /* sin and cos of one argument, from one call */\n" + body[m.end():]
    return body


def fuse_sincos(c_text: str, name: str) -> tuple[str, int]:
    """(c_text with each sinf/cosf pair of one argument per function replaced by ``name``'s one call, pairs fused)."""
    n = 0

    def one(mo: re.Match[str]) -> str:
        nonlocal n
        new = _fuse_in_function(mo.group(0), name)
        n += new != mo.group(0)
        return new

    return _FUNCTION.sub(one, c_text), n
