"""The emitted fmin/fmax/sign helpers: libm's and CasADi's values bit for bit, NaN kept for non-finite operands.

codegen.emit replaces CasADi's libm-calling fmin/fmax and its branchy sign by
inline code (for speed, see validation.bench), and its fmin/fmax return NaN
for a NaN or infinite operand where C99 returns the other operand (issue 12:
the actuator clamp hid a NaN). This compiles the committed generated/ sources
and compares the helpers with the host's libm (fmin, fmax, fminf, fmaxf) on
every pair of finite special values (zeros of both signs, subnormals,
normals, +-MAX), checks NaN for every pair with a NaN or an infinity, and
compares sign with CasADi's formula on all of them.
"""

from __future__ import annotations

import subprocess

import pytest

from codegen.paths import GENERATED as GEN
from tests.toolchains import require_tools

pytestmark = pytest.mark.codegen

_CHECK = r"""
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#define CAT(a, b) a##b
#define NAME(p, f) CAT(p, f)
REAL NAME(PREFIX, fmax)(REAL x, REAL y);
REAL NAME(PREFIX, fmin)(REAL x, REAL y);
REAL NAME(PREFIX, sign)(REAL x);
static REAL casadi_sign_ref(REAL x) { return x<0 ? -1 : x>0 ? 1 : x; }
static int same(REAL a, REAL b) { return memcmp(&a, &b, sizeof a) == 0; }
int main(void) {
    volatile REAL v[] = {0, -0.0, NAN, -NAN, INFINITY, -INFINITY, MIN / 4, -MIN / 4, MIN, 1.5, -2.5, MAX, -MAX};
    int n = (int)(sizeof v / sizeof v[0]), bad = 0;
    for (int i = 0; i < n; ++i) {
        if (!same(NAME(PREFIX, sign)(v[i]), casadi_sign_ref(v[i]))) { printf("sign(%g)\n", (double)v[i]); ++bad; }
        for (int j = 0; j < n; ++j) {
            REAL hi = NAME(PREFIX, fmax)(v[i], v[j]), lo = NAME(PREFIX, fmin)(v[i], v[j]);
            if (isfinite(v[i]) && isfinite(v[j])) {
                if (!same(hi, LIBMAX(v[i], v[j]))) { printf("fmax(%g, %g)\n", (double)v[i], (double)v[j]); ++bad; }
                if (!same(lo, LIBMIN(v[i], v[j]))) { printf("fmin(%g, %g)\n", (double)v[i], (double)v[j]); ++bad; }
            } else if (!isnan(hi) || !isnan(lo)) {
                printf("fmax/fmin(%g, %g) not NaN\n", (double)v[i], (double)v[j]); ++bad;
            }
        }
    }
    return bad != 0;
}
"""

_PRECISIONS = {
    "uuv_dsmc": ("double", "DBL_MIN", "DBL_MAX", "fmax", "fmin"),
    "uuv_dsmc_f32": ("float", "FLT_MIN", "FLT_MAX", "fmaxf", "fminf"),
}


@pytest.mark.parametrize("analyser", [False, True], ids=["compiled", "as-frama-c-reads-it"])
@pytest.mark.parametrize("prefix", sorted(_PRECISIONS))
def test_inline_helpers_match_libm_and_casadi(tmp_path, prefix, analyser):
    # Both spellings of the finiteness test (fabs for compilers, range compares under __FRAMAC__).
    require_tools("gcc")
    real, lo, hi, fmax, fmin = _PRECISIONS[prefix]
    src = tmp_path / "check.c"
    src.write_text(_CHECK)
    exe = tmp_path / "check"
    defs = [
        f"-DREAL={real}",
        f"-DPREFIX={prefix}_",
        f"-DMIN={lo}",
        f"-DMAX={hi}",
        f"-DLIBMAX={fmax}",
        f"-DLIBMIN={fmin}",
    ]
    defs += ["-D__FRAMAC__"] if analyser else []
    subprocess.run(
        ["gcc", "-std=c99", "-O2", *defs, str(src), str(GEN / f"{prefix}.c"), "-o", str(exe), "-lm"],
        check=True,
        capture_output=True,
    )
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, f"helpers differ from libm / CasADi's sign / NaN-keeping:\n{run.stdout}"


def test_helpers_are_inline_not_libm_calls():
    for prefix in _PRECISIONS:
        code = (GEN / f"{prefix}.c").read_text()
        assert "return fmax" not in code and "return fmin" not in code, prefix
        assert "x<0 ? -1 : x>0 ? 1 : x" not in code, prefix
