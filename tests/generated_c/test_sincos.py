"""The float32 C's fused sin/cos (codegen/sincos.py) against double libm, its Eva spelling, and its NumPy model.

The helper ``uuv_dsmc_f32_sincos`` is taken from the generated file as it
is and compiled twice: as compilers read it, and with its ``__FRAMAC__``
branches (the range compares, the clamp of r that Frama-C/Eva analyses).
Both must give the same bits; sin and cos must be within
``codegen.sincos.ULP_BOUND`` ulps of double libm's (glibc's sin/cos, whose
own error, below one double ulp, is 2^-29 of a float32 ulp). CI runs a fixed
slice: every edge (0, -0, subnormals, FLT_MIN, the float32 values next to each
multiple of pi/4 over the domain, PSI_MAX and its neighbours, +-Inf, NaN,
values beyond) and 2^21 seeded values (uniform over the domain, and
log-uniform magnitudes down to 2^-40 PSI_MAX). ``-DEXHAUSTIVE=1`` walks every float32 |x| <= PSI_MAX
(about 2.3e9 values, run once by hand; docs/benchmarks-symforce-cycles.md).
"""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest

from codegen.paths import GENERATED as GEN
from codegen.sincos import PSI_LIMIT, ULP_BOUND, sincos_f32
from tests.toolchains import require_tools

pytestmark = pytest.mark.sil

NAME = "uuv_dsmc_f32_sincos"


def _helper(framac: bool) -> str:
    """The helper's text from the generated float32 C, its __FRAMAC__ branches on or off, renamed sc_fc / sc_cc."""
    m = re.search(rf"^#if defined\(__GNUC__\) && defined\(__OPTIMIZE__\).*?^static inline void {NAME}\(.*?^\}}\n", (GEN / "uuv_dsmc_f32.c").read_text(),
                  re.M | re.S)  # fmt: skip
    assert m, f"{NAME} not found in the generated float32 C"
    text = m.group(0).replace("#ifdef __FRAMAC__", "#if 1" if framac else "#if 0")
    return text.replace(NAME, "sc_fc" if framac else "sc_cc")


_DRIVER = r"""
#define _GNU_SOURCE
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
typedef float casadi_real;
%(helpers)s
static const float LIM = %(lim)s;
static double max_s = 0, max_c = 0, worst_s = 0, worst_c = 0;
static unsigned long long differ = 0, n = 0, libm_bad = 0;
static FILE *dump;
static double ulp32(double y) {
    int e;
    y = fabs(y);
    if (y < 0x1p-126) return 0x1p-149;
    frexp(y, &e);
    return ldexp(1.0, e - 24);
}
static void check(float x) {
    float s, c, s2, c2;
    sc_cc(x, &s, &c);
    sc_fc(x, &s2, &c2);
    differ += memcmp(&s, &s2, sizeof s) != 0 || memcmp(&c, &c2, sizeof c) != 0;
    if (dump) { uint32_t b[3]; memcpy(b, &x, 4); memcpy(b + 1, &s, 4); memcpy(b + 2, &c, 4); fwrite(b, 4, 3, dump); }
    ++n;
    if (!(fabsf(x) <= LIM)) { /* beyond the domain, +-Inf, NaN: libm's own values */
        float ls = sinf(x), lc = cosf(x);
        libm_bad += memcmp(&s, &ls, sizeof s) != 0 || memcmp(&c, &lc, sizeof c) != 0;
        return;
    }
    double rs, rc, es, ec;
    sincos((double)x, &rs, &rc);
    es = fabs(s - rs) / ulp32(rs);
    ec = fabs(c - rc) / ulp32(rc);
    if (es > max_s) { max_s = es; worst_s = x; }
    if (ec > max_c) { max_c = ec; worst_c = x; }
    if (x == 0 && signbit(s) != signbit(x)) ++differ; /* sin(-0) = -0 */
}
#if !EXHAUSTIVE
static void near(double v) { /* the float32 values around v, both signs */
    float f = (float)v;
    for (int d = -2; d <= 2; ++d) {
        uint32_t u; memcpy(&u, &f, 4); u += (uint32_t)d; float g; memcpy(&g, &u, 4);
        check(g); check(-g);
    }
}
#endif
int main(int argc, char **argv) {
    dump = argc > 1 ? fopen(argv[1], "wb") : NULL;
#if EXHAUSTIVE
    uint32_t top; memcpy(&top, &LIM, 4);
    for (uint32_t u = 0; u <= top; ++u) { float x, y; uint32_t v = u | 0x80000000u; memcpy(&x, &u, 4); memcpy(&y, &v, 4); check(x); check(y); }
#else
    static const float special[] = {0.0f, -0.0f, 0x1p-149f, -0x1p-149f, 0x1.fffffcp-127f, FLT_MIN, -FLT_MIN, 1e-30f, 0x1p-12f,
                                    1.0f, -1.0f, INFINITY, -INFINITY, NAN, -NAN, FLT_MAX, -FLT_MAX, 1e5f, -3e8f};
    for (unsigned i = 0; i < sizeof special / sizeof special[0]; ++i) check(special[i]);
    near(LIM); /* PSI_MAX: the last reduced value and the first handed to libm */
    for (long k = 1; k * 0.7853981633974483 <= LIM + 1; ++k) near(k * 0.7853981633974483); /* next to each k pi/4 */
    uint64_t st = 0x9e3779b97f4a7c15ull;
    for (long i = 0; i < (1L << 20); ++i) { /* seeded: uniform in [-LIM, LIM], and log-uniform magnitudes */
        st ^= st << 13; st ^= st >> 7; st ^= st << 17;
        double u = (double)(st >> 11) * 0x1p-53;
        check((float)((2 * u - 1) * LIM));
        check((float)((st & 1 ? 1 : -1) * LIM * pow(2.0, -40 * u)));
    }
#endif
    printf("%%llu %%llu %%llu %%.6f %%a %%.6f %%a\n", n, differ, libm_bad, max_s, worst_s, max_c, worst_c);
    if (dump) fclose(dump);
    return 0;
}
"""


