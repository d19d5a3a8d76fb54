"""The decision variables: one table, ranges that hold the paper's gains, an exact unit-box round trip."""

from __future__ import annotations

import dataclasses
import numpy as np
import pytest

from symbolic.config import Config, Gains
from validation.tune.variables import VARIABLES, Variable, active_variables, decode, encode, gain_values

pytestmark = pytest.mark.tune

# log/exp round trip of a double: a few ulp (measured below 5e-16 relative); 1e-12 is far above
# rounding and far below any gain change that matters (the C is exported with 17 significant digits).
ROUND_TRIP = 1e-12


def test_every_tuned_gain_has_one_row_and_the_paper_value_is_inside_its_range():
    names = [v.name for v in VARIABLES]
    assert len(names) == len(set(names))
    assert set(names) >= {"k1", "k2", "k3", "c1", "c2", "ks1", "ks2", "ws1", "ws2", "gamma1", "gamma2", "gamma3"}
    paper = Config()
    for v in active_variables(paper):
        value = getattr(getattr(paper, v.section), v.name)
        assert v.low < value < v.high, f"{v.name} = {value} outside [{v.low}, {v.high}]"
        assert v.log and v.why


def test_log_scale_puts_the_geometric_mean_in_the_middle():
    v = Variable("x", "gains", 0.01, 100.0, True, "test")
    assert v.from_unit(0.5) == pytest.approx(1.0, rel=ROUND_TRIP)
    assert v.from_unit(0.0) == pytest.approx(0.01, rel=ROUND_TRIP) and v.from_unit(1.0) == pytest.approx(
        100.0, rel=ROUND_TRIP
    )
    assert v.from_unit(-3.0) == v.from_unit(0.0) and v.from_unit(7.0) == v.from_unit(1.0)  # clipped into the range
    assert v.to_unit(10.0) == pytest.approx(0.75, rel=ROUND_TRIP)


def test_a_range_must_be_ordered_and_positive_when_logarithmic():
    with pytest.raises(ValueError, match="x"):
        Variable("x", "gains", 0.0, 1.0, True, "")
    with pytest.raises(ValueError, match="x"):
        Variable("x", "gains", 2.0, 1.0, False, "")


def test_decode_of_encode_gives_the_configuration_back():
    cfg = dataclasses.replace(Config(), gains=dataclasses.replace(Gains(), k1=0.37, c2=6.1, ws2=42.0))
    variables = active_variables(cfg)
    back = decode(encode(cfg, variables), cfg, variables)
    for name, value in gain_values(cfg, variables).items():
        assert gain_values(back, variables)[name] == pytest.approx(value, rel=ROUND_TRIP)
    assert back.vehicle == cfg.vehicle and back.options == cfg.options


def test_decode_of_random_points_stays_in_range_and_is_a_valid_config():
    cfg = Config()
    variables = active_variables(cfg)
    rng = np.random.default_rng(11)
    for z in rng.uniform(-0.5, 1.5, size=(50, len(variables))):
        values = gain_values(decode(z, cfg, variables), variables)
        for v in variables:
            assert v.low * (1 - ROUND_TRIP) <= values[v.name] <= v.high * (1 + ROUND_TRIP)


def test_start_points_outside_the_ranges_start_at_the_edge():
    cfg = dataclasses.replace(Config(), gains=dataclasses.replace(Gains(), k1=1000.0))
    z = encode(cfg, active_variables(cfg))
    assert np.all((0 <= z) & (z <= 1)) and z[0] == 1.0


def test_boundary_layer_is_tuned_with_sat_and_tanh_only():
    assert "boundary_layer" not in [v.name for v in active_variables(Config())]
    for switching in ("sat", "tanh"):
        assert "boundary_layer" in [v.name for v in active_variables(Config().with_options(switching=switching))]


def test_gamma_is_tuned_exactly_where_the_configuration_has_it():
    has_gamma = "gamma1" in {f.name for f in dataclasses.fields(Gains)}
    names = [v.name for v in active_variables(Config())]
    assert ("gamma1" in names) == has_gamma and ("gamma3" in names) == has_gamma
    # the paper's nine gains are always tuned
    assert all(n in names for n in ("k1", "k2", "k3", "c1", "c2", "ks1", "ks2", "ws1", "ws2"))
