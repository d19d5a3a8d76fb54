"""The numeric promise of the C API: a NaN or overflow anywhere inside a step is an error bit, never a result.

The oracle is :func:`validation.host.trace.trace_step`: the step's CasADi
Function replayed instruction by instruction at the C's precision, each work
value checked. It sees a NaN where it is made, before any fmin/fmax clamp or
comparison could discard it, so it catches exactly the hole of issue 12
(the actuator clamp turned a NaN rate into +-limit and the step was accepted
with only SATURATED set). Inputs are inside the stated domain, so ERR_INPUT
does not get in the way; the non-finite values come from controller states
with huge estimates (a corrupted or never-projected state), both precisions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from codegen.precision import FLOAT32, PRECISIONS, by_prefix
from codegen.functions import step_status_function
from symbolic.config import Config
from validation.host.api import ERROR_MASK, STATUS, CompiledApi, compile_api
from validation.host.trace import trace_step

pytestmark = pytest.mark.sil

CFG = Config()
GOOD = dict(eta=[1.0, 2.0, 0.3], nu=[1.0, 0.1, 0.05], ref=[0.0, 0.0, 1.0, 0.2, 0.01, 0.02], dt=0.01)
DTYPE = {"uuv_dsmc": np.float64, "uuv_dsmc_f32": np.float32}
LOG10_MAX = {"uuv_dsmc": 308.25, "uuv_dsmc_f32": 38.5}  # log10 of DBL_MAX, FLT_MAX

SETTINGS = settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return compile_api(build_dir=tmp_path_factory.mktemp("api_numeric"))


@pytest.fixture(scope="module")
def step_fn():
    return step_status_function(CFG)


@pytest.fixture(scope="module", params=PRECISIONS, ids=lambda p: p.name)
def api(lib, request):
    return CompiledApi(lib, request.param)


def _real(api: CompiledApi, values) -> list[float]:
    return [api.real(v).value for v in values]


def test_issue_example_is_refused(lib):
    # Issue 12, verbatim: float32, after one good step, x = 1e20 used to give
    # status SATURATED, tau = (2000, 1000) and estimates near 1e15.
    api = CompiledApi(lib, FLOAT32)
    good = api.step(GOOD["eta"], GOOD["nu"], GOOD["ref"], GOOD["dt"])
    assert good.status & ERROR_MASK == 0
    res = api.step([1e20, 2.0, 0.3], GOOD["nu"], GOOD["ref"], GOOD["dt"])
    assert res.status & ERROR_MASK, f"accepted with status {res.status:#x}, tau {res.tau}"
    assert res.status & ~ERROR_MASK == 0
    assert res.state_after == res.state_before
    assert np.array_equal(res.tau, good.tau)


def _in_domain_inputs():
    # Ordinary magnitudes, well inside the header's domain (positions within
    # 50 m, speeds within 3 m/s): any trouble must come from the state.
    pos, vel = st.floats(-50, 50), st.floats(-3, 3)
    eta = st.tuples(pos, pos, st.floats(-10, 10))
    nu = st.tuples(vel, st.floats(-1, 1), st.floats(-1, 1))
    ref = st.tuples(pos, pos, vel, vel, st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
    return st.tuples(eta, nu, ref, st.floats(1e-3, 1.0))


def _huge_states(prefix: str):
    # tau inside its limits (a clamped integrator), estimates log-uniform up to
    # the type's largest finite value: overflow is reached inside the law.
    # Half of them within two decades of the largest value (where overflow
    # lives), half anywhere: Hypothesis favours small exponents otherwise.
    top = LOG10_MAX[prefix]
    mag = st.one_of(st.floats(top - 2.0, top), st.floats(0.0, top)).map(lambda e: 10.0**e)
    est = st.tuples(mag, st.booleans()).map(lambda t: t[0] if t[1] else -t[0])
    lim_u, lim_r = CFG.options.tau_u_max, CFG.options.tau_r_max
    return st.tuples(st.floats(-lim_u, lim_u), st.floats(-lim_r, lim_r), est, est, est)


def _check(api: CompiledApi, step_fn, ctrl, eta, nu, ref, dt) -> tuple[bool, int]:
    """One API step against the replay oracle; returns (non-finite inside, status)."""
    ctrl = _real(api, ctrl)
    if not all(map(math.isfinite, ctrl)):
        return False, -1
    api.reset(ctrl)
    tau_last = list(api.state.tau_last)
    res = api.step(eta, nu, ref, dt)
    args = [_real(api, eta), _real(api, nu), ctrl, _real(api, ref), _real(api, [dt])]
    tr = trace_step(step_fn, args, DTYPE[api.prefix])
    assert not res.status & STATUS["ERR_INPUT"], f"in-domain input refused: {res.status:#x}"
    if tr.nonfinite:
        assert res.status & STATUS["ERR_NUMERIC"], (
            f"non-finite value at instruction {tr.first_bad} inside the step, accepted with status "
            f"{res.status:#x}, tau {res.tau}, state {api.ctrl}"
        )
    if res.status & ERROR_MASK:
        assert tr.nonfinite, f"ERR_NUMERIC without a non-finite value inside the step: {res.status:#x}"
        assert res.status & ~ERROR_MASK == 0
        assert res.state_after == res.state_before, "state changed on a refused step"
        assert list(res.tau) == tau_last, "output is not the last valid tau"
    else:
        # Accepted: finite and within the limits. (Values are not compared with
        # the replay: NumPy's sin/cos may differ from libm's by an ulp, which
        # huge estimates amplify; tests/generated_c/test_api.py compares the
        # values bit for bit with the CasADi Function.)
        assert np.all(np.isfinite(api.ctrl)) and np.all(np.isfinite(res.tau))
        assert abs(res.tau[0]) <= CFG.options.tau_u_max and abs(res.tau[1]) <= CFG.options.tau_r_max
    return tr.nonfinite, res.status


@pytest.mark.parametrize("prefix", ["uuv_dsmc", "uuv_dsmc_f32"])
def test_nonfinite_inside_the_step_is_err_numeric(lib, step_fn, prefix):
    api = CompiledApi(lib, by_prefix(prefix))
    seen = {"nonfinite": 0, "finite": 0}

    @SETTINGS
    @given(ctrl=_huge_states(prefix), inputs=_in_domain_inputs())
    def run(ctrl, inputs):
        bad, _ = _check(api, step_fn, ctrl, *inputs)
        seen["nonfinite" if bad else "finite"] += 1

    run()
    # Not vacuous: the sample contains both kinds of step (counts from the fixed, derandomized sample).
    assert seen["nonfinite"] >= 10 and seen["finite"] >= 10, seen


@pytest.mark.parametrize(
    "prefix, ctrl",
    [
        # Found by the replay: a NaN born inside the step and then clamped
        # away (status was SATURATED | REVERSE, the step accepted).
        ("uuv_dsmc_f32", [1446.7169, -134.7491, 33404188672.0, 1.777871245383962e38, -6.415592998086371e36]),
        # Double: an estimate near DBL_MAX overflows the same way.
        ("uuv_dsmc", [0.0, 0.0, 1.7e308, 1.7e308, -1.7e308]),
    ],
)
def test_nan_hidden_by_the_clamp_is_caught(lib, step_fn, prefix, ctrl):
    api = CompiledApi(lib, by_prefix(prefix))
    eta, nu = (
        [23.008591447430234, -6.930421321372705, -1.7697379637548067],
        [0.9113186827035245, 0.8919743150212613, 0.6086157618103931],
    )
    ref = [
        -21.479822562798255,
        -27.189424363846282,
        1.6298727671296023,
        1.2307708766207401,
        0.36360174625480024,
        -0.35363838904110567,
    ]
    bad, status = _check(api, step_fn, ctrl, eta, nu, ref, 0.0017833562429684093)
    assert bad and status == STATUS["ERR_NUMERIC"], f"{status:#x}"
