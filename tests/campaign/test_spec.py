"""Campaign specs: bad files refused with the key and the allowed values; draws depend on (seed, run id) only."""

from __future__ import annotations

import dataclasses
import math

import pytest

from symbolic.config import Config
from validation.campaign.spec import BASIN_SPEC, FACTORS, PLANT_FACTORS, SpecError, load_spec

pytestmark = pytest.mark.campaign


def _load(tmp_path, text: str):
    p = tmp_path / "spec.toml"
    p.write_text(text)
    return load_spec(p)


@pytest.mark.parametrize(
    "text,needles",
    [
        ("[draw]\nspeed = { value = 1.0 }\n", ["speed", "allowed", "scenario", "lag"]),
        ("[campaign]\nrunz = 3\n", ["runz", "allowed", "runs"]),
        ("[bogus]\n", ["bogus", "allowed", "campaign"]),
        ("[draw.plant]\nmass = { value = 1.0 }\n", ["mass", "allowed", "X_udot"]),
        ("[draw]\nlag = { uniform = [0.5, 0.1] }\n", ["draw.lag", "empty range", "lo < hi"]),
        ("[draw]\nalong = { uniform = [3.0, 3.0] }\n", ["draw.along", "empty range"]),
        ("[draw]\nscenario = { choice = [] }\n", ["draw.scenario", "non-empty", "circle"]),
        ("[draw]\nheading = { linspace = [1.0, -1.0, 5] }\n", ["draw.heading", "empty range"]),
        ("[noise]\npsi = -0.01\n", ["noise.psi", ">= 0", "rad"]),
        ("[draw]\nnoise_scale = { value = -1.0 }\n", ["draw.noise_scale", "[0, 100]"]),
        ("[draw]\ndt = { choice = [0.01, 2.0] }\n", ["draw.dt", "2.0", "[0.001, 1] s"]),
        ("[draw]\ndt = { value = 0.0 }\n", ["draw.dt", "[0.001, 1] s"]),
        ("[draw]\ndelay = { choice = [0, 3] }\n", ["draw.delay", "integers in [0, 2]"]),
        ("[draw]\ndelay = { uniform = [0, 2] }\n", ["draw.delay", "integers"]),
        ("[draw]\nscenario = { value = 'spiral' }\n", ["draw.scenario", "spiral", "'circle', 'dubins', 'sinusoid'"]),
        ("[draw]\nvariant = { uniform = [0, 1] }\n", ["draw.variant", "discrete", "'paper', 'corrected'"]),
        ("[draw]\nprecision = { value = 'half' }\n", ["draw.precision", "'double', 'float32'"]),
        ("[draw]\ncompensation = { value = 11 }\n", ["draw.compensation", "'config', 'matched', 'off', 0, 1"]),
        ("[draw]\ncompensation = { value = 'always' }\n", ["draw.compensation", "always", "'matched'"]),
        ("[draw]\nlag = 0.3\n", ["draw.lag", "value", "uniform"]),
        ("[draw.plant]\nall = { uniform = [0.0, 1.3] }\n", ["draw.plant.", "[0.01, 100]"]),
        ("[campaign]\nruns = 0\n", ["campaign.runs", ">= 1"]),
        ("[campaign]\nseed = -4\n", ["campaign.seed", ">= 0"]),
        ("[campaign]\nconverged_e_rms = 0\n", ["campaign.converged_e_rms", "> 0"]),
        ("[campaign\n", ["not valid TOML"]),
    ],
)
def test_bad_spec_is_refused_naming_key_and_allowed_values(tmp_path, text, needles):
    with pytest.raises(SpecError) as exc:
        _load(tmp_path, text)
    for n in needles:
        assert n in str(exc.value), (n, str(exc.value))


def test_missing_spec_file(tmp_path):
    with pytest.raises(SpecError, match="does not exist"):
        load_spec(tmp_path / "nope.toml")


def test_default_spec_is_the_issue_s_campaign():
    s = load_spec(None)
    assert s.runs == 10_000 and s.converged_e_rms == 0.5
    assert s.draws["dt"].values == (0.01, 0.02, 0.05, 0.1)
    assert s.draws["disturbance_scale"].values == (0.0, 3.0) and s.draws["lag"].values == (0.0, 0.5)
    assert all(s.draws[f"plant.{n}"].values == (0.7, 1.3) for n in PLANT_FACTORS)
    assert s.noise == (0.1, 0.1, 0.01, 0.02, 0.02, 0.005)


