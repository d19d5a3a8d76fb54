"""The main job of README's first command: `python -m validation` exports, compiles, checks, summarises."""

from __future__ import annotations

import pytest

from validation.__main__ import main

pytestmark = pytest.mark.closedloop


def test_main_job_passes_and_summarises(tmp_path, capsys):
    assert main(["--out", str(tmp_path / "gen"), "--samples", "2000"]) == 0
    out = capsys.readouterr().out
    for line in (
        "SIL      2000 random inputs",
        "circle    e RMS",
        "dubins    e RMS",
        "sinusoid  e RMS",
        "PIL      ",
        "result   all checks passed",
    ):
        assert line in out, (line, out)
    assert (tmp_path / "gen" / "uuv_dsmc.c").is_file()


def test_main_job_bad_config_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text("[vehicle]\nm = -1\n")
    assert main(["--config", str(f), "--out", str(tmp_path / "gen")]) == 2
    err = capsys.readouterr().err
    assert "vehicle.m = -1" in err and "> 0" in err
