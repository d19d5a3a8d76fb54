"""symbolic.guards.vp_sq_threshold against its definition, found by bisection; vp_below_min in both of its branches.

The singular flag tests vp < vp_min on q = xd_dot^2 + yd_dot^2 as q < T
(codegen emits T into both precisions' C). T must be the least double q >= 0
with sqrt(q) >= vp_min, and it serves the float32 C only if, rounded to
float32, it is float32's least such q too; otherwise there is no T (None) and
the law keeps sqrt(q) < vp_min. Here both least values are found
independently, by bisection over the bit patterns of the non-negative doubles
and floats (sqrt is correctly rounded, so monotone in q, and the patterns are
ordered like the values), for the default vp_min and 300 others.
tests/generated_c/test_vp_flag.py checks the compiled spellings of the default.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from symbolic.backend import NUMPY
from symbolic.guards import vp_below_min, vp_sq_threshold

pytestmark = pytest.mark.symbolic

_F32 = np.float32


def _least(reaches, hi: int) -> int:
    """The least bit pattern n in [0, hi] with reaches(n) (reaches is monotone and reaches(hi) holds)."""
    lo = 0
    while lo < hi:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if reaches(mid) else (mid + 1, hi)
    return lo


def least_double(vp_min: float) -> float:
    """The least double q >= 0 with sqrt(q) >= vp_min."""
    as_double = lambda n: float(np.array(n, dtype=np.int64).view(np.float64))  # noqa: E731
    return as_double(_least(lambda n: math.sqrt(as_double(n)) >= vp_min, 0x7FF0000000000000))


def least_float(vp_min: float) -> np.float32:
    """The least float32 q >= 0 with sqrtf(q) >= fl32(vp_min)."""
    c = _F32(vp_min)
    as_float = lambda n: np.array(n, dtype=np.int32).view(np.float32)[()]  # noqa: E731
    return as_float(_least(lambda n: np.sqrt(as_float(n)) >= c, 0x7F800000))


def expected_threshold(vp_min: float) -> float | None:
    t = least_double(vp_min)
    return t if _F32(t) == least_float(vp_min) else None


VP_MINS = [0.05, 0.5, 1.0, 2.0, 0.1, 1e-3] + list(
    np.exp(np.random.default_rng(5).uniform(math.log(1e-4), math.log(10.0), 300))
)


def test_threshold_is_the_least_square_reaching_vp_min_in_both_precisions():
    got = [vp_sq_threshold(v) for v in VP_MINS]
    want = [expected_threshold(v) for v in VP_MINS]
    bad = [(v, g, w) for v, g, w in zip(VP_MINS, got, want) if g != w]
    assert not bad, bad[:5]
    # Not vacuous: the default has its T (the double 0.0025, not 0.05^2), and both cases are common
    # (146 of the 306 have a T: for the others, float32 rounds T off float32's own least square).
    assert got[0] == 0.0025
    assert sum(g is None for g in got) >= 50 and sum(g is not None for g in got) >= 50


def _probe_squares(vp_min: float) -> np.ndarray:
    """q next to the threshold (both sides, the threshold itself), 0, +Inf, NaN and a spread of others."""
    t = least_double(vp_min)
    near = [t]
    for direction in (0.0, math.inf):
        q = t
        for _ in range(4):
            q = math.nextafter(q, direction)
            near.append(q)
    spread = list(vp_min**2 * np.exp(np.linspace(-5.0, 5.0, 41)))
    return np.array(near + spread + [0.0, math.inf, math.nan])


@pytest.mark.parametrize("has_threshold", [True, False])
def test_vp_below_min_is_sqrt_less_than_vp_min(has_threshold):
    vp_min = next(v for v in VP_MINS if (vp_sq_threshold(v) is not None) == has_threshold)
    q = _probe_squares(vp_min)
    got = np.asarray(vp_below_min(NUMPY, q, vp_min))
    want = np.sqrt(q) < vp_min  # NaN: False on both sides
    assert np.array_equal(got, want), (vp_min, q[got != want])
    assert got.any() and not got.all()
