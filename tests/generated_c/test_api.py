"""The generated C API on the host: same numbers as the law, status bits, errors that touch nothing."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

from codegen.precision import DOUBLE, PRECISIONS
from symbolic.config import Config
from symbolic.signals import FLAGS
from validation.host.api import ERROR_MASK, STATUS, CompiledApi, compile_api
from validation.host.sampling import random_inputs

pytestmark = pytest.mark.sil

OPTS = Config().options
GOOD = dict(eta=[1.0, 2.0, 0.3], nu=[1.0, 0.1, 0.05], ref=[0.0, 0.0, 1.0, 0.2, 0.01, 0.02], dt=0.01)
BIT_OF_FLAG = {
    "singular_guard": "SINGULAR_GUARD",
    "yaw_gain_low": "YAW_GAIN_LOW",
    "reverse": "REVERSE",
    "saturated": "SATURATED",
}


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return compile_api(build_dir=tmp_path_factory.mktemp("api"))


@pytest.fixture(params=PRECISIONS, ids=lambda p: p.name)
def api(lib, request):
    return CompiledApi(lib, request.param)


def _expected_bits(flags: np.ndarray) -> int:
    return sum(STATUS[BIT_OF_FLAG[n]] for n, f in zip(FLAGS, flags) if f != 0)


def test_double_api_is_the_step_status_function(lib, casadi_functions):
    # Bit-exact: the API copies inputs, runs uuv_dsmc_step_status (its body, copied into the API file) and copies
    # the results; the status bits are its flags.
    api = CompiledApi(lib, DOUBLE)
    fn = casadi_functions["step_status"]
    x = random_inputs(300, np.random.default_rng(3))
    for i in range(len(x)):
        eta, nu, ctrl, ref, dt = x.row(i)
        api.reset(ctrl)
        res = api.step(eta, nu, ref, float(dt[0]))
        ctrl_next, tau, flags = (np.asarray(o).ravel() for o in fn(eta, nu, ctrl, ref, dt))
        assert np.array_equal(res.tau, tau) and np.array_equal(api.ctrl, ctrl_next)
        assert res.status == _expected_bits(flags)
        assert api.state.steps == 1


@pytest.mark.parametrize("where, index", [("eta", 0), ("eta", 2), ("nu", 1), ("ref", 0), ("ref", 3), ("ref", 5)])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_refused_and_touches_nothing(api, where, index, bad):
    first = api.step(GOOD["eta"], GOOD["nu"], GOOD["ref"], GOOD["dt"])
    assert not first.status & ERROR_MASK
    args = {k: list(v) if isinstance(v, list) else v for k, v in GOOD.items()}
    args[where][index] = bad
    res = api.step(args["eta"], args["nu"], args["ref"], args["dt"])
    assert res.status == STATUS["ERR_INPUT"]
    assert res.state_after == res.state_before, "state changed on a refused step"
    assert np.array_equal(res.tau, first.tau), "output must be the last valid tau"


@pytest.mark.parametrize("dt", [0.0, -0.01, math.nan, math.inf, OPTS.dt_max * 1.5])
def test_dt_outside_range_is_refused(api, dt):
    res = api.step(GOOD["eta"], GOOD["nu"], GOOD["ref"], dt)
    assert res.status == STATUS["ERR_INPUT"] and res.state_after == res.state_before
    assert np.array_equal(res.tau, [0.0, 0.0])


@pytest.mark.parametrize("null", ["state", "meas", "ref", "out"])
def test_null_pointers_are_refused(api, null):
    res = api.step(GOOD["eta"], GOOD["nu"], GOOD["ref"], GOOD["dt"], null=null)
    assert res.status == STATUS["ERR_INPUT"] and res.state_after == res.state_before
    if null != "out":
        assert np.array_equal(res.tau, [0.0, 0.0])


def test_reverse_tracking_is_reported(api):
    # Heading opposite to the reference course (psi_d = atan2(0.2, 1)).
    eta = [1.0, 2.0, math.atan2(0.2, 1.0) + math.pi]
    res = api.step(eta, GOOD["nu"], GOOD["ref"], GOOD["dt"])
    assert res.status & STATUS["REVERSE"] and not res.status & ERROR_MASK


def test_zero_reference_speed_is_guarded(api):
    res = api.step(GOOD["eta"], GOOD["nu"], [0, 0, 0, 0, 0, 0], GOOD["dt"])
    assert res.status & STATUS["SINGULAR_GUARD"] and not res.status & ERROR_MASK
    assert np.all(np.isfinite(res.tau)) and np.all(np.isfinite(api.ctrl))


def test_saturation_clamps_and_stops_integration(api):
    # Far behind the reference the surge law pushes tau_u up: at the limit it
    # stays there and F1_hat stops adapting (anti-windup), while F2_hat goes on.
    eta, nu, ref = [-500.0, 5.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    # F1_hat below -tau_u makes -c1 (F1_hat + tau_u) in T1 (21) push outward
    # (inside its projection interval, so that only the anti-windup acts).
    ctrl0 = np.array([OPTS.tau_u_max, 0.0, -1500.0, 5.0, 0.0])
    api.reset(ctrl0)
    res = api.step(eta, nu, ref, 0.05)
    assert res.status & STATUS["SATURATED"] and not res.status & ERROR_MASK
    # Exact: 2000 and -1500 are floats in both precisions, the clamp returns
    # the limit itself and the anti-windup rate of F1_hat is exactly 0.
    assert res.tau[0] == OPTS.tau_u_max
    assert api.ctrl[2] == ctrl0[2], "F1_hat adapted while tau_u was held at its limit"
    assert api.ctrl[3] != ctrl0[3], "F2_hat should keep adapting"


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_yaw_saturation_clamps_and_stops_integration(api, sign):
    # The yaw axis like the surge one: tau_r held at +-tau_r_max by a T2 pointing
    # outward (a yaw rate of 2 rad/s against the limit's sign: -m33 re in (41)
    # dominates; F3_hat inside its projection bound, so only the anti-windup
    # can hold it), F3_hat stops adapting although its law's rate is not zero,
    # F2_hat (through rd) and the unsaturated surge axis go on.
    eta, nu, ref = [1.0, 2.0, 0.3], [1.0, 0.1, -sign * 2.0], [0.0, 0.0, 1.0, 0.2, 0.01, 0.02]
    ctrl0 = np.array([100.0, sign * OPTS.tau_r_max, -50.0, 5.0, -sign * 900.0])
    api.reset(ctrl0)
    res = api.step(eta, nu, ref, 0.05)
    assert res.status & STATUS["SATURATED"] and not res.status & ERROR_MASK
    # Exact: 1000 and 900 are floats in both precisions; the held rate is exactly 0.
    assert res.tau[1] == sign * OPTS.tau_r_max
    assert api.ctrl[4] == ctrl0[4], "F3_hat adapted while tau_r was held at its limit"
    assert api.ctrl[3] != ctrl0[3], "F2_hat should keep adapting"
    assert api.ctrl[0] != ctrl0[0] and api.ctrl[2] != ctrl0[2], "the surge axis is not saturated: it integrates"


@pytest.mark.parametrize("axis", [0, 1])
def test_an_input_at_its_limit_pulled_inward_integrates(api, axis):
    # Anti-windup holds only a rate that points outward: with the estimate
    # pulling the input back (F_hat far on the other side), the input leaves its
    # limit and its estimate adapts.
    eta, nu, ref = [1.0, 2.0, 0.3], [1.0, 0.1, 0.05], [0.0, 0.0, 1.0, 0.2, 0.01, 0.02]
    limit = (OPTS.tau_u_max, OPTS.tau_r_max)[axis]
    ctrl0 = np.array([100.0, 10.0, -50.0, 5.0, 0.0])
    ctrl0[axis] = limit
    ctrl0[2 + 2 * axis] = 3000.0  # -c1 (F1_hat + tau_u) (21) / -c2 (F3_hat + tau_r) (41) pull inward
    api.reset(ctrl0)
    res = api.step(eta, nu, ref, 0.05)
    assert not res.status & ERROR_MASK
    assert res.tau[axis] < limit, "a rate pointing inward must move the input off its limit"
    assert api.ctrl[2 + 2 * axis] != ctrl0[2 + 2 * axis]


# The domain's position bound, typed from the header's documentation (the oracle's copy), not from codegen.
POS_MAX = 1e7


@pytest.mark.parametrize("field", ["x", "y", "xd", "yd"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_position_beyond_pos_max_is_refused_also_where_the_error_is_small(api, field, sign):
    # One position 1e-3 beyond POS_MAX (float32 spacing there is 1 m), its partner
    # exactly at POS_MAX: x - xd = 1e4 m lies inside POS_ERR_MAX (1e5 m), so only the
    # position test itself can refuse it (the domain-edge test moves x and xd together).
    eta, ref = list(GOOD["eta"]), list(GOOD["ref"])
    where = {"x": (eta, 0, ref, 0), "y": (eta, 1, ref, 1), "xd": (ref, 0, eta, 0), "yd": (ref, 1, eta, 1)}
    vec, i, partner, j = where[field]
    vec[i], partner[j] = sign * POS_MAX * (1 + 1e-3), sign * POS_MAX
    api.reset([100.0, 10.0, -50.0, 20.0, 5.0])
    res = api.step(eta, GOOD["nu"], ref, GOOD["dt"])
    assert res.status == STATUS["ERR_INPUT"], f"{field} = {vec[i]:g} accepted: status {res.status:#x}"
    assert res.state_after == res.state_before
    # The partner alone at the bound is accepted: the refusal above is the beyond-bound position's.
    vec[i] = partner[j]
    assert not api.step(eta, GOOD["nu"], ref, GOOD["dt"]).status & ERROR_MASK


def test_init_sets_every_field_of_a_state_holding_garbage(api):
    # A state in static or stack memory holds anything before ctl_init: init must
    # write each field, not rely on zeroed memory (ctypes' structs start zeroed).
    ctypes.memset(ctypes.byref(api.state), 0x5A, ctypes.sizeof(api.state))
    api.reset()
    assert list(api.state.ctrl) == [0.0] * 5 and list(api.state.tau_last) == [0.0, 0.0]
    assert api.state.steps == 0 and api.state.status == 0  # UUV_DSMC_OK


@pytest.mark.parametrize("index", range(5))
def test_a_nan_in_the_state_gives_err_numeric_and_touches_nothing(api, index):
    # The header: ERR_NUMERIC "remains as a defence for a state written from outside
    # the API"; every guard keeps NaN, so a NaN in any one of tau_u, tau_r,
    # F1_hat..F3_hat reaches ctrl_next and each element of it must be tested.
    ctrl = [100.0, 10.0, -50.0, 20.0, 5.0]
    ctrl[index] = math.nan
    api.reset(ctrl)
    res = api.step(GOOD["eta"], GOOD["nu"], GOOD["ref"], GOOD["dt"])
    assert res.status == STATUS["ERR_NUMERIC"], f"NaN in ctrl[{index}]: status {res.status:#x}"
    assert res.state_after == res.state_before
    assert np.array_equal(res.tau, [0.0, 0.0]), "output must be the last valid tau (none yet: 0)"
