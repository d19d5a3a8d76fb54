"""`python -m validation.reproduce` refuses bad arguments with exit 2 and a message, before building the loop."""

from __future__ import annotations

import pytest

from tests.cli import forbid, refused
from validation.sim import reproduce

pytestmark = pytest.mark.closedloop


@pytest.fixture
def no_build(monkeypatch):
    forbid(monkeypatch, reproduce, "controller_functions", "build_closed_loop")


DT_RANGE = "must be in [0.001, 1] s"


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--dt", "inf"], f"--dt inf: {DT_RANGE}"),
        (["--dt", "nan"], f"--dt nan: {DT_RANGE}"),
        (["--dt", "1e-9"], f"--dt 1e-09: {DT_RANGE}"),
        (["--dt", "1e-4"], f"--dt 0.0001: {DT_RANGE}"),
        (["--dt", "0"], f"--dt 0.0: {DT_RANGE}"),
        (["--dt", "100"], f"--dt 100.0: {DT_RANGE}"),
        (["--heading", "nan"], "--heading nan: must be a finite number"),
        (["--heading", "0.3", "--heading", "inf"], "--heading inf: must be a finite number"),
        (["--behind", "nan"], "--behind nan: must be a finite number"),
        (["--left=-inf"], "--left -inf: must be a finite number"),
        (["--seed", "-1"], "--seed -1: must be >= 0"),
        (["--substeps", "0"], "--substeps 0: must be in [1, 100]"),
    ],
)
def test_reproduce_refuses_bad_arguments(argv, message, tmp_path, capsys, no_build):
    assert message in refused(reproduce.main, [*argv, "--out", str(tmp_path / "out")], capsys)
    assert not (tmp_path / "out").exists()


def test_reproduce_dt_bound_follows_the_configuration(tmp_path, capsys, no_build):
    f = tmp_path / "c.toml"
    f.write_text("[options]\ndt_max = 0.05\n")
    err = refused(reproduce.main, ["--config", str(f), "--dt", "0.1", "--out", str(tmp_path / "out")], capsys)
    assert "--dt 0.1: must be in [0.001, 0.05] s" in err and "options.dt_max = 0.05 s" in err


def test_reproduce_reports_an_unwritable_out_folder(capsys, no_build):
    assert reproduce.main(["--out", "/proc/x"]) == 2
    assert capsys.readouterr().err.startswith("error: --out /proc/x: cannot write (")


@pytest.mark.parametrize(
    "plant, needle",
    [
        ("nosuch.module:Plant", "--plant nosuch.module:Plant: cannot import nosuch"),
        ("missing.fmu", "--plant missing.fmu: no such file"),
    ],
)
def test_reproduce_refuses_an_unusable_plant_in_one_line(plant, needle, tmp_path, capsys, no_build):
    assert reproduce.main(["--plant", plant, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err and not (tmp_path / "out").exists()
