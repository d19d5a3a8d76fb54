"""tuned.toml is a complete configuration: it loads into exactly the tuned Config and exports to C."""

from __future__ import annotations

import dataclasses

import pytest

from codegen.export import main as export_main
from symbolic.config import Config, Gains, load_config
from validation.tune.report import config_toml, write_tuned

pytestmark = pytest.mark.tune


def tuned_like() -> Config:
    """Gains of the kind a tuner returns: many digits, some tiny, some large; a non-default option."""
    g = dataclasses.replace(
        Gains(),
        k1=1.1693404276321653,
        k2=0.20376548810758208,
        c1=9.582889770596282,
        ks2=1.2345678901234567e-05,
        ws1=87.65432109876543,
    )
    return dataclasses.replace(Config(), gains=g).with_options(switching="tanh", boundary_layer=0.0123)


def test_every_field_is_written_and_loads_back_exactly(tmp_path):
    cfg = tuned_like()
    path = write_tuned(cfg, tmp_path / "tuned.toml", "Tuned by: a test\nsecond line")
    assert load_config(path) == cfg
    text = path.read_text()
    assert text.startswith("# Tuned by: a test\n# second line\n")
    for section in ("vehicle", "gains", "options"):
        for f in dataclasses.fields(getattr(cfg, section)):
            left_out = getattr(getattr(cfg, section), f.name) is None  # options.tau_u_min: a comment says so
            assert (f"\n# {f.name} left out: " if left_out else f"\n{f.name} = ") in text, f"{section}.{f.name} missing"


def test_asymmetric_surge_limits_are_kept(tmp_path):
    cfg = tuned_like().with_options(tau_u_max=239.0, tau_u_min=-133.0)
    path = write_tuned(cfg, tmp_path / "t.toml", "x")
    assert load_config(path) == cfg and "\ntau_u_min = -133.0" in path.read_text()


def test_a_heavier_vehicle_is_kept(tmp_path):
    cfg = dataclasses.replace(tuned_like(), vehicle=Config().vehicle.scaled(2.0))
    assert load_config(write_tuned(cfg, tmp_path / "t.toml", "x")) == cfg


def test_tuned_toml_exports_to_c_with_the_tuned_gains(tmp_path):
    cfg = tuned_like()
    path = tmp_path / "tuned.toml"
    path.write_text(config_toml(cfg, "test"))
    out = tmp_path / "c"
    assert export_main(["--config", str(path), "--out", str(out)]) == 0
    for name in ("uuv_dsmc.c", "uuv_dsmc.h", "uuv_dsmc_f32.c", "uuv_dsmc_api.h", "uuv_dsmc_f32_api.h"):
        assert (out / name).is_file()
    # the gains are constants of the emitted code, printed with 17 significant digits
    src = (out / "uuv_dsmc.c").read_text()
    for value in (cfg.gains.k1, cfg.gains.ws1):
        assert f"{value:.16e}" in src


def test_the_options_of_a_vehicle_controller_are_kept(tmp_path):
    # Tuned with the forward supervisor (its own parameters) and delay compensation: both survive, the
    # count as a TOML integer, as a user writes it.
    cfg = dataclasses.replace(
        tuned_like().with_options(forward=True, delay_steps=2),
        forward=dataclasses.replace(Config().forward, lookahead=12.5),
    )
    path = write_tuned(cfg, tmp_path / "t.toml", "x")
    text = path.read_text()
    assert load_config(path) == cfg
    assert "\ndelay_steps = 2  #" in text and "\n[forward]\n" in text and "\nlookahead = 12.5  #" in text
    assert "\n[forward]\n" not in config_toml(tuned_like(), "x")  # the paper's law: no supervisor section
