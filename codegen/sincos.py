"""One fused float32 sin/cos for the generated float32 C: the helper's C text and its NumPy model.

The pass that calls it in place of each sinf/cosf pair is
:func:`codegen.rewrite.float32.fused_sincos`.

The float32 step calls ``cosf(a)`` and ``sinf(a)`` of the same argument (psi)
in each of its functions. On a Cortex-M4F newlib's pair costs about 224
cycles a call (two wrappers, two kernels, and on |psi| > pi/4 two argument
reductions, ``__ieee754_rem_pio2f``). The helper computes both at once:

1. k = the integer nearest to x / (pi/2) (ties to even), by adding and
   subtracting 1.5 * 2^23 to x * fl(2/pi): exact for |x * 2/pi| < 2^22;
2. Cody-Waite reduction to a pair r + rl = x - k (P1 + P2 + P3), where
   P1 + P2 + P3 is pi/2 to 2^-96 (each part truncated to 24 bits, so all are
   positive and -0 stays -0; |k| <= 6367 over |x| <= PSI_MAX):
   r1 = fmaf(-k, P1, x) is exact (|r1| < 1 and a multiple of 2^-24); k P2
   is split exactly into ch + (its rounding error, one fmaf); r1 - ch is a
   2Sum, so r + rl carries x - k pi/2 to about 2^-48 relative even next to
   a multiple of pi/2. fmaf is VFMA/VFMS on the M4F's FPU (3 cycles; GCC
   emits it in line for fmaf), glibc's exact fmaf on the host;
3. minimax polynomials on |r| <= pi/4 (Cephes' sinf/cosf coefficients,
   S. L. Moshier, Cephes Math Library 2.x); r exceeds pi/4 by at most 7e-4
   (the rounding of x fl(2/pi)), which the exhaustive sweep covers. rl and
   the exact rounding error of r^2 are folded into the small terms, and
   1 - r^2/2 is summed exactly (Fast2Sum): the polynomials' own rounding is
   then about half an ulp. sin(r) = r + (rl + r (z S1 + z^2 (S2 + z S3))),
   z = r^2;
4. the quadrant k mod 4 swaps and negates the two (IT blocks, no branch).

For |x| < 2^-12 it returns x and 1 (the rounded values; sin(-0) = -0);
for |x| > PSI_MAX (the C API refuses such a psi before the step; the bare
CasADi functions do not), +-Inf and NaN it calls libm's sinf/cosf.

Accuracy, measured by the exhaustive sweep of every float32 |x| <= PSI_MAX
(``tests/generated_c/test_sincos.py``, ``-DEXHAUSTIVE=1``): see
:data:`ULP_BOUND`. The model :func:`sincos_f32` reproduces the C bit for bit
(float32 NumPy arithmetic, each fmaf rounded once from its exact value), so
the float32 replay of :mod:`validation.host.trace` uses the same numbers as
the C. The double C keeps libm's sin/cos (it must agree with CasADi bit for bit).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from .domain import DOMAIN

__all__ = ["PSI_LIMIT", "R_MAX", "RL_MAX", "ULP_BOUND", "sincos_c", "sincos_f32", "fmaf"]

_F = np.float32

#: Where the helper stops reducing and calls libm: the API's PSI_MAX [rad].
PSI_LIMIT = float(DOMAIN.psi.limit)
#: |r| after the reduction, bound for every float32 |x| <= PSI_LIMIT (exhaustive sweep: max 0.78608);
#: Frama-C/Eva reads the reduction through a clamp to this bound (the identity for the compiled code).
R_MAX = 0.7862
#: |rl|, the low part of the reduced argument: at most half an ulp of r (2^-25) plus |cl| (< 4e-11).
RL_MAX = 3.0e-8
#: Max error of the helper in ulps of float32 against double libm, over every float32 |x| <= PSI_LIMIT:
#: the exhaustive sweep measured 0.951 (sin, at x = 0x1.2d9deep+1) and 0.943 (cos, at 0x1.63c93p+8);
#: below one ulp, so every result is one of the two floats around the exact value, as newlib's are.
ULP_BOUND = 0.96

# hex literals: exact in C and in Python alike.
_INV_PIO2 = "0x1.45f306p-1"  # fl32(2/pi)
_ROUNDER = "0x1.8p+23"  # 1.5 * 2^23: x + it - it rounds x to an integer for |x| < 2^22
_TINY = "0x1p-12"  # below it sin x rounds to x and cos x to 1 (x^2/6 < 2^-25 |x|, x^2/2 < 2^-25)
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
    if abs(x) < _f32(_TINY):
        return x, _F(1.0)
    k = (x * _f32(_INV_PIO2) + _f32(_ROUNDER)) - _f32(_ROUNDER)
    q = int(k)
    p1, p2, p3 = (_f32(p) for p in _PIO2)
    r1 = fmaf(-k, p1, x)
    ch = k * p2
    cl = fmaf(k, p2, -ch) + k * p3
    r = r1 - ch
    v = r - r1
    rl = ((r1 - (r - v)) + (-ch - v)) - cl
    s1, s2, s3 = (_f32(c) for c in _SIN)
    c1, c2, c3 = (_f32(c) for c in _COS)
    z = r * r
    z2 = z * z
    zl = fmaf(r, r, -z)
    ps = r + (rl + r * (z * s1 + z2 * (s2 + z * s3)))
    h = _F(0.5) * z
    t = _F(1.0) - h
    e = (_F(1.0) - t) - h
    pc = t + (e + ((z2 * (c1 + z * (c2 + z * c3)) - _F(0.5) * zl) - r * rl))
    a, b = (pc, ps) if q & 1 else (ps, pc)
    return (-a if q & 2 else a), (-b if (q + 1) & 2 else b)


def _c_float(lit: str) -> str:
    return lit + "f"


def sincos_c(name: str) -> str:
    """The helper ``static inline void NAME(casadi_real x, casadi_real* s, casadi_real* c)`` as C text."""
    p1, p2, p3 = (_c_float(p) for p in _PIO2)
    s1, s2, s3 = (_c_float(c) for c in _SIN)
    c1, c2, c3 = (_c_float(c) for c in _COS)
    lim, tiny = f"{PSI_LIMIT:.1e}f", _c_float(_TINY)
    rmax, rlmax = f"{R_MAX}f", f"{RL_MAX}f"
    return f"""\
