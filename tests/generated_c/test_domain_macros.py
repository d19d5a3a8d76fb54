"""The API's WITHIN and FINITE macros: the compilers' spelling is the analyser's predicate, value for value.

uuv_dsmc[_f32]_api.c spells each test twice: compares on x itself (x == x
explicit) where ``__FRAMAC__`` is defined, which Frama-C/Eva narrows the
inputs by, and one compare on fabs(x) for compilers (cheaper on a Cortex-M4F).
The proofs of validation.formal are about the first; this shows the second is
the same predicate, so they hold for the compiled code: for float32 on every
sign and exponent (NaN and infinity patterns included) with mantissas spread
over all bits and on every pattern within 2^15 ulps of each limit (the
walk over all 2^32 patterns, ``-DEXHAUSTIVE=1``, found none either), and for
double on the special values, 2^20 random bit patterns and the values next
to each limit.
"""

from __future__ import annotations

import re
import subprocess

import pytest

from codegen.paths import GENERATED as GEN
from tests.toolchains import require_tools

pytestmark = pytest.mark.sil


def _spellings(api_c: str) -> tuple[str, str]:
    """(analyser's, compilers') #define lines of WITHIN and FINITE,
    renamed WITHIN_FC/FINITE_FC and WITHIN_CC/FINITE_CC."""
    m = re.search(
        r"^#ifdef __FRAMAC__\n(#define WITHIN.*\n#define FINITE.*\n)#else\n"
        r"(#define WITHIN.*\n#define FINITE.*\n)#endif\n",
        api_c,
        re.M,
    )
    assert m, "the API no longer spells WITHIN/FINITE as #ifdef __FRAMAC__ ... #else ... #endif"
    fc = m.group(1).replace("WITHIN(", "WITHIN_FC(").replace("FINITE(", "FINITE_FC(")
    cc = m.group(2).replace("WITHIN(", "WITHIN_CC(").replace("FINITE(", "FINITE_CC(")
    return fc, cc


_DRIVER = r"""
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
%(defines)s
/* The limits the API tests against, and the largest finite value (FINITE's). */
static const REAL lims[] = {%(lims)s};
static int check(REAL x) {
    int bad = 0;
    for (unsigned k = 0; k < sizeof lims / sizeof lims[0]; ++k)
        bad |= (!!WITHIN_FC(x, lims[k])) != (!!WITHIN_CC(x, lims[k]));
    return bad | ((!!FINITE_FC(x)) != (!!FINITE_CC(x)));
}
int main(void) {
    unsigned long long bad = 0;
#if EXHAUSTIVE
    uint32_t u = 0;
    do { REAL x; memcpy(&x, &u, sizeof x); bad += check(x); } while (++u != 0);
#elif FLOAT_PATTERNS
    /* Every sign and exponent (NaN and Inf patterns included) with 2^12 mantissas spread over
     * all 23 bits, and every pattern within 2^15 ulps of each limit, both signs. */
    for (uint32_t se = 0; se < 512u; ++se)
        for (uint32_t i = 0; i < 4096u; ++i) {
            uint32_t u = (se << 23) | (i << 11) | (i & 0x7ffu);
            REAL x; memcpy(&x, &u, sizeof x); bad += check(x);
        }
    for (unsigned k = 0; k < sizeof lims / sizeof lims[0]; ++k) {
        uint32_t c; REAL l = lims[k]; memcpy(&c, &l, sizeof c);
        for (uint32_t d = 0; d < 65536u; ++d) {
            uint32_t u = c - 32768u + d, v = u ^ 0x80000000u;
            REAL x, y; memcpy(&x, &u, sizeof x); memcpy(&y, &v, sizeof y);
            bad += check(x) + check(y);
        }
    }
#else
    static const REAL special[] = {0.0, -0.0, NAN, -NAN, INFINITY, -INFINITY, DBL_MIN, -DBL_MIN, DBL_MIN / 8,
                                   DBL_MAX, -DBL_MAX, 1.0, -1.0, 1e7, -1e7, 1e7 + 1e-9, -1e7 - 1e-9};
    uint64_t s = 0x9e3779b97f4a7c15ull;
    for (unsigned i = 0; i < sizeof special / sizeof special[0]; ++i) bad += check(special[i]);
    for (long i = 0; i < (1L << 20); ++i) {
        REAL x;
        s ^= s << 13; s ^= s >> 7; s ^= s << 17; /* xorshift64: any bit pattern, NaNs included */
        memcpy(&x, &s, sizeof x);
        bad += check(x);
        for (unsigned k = 0; k < sizeof lims / sizeof lims[0]; ++k) { /* and values next to each limit */
            bad += check(nextafter(lims[k], 0) * (s & 1 ? 1 : -1));
            bad += check(nextafter(lims[k], INFINITY) * (s & 2 ? 1 : -1));
        }
    }
#endif
    printf("%%llu\n", bad);
    return bad != 0;
}
"""


@pytest.mark.parametrize("prefix, real", [("uuv_dsmc_f32", "float"), ("uuv_dsmc", "double")])
def test_compiled_and_analysed_spellings_agree(tmp_path, prefix, real):
    require_tools("gcc")
    fc, cc = _spellings((GEN / f"{prefix}_api.c").read_text())
    header = (GEN / f"{prefix}_api.h").read_text()
    names = sorted(
        set(re.findall(rf"WITHIN\(\w+(?:->\w+)?, ({prefix.upper()}_\w+)\)", (GEN / f"{prefix}_api.c").read_text()))
    )
    assert len(names) >= 5, names  # POS_MAX, POS_ERR_MAX, PSI_MAX, VEL_MAX, YAW_RATE_MAX, ACC_MAX
    lims = [re.search(rf"^#define {n} (\S+)", header, re.M).group(1) for n in names]
    big = "FLT_MAX" if real == "float" else "DBL_MAX"
    src = tmp_path / "macros.c"
    src.write_text(_DRIVER % {"defines": f"#define REAL {real}\n" + fc + cc, "lims": ", ".join(lims + [big])})
    exe = tmp_path / "macros"
    # -DEXHAUSTIVE=1 (float) walks all 2^32 bit patterns: 0 differences, about 1 min of CPU, run once
    # by hand (docs/benchmarks-symforce-cycles.md); CI walks the structured sample below.
    flags = ["-std=c11", "-O2", "-ffp-contract=off", f"-DFLOAT_PATTERNS={int(real == 'float')}"]
    subprocess.run(["gcc", *flags, str(src), "-o", str(exe), "-lm"], check=True, capture_output=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and run.stdout.strip() == "0", f"{run.stdout.strip()} values where the spellings differ"
