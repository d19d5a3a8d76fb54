"""`python -m validation.tune` refuses bad arguments with exit 2 and a message naming the flag, before any work."""

from __future__ import annotations

import pytest

from tests.cli import forbid, refused
from validation.tune import cli, settings

pytestmark = pytest.mark.tune


@pytest.fixture
def no_heavy_work(monkeypatch):
    """Argument errors stop before the settings, the spec or a cluster are even loaded."""
    forbid(monkeypatch, settings, "load_settings")


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--budget", "0"], ["--budget 0", "[1, 1,000,000]"]),
        (["--budget", "x"], ["--budget", "invalid int"]),
        (["--workers", "0"], ["--workers 0", "[1, 64]"]),
        (["--workers", "65"], ["--workers 65", "[1, 64]"]),
        (["--scheduler", "not an address"], ["--scheduler", "PROTOCOL://HOST:PORT"]),
        (["--scheduler", "10.0.0.5:8786"], ["--scheduler", "PROTOCOL://HOST:PORT"]),
        (["--scheduler", "tcp://10.0.0.5:8786", "--workers", "2"], ["--workers", "--scheduler"]),
        (["--seed", "-1"], ["--seed -1", "[0, 2^31)"]),
        (["--worker-wait", "0"], ["--worker-wait 0", "(0, 3600]"]),
        (["--worker-wait", "inf"], ["--worker-wait inf", "(0, 3600]"]),
        (["--frobnicate"], ["unrecognized arguments", "--frobnicate"]),
    ],
)
def test_bad_arguments(argv, words, capsys, no_heavy_work, tmp_path):
    err = refused(cli.main, argv + ["--out", str(tmp_path / "o")], capsys)
    for w in words:
        assert w in err
    assert "Traceback" not in err


def test_resume_needs_a_state(tmp_path, capsys, no_heavy_work):
    err = refused(cli.main, ["--resume", "--out", str(tmp_path)], capsys)
    assert "--resume" in err and "cma_state.pkl does not exist" in err


def test_an_existing_state_is_not_overwritten_without_resume(tmp_path, capsys, no_heavy_work):
    (tmp_path / "cma_state.pkl").write_bytes(b"x")
    err = refused(cli.main, ["--out", str(tmp_path)], capsys)
    assert "--out" in err and "--resume" in err
    assert (tmp_path / "cma_state.pkl").read_bytes() == b"x"


def test_out_must_be_a_folder(tmp_path, capsys, no_heavy_work):
    f = tmp_path / "file"
    f.write_text("")
    assert "is a file" in refused(cli.main, ["--out", str(f)], capsys)


def test_a_bad_config_or_spec_is_exit_2_with_the_file_and_key(tmp_path, capsys):
    bad = tmp_path / "v.toml"
    bad.write_text("[gains]\nk1 = -1.0\n")
    assert cli.main(["--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "gains.k1 = -1.0" in err and "> 0" in err and "Traceback" not in err
    spec = tmp_path / "s.toml"
    spec.write_text("[tune]\nbudget = 0\n")
    assert cli.main(["--spec", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "tune.budget = 0" in err and str(spec) in err
