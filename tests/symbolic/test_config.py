"""Configuration: the paper's defaults, TOML loading, and a clear error per kind of bad value."""

from __future__ import annotations

import math

import pytest

from symbolic.config import Config, ConfigError, Gains, Options, VehicleParams, load_config

pytestmark = pytest.mark.symbolic


def test_defaults_are_the_papers_values():
    v = Config().vehicle
    assert (v.m11, v.m22, v.m33) == (215.0, 265.0, 80.0)
    g = Config().gains
    assert (g.k1, g.k2, g.k3, g.c1, g.c2, g.ks1, g.ks2, g.ws1, g.ws2) == (1.7, 1, 0.1, 0.8, 1.3, 0.5, 0.5, 1, 1)
    assert Config().options.variant == "paper"


def test_every_field_has_unit_and_source():
    for section in (VehicleParams(), Gains()):
        for name, _value, unit, source in section.describe():
            assert unit and source, name


def test_plant_scaling_scales_derived_masses():
    p = VehicleParams().scaled(1.1)
    assert p.m11 == pytest.approx(1.1 * 215.0, rel=1e-15)
    assert p.X_uu == pytest.approx(-110.0, rel=1e-15)


def test_toml_roundtrip(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[vehicle]\nm = 200\n[gains]\nk1 = 2.5\n[options]\nvariant = "corrected"\n')
    c = load_config(f)
    assert c.vehicle.m == 200.0 and c.vehicle.m11 == 230.0
    assert c.gains.k1 == 2.5 and c.gains.k2 == 1.0
    assert c.options.variant == "corrected"


@pytest.mark.parametrize(
    "toml, words",
    [
        ("[gains]\nk1 = -1.0\n", ["gains.k1", "-1.0", "> 0"]),
        ("[gains]\nws2 = 0\n", ["gains.ws2", "0", "> 0"]),
        ("[vehicle]\nm = 0.0\n", ["vehicle.m", "> 0", "kg"]),
        ("[vehicle]\nIz = -5\n", ["vehicle.Iz", "> 0"]),
        ("[vehicle]\nX_u = 70.0\n", ["vehicle.X_u", "70.0", "<= 0"]),
        ("[vehicle]\nN_rr = 1e-3\n", ["vehicle.N_rr", "<= 0"]),
        ("[gains]\nk2 = nan\n", ["gains.k2", "nan", "finite"]),
        ("[gains]\nk3 = inf\n", ["gains.k3", "inf", "finite"]),
        ('[gains]\nc1 = "0.8"\n', ["gains.c1", "'0.8'", "real number", "str"]),
        ("[gains]\nc2 = true\n", ["gains.c2", "True", "bool"]),
        ("[gains]\nk9 = 1.0\n", ["[gains]", "k9", "allowed"]),
        ("[controller]\nk1 = 1.0\n", ["unknown section", "controller"]),
        ('[options]\nvariant = "fixed"\n', ["options.variant", "'fixed'", "'paper'", "'corrected'"]),
        ('[options]\nswitching = "sat"\nboundary_layer = -0.1\n', ["options.boundary_layer", "> 0"]),
        ("gains = 3\n", ["[gains]", "table"]),
    ],
)
def test_bad_values_named_with_range(tmp_path, toml, words):
    f = tmp_path / "bad.toml"
    f.write_text(toml)
    with pytest.raises(ConfigError) as exc:
        load_config(f)
    msg = str(exc.value)
    assert str(f) in msg
    for w in words:
        assert w in msg, (w, msg)


def test_direct_construction_is_validated_too():
    with pytest.raises(ConfigError, match=r"gains\.ks1 = -0\.5"):
        Gains(ks1=-0.5)
    with pytest.raises(ConfigError, match=r"vehicle\.m = nan"):
        VehicleParams(m=math.nan)
    with pytest.raises(ConfigError, match=r"options\.switching"):
        Options(switching="smooth")


def test_frozen():
    with pytest.raises(AttributeError):
        Config().gains.k1 = 3.0  # type: ignore[misc]


def test_missing_and_broken_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "none.toml")
    with pytest.raises(ConfigError, match="cannot be read"):
        load_config(tmp_path)  # a folder
    f = tmp_path / "broken.toml"
    f.write_text("[gains\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(f)
