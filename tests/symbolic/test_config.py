"""Configuration: the paper's defaults, TOML loading, and a clear error per kind of bad value."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from symbolic.config import (
    KINDS,
    MAGNITUDE,
    Config,
    ConfigError,
    ForwardParams,
    Gains,
    Options,
    VehicleParams,
    load_config,
)

pytestmark = pytest.mark.symbolic


# Contract values, typed from the documents (not from config.py): (value, unit, source).
# Spec = ../shared/spec/controller.md (the paper's sec. 4, "as in Pettersen");
# embedded = docs/embedded.md "Guards"; README/proof = the "Configuration" choices
# (docs/proof.md, docs/configuration.md); testing = docs/testing.md
# "Contract values" (the options README does not give a number for).
PETTERSEN = "Xu, Wang & Qiao (2015), sec. 4, after Pettersen"
PAPER = "Xu, Wang & Qiao (2015), sec. 4"
VEHICLE = {  # spec sec. 1
    "m": (185.0, "kg"),
    "Iz": (50.0, "kg m^2"),
    "X_udot": (-30.0, "kg"),
    "Y_vdot": (-80.0, "kg"),
    "N_rdot": (-30.0, "kg m^2"),
    "X_u": (-70.0, "kg/s"),
    "X_uu": (-100.0, "kg/m"),
    "Y_v": (-100.0, "kg/s"),
    "Y_vv": (-200.0, "kg/m"),
    "N_r": (-50.0, "kg m^2/s"),
    "N_rr": (-100.0, "kg m^2"),
}
GAINS = {  # spec sec. 3; gamma_i: issue 10 ("default 1.0, the paper")
    "k1": (1.7, "1/s", PAPER),
    "k2": (1.0, "1/s", PAPER),
    "k3": (0.1, "1/s", PAPER),
    "c1": (0.8, "1/s", PAPER),
    "c2": (1.3, "1/s", PAPER),
    "ks1": (0.5, "N/s", PAPER),
    "ks2": (0.5, "N m/s", PAPER),
    "ws1": (1.0, "kg/s^2", PAPER),
    "ws2": (1.0, "kg m^2/s^2", PAPER),
    "gamma1": (1.0, "N/m", "uuv-dsmc; 1 is the paper's"),
    "gamma2": (1.0, "N/m", "uuv-dsmc; 1 is the paper's"),
    "gamma3": (1.0, "N m/rad", "uuv-dsmc; 1 is the paper's"),
}
OPTIONS = {
    "variant": ("paper", None, "uuv-dsmc option"),  # README (variant, switching)
    "switching": ("sign", None, "uuv-dsmc option"),  # README (variant, switching)
    "boundary_layer": (0.1, "same as S", "uuv-dsmc option"),  # testing
    "guards": (True, None, "uuv-dsmc option"),  # embedded: "on by default"
    "vp_min": (0.05, "m/s", "uuv-dsmc guard"),  # embedded
    "rd_den_min": (0.05, "m/s", "uuv-dsmc guard"),  # embedded
    "tau_u_max": (2000.0, "N", "uuv-dsmc guard"),  # embedded
    "tau_u_min": (None, "N", "uuv-dsmc guard"),  # issue 25: left out, the symmetric -tau_u_max
    "tau_r_max": (1000.0, "N m", "uuv-dsmc guard"),  # embedded
    "projection": (True, None, "uuv-dsmc option"),  # issue 10: default true
    "F1_hat_max": (2000.0, "N", "uuv-dsmc projection"),  # testing
    "F2_hat_max": (1000.0, "N", "uuv-dsmc projection"),  # testing
    "F3_hat_max": (1000.0, "N m", "uuv-dsmc projection"),  # testing
    "dt_max": (1.0, "s", "uuv-dsmc C API"),  # testing (UUV_DSMC_DT_MAX)
    "yaw_gain_min": (0.1, "1", "uuv-dsmc status"),  # testing
    "delay_steps": (0, "1", "uuv-dsmc delay compensation"),  # issue 23: "0 = off and the default"; a count
    "forward": (False, None, "uuv-dsmc option"),  # issue 22: default false, the paper's law exactly
}
# docs/forward.md, "Parameters" (the values chosen on the campaign's draws): (value, unit).
FORWARD = {
    "psi_on": (0.6, "rad"),
    "psi_off": (1.2, "rad"),
    "e_on": (2.0, "m"),
    "e_off": (8.0, "m"),
    "lead_on": (0.5, "m"),
    "speed_on": (0.03, "m/s"),
    "lookahead": (10.0, "m"),
    "turn_rate": (0.5, "rad/s"),
    "speed_margin": (0.7, "1"),
    "speed_scale": (5.0, "m"),
    "k_u": (0.5, "1/s"),
    "k_r": (2.0, "1/s"),
    "ki_u": (0.1, "1/s^2"),
    "ki_r": (0.25, "1/s^2"),
    "input_lag": (0.3, "s"),
    "warm_start": (False, None),
}


def _meta(cls):
    return {f.name: f for f in dataclasses.fields(cls)}


@pytest.mark.parametrize("name", list(VEHICLE))
def test_vehicle_default_is_the_documented_value(name):
    value, unit = VEHICLE[name]
    f = _meta(VehicleParams)[name]
    assert (getattr(VehicleParams(), name), f.metadata["unit"], f.metadata["source"]) == (value, unit, PETTERSEN)


def test_derived_masses_and_damping_are_the_spec_s():
    # Spec sec. 1: m11 = 215, m22 = 265, m33 = 80; d11 = 70 + 100|u| etc. from the
    # negative derivatives: the damping the model applies at |u| = |v| = |r| = 1.
    v = VehicleParams()
    assert (v.m11, v.m22, v.m33) == (215.0, 265.0, 80.0)
    assert (-v.X_u - v.X_uu, -v.Y_v - v.Y_vv, -v.N_r - v.N_rr) == (170.0, 300.0, 150.0)


@pytest.mark.parametrize("name", list(GAINS))
def test_gain_default_is_the_documented_value(name):
    value, unit, source = GAINS[name]
    f = _meta(Gains)[name]
    assert (getattr(Gains(), name), f.metadata["unit"]) == (value, unit)
    assert f.metadata["source"].startswith(source)  # the gamma_i's source goes on with a reference


@pytest.mark.parametrize("name", list(OPTIONS))
def test_option_default_is_the_documented_value(name):
    value, unit, source = OPTIONS[name]
    f = _meta(Options)[name]
    assert getattr(Options(), name) == value and type(getattr(Options(), name)) is type(value)
    assert f.metadata.get("unit") == unit and f.metadata["source"].startswith(source)  # F bounds: + the measured peaks


@pytest.mark.parametrize("name", list(FORWARD))
def test_forward_default_is_the_documented_value(name):
    value, unit = FORWARD[name]
    f = _meta(ForwardParams)[name]
    assert getattr(ForwardParams(), name) == value and type(getattr(ForwardParams(), name)) is type(value)
    assert f.metadata.get("unit") == unit and "docs/forward.md" in f.metadata["source"]


def test_every_field_is_pinned():
    # A new field must be added to the tables above with its documented value.
    assert set(_meta(VehicleParams)) == set(VEHICLE)
    assert set(_meta(Gains)) == set(GAINS)
    assert set(_meta(Options)) == set(OPTIONS)
    assert set(_meta(ForwardParams)) == set(FORWARD)


@pytest.mark.parametrize(
    "bad, says",
    [
        ({"psi_on": 1.3}, "forward.psi_on = 1.3 must be below forward.psi_off = 1.2"),
        ({"e_off": 1.0}, "forward.e_on = 2.0 must be below forward.e_off = 1.0"),
        ({"psi_off": 2.0}, "forward.psi_off = 2.0: must be in (0, pi/2), at least 1e-18 [rad]"),
        ({"speed_margin": 1.0}, "forward.speed_margin = 1.0: must be in (0, 1), at least 1e-18 [1]"),
    ],
)
def test_forward_parameters_are_refused_naming_field_and_range(bad, says):
    with pytest.raises(ConfigError) as exc:
        ForwardParams(**bad)
    assert str(exc.value).startswith(says)


def test_forward_section_from_toml(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[options]\nforward = true\n[forward]\ne_on = 3\nwarm_start = true\n")
    c = load_config(f)
    assert c.options.forward and c.forward.e_on == 3.0 and c.forward.warm_start and c.forward.e_off == 8.0
    f.write_text("[forward]\ne_onn = 3\n")
    with pytest.raises(ConfigError, match=r"\[forward\] has unknown key\(s\) e_onn"):
        load_config(f)


def _metadata_problems(cls) -> list[str]:
    """Fields of a config section without source or doc, or (numbers) without unit, kind or range."""
    problems = []
    for f in dataclasses.fields(cls):
        m = f.metadata
        if "flag" in m or "choices" in m:
            needed: tuple[str, ...] = ("source", "doc")
        else:
            needed = (
                "unit",
                "source",
                "kind",
                "bounds" if KINDS.get(m.get("kind")) and KINDS[m["kind"]].integer else "range",
                "doc",
            )
        problems += [f"{f.name}: no {k}" for k in needed if not m.get(k)]
        if m.get("kind") is not None and m["kind"] not in KINDS:
            problems.append(f"{f.name}: unknown kind {m['kind']!r}")
    return problems


@pytest.mark.parametrize("cls", [VehicleParams, Gains, Options, ForwardParams])
def test_every_field_has_unit_source_and_doc(cls):
    assert _metadata_problems(cls) == []


def test_metadata_check_sees_a_field_without_unit_or_source():
    # The check above must be able to fail: describe() skips fields without a
    # unit, which is why the former test (over describe()) could not.
    @dataclasses.dataclass(frozen=True)
    class Bad:
        a: float = dataclasses.field(
            default=1.0, metadata={"source": "x", "range": "positive", "doc": "d", "kind": "gain"}
        )
        b: float = dataclasses.field(
            default=1.0, metadata={"unit": "m", "range": "positive", "doc": "d", "kind": "gain"}
        )
        c: bool = dataclasses.field(default=True, metadata={"flag": True, "doc": "d"})
        d: float = dataclasses.field(
            default=1.0, metadata={"unit": "m", "source": "x", "range": "positive", "doc": "d"}
        )
        e: int = dataclasses.field(default=1, metadata={"unit": "1", "source": "x", "doc": "d", "kind": "count"})
        f: float = dataclasses.field(
            default=1.0, metadata={"unit": "m", "source": "x", "range": "positive", "doc": "d", "kind": "speed"}
        )

    assert _metadata_problems(Bad) == [
        "a: no unit",
        "b: no source",
        "c: no source",
        "d: no kind",
        "e: no bounds",
        "f: unknown kind 'speed'",
    ]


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


@pytest.mark.parametrize("variant, switching", [("paper", "sign"), ("corrected", "sat"), ("paper", "tanh")])
def test_options_read_from_a_file_give_the_same_law_as_the_same_options_in_code(tmp_path, variant, switching):
    # tomllib returns new str objects, not the interned literals of the defaults and of
    # with_options: the law must compare choices by value. Exact equality: one law,
    # two routes to the same options.
    import numpy as np

    from codegen.functions import rhs_function
    from validation.host.sampling import random_inputs

    f = tmp_path / "c.toml"
    f.write_text(f'[options]\nvariant = "{variant}"\nswitching = "{switching}"\n')
    x = random_inputs(50, np.random.default_rng(16))
    args = (x.eta.T, x.nu.T, x.ctrl.T, x.ref.T)
    from_file = rhs_function(load_config(f)).map(50)(*args)
    in_code = rhs_function(Config().with_options(variant=variant, switching=switching)).map(50)(*args)
    for a, b in zip(from_file, in_code):
        assert np.array_equal(np.asarray(a), np.asarray(b))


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
        # issue 23: an integer, 0 = off, at most the justified maximum (10, docs/delay.md)
        ("[options]\ndelay_steps = 11\n", ["options.delay_steps", "11", "an integer in [0, 10]", "control periods"]),
        ("[options]\ndelay_steps = -1\n", ["options.delay_steps", "-1", "an integer in [0, 10]"]),
        ("[options]\ndelay_steps = 2.5\n", ["options.delay_steps", "2.5", "non-integer"]),
        ("[options]\ndelay_steps = true\n", ["options.delay_steps", "True", "bool"]),
        ('[options]\ndelay_steps = "2"\n', ["options.delay_steps", "'2'", "str"]),
        ("[options]\ndelay_steps = nan\n", ["options.delay_steps", "nan", "non-integer"]),
        # Malformed files (issue 27), as bytes:
        (b"\x93\xfe\x00\x81binary", ["not UTF-8 text", "byte 0x93 on line 1"]),
        (b"[vehicle]\n# masse\xe9\nm = 185\n", ["not UTF-8 text", "byte 0xe9 on line 2"]),
        ("[gains]\nk1 = 1.0\n".encode("utf-16"), ["not UTF-8 text", "byte 0xff on line 1"]),
        (b"[gains]\nk1 = 1.0\x00\n", ["not valid TOML"]),
        (
            b"[gains]\nk1 = " + b"9" * 400 + b"\n",
            ["gains.k1 = 999999...999 (an integer of 400 digits)", "beyond the range of a double"],
        ),
        (b"[gains]\nk1 = " + b"9" * 5000 + b"\n", ["not usable TOML", "4300 digits"]),
        (b"[gains]\nk1 = 1e400\n", ["gains.k1 = inf: must be a finite number > 0, in [1e-18, 1e18] [1/s]"]),
        (b"[gains]\nk2 = -nan\n", ["gains.k2 = nan: must be a finite number"]),
        (b"[options]\ntau_u_max = -inf\n", ["options.tau_u_max = -inf: must be a finite number"]),
        (b"[gains]\nk1 = {value = 1.7}\n", ["gains.k1 = a table: must be a real number", "got a table"]),
        (b"[gains]\nk1 = [1.7]\n", ["gains.k1 = an array: must be a real number", "got an array"]),
        (b"[gains]\nks1 = 1979-05-27\n", ["gains.ks1 = 1979-05-27: must be a real number", "got date"]),
        (b"[options]\nguards = {a = 1}\n", ["options.guards = a table: must be true or false, got a table"]),
        (b"[options]\nvariant = 3\n", ["options.variant = 3: must be one of 'paper', 'corrected'"]),
        (b"[[gains]]\nk1 = 1.0\n", ["[gains] must be a table, got an array"]),
        (b"vehicle = 185.0\n", ["[vehicle] must be a table, got float"]),
        (b"x = " + b"[" * 3000 + b"]" * 3000 + b"\n", ["nested too deeply"]),
        (b"a." * 200 + b"b = 1\n", ["line 1: more than 128 '.'"]),
        (b"# comment\n" * 7000, ["larger than 64 KiB"]),
    ],
    ids=lambda v: repr(v)[:40] if isinstance(v, (str, bytes)) else "",  # a 5000-digit file is no test id
)
def test_bad_values_named_with_range(tmp_path, toml, words):
    f = tmp_path / "bad.toml"
    f.write_bytes(toml if isinstance(toml, bytes) else toml.encode())
    with pytest.raises(ConfigError) as exc:
        load_config(f)
    msg = str(exc.value)
    assert str(f) in msg and "\n" not in msg, msg
    for w in words:
        assert w in msg, (w, msg)


@pytest.mark.parametrize("text, value", [("2", 2), ("10", 10), ("0", 0), ("2.0", 2)])
def test_delay_steps_is_stored_as_an_int(tmp_path, text, value):
    # 2.0 counts: a writer of floats (validation.tune's tuned.toml) must load back into the same Config.
    f = tmp_path / "c.toml"
    f.write_text(f"[options]\ndelay_steps = {text}\n")
    got = load_config(f).options.delay_steps
    assert got == value and type(got) is int


def test_integer_fields_stay_out_of_describe():
    # describe() feeds the generated headers and the FMU's description: the default config's
    # C must stay byte-identical (tests/codegen), so the integer option is not listed there.
    assert "delay_steps" not in {name for name, *_ in Options(delay_steps=3).describe()}


def test_direct_construction_is_validated_too():
    with pytest.raises(ConfigError, match=r"gains\.ks1 = -0\.5"):
        Gains(ks1=-0.5)
    with pytest.raises(ConfigError, match=r"vehicle\.m = nan"):
        VehicleParams(m=math.nan)
    with pytest.raises(ConfigError, match=r"options\.switching"):
        Options(switching="smooth")


def test_missing_and_broken_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "none.toml")
    with pytest.raises(ConfigError, match="cannot be read"):
        load_config(tmp_path)  # a folder
    f = tmp_path / "broken.toml"
    f.write_text("[gains\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(f)


# --- what the float32 build needs (issue 27) -------------------------------------------------------

FLT32_MIN, FLT32_MAX = 2.0**-126, 3.4028234663852886e38  # float32's least normal and largest finite value


def _meta_of(name):
    return next(f.metadata for _, _, f in _number_fields() if f.name == name)


def _number_fields():
    for name, cls in (("vehicle", VehicleParams), ("gains", Gains), ("options", Options)):
        for f in dataclasses.fields(cls):
            if "flag" not in f.metadata and "choices" not in f.metadata:
                yield name, cls, f


def test_every_number_declares_a_float32_kind():
    # Every real of today's sections is baked into the C as a constant (the FMU lists the damping too);
    # the one integer (options.delay_steps) is a count.
    kinds = {f.name: f.metadata.get("kind") for _, _, f in _number_fields()}
    reals = {n: k for n, k in kinds.items() if "bounds" not in dict(_meta_of(n))}
    assert all(k in ("coefficient", "gain", "limit") for k in reals.values()), kinds
    assert all(KINDS[k].float32 and not KINDS[k].integer for k in reals.values())
    assert {n: k for n, k in kinds.items() if n not in reals} == {"delay_steps": "count"}


def test_magnitude_window_keeps_every_two_value_constant_normal_in_float32():
    # The constants the C folds from two values (m22 = m - Y_vdot, then m33/m22, gamma2/m33, vp_min^2, 1/x):
    # their extremes over the window must be float32 normals, so that no precision flushes or overflows them.
    lo, hi = MAGNITUDE
    extremes = [lo / (2 * hi), 2 * hi / lo, lo * lo, hi * hi, 1 / (2 * hi), 1 / lo]
    assert all(FLT32_MIN < x < FLT32_MAX for x in extremes), extremes


@pytest.mark.parametrize(
    "section, name, value",
    [
        ("options", "tau_u_max", 1e39),  # the issue's: 13 files exported, the float32 build failed
        ("vehicle", "m", 1e300),
        ("vehicle", "Iz", 1e19),
        ("gains", "k1", 1e-40),  # a float32 subnormal: k1 would lose its digits
        ("gains", "gamma2", 1e-50),  # flushed to 0 in float32: no adaptation at all
        ("vehicle", "X_udot", -1e-30),  # nonzero, but its products are not float32 normals
    ],
)
def test_config_refuses_what_the_float32_c_cannot_hold(tmp_path, section, name, value):
    f = tmp_path / "f32.toml"
    f.write_text(f"[{section}]\n{name} = {value!r}\n")
    with pytest.raises(ConfigError) as exc:
        load_config(f)
    msg = str(exc.value)
    assert msg.startswith(f"{f}: {section}.{name} = {value!r}: must be ") and "1e-18" in msg and "1e18" in msg, msg
    assert "float32" in msg and "\n" not in msg


def test_window_edges_are_accepted_and_zero_where_the_sign_allows():
    lo, hi = MAGNITUDE
    cfg = Config(VehicleParams(m=hi, X_udot=-hi, Y_vdot=0.0, N_rdot=-0.0, Iz=lo), Gains(k1=lo, k2=hi))
    assert cfg.vehicle.m11 == 2 * hi and cfg.gains.k1 == lo
    with pytest.raises(ConfigError, match=r"vehicle\.m = 1\.0000000000000001e\+18: .*\(and 1 more field"):
        Config(VehicleParams(m=math.nextafter(hi, math.inf), Iz=math.nextafter(lo, 0.0)))


def test_a_plant_may_leave_the_window_a_controller_config_may_not():
    # VehicleParams also describes the simulated plant (double; campaign factors up to 100): its sign and
    # finiteness are checked, the float32 window only where a Config, which the C is built from, holds it.
    plant = VehicleParams(m=1e17).scaled(100.0)
    assert plant.m == 1e19
    with pytest.raises(ConfigError, match=r"vehicle\.m = 1e\+19"):
        Config(vehicle=plant)
    with pytest.raises(ConfigError, match=r"options\.dt_max = 1e-20"):
        Config().with_options(dt_max=1e-20)


def test_integer_fields_by_declaration():
    # The generic mechanism (options.delay_steps uses it): kind "count", bounds, no float32 window.
    from symbolic.config import _int, _Validated

    @dataclasses.dataclass(frozen=True)
    class Section(_Validated):
        _section = "test"
        n: int = _int(3, "steps", "test", 0, 50, "a count")

    assert Section().n == 3 and type(Section(n=50).n) is int and Section(n=2.0).n == 2  # an integral float counts
    for bad, words in [
        (51, "must be an integer in [0, 50] (steps)"),
        (-1, "must be an integer in [0, 50]"),
        (2.5, "non-integer"),
        (True, "got bool"),
        ("3", "got str"),
        (10**400, "(an integer of 401 digits)"),
    ]:
        with pytest.raises(ConfigError) as exc:
            Section(n=bad)
        assert str(exc.value).startswith("test.n = ") and words in str(exc.value), str(exc.value)
    assert Section(n=7).float32_problems() == []  # an integer is no float32 constant
    delay_steps = {f.name: f for f in dataclasses.fields(Options)}["delay_steps"]
    assert KINDS[delay_steps.metadata["kind"]].integer  # a count


def test_a_device_is_not_read_whole(tmp_path):
    # /dev/zero would never end: the loader reads at most MAX_FILE_BYTES + 1 bytes.
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    with pytest.raises(ConfigError, match="larger than 64 KiB"):
        load_config("/dev/zero")


def test_tau_u_min_left_out_is_the_symmetric_limit():
    o = Options(tau_u_max=1500.0)
    assert o.tau_u_min is None and o.tau_u_lo == -1500.0 and o.tau_u_symmetric
    # A copy with another upper limit stays symmetric: the lower limit is not frozen at construction.
    assert dataclasses.replace(o, tau_u_max=700.0).tau_u_lo == -700.0
    assert "tau_u_min" not in [d[0] for d in o.describe()]  # the headers' listing names it only when set


def test_tau_u_min_from_toml(tmp_path):
    p = tmp_path / "twin.toml"
    p.write_text("[options]\ntau_u_max = 239\ntau_u_min = -133\n")
    o = load_config(p).options
    assert (o.tau_u_min, o.tau_u_lo, o.tau_u_symmetric) == (-133.0, -133.0, False)
    assert isinstance(o.tau_u_min, float)
    assert ("tau_u_min", -133.0, "N", "uuv-dsmc guard") in o.describe()
    assert Options(tau_u_min=0).tau_u_lo == 0.0  # a vehicle that cannot reverse


@pytest.mark.parametrize("value", [300.0, 239.0, 1e-3])
def test_tau_u_min_at_or_above_the_upper_limit_is_refused_naming_both(tmp_path, value):
    # Above 0 is refused by its range, which states the interval with both fields: ctl_init's tau_u = 0 must
    # lie in it, and with tau_u_max > 0 that makes tau_u_min < tau_u_max too.
    p = tmp_path / "bad.toml"
    p.write_text(f"[options]\ntau_u_max = 239\ntau_u_min = {value!r}\n")
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    msg = str(exc.value)
    assert f"options.tau_u_min = {value!r}: must be <= 0" in msg
    assert "[options.tau_u_min, options.tau_u_max]" in msg and "\n" not in msg


def test_diagonal_masses_give_the_same_model(tmp_path):
    d = VehicleParams()
    p = tmp_path / "diag.toml"
    p.write_text(f"[vehicle]\nm11 = {d.m11!r}\nm22 = {d.m22!r}\nm33 = {d.m33!r}\nX_u = -35.0\n")
    v = load_config(p).vehicle
    assert (v.m11, v.m22, v.m33) == (d.m11, d.m22, d.m33)  # exact: 215 and 265 lie within a factor 2
    assert v.X_u == -35.0 and v.N_rr == d.N_rr  # the damping as given, else the defaults
    assert min(v.X_udot, v.Y_vdot) < 0 and max(v.X_udot, v.Y_vdot) == 0 and v.N_rdot == 0  # the split's signs
    w = VehicleParams.from_diagonal(300.0, 120.0, 40.0)  # sway lighter than surge: the split the other way
    assert (w.m11, w.m22, w.m33, w.m, w.Y_vdot) == (300.0, 120.0, 40.0, 120.0, 0.0)


@pytest.mark.parametrize(
    "text, says",
    [
        (
            "m11 = 205.0\nm22 = 270.0\nm33 = 95.0\nm = 180.0\nN_rdot = -35.0\n",
            (
                "[vehicle] gives m11, m22, m33 and m, N_rdot: give either the diagonal masses m11, m22, m33 or the "
                "mass and added masses m, Iz, X_udot, Y_vdot, N_rdot, not both"
            ),
        ),
        ("m22 = 270.0\n", "[vehicle] gives m22 without m11, m33: the diagonal masses m11, m22, m33 go together"),
        ("m11 = 205.0\nm22 = 0.0\nm33 = 95.0\n", "vehicle.m22 = 0.0: must be > 0, in [1e-18, 1e18] [kg]"),
        ('m11 = 205.0\nm22 = 270.0\nm33 = "95"\n', "vehicle.m33 = '95': must be a real number > 0"),
        ("m11 = 205.0\nm22 = 270.0\nm33 = 95.0\nX_uu = 1.0\n", "vehicle.X_uu = 1.0: must be <= 0"),
        ("m11 = 205.0\nm22 = 270.0\nm33 = 95.0\nm23 = 19.0\n", "[vehicle] has unknown key(s) m23; allowed with m11"),
    ],
)
def test_diagonal_masses_refused_with_one_line(tmp_path, text, says):
    p = tmp_path / "bad.toml"
    p.write_text("[vehicle]\n" + text)
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    assert str(exc.value).startswith(f"{p}: {says}") and "\n" not in str(exc.value)


# The shipped test vehicle's matrices (validation/sim/vehicles/twin.py: M with m23 = 19 kg m; D = -[[X_u, 0, 0],
# [0, Y_v, Y_r], [0, N_v, N_r]], its linear damping with the cross terms Y_r = -15, N_v = -12).
MATRICES_TOML = """[vehicle]
M = [[205.0, 0.0, 0.0], [0.0, 270.0, 19.0], [0.0, 19.0, 95.0]]
D = [[35, 0, 0], [0, 110, 15], [0, 12, 55]]
X_uu = -45.0
"""


def test_mass_and_damping_matrices_give_their_diagonal(tmp_path):
    p = tmp_path / "md.toml"
    p.write_text(MATRICES_TOML)
    notes: list[str] = []
    v = load_config(p, notes=notes).vehicle
    assert (v.m11, v.m22, v.m33, v.X_u, v.Y_v, v.N_r, v.X_uu) == (205.0, 270.0, 95.0, -35.0, -110.0, -55.0, -45.0)
    assert v.Y_vv == VehicleParams().Y_vv  # quadratic damping: not in D, the field's default
    # Every neglected (nonzero off-diagonal) entry, once, with its size relative to the diagonal:
    # 19 / sqrt(270 * 95) = 0.1187, 15 / sqrt(110 * 55) = 0.1929, 12 / sqrt(55 * 110) = 0.1543.
    assert [n.split(": ", 1)[1] for n in notes] == [
        "vehicle.M[1][2] = 19.0 kg m (sway-yaw) neglected by model (1): 0.119 of sqrt(M[1][1] M[2][2])",
        "vehicle.M[2][1] = 19.0 kg m (yaw-sway) neglected by model (1): 0.119 of sqrt(M[2][2] M[1][1])",
        "vehicle.D[1][2] = 15.0 kg m/s (sway-yaw) neglected by model (1): 0.193 of sqrt(D[1][1] D[2][2])",
        "vehicle.D[2][1] = 12.0 kg m/s (yaw-sway) neglected by model (1): 0.154 of sqrt(D[2][2] D[1][1])",
    ]
    assert all(n.startswith(f"{p}: ") for n in notes)
    diagonal = tmp_path / "diag.toml"
    diagonal.write_text(
        "[vehicle]\nm11 = 205.0\nm22 = 270.0\nm33 = 95.0\nX_u = -35.0\nY_v = -110.0\nN_r = -55.0\nX_uu = -45.0\n"
    )
    assert load_config(diagonal) == load_config(p)  # the same model (1)


def test_the_commands_print_the_neglected_terms_as_warnings(tmp_path, capsys):
    from symbolic import cli

    p = tmp_path / "md.toml"
    p.write_text(MATRICES_TOML)
    cli.load_config_argument("--config", p)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 4 and all(ln.startswith(f"warning: --config {p}: vehicle.") for ln in err), err
    cli.load_config_argument("--config", None)  # nothing neglected, nothing printed
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    "text, says",
    [
        (
            "M = [[1.0, 0.0], [0.0, 1.0]]",
            "vehicle.M = an array: must be a 3x3 array of numbers, rows and columns surge, sway, yaw",
        ),
        ("M = 3.0", "vehicle.M = 3.0: must be a 3x3 array"),
        ("M = [[205.0, 0, 0], [0, -1.0, 0], [0, 0, 95.0]]", "vehicle.M[1][1] = -1.0: must be > 0"),
        (
            'M = [[205.0, 0, 0], [0, 270.0, "x"], [0, 0, 95.0]]',
            "vehicle.M[1][2] = 'x': must be a finite real number [kg m]",
        ),
        ("D = [[-35.0, 0, 0], [0, 110.0, 0], [0, 0, 55.0]]", "vehicle.D[0][0] = -35.0: must be >= 0"),
        (
            "M = [[205.0, 0, 0], [0, 270.0, 0], [0, 0, 95.0]]\nIz = 60.0",
            "[vehicle] gives M and Iz: M (the mass matrix, rigid body + added mass) gives m11, m22, m33; "
            "give one or the other",
        ),
        ("M = [[205.0, 0, 0], [0, 270.0, 0], [0, 0, 95.0]]\nm11 = 205.0", "[vehicle] gives M and m11: "),
        (
            "D = [[35.0, 0, 0], [0, 110.0, 0], [0, 0, 55.0]]\nN_r = -50.0",
            "[vehicle] gives D and N_r: D (the linear damping",
        ),
    ],
)
def test_bad_matrices_are_refused_naming_the_entry(tmp_path, text, says):
    p = tmp_path / "bad.toml"
    p.write_text("[vehicle]\n" + text + "\n")
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    assert str(exc.value).startswith(f"{p}: {says}") and "\n" not in str(exc.value), str(exc.value)
