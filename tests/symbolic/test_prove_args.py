"""`python -m symbolic.prove` refuses bad arguments with exit 2 and a message, before the proof runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from symbolic import prove
from tests.cli import forbid, refused

pytestmark = pytest.mark.symbolic


@pytest.fixture
def no_proof(monkeypatch):
    import symbolic.proof.runner as runner

    forbid(monkeypatch, runner, "run_proof")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--samples", "-5"], "--samples -5: must be in [1, 10000000]"),
        (["--samples", "0"], "--samples 0: must be in [1, 10000000]"),
        (["--samples", "10000001"], "--samples 10000001: must be in [1, 10000000]"),
        (["--seed", "-1"], "--seed -1: must be >= 0"),
    ],
)
def test_prove_refuses_out_of_range_arguments(argv, message, capsys, no_proof):
    assert message in refused(prove.main, argv, capsys)


def test_prove_refuses_a_missing_report_folder(tmp_path, capsys, no_proof):
    assert "--report" in refused(prove.main, ["--report", str(tmp_path / "no" / "report.md")], capsys)


def test_prove_reports_a_bad_config_file(tmp_path, capsys, no_proof):
    assert prove.main(["--config", str(tmp_path / "nonexistent.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --config ") and "does not exist" in err and "Traceback" not in err
    bad = tmp_path / "bad.toml"
    bad.write_text("[gains]\nk1 = -1.0\n")
    assert prove.main(["--config", str(bad)]) == 2
    assert "gains.k1 = -1.0: must be > 0" in capsys.readouterr().err
    assert prove.main(["--config", str(tmp_path)]) == 2  # a folder
    assert "--config" in capsys.readouterr().err


@pytest.mark.parametrize(
    "where, words",
    [
        (lambda t: t, "is a folder"),  # the issue's: refused only after the whole proof had run
        (lambda t: t / "none" / "report.md", "folder"),
        (lambda t: (t / "plain.txt").write_text("x") and t / "plain.txt" / "report.md", "is not a folder"),
    ],
)
def test_prove_refuses_a_report_path_it_cannot_write_before_any_work(tmp_path, capsys, no_proof, where, words):
    path = where(tmp_path)
    err = refused(prove.main, ["--report", str(path)], capsys)
    last = err.strip().splitlines()[-1]  # argparse's usage, then one line
    assert last.startswith(f"python -m symbolic.prove: error: --report {path}: ") and words in last, err


def test_prove_refuses_an_unwritable_report_path(capsys, no_proof):
    # /sys refuses a new file even to root, whom permission bits do not stop.
    target = Path("/sys/uuv_dsmc_report.md")
    if prove.report_problem(target) is None:
        pytest.skip("/sys accepts files here")
    assert "cannot write" in refused(prove.main, ["--report", str(target)], capsys)


def test_the_report_check_leaves_no_file_and_keeps_an_existing_one(tmp_path):
    fresh, old = tmp_path / "fresh.md", tmp_path / "old.md"
    old.write_text("previous report\n")
    assert prove.report_problem(fresh) is None and not fresh.exists()
    assert prove.report_problem(old) is None and old.read_text() == "previous report\n"
