"""Adaptation gains gamma_i and the projection of the estimates in the law (CasADi form, the generated one)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from codegen.functions import rhs_function, step_function
from symbolic import guards
from symbolic.backend import NUMPY
from symbolic.config import Config, ConfigError, Gains, load_config
from validation.host.sampling import random_inputs

pytestmark = pytest.mark.symbolic

BOUNDS = {2: "F1_hat_max", 3: "F2_hat_max", 4: "F3_hat_max"}  # ctrl index -> option


def _rates(cfg: Config, x) -> np.ndarray:
    f = rhs_function(cfg)
    return np.asarray(f.map(len(x))(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T)[0]).T


def _with_gains(cfg: Config, **g) -> Config:
    return dataclasses.replace(cfg, gains=dataclasses.replace(cfg.gains, **g))


def test_defaults_are_the_papers_unit_gains_and_projection_on():
    g, o = Config().gains, Config().options
    assert (g.gamma1, g.gamma2, g.gamma3) == (1.0, 1.0, 1.0)
    assert o.projection is True
    assert (o.F1_hat_max, o.F2_hat_max, o.F3_hat_max) == (2000.0, 1000.0, 1000.0)
    units = {n: u for n, _v, u, _s in Config().options.describe()}
    assert (units["F1_hat_max"], units["F2_hat_max"], units["F3_hat_max"]) == ("N", "N", "N m")
    src = {n: s for n, _v, _u, s in Config().options.describe()}
    assert all("docs/adaptation.md" in src[n] and "physical" in src[n] for n in BOUNDS.values())


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("gamma1", 0.0, "gains.gamma1 = 0.0: must be > 0, in [1e-18, 1e18] [N/m]"),
        ("gamma3", -2.0, "gains.gamma3 = -2.0: must be > 0, in [1e-18, 1e18] [N m/rad]"),
    ],
)
def test_gains_must_be_positive(field, value, message):
    with pytest.raises(ConfigError) as exc:
        Gains(**{field: value})
    assert str(exc.value) == message


def test_bounds_and_flag_are_validated_from_toml(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[gains]\ngamma1 = 5\n[options]\nprojection = false\nF2_hat_max = 50\n")
    c = load_config(f)
    assert c.gains.gamma1 == 5.0 and c.options.projection is False and c.options.F2_hat_max == 50.0
    f.write_text("[options]\nF1_hat_max = -1\n")
    with pytest.raises(ConfigError, match=r"options.F1_hat_max = -1: must be > 0, in \[1e-18, 1e18\] \[N\]"):
        load_config(f)
    f.write_text('[options]\nprojection = "yes"\n')
    with pytest.raises(ConfigError, match="options.projection = 'yes': must be true or false"):
        load_config(f)


def test_gamma_scales_only_its_estimates_rate(cfg, rng):
    # Inside the box (random_inputs keeps |F_hat| <= 300), gamma_i multiplies F_i_hat_dot; T1 and T2
    # hold -F1_hat_dot, -F3_hat_dot (21), (41), so they move by the change of those rates and nothing else.
    # 1e-12 relative: one extra product and a different rounding order in ~300 operations.
    x = random_inputs(400, rng)
    base = _rates(cfg, x)
    for variant in ("paper", "corrected"):
        b = _rates(cfg.with_options(variant=variant), x)
        g = _rates(_with_gains(cfg.with_options(variant=variant), gamma1=3.0, gamma2=0.5, gamma3=7.0), x)
        np.testing.assert_allclose(g[:, 2:], b[:, 2:] * [3.0, 0.5, 7.0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(g[:, 0] - b[:, 0], -(g[:, 2] - b[:, 2]), rtol=1e-9, atol=1e-9)
        # rd (26) holds F2_hat, not its rate: of the estimates' rates only F3_hat_dot enters T2.
        np.testing.assert_allclose(g[:, 1] - b[:, 1], -(g[:, 4] - b[:, 4]), rtol=1e-9, atol=1e-9)
    assert np.array_equal(base, _rates(_with_gains(cfg, gamma1=1.0), x))


def test_projection_zeroes_only_the_outward_rate_at_a_bound(cfg, rng):
    x = random_inputs(400, rng)
    for i, name in BOUNDS.items():
        b = getattr(cfg.options, name)
        for side in (1.0, -1.0):
            xs = random_inputs(400, rng)
            xs.ctrl[:, i] = side * b
            on, off = _rates(cfg, xs), _rates(cfg.with_options(projection=False), xs)
            outward = side * off[:, i] > 0
            assert outward.any() and (~outward).any(), "both directions drawn"
            assert np.all(on[outward, i] == 0)
            assert np.array_equal(on[~outward, i], off[~outward, i]), "inward rate kept, bit for bit"
            # T1 (21) / T2 (41) hold the applied estimate rate: they gain back the zeroed one.
            t = {2: 0, 4: 1}.get(i)
            if t is not None:
                np.testing.assert_allclose(on[outward, t], off[outward, t] + off[outward, i], rtol=1e-12, atol=1e-9)
    assert np.array_equal(_rates(cfg, x), _rates(cfg.with_options(projection=False), x)), "inside: unchanged"


def test_projection_needs_the_guards(cfg, rng):
    x = random_inputs(50, rng)
    x.ctrl[:, 2] = cfg.options.F1_hat_max
    assert np.array_equal(
        _rates(cfg.with_options(guards=False), x), _rates(cfg.with_options(guards=False, projection=False), x)
    )


def test_euler_step_clamps_the_estimates_into_their_box(cfg, rng):
    x = random_inputs(400, rng)
    # From just inside the bound, a long step crosses it: the step ends exactly on the bound.
    x.ctrl[:, 2:] = [cfg.options.F1_hat_max - 1e-3, -(cfg.options.F2_hat_max - 1e-3), 0.0]
    f = step_function(cfg)
    dt = np.full((1, len(x)), 0.5)
    nxt = np.asarray(f.map(len(x))(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T, dt)[0]).T
    nxt_off = np.asarray(
        step_function(cfg.with_options(projection=False)).map(len(x))(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T, dt)[0]
    ).T
    for i, name in BOUNDS.items():
        b = getattr(cfg.options, name)
        assert np.all(np.abs(nxt[:, i]) <= b)
        crossed = np.abs(nxt_off[:, i]) > b
        if i in (2, 3):
            assert crossed.any(), "some steps cross the bound without projection"
        assert np.all(np.abs(nxt[crossed, i]) == b)
        assert np.array_equal(nxt[~crossed, i], nxt_off[~crossed, i])


def test_clamp_lets_nan_through_so_the_api_can_refuse_it(cfg):
    o = cfg.options
    F = np.array([np.nan, 3000.0, -5000.0, 12.5])
    out = guards.clamp_estimates(NUMPY, o, [F, F, F])
    assert np.isnan(out[0][0]) and list(out[0][1:]) == [2000.0, -2000.0, 12.5]
    assert list(out[2][1:]) == [1000.0, -1000.0, 12.5]
    # CasADi's fmin/fmax follow C99 (fmax(-b, NaN) = -b), which would hide it:
    assert float(ca.fmin(2000.0, ca.fmax(-2000.0, ca.DM(np.nan)))) == -2000.0
