"""A configuration that validates always builds: random valid configurations, exported, built with the Makefile.

Hypothesis draws every field over its whole allowed range, read from the
field's metadata (so a field added later is drawn by its declared kind
without touching this file): reals of a float32 kind log-uniformly over the
magnitudes of ``symbolic.config.MAGNITUDE`` with both ends and 0 where the
sign allows, integers over their bounds, flags and choices over their values.
Each configuration is exported, every floating constant of the float32 C is
checked to be 0 or a float32 normal (what the window promises, and more than
the compiler checks: it accepts a subnormal), then the generated Makefile
builds both precisions for the host and the Cortex-M4F with its strict flags
(``-Werror``, ``-Wdouble-promotion``, ``-Wfloat-conversion``).

Lean for CI: derandomized (the same examples every run), ``EXAMPLES`` drawn
examples plus the three corners below, about 3 s each (export 1 s, make 2 s).
``UUV_DSMC_CONFIG_EXAMPLES=N`` draws N instead, for a wider run by hand.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import subprocess
from collections.abc import Mapping
from typing import Any

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from codegen.export import export
from codegen.paths import GENERATED
from symbolic.config import (
    _RANGES,
    DELAY_STEPS_MAX,
    KINDS,
    MAGNITUDE,
    Config,
    ConfigError,
    ForwardParams,
    Gains,
    Options,
    VehicleParams,
)
from tests.toolchains import require_tools

pytestmark = pytest.mark.codegen

#: Drawn configurations per CI run (plus the 3 explicit corners): 9 builds, about 30 s.
EXAMPLES = int(os.environ.get("UUV_DSMC_CONFIG_EXAMPLES", "6"))
#: Every section of a Config (the class of each field's default), so that a new section is drawn too.
SECTIONS = tuple((f.name, f.default_factory) for f in dataclasses.fields(Config))
FLT32_MIN, FLT32_MAX = 2.0**-126, 3.4028234663852886e38
# A C floating literal as the float32 files spell them (codegen.emit adds the f): decimal, suffix optional.
FLOAT_LITERAL = re.compile(r"(?<![\w.])((?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)[fF]?(?![\w.])")

LO, HI = MAGNITUDE
magnitude = st.one_of(
    st.sampled_from([LO, HI]),
    st.floats(math.log10(LO), math.log10(HI)).map(lambda e: min(max(10.0**e, LO), HI)),
)


def field_values(f: dataclasses.Field) -> st.SearchStrategy:
    """Every value field ``f`` allows, from its metadata; a field that may be left out
    (options.tau_u_min) left out too."""
    if "unset" in f.metadata:
        return st.one_of(st.none(), _values(f.metadata))
    return _values(f.metadata)


def _values(m: Mapping[str, Any]) -> st.SearchStrategy:
    """Every value a field of metadata ``m`` allows."""
    if "flag" in m:
        return st.booleans()
    if "choices" in m:
        return st.sampled_from(m["choices"])
    kind = KINDS[m.get("kind", "coefficient")]
    if kind.integer:
        return st.integers(*m["bounds"])
    sign = m["range"]
    if sign == "positive":
        return magnitude
    if sign == "nonnegative":
        return st.one_of(st.just(0.0), magnitude)
    if sign in ("nonpositive", "lower_limit"):
        return st.one_of(st.just(0.0), magnitude.map(lambda x: -x))
    # An interval within (0, HI] ("in (0, 1)", "in (0, pi/2)"): its upper end from the range's own predicate.
    inside = _RANGES[sign][0]
    top = _upper_end(inside)
    return st.one_of(
        st.just(LO),
        st.floats(math.log10(LO), math.log10(top)).map(lambda e: min(max(10.0**e, LO), top)),
        st.just(math.nextafter(top, 0.0)),
    ).filter(inside)


def _upper_end(inside) -> float:
    """The supremum of {x in [LO, HI]: inside(x)} for a predicate true on an interval starting at or below LO."""
    lo, hi = LO, HI
    for _ in range(200):  # bisection to the last bit
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if inside(mid) else (lo, mid)
    return hi


def _section(cls: type, kw: dict) -> object | None:
    """The section, or None where a rule across its fields refuses the draw (forward: psi_on < psi_off)."""
    try:
        return cls(**kw)
    except ConfigError:
        return None


def section_values(cls: type) -> st.SearchStrategy:
    fields = st.fixed_dictionaries({f.name: field_values(f) for f in dataclasses.fields(cls)})
    return fields.map(lambda kw: _section(cls, kw)).filter(lambda sec: sec is not None)


configs = st.builds(Config, *(section_values(cls) for _, cls in SECTIONS))


def _corner(vehicle: dict, gains: float, limits: float, supervisor: dict, **options) -> Config:
    """Every vehicle field as given (others at +-HI), every gain and every real option at one magnitude, the
    forward supervisor's reals at ``limits`` where their range allows (its bounded ones and ``supervisor`` as given)."""
    v = {f.name: (HI if f.metadata["range"] == "positive" else -HI) for f in dataclasses.fields(VehicleParams)}
    real = {
        f.name
        for f in dataclasses.fields(Options)
        if "range" in f.metadata and "bounds" not in f.metadata and "unset" not in f.metadata
    }
    fw = {f.name: limits for f in dataclasses.fields(ForwardParams) if f.metadata.get("range") == "positive"}
    return Config(
        VehicleParams(**{**v, **vehicle}),
        Gains(**{f.name: gains for f in dataclasses.fields(Gains)}),
        Options(**{n: limits for n in real}, **options),
        ForwardParams(**{**fw, **supervisor}),
    )


