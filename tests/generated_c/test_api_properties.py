"""Bad input, hard: property-based tests of the compiled C API (both precisions) on the host.

Hypothesis drives ``*_ctl_step`` with plain values (dt over (0, DT_MAX]), in
half of the draws as they are (inside the domain: accepted steps), in the
other half with one to three of the 13 inputs (measurement, reference, dt)
replaced by extreme finite numbers, NaN, Inf, denormals or signed zeros, from
random finite states.
Derandomized (the same examples every run) and without deadlines; 400
examples per precision and property keep the file at a few seconds.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from codegen.precision import PRECISIONS, by_prefix
from symbolic.config import Config
from validation.host.api import ERROR_MASK, STATUS, CompiledApi, compile_api, in_domain

pytestmark = pytest.mark.sil

OPTS = Config().options
# The documented API contract (uuv_dsmc_status.h, docs/testing.md): dt in (0, DT_MAX], DT_MAX = 1 s.
DT_MAX = 1.0
FLT_MAX, FLT_MIN, DBL_MAX, DBL_MIN = (
    3.4028234663852886e38,
    1.1754943508222875e-38,
    1.7976931348623157e308,
    2.2250738585072014e-308,
)
SPECIAL = [
    0.0,
    -0.0,
    math.nan,
    -math.nan,
    math.inf,
    -math.inf,
    5e-324,
    -5e-324,
    DBL_MIN,
    1e-40,
    -1.4e-45,
    FLT_MIN,
    -FLT_MIN,
    FLT_MAX,
    -FLT_MAX,
    3.5e38,
    1e19,
    -1e20,
    1e30,
    -1e200,
    DBL_MAX,
    -DBL_MAX,
]
# Plain ranges per input: x y psi u v r | xd yd xd_dot yd_dot xd_ddot yd_ddot | dt.
PLAIN = [50, 50, 10, 3, 1, 1, 50, 50, 3, 3, 0.5, 0.5]

hard_value = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),  # anything, incl. NaN payloads
    st.floats(min_value=-1e-30, max_value=1e-30, allow_subnormal=True),  # tiny and denormal
    st.tuples(st.floats(min_value=1e6, max_value=DBL_MAX), st.booleans()).map(
        lambda t: t[0] if t[1] else -t[0]
    ),  # huge
)
# dt over the whole accepted interval (0, DT_MAX], as float32 values (width=32): the same period in both
# precisions; a double below float32's least subnormal would reach the float32 API as 0, outside.
plain_inputs = st.tuples(*[st.floats(-p, p) for p in PLAIN], st.floats(0.0, DT_MAX, exclude_min=True, width=32))
# Finite positions whose squares overflow inside the law (E = sqrt(1 + xe^2 + ye^2)):
# 1e30 for float32, 1e200 for double, outside the stated domain (ERR_INPUT).
# Drawn as their own family (a quarter of the corruptions) so that these
# inputs are reached whatever order a Hypothesis release draws the others in.
beyond_range = st.sampled_from([1e30, 1e200]).flatmap(
    lambda far: st.tuples(st.integers(0, 1), st.booleans()).map(lambda t: [(t[0], far if t[1] else -far)])
)
# Half of the draws leave the plain inputs alone (inside the domain, so the step is accepted and the
# law runs: the accepted path is fuzzed at least as much as the refusals); test_strategies_reach_every_outcome
# counts and prints the accepted steps.
corrupted = st.one_of(*[st.lists(st.tuples(st.integers(0, 12), hard_value), min_size=1, max_size=3)] * 3, beyond_range)
corruptions = st.one_of(st.just([]), corrupted)
finite_state = st.lists(st.floats(-3000.0, 3000.0), min_size=7, max_size=7)  # ctrl[5], tau_last[2]

SETTINGS = settings(max_examples=400, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return compile_api(build_dir=tmp_path_factory.mktemp("api_props"))


@pytest.fixture(scope="module", params=PRECISIONS, ids=lambda p: p.name)
def api(lib, request):
    return CompiledApi(lib, request.param)


def _inputs(plain, corrupt):
    x = list(plain)
    for i, v in corrupt:
        x[i] = v
    return x[0:3], x[3:6], x[6:12], x[12]


def _as_real(api: CompiledApi, v: float) -> float:
    """The value the C function receives (float32: rounded, out of range -> +-Inf)."""
    return api.real(v).value


def _set_state(api: CompiledApi, state) -> None:
    api.reset(state[:5])
    api.state.tau_last[0], api.state.tau_last[1] = state[5], state[6]


def _check_step(api: CompiledApi, eta, nu, ref, dt):
    """One ctl_step and every property that must hold after it; returns its status."""
    before = api.State.from_buffer_copy(api.state_bytes())
    res = api.step(eta, nu, ref, dt)
    s = res.status
    received = [_as_real(api, v) for v in (*eta, *nu, *ref)]
    bad_input = not in_domain(api.real, eta, nu, ref, dt)

    assert np.all(np.isfinite(res.tau)), f"non-finite output {res.tau} (status {s:#x})"
    assert bool(s & STATUS["ERR_INPUT"]) == bad_input, f"status {s:#x}, inputs {received}, dt {dt}"
    if s & ERROR_MASK:
        assert s & ~ERROR_MASK == 0, f"condition bits with an error: {s:#x}"
        assert res.state_after == res.state_before, "state changed on a refused step"
        assert np.array_equal(res.tau, before.tau_last[:]), "output is not the last valid tau"
        if s & STATUS["ERR_NUMERIC"]:
            assert not bad_input  # ERR_NUMERIC only for finite inputs the law could not handle
        return s
    after = api.state
    assert all(math.isfinite(c) for c in after.ctrl), f"non-finite state after an accepted step: {after.ctrl[:]}"
    assert list(res.tau) == after.ctrl[:2] == after.tau_last[:]
    assert abs(res.tau[0]) <= OPTS.tau_u_max and abs(res.tau[1]) <= OPTS.tau_r_max
    at_limit = abs(res.tau[0]) >= _as_real(api, OPTS.tau_u_max) or abs(res.tau[1]) >= _as_real(api, OPTS.tau_r_max)
    assert bool(s & STATUS["SATURATED"]) == at_limit
    assert after.steps == before.steps + 1 and after.status == s
    return s


@SETTINGS
@given(state=finite_state, plain=plain_inputs, corrupt=corruptions)
def test_one_step_from_any_finite_state(api, state, plain, corrupt):
    _set_state(api, state)
    _check_step(api, *_inputs(plain, corrupt))


@SETTINGS
@given(state=finite_state, plain=plain_inputs, corrupt=corruptions)
def test_same_call_same_result(api, state, plain, corrupt):
    # No hidden state (no static mutable data): the same call from the same state gives the same bytes.
    args = _inputs(plain, corrupt)
    _set_state(api, state)
    first = api.step(*args)
    _set_state(api, state)
    second = api.step(*args)
    assert first.status == second.status and first.state_after == second.state_after
    assert first.tau.tobytes() == second.tau.tobytes()


@settings(max_examples=60, deadline=None, derandomize=True)
@given(steps=st.lists(st.tuples(plain_inputs, corruptions), min_size=5, max_size=40))
def test_sequences_never_corrupt_the_state(api, steps):
    # A controller run through bad stretches: after every accepted step the
    # state is finite, refused steps leave it alone, and steps counts accepts.
    api.reset()
    accepted = 0
    for plain, corrupt in steps:
        s = _check_step(api, *_inputs(plain, corrupt))
        accepted += not s & ERROR_MASK
    assert api.state.steps == accepted


@pytest.mark.parametrize("prefix, far", [("uuv_dsmc_f32", 1e20), ("uuv_dsmc", 1e200), ("uuv_dsmc", 1.0000001e7)])
def test_finite_inputs_beyond_the_domain_give_err_input(lib, prefix, far):
    # 1e20 m is a float32, but its square in sqrt(1 + xe^2 + ye^2) overflows
    # (likewise 1e200 in double): refused as outside the stated domain
    # (POS_MAX = 1e7 m) before any arithmetic, state untouched, last valid output.
    # Before issue 12 the float32 step was accepted with tau clamped to the limits.
    api = CompiledApi(lib, by_prefix(prefix))
    good = api.step([1.0, 2.0, 0.3], [1.0, 0.1, 0.05], [0, 0, 1, 0.2, 0.01, 0.02], 0.01)
    assert good.status & ERROR_MASK == 0
    res = api.step([far, -far, 0.3], [1.0, 0.1, 0.05], [0, 0, 1, 0.2, 0.01, 0.02], 0.01)
    assert res.status == STATUS["ERR_INPUT"]
    assert res.state_after == res.state_before and np.array_equal(res.tau, good.tau)


def _outcomes(api: CompiledApi) -> tuple[int, int, int, int]:
    """(status bits seen, calls, calls inside the domain, accepted steps) over the properties' 400 draws."""
    seen, calls, inside, accepted = 0, 0, 0, 0

    @SETTINGS  # the settings of the properties above: the same 400 draws
    @given(state=finite_state, plain=plain_inputs, corrupt=corruptions)
    def collect(state, plain, corrupt):
        nonlocal seen, calls, inside, accepted
        _set_state(api, state)
        args = _inputs(plain, corrupt)
        s = api.step(*args).status
        calls += 1
        inside += in_domain(api.real, *args)
        accepted += s & ERROR_MASK == 0
        seen |= s

    collect()
    return seen, calls, inside, accepted