def _run(tmp_path, exhaustive: bool = False, dump: bool = False) -> tuple[list[str], np.ndarray | None]:
    require_tools("gcc")
    src = tmp_path / "sincos.c"
    src.write_text(_DRIVER % {"helpers": _helper(False) + _helper(True), "lim": f"{PSI_LIMIT!r}f"})
    exe = tmp_path / "sincos"
    # The Makefile's host flags (no FMA contraction: the helper's fmaf are its only fused operations).
    flags = ["-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror", f"-DEXHAUSTIVE={int(exhaustive)}"]
    subprocess.run(["gcc", *flags, str(src), "-o", str(exe), "-lm"], check=True, capture_output=True)
    out = tmp_path / "dump.bin"
    run = subprocess.run([str(exe), *([str(out)] if dump else [])], capture_output=True, text=True, timeout=3600)
    assert run.returncode == 0, run.stderr
    rows = np.fromfile(out, dtype=np.uint32).reshape(-1, 3) if dump else None
    return run.stdout.split(), rows


def test_within_the_ulp_bound_and_the_eva_spelling_agrees(tmp_path):
    (n, differ, libm_bad, max_s, worst_s, max_c, worst_c), _ = _run(tmp_path)
    assert int(n) > 2_000_000, n
    assert int(differ) == 0, f"{differ} values where the __FRAMAC__ spelling differs (or sin(-0) is not -0)"
    assert int(libm_bad) == 0, f"{libm_bad} values beyond PSI_MAX not libm's"
    # ULP_BOUND is the max over every float32 |x| <= PSI_MAX (the exhaustive walk); the slice's
    # edges (next to multiples of pi/2, where the reduction is hardest) must not exceed it.
    assert float(max_s) <= ULP_BOUND, f"sin: {max_s} ulp at {worst_s}"
    assert float(max_c) <= ULP_BOUND, f"cos: {max_c} ulp at {worst_c}"


def test_numpy_model_is_the_c_bit_for_bit(tmp_path):
    # validation.host.trace replays the float32 step with codegen.sincos.sincos_f32: it must be the C's.
    _, rows = _run(tmp_path, dump=True)
    pick = np.r_[np.arange(0, min(len(rows), 3000)), np.random.default_rng(14).integers(0, len(rows), 2000)]
    bad = []
    for x_bits, s_bits, c_bits in rows[pick]:
        x = x_bits.view(np.float32)
        if not abs(x) <= PSI_LIMIT:
            continue  # libm's there (checked by the C driver), which the model only approximates
        s, c = sincos_f32(x)
        if (np.float32(s).view(np.uint32), np.float32(c).view(np.uint32)) != (s_bits, c_bits):
            bad.append(float(x))
    assert not bad, f"{len(bad)} values where the model differs from the C, e.g. {bad[:5]}"