# The corners of the window where the folded constants are extreme: m22 = 2e18 with m33 = 1e-18 (m33/m22
# = 5e-37), gamma2/m33 = 1e36, vp_min^2 = 1e-36 and 1/boundary_layer = 1e18 ('corrected' folds gamma2/m33);
# the second with the longest delay compensation (the predictor's model (1) holds m, the damping, 1/m_ii),
# the first and the third with the forward supervisor (m11 k_u, m33 k_r, m11 - m22, 1/lookahead).
SMALL_YAW = {"Iz": LO, "N_rdot": 0.0}
CORNERS = [
    _corner(
        SMALL_YAW,
        HI,
        LO,
        {"e_off": HI, "psi_on": LO, "psi_off": 1.5, "speed_margin": LO},
        variant="corrected",
        switching="sat",
        forward=True,
    ),
    _corner(
        {},
        LO,
        HI,
        {"e_on": LO, "psi_on": 1.5, "psi_off": 1.57, "speed_margin": 0.999999},
        variant="corrected",
        switching="tanh",
        guards=False,
        delay_steps=DELAY_STEPS_MAX,
    ),
    _corner(
        {"m": LO, "X_udot": 0.0, "Y_vdot": 0.0, **SMALL_YAW},
        LO,
        LO,
        {"e_off": 1.0},
        variant="paper",
        projection=False,
        forward=True,
    ),
]


def float32_constant_problems(text: str) -> list[str]:
    """Floating constants of emitted float32 C that are neither 0 nor a float32 normal."""
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)  # the banner lists the configuration in double
    bad = []
    for mo in FLOAT_LITERAL.finditer(code):
        x = abs(float(mo.group(1)))
        if x != 0 and not FLT32_MIN <= x <= FLT32_MAX:
            bad.append(mo.group(1))
    return bad


def test_the_constant_scan_sees_a_subnormal_and_an_overflow():
    # Not vacuous: what the property below asserts about every emitted constant can fail.
    assert float32_constant_problems("a = 1e-39f; /* 1e-50 */ b = 2.5e38f; c = 0.0f; d = 1.0e+04f;") == ["1e-39"]
    assert float32_constant_problems("x = 3.5e38f * y;") == ["3.5e38"]
    assert len(FLOAT_LITERAL.findall((GENERATED / "uuv_dsmc_f32.c").read_text())) > 50  # it reads the real file


@pytest.fixture(scope="module")
def toolchain():
    require_tools("make", "gcc", "arm-none-eabi-gcc")


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much],
)
@example(cfg=CORNERS[0])
@example(cfg=CORNERS[1])
@example(cfg=CORNERS[2])
@given(cfg=configs)
def test_a_valid_configuration_exports_and_builds_in_both_precisions(toolchain, tmp_path_factory, cfg):
    out = tmp_path_factory.mktemp("cfg")
    export(cfg, out)
    for name in ("uuv_dsmc_f32.c", "uuv_dsmc_f32_api.c"):
        assert float32_constant_problems((out / name).read_text()) == [], (name, cfg)
    proc = subprocess.run(["make", "-j2", "-C", str(out), f"BUILD={out / 'build'}"], capture_output=True, text=True)
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "warning" not in log.lower(), f"{cfg}\n{log[-3000:]}"
    for target in ("host", "m4f"):
        assert (out / "build" / target / "libuuv_dsmc.a").is_file(), target
