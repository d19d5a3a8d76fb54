"""References: analytic derivatives are the derivatives, the Dubins geometry is the documented one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from validation.sim.references import (
    DUBINS_PATH,
    REFERENCES,
    Arc,
    Line,
    Reference,
    SegmentPath,
    get_reference,
    register,
)

pytestmark = pytest.mark.closedloop


def _away_from_joints(ref: Reference, n: int, rng) -> np.ndarray:
    t = rng.uniform(1.0, ref.duration - 1.0, n)
    for j in ref.joints:
        t = t[np.abs(t - j) > 1e-3]
    return t


@pytest.mark.parametrize("name", list(REFERENCES))
def test_derivatives_match_central_differences(name, rng):
    # Central differences with h = 1e-3 s: truncation error h^2/6 |f'''| <= 1e-7 * 1e-4
    # for these slow references (|d^3| <= 1e-4), rounding 1e-16 * 100 m / 1e-3 s = 1e-11.
    # 1e-8 is far above both and far below any wrong factor (derivatives are O(1e-2..1)).
    ref = get_reference(name)
    t = _away_from_joints(ref, 200, rng)
    h = 1e-3
    d, dp, dm = ref.derivatives(t), ref.derivatives(t + h), ref.derivatives(t - h)
    for order in range(3):
        fd = (dp[order] - dm[order]) / (2 * h)
        assert np.max(np.abs(fd - d[order + 1])) < 1e-8, f"order {order + 1}"


def test_circle_and_sinusoid_are_the_papers(rng):
    t = rng.uniform(0, 800, 50)
    c = get_reference("circle").ref(t)
    assert np.allclose(c[:, 0], 100 * np.sin(0.01 * t)) and np.allclose(c[:, 1], 100 * np.cos(0.01 * t))
    s = get_reference("sinusoid").ref(t)
    assert np.allclose(s[:, 0], t) and np.allclose(s[:, 1], 100 * np.sin(0.01 * t))
    assert get_reference("circle").duration == 600 and get_reference("sinusoid").duration == 800


def test_dubins_geometry_and_joints():
    ref = get_reference("dubins")
    assert ref.duration == 600
    t1, t2 = ref.joints
    assert t2 == pytest.approx(400.0, abs=1e-9), "the arc-to-line switch of Fig. 5 is at 400 s"
    assert t1 == pytest.approx(400 - 50 * math.pi)
    r = ref.ref(np.array([0.0, t1, t2, 600.0]))
    assert np.allclose(r[0, :4], [0, 100, 1, 0])  # start (0, 100), heading east at 1 m/s
    assert np.allclose(r[1, :2], [t1, 100])
    assert np.allclose(r[2, :4], [t1 + 100, 0, 0, -1])  # after the right turn: heading south
    assert np.allclose(r[3, :2], [t1 + 100, -200])
    assert np.allclose(ref.speed(np.linspace(0, 600, 1001)), 1.0)


def test_dubins_joints_continuous_in_position_and_velocity_acceleration_jumps():
    ref = get_reference("dubins")
    eps = 1e-9
    for j, turning_after in zip(ref.joints, (True, False)):
        before, after = ref.ref(j - eps)[0], ref.ref(j)[0]
        # Continuous: over eps the position moves by V eps = 1e-9 m and the
        # velocity by a eps = 1e-11 m/s; 1e-8 allows that plus rounding of
        # positions of ~300 m (3e-14), and a jump of any real size fails.
        assert np.allclose(before[:4], after[:4], rtol=0, atol=1e-8)
        # |acceleration| = V^2 / R = 0.01 m/s^2 on the arc, 0 on the lines; right-continuous.
        a_before, a_after = np.hypot(*before[4:6]), np.hypot(*after[4:6])
        assert (a_before, a_after) == pytest.approx((0.0, 0.01) if turning_after else (0.01, 0.0), abs=1e-12)


def test_segment_path_closes_a_loop():
    # Four quarter turns of a left-turning square with rounded corners returns to the start.
    p = SegmentPath((0.0, 0.0), 0.3, tuple(x for _ in range(4) for x in (Line(10.0), Arc(5.0, math.pi / 2))), 2.0)
    end = p.derivatives(np.array([p.duration]))
    # 1e-9 m: eight segments summed in double on 10 m scales round at ~1e-14.
    assert np.allclose(end[0, :, 0], [0, 0], atol=1e-9) and np.allclose(
        end[1, :, 0], [2 * math.cos(0.3), 2 * math.sin(0.3)]
    )
    assert DUBINS_PATH.duration == pytest.approx(600.0)


def test_registry():
    with pytest.raises(ValueError, match="already registered"):
        register("circle", lambda: get_reference("circle"))
    with pytest.raises(ValueError, match="known: circle"):
        get_reference("nope")
