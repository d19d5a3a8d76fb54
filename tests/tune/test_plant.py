"""`python -m validation.tune --plant` and `validation.tune.floor --plant`: an unusable plant is exit 2 and one line
before any work; a tiny tuning on a Python plant names it in tune.md with issue 25's target."""

from __future__ import annotations

import pytest

from tests.cli import forbid
from tests.tune.test_command import SPEC  # 60 s circles at dt 0.05, two training and two held-out runs, one generation
from validation.tune import cli, floor, run

pytestmark = pytest.mark.tune

TINY = "tests.sim.tiny_plant"


@pytest.mark.parametrize("main", [cli.main, floor.main], ids=["tune", "floor"])
@pytest.mark.parametrize(
    "plant, needle",
    [
        ("nosuch.module:Plant", "--plant nosuch.module:Plant: cannot import nosuch"),
        (f"{TINY}:BadStep", "step(tau, dt) must return eta"),
        ("missing.fmu", "--plant missing.fmu: no such file"),
    ],
)
def test_an_unusable_plant_exits_2_with_one_line(main, plant, needle, tmp_path, monkeypatch, capsys):
    forbid(monkeypatch, run, "run_tuning")
    forbid(monkeypatch, floor, "floor_table")
    extra = ["--tuned", "docs/tune/paper/tuned.toml"] if main is floor.main else []
    assert main([*extra, "--plant", plant, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --plant") and err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_a_tuning_through_a_python_plant(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("UUV_DSMC_CACHE", str(tmp_path / "cache"))
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    assert cli.main(["--spec", str(spec), "--plant", f"{TINY}:Paper", "--workers", "1", "--out", str(out)]) == 0
    assert "goal <= 0.6 x start" in capsys.readouterr().out
    md = (out / "tune.md").read_text()
    assert f"simulated plant: `{TINY}:Paper` (Python plant, draws applied: f_m," in md
    assert "| median e RMS last 1/4 [m] |" in md and "<= 0.6 x start" in md
