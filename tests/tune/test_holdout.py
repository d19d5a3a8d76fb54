"""validation.tune.holdout: the targets compare a run's peak tau with the limit its precision's C holds."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.export import export
from codegen.precision import FLOAT32
from symbolic.config import Config
from validation.host.api import CompiledApi, compile_api
from validation.tune.holdout import Summary, enforced_limit, targets

pytestmark = pytest.mark.closedloop

LIMIT = 52.7  # N m: not a float32 number; the float32 C clamps at the float nearest it, above it


def _summary(peak_tau_r: float) -> Summary:
    return Summary(
        runs=1,
        e_median=0.1,
        e_p95=0.2,
        converged=1.0,
        reversed=0.0,
        nonfinite=0.0,
        peak_tau_u=1.0,
        peak_tau_r=peak_tau_r,
        tv_tau_u_per_s=1.0,
        tv_tau_r_per_s=1.0,
        saturated=0.0,
    )


@pytest.fixture(scope="module")
def clamped_tau_r(tmp_path_factory) -> float:
    """|tau_r| of the float32 C at its limit: a step from tau_r at the limit with a large heading error."""
    out = tmp_path_factory.mktemp("limit")
    cfg = Config().with_options(tau_r_max=LIMIT)
    export(cfg, out / "generated")
    api = CompiledApi(compile_api(out / "generated", out / "build"), FLOAT32, cfg)
    peak = 0.0
    for sign in (1.0, -1.0):
        api.reset([0.0, sign * LIMIT, 0.0, 0.0, 0.0])
        for _ in range(20):  # 2 s at 0.1 s: the yaw law drives tau_r onto the clamp within it
            res = api.step([0.0, 0.0, 2.5], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], 0.1)
            peak = max(peak, abs(float(res.tau[1])))
    return peak


def test_a_float32_run_at_its_limit_meets_the_peak_target(clamped_tau_r):
    assert clamped_tau_r > LIMIT  # the case of issue 25: 52.700000763 > 52.7, so a double comparison misfires
    assert clamped_tau_r == enforced_limit(LIMIT)
    peak = {t.name: t for t in targets(_summary(1.0), _summary(clamped_tau_r), 2000.0, LIMIT)}["peak abs(tau_r) [N m]"]
    assert peak.met


def test_a_peak_beyond_the_float32_limit_still_fails(clamped_tau_r):
    over = float(np.nextafter(np.float32(clamped_tau_r), np.float32(np.inf)))  # one float32 step beyond the clamp
    peak = {t.name: t for t in targets(_summary(1.0), _summary(over), 2000.0, LIMIT)}["peak abs(tau_r) [N m]"]
    assert not peak.met
    assert enforced_limit(1000.0) == 1000.0  # a float32 number is its own limit
