"""Invariant of the C state (both precisions): from inside the box, one ctl_step ends inside it, or refuses.

The box is the header's: |tau_u| <= TAU_U_MAX, |tau_r| <= TAU_R_MAX,
|F_i_hat| <= F<i>_HAT_MAX. States are drawn inside it, with a third of the
coordinates exactly on a bound (where the projection and the actuator clamp
act), inputs are the plain and corrupted inputs of the API property tests,
and dt up to DT_MAX so that a step can cross a bound from well inside.
No tolerance: the bounds are exact in both precisions (2000, 1000) and the
clamp writes the bound itself.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from codegen.precision import DOUBLE, PRECISIONS
from symbolic.config import Config
from validation.host.api import ERROR_MASK, CompiledApi, compile_api
from validation.host.sil import GENERATED

from .test_api_properties import SETTINGS, _inputs, corruptions, plain_inputs

pytestmark = pytest.mark.sil

OPTS = Config().options
BOX = np.array([OPTS.tau_u_max, OPTS.tau_r_max, OPTS.F1_hat_max, OPTS.F2_hat_max, OPTS.F3_hat_max])
NAMES = ("TAU_U_MAX", "TAU_R_MAX", "F1_HAT_MAX", "F2_HAT_MAX", "F3_HAT_MAX")


def _coordinate(b: float):
    return st.one_of(st.sampled_from([b, -b]), st.floats(-b, b), st.floats(-b, b))


box_state = st.tuples(*[_coordinate(float(b)) for b in BOX])
long_dt = st.floats(1e-3, OPTS.dt_max)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return compile_api(build_dir=tmp_path_factory.mktemp("state_box"))


@pytest.fixture(scope="module", params=PRECISIONS, ids=lambda p: p.name)
def api(lib, request):
    return CompiledApi(lib, request.param)


@pytest.mark.parametrize("prefix", ["uuv_dsmc", "uuv_dsmc_f32"])
def test_box_constants_in_the_api_header(prefix):
    text = (GENERATED / f"{prefix}_api.h").read_text()
    up = prefix.upper()
    for name, b in zip(NAMES, BOX):
        m = re.search(rf"#define {up}_{name} ([0-9.e+]+)f? ", text)
        assert m and float(m.group(1)) == b, name
    assert f"#define {up}_STATE_BOXED 1" in text


def _step_in_box(api: CompiledApi, state, eta, nu, ref, dt) -> int:
    api.reset(list(state))
    before = api.state_bytes()
    res = api.step(eta, nu, ref, dt)
    if res.status & ERROR_MASK:
        assert res.state_after == before, "state changed on a refused step"
    else:
        c = api.ctrl
        assert np.all(np.abs(c) <= BOX), f"left the box: {c} from {state} (status {res.status:#x})"
    return res.status


@SETTINGS
@given(state=box_state, plain=plain_inputs, corrupt=corruptions, dt=long_dt)
def test_one_step_from_inside_the_box_stays_inside(api, state, plain, corrupt, dt):
    eta, nu, ref, _ = _inputs(plain, corrupt)
    _step_in_box(api, state, eta, nu, ref, dt)


def test_at_a_bound_the_outward_estimate_stays_and_the_inward_moves(api):
    # The deterministic counterpart of the property: F1_hat on +F1_HAT_MAX,
    # tau_u = -1990 N (so S1 (15) is about c1 ue + xe/m11), reference along x at
    # vp = 1 m/s, vehicle at rest: xe = +30 m gives ue = -1 + k1 xe/E ~ +0.7 m/s,
    # F1_hat_dot = ue + c1 S1 > 0 (outward: held); xe = -30 m gives ~ -2.7 m/s (inward: moves).
    b = OPTS.F1_hat_max
    ref = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    for x, outward in ((30.0, True), (-30.0, False)):
        api.reset([-1990.0, 0.0, b, 0.0, 0.0])
        s = api.step([x, 0.0, 0.0], [0.0, 0.0, 0.0], ref, 0.5).status
        assert not s & ERROR_MASK
        F1 = api.ctrl[2]
        assert (F1 == b) if outward else (F1 < b - 0.5), (x, F1)


def test_without_projection_steps_leave_the_box(tmp_path):
    # The property is not vacuous: the same law exported with projection off
    # leaves the box from about half of such draws (measured 1591 of 3000).
    from codegen.export import export

    export(Config().with_options(projection=False), tmp_path / "off")
    api = CompiledApi(compile_api(tmp_path / "off", tmp_path / "build"), DOUBLE)
    rng = np.random.default_rng(1)
    left = 0
    for _ in range(200):
        state = rng.uniform(-1, 1, 5) * BOX
        on_bound = rng.random(5) < 1 / 3
        state[on_bound] = np.sign(state[on_bound]) * BOX[on_bound]
        api.reset(list(state))
        eta = list(rng.uniform(-50, 50, 3))
        nu = list(rng.uniform(-1, 1, 3) * [3, 1, 1])
        ref = list(rng.uniform(-1, 1, 6) * [50, 50, 3, 3, 0.5, 0.5])
        res = api.step(eta, nu, ref, float(rng.uniform(1e-3, OPTS.dt_max)))
        left += not res.status & ERROR_MASK and bool(np.any(np.abs(api.ctrl) > BOX))
    assert left > 20, left
