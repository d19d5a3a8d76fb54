"""`python -m codegen.fmu` and `python -m validation.fmu`: bad arguments stop early with exit 2 and a message."""

from __future__ import annotations

import importlib.util

import pytest

from codegen import fmu as F
from tests.cli import forbid, refused
from validation.fmu import __main__ as V

pytestmark = pytest.mark.fmu


@pytest.mark.parametrize(
    "argv, flag",
    [(["--precision", "half"], "--precision"), (["--fmi", "1"], "--fmi"), (["--variant", "x"], "--variant")],
)
def test_fmu_refuses_bad_choices(argv, flag, capsys, monkeypatch):
    forbid(monkeypatch, F, "build_fmu")
    assert flag in refused(F.main, argv, capsys)


def test_fmu_refuses_a_missing_config(tmp_path, capsys, monkeypatch):
    forbid(monkeypatch, F, "build_fmu")
    assert F.main(["--config", str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err
    assert "none.toml does not exist" in err and "Traceback" not in err


def test_fmu_without_fmpy_says_what_to_install(capsys, monkeypatch):
    forbid(monkeypatch, F, "build_fmu")
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "fmpy" else real(name, *a))
    assert F.main([]) == 2
    assert "pip install 'uuv-dsmc[fmu]'" in capsys.readouterr().err


def test_fmu_refuses_an_unwritable_out(capsys, monkeypatch):
    forbid(monkeypatch, F, "build_fmu")
    assert F.main(["--out", "/proc/x"]) == 2
    assert capsys.readouterr().err.startswith("error: --out /proc/x: cannot write (")


def test_fmu_command_writes_the_fmu(tmp_path, capsys):
    assert F.main(["--out", str(tmp_path), "--precision", "float32"]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "uuv_dsmc.fmu").is_file()
    assert "FMI 2.0 Co-Simulation, float32" in out and "binaries/linux64/uuv_dsmc.so" in out


def test_check_refuses_a_missing_fmu(tmp_path, capsys, monkeypatch):
    forbid(monkeypatch, V, "build_fmu", "_run_checks")
    assert V.main(["--fmu", str(tmp_path / "no.fmu")]) == 2
    assert "--fmu" in capsys.readouterr().err


def test_check_refuses_an_fmu_of_another_configuration(fmu2_path, capsys, monkeypatch):
    forbid(monkeypatch, V, "build_fmu", "_run_checks")
    assert V.main(["--fmu", str(fmu2_path), "--variant", "corrected"]) == 2
    assert "config.options.variant = 'paper' in the FMU, 'corrected' in the configuration" in capsys.readouterr().err


def test_check_refuses_a_file_that_is_no_fmu(tmp_path, capsys, monkeypatch):
    forbid(monkeypatch, V, "build_fmu", "_run_checks")
    bogus = tmp_path / "x.fmu"
    bogus.write_text("not a zip")
    assert V.main(["--fmu", str(bogus)]) == 2
    assert "not a readable FMU" in capsys.readouterr().err


def test_check_command_passes_and_writes_the_figure(fmu2_path, tmp_path, capsys):
    assert V.main(["--fmu", str(fmu2_path), "--plot", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "FAIL" not in out
    # six checks; Ecos and cmake are optional, and say so when absent
    assert out.count("[ok]") + out.count("[skip]") == 6 and out.count("[skip]") <= 2
    assert "bit-identical (0 of 780011 entries differ" in out
    png = tmp_path / "fmu_circle.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_check_refuses_build_choices_with_a_given_fmu(fmu2_path, capsys, monkeypatch):
    forbid(monkeypatch, V, "build_fmu", "_run_checks")
    assert V.main(["--fmu", str(fmu2_path), "--fmi", "3"]) == 2
    assert "with --fmu they come from the file" in capsys.readouterr().err


def test_the_check_wants_exactly_the_constants_the_build_lists(monkeypatch, tmp_path):
    """An FMU of cfg lists codegen.fmu_model.config_constants(cfg), no more, no less: a constant the
    configuration leaves out (a tau_u_min, [forward] of a non-forward config) is a mismatch as a changed value is."""
    from codegen.fmu_model import config_constants
    from symbolic.config import Config

    cfg = Config()
    listed = {name: value for name, value, _f in config_constants(cfg)}
    assert "config.options.tau_u_min" not in listed and not any(n.startswith("config.forward.") for n in listed)

    def fmu_listing(consts):
        monkeypatch.setattr(V, "_config_of_fmu", lambda fmu: (consts, "double"))
        return V._check_fmu_matches(tmp_path / "x.fmu", cfg)

    assert fmu_listing(dict(listed)) is None
    extra = fmu_listing({**listed, "config.options.tau_u_min": -133.0})
    assert extra == "config.options.tau_u_min = -133.0 in the FMU, left out in the configuration"
    missing = dict(listed)
    del missing["config.gains.k1"]
    assert fmu_listing(missing) == "config.gains.k1 = None in the FMU, 1.7 in the configuration"