/* {name}: sin x and cos x in one pass, in float32 (codegen/sincos.py; the double C calls libm):
 * k = nearest integer to x/(pi/2), r + rl = x - k pi/2 (pi/2 = P1 + P2 + P3 to 2^-96; fmaf),
 * Cephes' minimax polynomials on |r| <= pi/4 with rl and r^2's rounding error folded in, then the
 * quadrant k mod 4. Within {ULP_BOUND} ulp of the exact values for every float32 |x| <= {PSI_LIMIT:g}
 * (exhaustive sweep); x itself and 1 for |x| < 2^-12; libm beyond PSI_MAX, for +-Inf and NaN. */
#if defined(__GNUC__) && defined(__OPTIMIZE__) /* in line: one call per function; a real call would spill registers */
__attribute__((always_inline))
#endif
static inline void {name}(casadi_real x, casadi_real* s, casadi_real* c) {{
  casadi_real k, r1, ch, cl, r, v, rl, z, z2, zl, h, t, e, ps, pc, a, b;
  int q;
#ifdef __FRAMAC__ /* range compares, which Frama-C/Eva narrows x by */
  if (!(x >= -{lim} && x <= {lim} && (x <= -{tiny} || x >= {tiny}))) {{
#else /* the same test (|x| is exact, NaN fails both) */
  if (!(fabsf(x) <= {lim} && fabsf(x) >= {tiny})) {{
#endif
    if (x > -{tiny} && x < {tiny}) {{ /* sin x rounds to x (-0 stays -0), cos x to 1 */
      *s = x;
      *c = 1.0f;
    }} else {{
      *s = sinf(x);
      *c = cosf(x);
    }}
    return;
  }}
  k = (x * {_c_float(_INV_PIO2)} + {_c_float(_ROUNDER)}) - {_c_float(_ROUNDER)}; /* |x 2/pi| < 2^22: rounds to an integer */
  q = (int)k;
  r1 = fmaf(-k, {p1}, x); /* exact */
  ch = k * {p2};
  cl = fmaf(k, {p2}, -ch) + k * {p3}; /* k P2 = ch + its exact rounding error */
  r = r1 - ch; /* 2Sum: r + (r1 - ch - r) = r1 - ch exactly */
  v = r - r1;
  rl = ((r1 - (r - v)) + (-ch - v)) - cl;
#ifdef __FRAMAC__
  /* Eva does not relate r, rl to x and k; for every x above |r| <= {rmax}, |rl| <= {rlmax}
   * (the exhaustive sweep gives these clamps and the one below the same bits as without them). */
  r = r < -{rmax} ? -{rmax} : (r > {rmax} ? {rmax} : r);
  rl = rl < -{rlmax} ? -{rlmax} : (rl > {rlmax} ? {rlmax} : rl);
#endif
  z = r * r;
  z2 = z * z;
  zl = fmaf(r, r, -z); /* r^2 = z + zl exactly */
  ps = r + (rl + r * (z * {s1} + z2 * ({s2} + z * {s3})));
  h = 0.5f * z;
  t = 1.0f - h;
  e = (1.0f - t) - h; /* t + e = 1 - h exactly */
  pc = t + (e + ((z2 * ({c1} + z * ({c2} + z * {c3})) - 0.5f * zl) - r * rl));
#ifdef __FRAMAC__
  pc = pc < -1.0f ? -1.0f : (pc > 1.0f ? 1.0f : pc);
  ps = ps < -1.0f ? -1.0f : (ps > 1.0f ? 1.0f : ps);
#endif
  a = (q & 1) ? pc : ps;
  b = (q & 1) ? ps : pc;
  *s = (q & 2) ? -a : a;
  *c = ((q + 1) & 2) ? -b : b;
}}
"""  # noqa: E501 - C text (generated as written): one line of it is longer than 120
