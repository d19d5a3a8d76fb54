"""`python -m symbolic.prove` refuses bad arguments with exit 2 and a message, before the proof runs."""

from __future__ import annotations

import pytest

from symbolic import prove
from tests.cli import forbid, refused

pytestmark = pytest.mark.symbolic


@pytest.fixture
def no_proof(monkeypatch):
    import symbolic.proof.runner as runner

    forbid(monkeypatch, runner, "run_proof")


@pytest.mark.parametrize("argv, message", [
    (["--samples", "-5"], "--samples -5: must be in [1, 10000000]"),
    (["--samples", "0"], "--samples 0: must be in [1, 10000000]"),
    (["--samples", "10000001"], "--samples 10000001: must be in [1, 10000000]"),
    (["--seed", "-1"], "--seed -1: must be >= 0"),
])  # fmt: skip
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
