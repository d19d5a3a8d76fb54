"""`python -m validation.campaign`: argument errors exit 2 before any work; a small campaign end to end with replay.

Faults and Ctrl-C on real processes: test_cluster_faults.py; resumption rules: test_resume.py."""

from __future__ import annotations

import argparse
import json

import pandas as pd
import pytest

from tests.cli import forbid, refused
from validation.campaign import cli
from validation.campaign.cli import main
from validation.campaign.cluster import add_cluster_arguments, check_cluster_arguments

pytestmark = pytest.mark.campaign


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["--runs", "0"], "--runs 0"),
        (["--runs", "x"], "--runs"),
        (["--workers", "0"], "--workers 0"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "--workers: not with --scheduler"),
        (["--scheduler", "localhost 8786"], "--scheduler"),
        (["--seed", "-1"], "--seed -1"),
        (["--replay", "-2"], "--replay -2"),
        (["--chunk-size", "0"], "--chunk-size 0"),
        (["--worker-wait", "0"], "--worker-wait 0: must be in (0, 3600]"),
        (["--worker-wait", "nan"], "--worker-wait nan"),
        (["--variant", "other"], "--variant"),
        (["--config", "a.toml"] * 9, "at most 8 controllers"),
        (["--config", "default", "--config", "b.toml", "--replay", "1"], "--replay: replays one controller's run"),
        (["--out", "/dev/null/campaign"], "--out /dev/null/campaign: cannot write (/dev/null is not a folder)"),
        (["--bogus"], "unrecognized arguments"),
    ],
)
def test_bad_arguments_exit_2_before_any_work(argv, needle, monkeypatch, capsys):
    forbid(monkeypatch, cli, "load_spec", "_campaign", "open_client")
    assert needle in refused(main, argv, capsys)


@pytest.mark.parametrize(
    "address", ["tcp://[::1]:8786", "tcp://10.0.0.5:8786", "tls://sched.example:1", "tcp://[fe80::1%eth0]:9"]
)
def test_scheduler_addresses_dask_accepts_pass_the_check(address):
    ap = argparse.ArgumentParser()
    add_cluster_arguments(ap, 4)
    check_cluster_arguments(ap, ap.parse_args(["--scheduler", address]), 4)  # would exit 2 if refused


@pytest.mark.parametrize("address", ["tcp://[::1]", "tcp://::1:8786", "tcp://[::1]:70000", "tcp://host:0"])
def test_scheduler_addresses_without_a_valid_port_are_refused(address, monkeypatch, capsys):
    forbid(monkeypatch, cli, "load_spec", "_campaign", "open_client")
    assert "--scheduler" in refused(main, ["--scheduler", address], capsys)


def test_a_bad_config_exits_2_naming_the_key(tmp_path, monkeypatch, capsys):
    forbid(monkeypatch, cli, "_campaign", "open_client")
    bad = tmp_path / "bad.toml"
    bad.write_text("[gains]\nk1 = -1.0\n")
    assert main(["--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "error: --config:" in err and "gains.k1 = -1.0: must be > 0" in err and "Traceback" not in err
    assert main(["--config", "default", "--config", "default"]) == 2
    assert "the same controller" in capsys.readouterr().err


def test_replay_outside_the_campaign_exits_2(monkeypatch, capsys):
    forbid(monkeypatch, cli, "_campaign", "open_client")
    err = refused(main, ["--runs", "10", "--replay", "10"], capsys)
    assert "--replay 10" in err and "[0, 9]" in err


def test_bad_spec_exits_2_naming_the_key(tmp_path, monkeypatch, capsys):
    forbid(monkeypatch, cli, "_campaign", "open_client")
    bad = tmp_path / "bad.toml"
    bad.write_text("[draw]\nlag = { uniform = [0.5, 0.1] }\n")
    assert main(["--spec", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "draw.lag" in err and "empty range" in err and "Traceback" not in err


def test_small_campaign_end_to_end_then_replay(small_spec_path, tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(
            [
                "--spec",
                str(small_spec_path),
                "--runs",
                "12",
                "--workers",
                "1",
                "--chunk-size",
                "5",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    table = pd.read_parquet(out / "runs.parquet")
    assert list(table["run_id"]) == list(range(12))
    assert not (out / "parts").exists()  # merged and cleaned up
    md = (out / "campaign.md").read_text()
    for needle in ("95 % Wilson", "REVERSE status bit", "Worst runs", "--replay", "variant = paper"):
        assert needle in md, needle
    for png in ("basin_paper.png", "factors.png", "e_rms.png"):
        assert (out / png).stat().st_size > 10_000, png
    capsys.readouterr()
    assert main(["--spec", str(small_spec_path), "--runs", "12", "--out", str(out), "--replay", "4"]) == 0
    row = json.loads((out / "replay_4.json").read_text())
    expected = table.iloc[4]
    for k in ("e_rms_last_quarter", "t_reach", "n_reverse", "peak_tau_u", "reversed", "converged"):
        assert row[k] == (None if pd.isna(expected[k]) else expected[k]), k
    assert (out / "replay_4.png").stat().st_size > 10_000


def test_a_config_in_matrix_terms_warns_what_model_1_neglects(tmp_path, monkeypatch, capsys):
    """The campaign runs a config given as M and D matrices, and says on stderr, one warning line per term, what
    of them model (1) leaves out (as every command with --config does: tests/symbolic/test_config.py)."""
    from tests.symbolic.test_config import MATRICES_TOML

    monkeypatch.setattr(cli, "_campaign", lambda *a, **k: 0)  # up to the campaign itself: the config is loaded
    p = tmp_path / "md.toml"
    p.write_text(MATRICES_TOML)
    assert main(["--config", "default", "--config", str(p), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err.splitlines()
    warned = [ln for ln in err if ln.startswith("warning: --config")]
    assert len(warned) == 4 and all(ln.startswith(f"warning: --config {p}: vehicle.") for ln in warned), err