def test_strategies_reach_every_outcome(lib):
    # The generators are not vacuous: over a fixed sample they produce
    # accepted steps, refused inputs, saturation and the guard. (ERR_NUMERIC
    # needs a state outside the box now that the domain refuses overflowing
    # inputs: tests/generated_c/test_api_numeric.py.)
    for precision in PRECISIONS:
        prefix = precision.prefix
        seen, calls, inside, accepted = _outcomes(CompiledApi(lib, precision))
        print(f"{prefix}: {calls} calls, {inside} inside the domain, {accepted} accepted steps")
        for name in ("ERR_INPUT", "SATURATED", "SINGULAR_GUARD"):
            assert seen & STATUS[name], (prefix, name)
        # The weighting: at least half the calls inside the domain, and accepted (states of
        # |ctrl| <= 3000 can leave the box, where ERR_NUMERIC is legal: hence accepted <= inside).
        assert inside >= calls / 2 and accepted >= calls / 2, (prefix, calls, inside, accepted)


def _next_above(api: CompiledApi, x: float) -> float:
    """The smallest value of the API's precision above x."""
    if api.real is ctypes.c_float:
        return float(np.nextafter(np.float32(x), np.float32(np.inf)))
    return math.nextafter(x, math.inf)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(state=finite_state, plain=plain_inputs, at_limit=st.booleans())
