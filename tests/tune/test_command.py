"""`python -m validation.tune` end to end on a tiny campaign: the real engine on a one-worker local cluster."""

from __future__ import annotations

import csv

import pytest

from codegen.export import main as export_main
from symbolic.config import load_config
from validation.tune import cli
from validation.tune.variables import active_variables, gain_values

pytestmark = pytest.mark.tune

#: 60 s circles at dt 0.05 (1,200 periods), two training and two held-out runs, one generation of two:
#: three controller builds of ~2 s each on an idle core, the whole command in about half a minute.
SPEC = """
[campaign]
duration = 60.0
[draw]
scenario = { value = "circle" }
dt = { value = 0.05 }
[tune]
training_runs = 2
validation_runs = 2
popsize = 2
budget = 2
"""


def test_the_command_tunes_and_writes_a_config_that_exports(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("UUV_DSMC_CACHE", str(tmp_path / "cache"))  # inherited by the worker processes
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    assert cli.main(["--spec", str(spec), "--workers", "1", "--out", str(out), "--seed", "3"]) == 0
    printed = capsys.readouterr().out
    assert "generation 1/1" in printed and "median e RMS last 1/4" in printed

    for name in (
        "tuned.toml",
        "tune.md",
        "convergence.png",
        "circle_paper_vs_tuned.png",
        "history.csv",
        "evaluations.csv",
        "cma_state.pkl",
    ):
        assert (out / name).is_file(), name
    tuned = load_config(out / "tuned.toml")
    # tuned.toml holds the best candidate evaluated (or the start point, if none beat it)
    with (out / "evaluations.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1 + 2
    best = min(rows, key=lambda r: float(r["objective"]))
    for name, value in gain_values(tuned, active_variables(tuned)).items():
        assert value == float(best[name])
    md = (out / "tune.md").read_text()
    assert "## Held-out check" in md and "| median e RMS last 1/4 [m] |" in md and "| circle | tuned |" in md
    assert export_main(["--config", str(out / "tuned.toml"), "--out", str(tmp_path / "c")]) == 0
    assert (tmp_path / "c" / "uuv_dsmc_api.h").is_file()
