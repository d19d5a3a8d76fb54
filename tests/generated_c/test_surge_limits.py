"""Asymmetric surge limits (issue 25, ``[options] tau_u_min``) through the compiled C API of an export.

The twin-thruster case of the issue, +239 N ahead and -133 N astern, exported into a
temporary folder (never generated/) and built for both precisions: the clamp holds
tau_u in [tau_u_min, tau_u_max] exactly, SATURATED is "at either limit", and the
anti-windup holds tau_u and F1_hat at the astern bound while the law pushes past it.
A vehicle that cannot reverse (tau_u_min = 0) and the forward supervisor's approach
mode (its own clamp of the commands) are checked the same way.
"""

from __future__ import annotations

import numpy as np
import pytest

from codegen.export import export
from codegen.precision import PRECISIONS
from symbolic.config import Config, Options
from symbolic.signals import state_box
from tests.generated_c.test_options import _inputs
from validation.host.api import ERROR_MASK, STATUS, CompiledApi, compile_api

pytestmark = pytest.mark.sil

TWIN = Config(options=Options(tau_u_max=239.0, tau_u_min=-133.0))
CONFIGS = {
    "twin": TWIN,
    "no_reverse": Config(options=Options(tau_u_max=239.0, tau_u_min=0.0)),
    "twin_forward": Config(options=Options(tau_u_max=239.0, tau_u_min=-133.0, forward=True)),
}
# A vehicle 50 m ahead of a reference moving at 1 m/s, itself at 3 m/s: the surge law brakes, tau_u falls.
BRAKE = {"eta": [50.0, 0.0, 0.0], "nu": [3.0, 0.0, 0.0], "ref": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]}
# 500 m behind it at rest: the surge law pushes ahead.
PUSH = {"eta": [-500.0, 5.0, 0.0], "nu": [0.0, 0.0, 0.0], "ref": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    cache: dict[str, object] = {}

    def get(name: str):
        if name not in cache:
            d = tmp_path_factory.mktemp(name)
            export(CONFIGS[name], d / "c")
            cache[name] = compile_api(d / "c", d / "api")
        return cache[name]

    return get


def _as_real(api: CompiledApi, x: float) -> float:
    """x as the precision's C constant holds it (float32: rounded to nearest, as the compiler rounds the literal)."""
    return float(api.real(x).value)


def _drive(api: CompiledApi, steps: int, eta, nu, ref, dt: float = 0.05):
    """(tau_u, status, F1_hat) after each of ``steps`` calls with the same measurement and reference."""
    out = []
    for _ in range(steps):
        res = api.step(eta, nu, ref, dt)
        assert not res.status & ERROR_MASK
        out.append((res.tau[0], res.status, api.ctrl[2]))
    return out


@pytest.mark.parametrize("precision", PRECISIONS, ids=lambda p: p.name)
def test_reverse_demand_is_clamped_at_tau_u_min_and_held(built, precision):
    api = CompiledApi(built("twin"), precision, TWIN)
    lo = _as_real(api, -133.0)
    run = _drive(api, 60, **BRAKE)
    taus = np.array([t for t, _, _ in run])
    # Never below the astern limit, and the limit itself reached: the clamp returns the constant exactly.
    assert taus.min() == lo and np.all(taus >= lo)
    first = int(np.argmax(taus == lo))
    assert first > 0, "the first step from ctl_init's 0 should not reach the limit (it would not test the approach)"
    for k, (tau, status, _) in enumerate(run):
        assert bool(status & STATUS["SATURATED"]) == (tau == lo), (k, tau, hex(status))
    # Anti-windup: at the bound with T1 pointing further astern, tau_u stays exactly at it and F1_hat stops adapting
    # (every later step is held: the same measurement keeps the law pushing outward).
    assert np.all(taus[first:] == lo)
    f1 = np.array([f for _, _, f in run])
    assert np.all(f1[first + 1 :] == f1[first]), "F1_hat adapted while tau_u was held at tau_u_min"
    # ... and the integrated state is the output: the state holds the bound, not a wound-up value beyond it.
    assert api.ctrl[0] == lo


@pytest.mark.parametrize("precision", PRECISIONS, ids=lambda p: p.name)
def test_ahead_demand_is_clamped_at_tau_u_max(built, precision):
    api = CompiledApi(built("twin"), precision, TWIN)
    hi = _as_real(api, 239.0)
    run = _drive(api, 40, **PUSH)
    taus = np.array([t for t, _, _ in run])
    assert taus.max() == hi and np.all(taus <= hi)
    for tau, status, _ in run:
        assert bool(status & STATUS["SATURATED"]) == (tau == hi)


@pytest.mark.parametrize("precision", PRECISIONS, ids=lambda p: p.name)
def test_a_vehicle_that_cannot_reverse_stops_at_zero(built, precision):
    cfg = CONFIGS["no_reverse"]
    api = CompiledApi(built("no_reverse"), precision, cfg)
    run = _drive(api, 20, **BRAKE)
    for tau, status, _ in run:
        assert tau == 0.0 and status & STATUS["SATURATED"]  # braking asked, none available: reported every step


@pytest.mark.parametrize("name", ["twin", "twin_forward"])
@pytest.mark.parametrize("precision", PRECISIONS, ids=lambda p: p.name)
def test_every_step_from_the_box_stays_in_the_asymmetric_limits(built, name, precision):
    # Random states in the configuration's box (tau_u drawn over [-133, 239]) and inputs in the law's domain; with
    # forward = true both modes occur (the approach clamps its commands and integrates them with the same limits).
    cfg = CONFIGS[name]
    api = CompiledApi(built(name), precision, cfg)
    lo, hi = _as_real(api, -133.0), _as_real(api, 239.0)
    rng = np.random.default_rng(25)
    eta, nu, ctrl, ref, dt = _inputs(cfg, 400, rng)
    (tlo, thi) = state_box(cfg)[0]
    assert (tlo, thi) == (-133.0, 239.0)
    ctrl[:, 0] = rng.uniform(tlo, thi, len(ctrl))
    ctrl[:50, 0] = tlo  # at the astern bound, pushed either way
    saturated = 0
    for i in range(len(ctrl)):
        api.reset(ctrl[i])
        res = api.step(eta[i], nu[i], ref[i], float(dt[i, 0]))
        assert not res.status & ERROR_MASK
        assert lo <= res.tau[0] <= hi, (i, res.tau[0])
        at_limit = res.tau[0] in (lo, hi) or abs(res.tau[1]) >= _as_real(api, cfg.options.tau_r_max)
        assert bool(res.status & STATUS["SATURATED"]) == at_limit, (i, res.tau, hex(res.status))
        saturated += at_limit
    assert saturated > 0, "no step at a limit: the SATURATED check above was not exercised"
