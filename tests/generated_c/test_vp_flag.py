"""The singular flag's "vp < vp_min", tested on vp^2 (symbolic.guards.vp_below_min), is sqrt(vp^2) < vp_min exactly.

The step compares the squared reference speed q = xd_dot^2 + yd_dot^2 (never
negative) with the threshold T of symbolic.guards.vp_sq_threshold instead of
taking its square root (one VSQRT, 14 cycles on a Cortex-M4F, less). Both
spellings are compiled here with the constants as the generated C writes
them and compared: in float32 on every non-negative pattern (all 2^31 of them,
+Inf and the NaNs included), in double on the 2^20 patterns each side of T,
the special values and 2^20 random non-negative patterns (sqrt is monotone,
so away from T both spellings are trivially the same).
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from codegen.paths import GENERATED as GEN
from symbolic.config import Config
from symbolic.guards import vp_sq_threshold
from tests.toolchains import require_tools

pytestmark = pytest.mark.sil

_DRIVER = r"""
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
static int differ_f(float q) { return (sqrtf(q) < %(vp_f)s) != (q < %(t_f)s); }
static int differ_d(double q) { return (sqrt(q) < %(vp_d)s) != (q < %(t_d)s); }
int main(void) {
    unsigned long long bad = 0;
    for (uint32_t u = 0; u <= 0x7fffffffu; ++u) { float q; memcpy(&q, &u, 4); bad += differ_f(q); }
    double t = %(t_d)s; uint64_t c; memcpy(&c, &t, 8);
    for (uint64_t d = 0; d < (1u << 21); ++d) { uint64_t u = c - (1u << 20) + d; double q; memcpy(&q, &u, 8); bad += differ_d(q); }
    static const double special[] = {0.0, 1e-300, 4.9e-324, 1.0, 1e300, INFINITY, NAN};
    for (unsigned i = 0; i < sizeof special / sizeof special[0]; ++i) bad += differ_d(special[i]);
    uint64_t s = 0x9e3779b97f4a7c15ull;
    for (long i = 0; i < (1L << 20); ++i) {
        double q; s ^= s << 13; s ^= s >> 7; s ^= s << 17;
        uint64_t u = s & 0x7fffffffffffffffull; memcpy(&q, &u, 8); bad += differ_d(q);
    }
    printf("%%llu\n", bad);
    return bad != 0;
}
"""  # noqa: E501 - C text (generated as written): one line of it is longer than 120


def _casadi_literal(x: float) -> str:
    """A constant as CasADi's code generator prints it (17 significant digits)."""
    return f"{x:.16e}"


def test_threshold_is_in_the_generated_c_and_both_spellings_agree(tmp_path):
    require_tools("gcc")
    vp_min = Config().options.vp_min
    t = vp_sq_threshold(vp_min)
    assert t is not None, "the default vp_min has an exact threshold (0.05: T = 0.0025)"
    lit = _casadi_literal(t)
    assert f"={lit};" in (GEN / "uuv_dsmc.c").read_text() and f"={lit}f;" in (GEN / "uuv_dsmc_f32.c").read_text()
    assert "sqrt(a" in (GEN / "uuv_dsmc.c").read_text()  # vp itself still has its root
    vp = _casadi_literal(vp_min)
    src = tmp_path / "vp_flag.c"
    src.write_text(_DRIVER % {"vp_f": vp + "f", "t_f": lit + "f", "vp_d": vp, "t_d": lit})
    exe = tmp_path / "vp_flag"
    subprocess.run(
        ["gcc", "-std=c99", "-O2", "-ffp-contract=off", str(src), "-o", str(exe), "-lm"],
        check=True,
        capture_output=True,
    )
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and run.stdout.strip() == "0", f"{run.stdout.strip()} values where the spellings differ"


def _least_double_reaching(vp_min: float) -> float:
    """The least double q with sqrt(q) >= vp_min, walked from vp_min^2 one ulp at a time."""
    q = vp_min * vp_min
    while np.sqrt(np.nextafter(q, 0.0)) >= vp_min:
        q = np.nextafter(q, 0.0)
    while np.sqrt(q) < vp_min:
        q = np.nextafter(q, np.inf)
    return float(q)


def _splits_float32(t: float, vp_min: float) -> bool:
    t32, c32 = np.float32(t), np.float32(vp_min)
    return bool(np.sqrt(t32) >= c32 and np.sqrt(np.nextafter(t32, np.float32(0))) < c32)


@pytest.mark.parametrize("vp_min", [0.05, 0.1, 0.5, 1.0, 0.3, 0.01, 0.07, 1e-3, 2.0])
def test_threshold_is_exact_where_given(vp_min):
    # T, where given, splits [0, inf) where sqrt crosses vp_min, in double and (as float32) in float32;
    # where float32's boundary is another number, no T is given and the root is kept.
    t = vp_sq_threshold(vp_min)
    least = _least_double_reaching(vp_min)
    if t is None:
        assert not _splits_float32(least, vp_min), vp_min
        return
    assert t == least and np.sqrt(t) >= vp_min and np.sqrt(np.nextafter(t, 0.0)) < vp_min
    assert _splits_float32(t, vp_min)
