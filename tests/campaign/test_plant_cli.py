"""`python -m validation.campaign --plant`: an unusable plant is exit 2 and one line before any work; a Python plant
end to end (its label and applied draws in the table and campaign.md); resumption never mixes plants."""

from __future__ import annotations

import pandas as pd
import pytest

from tests.cli import forbid
from validation.campaign import cli
from validation.campaign.cli import main

pytestmark = pytest.mark.campaign

TINY = "tests.sim.tiny_plant"


@pytest.mark.parametrize(
    "plant, needle",
    [
        ("nosuch.module:Plant", "--plant nosuch.module:Plant: cannot import nosuch"),
        (f"{TINY}:NoStep", f"--plant {TINY}:NoStep: the plant has no step() method"),
        ("vehicle.fmu", "--plant vehicle.fmu: no such file"),
        ("vehicle", "--plant vehicle: give module:factory (a Python plant) or a .fmu file (a plant FMU)"),
    ],
)
def test_an_unusable_plant_exits_2_with_one_line_before_any_work(plant, needle, tmp_path, monkeypatch, capsys):
    forbid(monkeypatch, cli, "_campaign", "open_client")
    assert main(["--plant", plant, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_a_python_plant_campaign_end_to_end_and_never_mixed_with_another_plant(small_spec_path, tmp_path, capsys):
    out = tmp_path / "out"
    args = ["--spec", str(small_spec_path), "--runs", "4", "--workers", "1", "--out", str(out), "--no-progress"]
    assert main([*args, "--plant", f"{TINY}:Paper"]) == 0
    table = pd.read_parquet(out / "runs.parquet")
    assert set(table["plant"]) == {f"{TINY}:Paper"} and table["finite"].all()
    assert (
        table["plant_applied"].iloc[0].startswith("f_m, f_Iz, f_X_udot")
        and "current" not in table["plant_applied"].iloc[0]
    )
    md = (out / "campaign.md").read_text()
    assert "## Plant" in md and f"Python plant `{TINY}:Paper`" in md and "--plant tests.sim.tiny_plant:Paper" in md
    capsys.readouterr()
    assert main(args) == 2  # the built-in plant on a folder of the Python plant's rows
    err = capsys.readouterr().err
    assert "another campaign (plant = python tests.sim.tiny_plant:Paper sha256:" in err and "builtin here" in err