def test_a_partial_spec_keeps_the_defaults(tmp_path):
    s = _load(tmp_path, "[draw]\ndt = { value = 0.05 }\n[draw.plant]\nm = { value = 1.0 }\n")
    d = load_spec(None)
    assert s.draws["dt"].values == (0.05,) and s.draws["lag"] == d.draws["lag"]
    assert s.draws["plant.m"].values == (1.0,) and s.draws["plant.Iz"] == d.draws["plant.Iz"]


def test_draws_depend_on_seed_and_run_id_only():
    s = load_spec(None)
    a = s.draw(17, 99)
    assert a == s.draw(17, 99) == load_spec(None).draw(17, 99)  # no hidden state between draws
    assert a != s.draw(18, 99) and a != s.draw(17, 100)
    # every draw inside its declared range
    for i in range(200):
        r = s.draw(i, 1)
        assert r.scenario in FACTORS["scenario"].options and r.dt in (0.01, 0.02, 0.05, 0.1)
        assert 0 <= r.lag <= 0.5 and -30 <= r.along <= 30 and -math.pi <= r.heading <= math.pi
        assert all(0.7 <= getattr(r, f"f_{n}") <= 1.3 for n in PLANT_FACTORS)
        assert r.controller.options.variant == r.variant


def test_fixing_one_factor_leaves_the_others_draws_alone(tmp_path):
    """Common random numbers: each factor consumes one number whether drawn or fixed."""
    s = load_spec(None)
    fixed = _load(tmp_path, "[draw]\nvariant = { value = 'corrected' }\n")
    a, b = s.draw(3, 5), fixed.draw(3, 5)
    assert b.variant == "corrected"
    assert dataclasses.replace(a, variant="corrected", controller=Config().with_options(variant="corrected")) == b


def test_the_compensation_factor_is_drawn_last_and_moves_no_other_draw(tmp_path):
    # Drawn after the plant's factors: a spec that compensates draws every other factor as one that does not
    # (common random numbers: compensated against uncompensated on the same draws); each value's meaning.
    plain = load_spec(None)
    for text, want in (("'matched'", lambda r: r.delay), ("2", lambda r: 2), ("'off'", lambda r: 0)):
        comp = _load(tmp_path, f"[draw]\ncompensation = {{ value = {text} }}\n")
        for i in range(8):
            a, b = plain.draw(i, 7), comp.draw(i, 7)
            assert b.controller.options.delay_steps == want(b) and a.controller.options.delay_steps == 0
            assert dataclasses.replace(b, compensation="config", controller=a.controller) == a
    grid = _load(tmp_path, "[draw]\ncompensation = { grid = [0, 1, 'matched'] }\n")
    assert [grid.draw(i, 7).compensation for i in range(3)] == ["0", "1", "matched"]


def test_basin_family_is_a_grid_of_starts():
    b = load_spec(BASIN_SPEC)
    assert b.runs == b.grid_size == 3 * 2 * 13 * 13 * 8
    starts = {(r.scenario, r.variant, r.along, r.cross, r.heading) for r in (b.draw(i, b.seed) for i in range(b.runs))}
    assert len(starts) == b.runs  # every grid point exactly once
    r = b.draw(0, b.seed)
    assert (r.along, r.cross, r.heading) == (-30.0, -30.0, -math.pi)
    assert r.noise_scale == 0 and r.delay == 0 and r.lag == 0 and r.dt == 0.01 and r.f_m == 1.1


def test_all_runs_is_the_lazy_sequence_of_draws():
    s = load_spec(None).with_(runs=1_000_000)  # a million runs: nothing is drawn until indexed
    runs = s.all_runs()
    assert len(runs) == 1_000_000
    assert runs[123_456] == s.draw(123_456, s.seed) and runs[-1] == s.draw(999_999, s.seed)
    assert runs[10:13] == [s.draw(i, s.seed) for i in (10, 11, 12)]
    with pytest.raises(IndexError):
        runs[1_000_000]


def test_runspec_fields_are_derived_from_the_vehicle_and_the_sensors():
    """One f_<coefficient> per VehicleParams field, one noise_<sensor> per sensor: a new vehicle field is drawn."""
    from symbolic.config import VehicleParams
    from validation.campaign.spec import SENSORS, RunSpec

    names = [f.name for f in dataclasses.fields(RunSpec)]
    assert [n for n in names if n.startswith("f_")] == [f"f_{f.name}" for f in dataclasses.fields(VehicleParams)]
    assert [n for n in names if n.startswith("noise_") and n not in ("noise_scale", "noise_seed")] == [
        f"noise_{s}" for s in SENSORS
    ]
    run = load_spec(None).draw(3, 2015)
    assert set(run.plant_params(VehicleParams()).__dict__) == {f.name for f in dataclasses.fields(VehicleParams)}