def test_dt_at_dt_max_is_accepted_and_just_above_refused(api, state, plain, at_limit):
    # The boundary of (0, DT_MAX] itself, not only values far outside it: DT_MAX
    # is a step, the next representable period above it is refused.
    eta, nu, ref, _ = _inputs(plain, [])
    dt = DT_MAX if at_limit else _next_above(api, DT_MAX)
    _set_state(api, state)
    s = _check_step(api, eta, nu, ref, dt)
    if at_limit:
        assert not s & STATUS["ERR_INPUT"], f"dt = DT_MAX refused: {s:#x}"
    else:
        assert s == STATUS["ERR_INPUT"], f"dt = {dt!r} > DT_MAX accepted: {s:#x}"


@pytest.mark.parametrize("dt", [5e-324, 1e-45])
def test_smallest_positive_dt_is_accepted(lib, dt):
    # (0, DT_MAX] is open at 0 only: the smallest positive period of each precision is a step.
    for prefix in ("uuv_dsmc", "uuv_dsmc_f32"):
        api = CompiledApi(lib, by_prefix(prefix))
        if prefix == "uuv_dsmc_f32" and dt < 1e-45:
            continue  # rounds to 0 in float: refused, as test_one_step_from_any_finite_state checks
        res = api.step([1.0, 2.0, 0.3], [1.0, 0.1, 0.05], [0, 0, 1, 0.2, 0.01, 0.02], dt)
        assert res.status & ERROR_MASK == 0, (prefix, dt, res.status)
