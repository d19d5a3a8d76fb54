"""python -m validation.delay and validation.delay.cycles refuse bad arguments with one line and exit 2."""

from __future__ import annotations

import pytest

from validation.delay import cycles
from validation.delay.cli import main

pytestmark = pytest.mark.closedloop


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--runs", "0"], "--runs 0: must be 1 to 10000"),
        (["--seed", "-1"], "--seed -1: must be >= 0"),
        (["--out", "/nonexistent/folder"], "--out /nonexistent/folder: not a folder"),
    ],
)
def test_bad_arguments_exit_2(argv, words, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and words in capsys.readouterr().err


def test_a_config_that_already_compensates_is_refused(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_text("[options]\ndelay_steps = 2\n")
    assert main(["--config", str(f)]) == 2
    assert "options.delay_steps = 2; the study sets the compensation per cell" in capsys.readouterr().err
    f.write_text("[options]\ndelay_steps = 20\n")
    assert main(["--config", str(f)]) == 2
    assert "an integer in [0, 10]" in capsys.readouterr().err


@pytest.mark.parametrize("argv, words", [(["--n", "11"], "--n 11: must be 1 to 10"), (["--rows", "0"], "--rows 0")])
def test_cycles_bad_arguments_exit_2(argv, words, capsys):
    with pytest.raises(SystemExit) as exc:
        cycles.main(argv)
    assert exc.value.code == 2 and words in capsys.readouterr().err
