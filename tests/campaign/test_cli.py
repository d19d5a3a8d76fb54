"""`python -m validation.campaign`: argument errors exit 2 before any work; a small campaign end to end; Ctrl-C and resume."""

from __future__ import annotations

import contextlib
import json

import pandas as pd
import pytest

from tests.cli import forbid, refused
from validation.campaign import cli, engine, report
from validation.campaign.cli import main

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
        (["--bogus"], "unrecognized arguments"),
    ],
)
def test_bad_arguments_exit_2_before_any_work(argv, needle, monkeypatch, capsys):
    forbid(monkeypatch, cli, "load_spec", "_campaign", "open_client")
    assert needle in refused(main, argv, capsys)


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
    assert main(["--spec", str(small_spec_path), "--runs", "12", "--workers", "1", "--chunk-size", "5",
                 "--out", str(out), "--no-progress"]) == 0  # fmt: skip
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


def test_ctrl_c_keeps_finished_chunks_and_the_same_command_resumes(small_spec_path, tmp_path, monkeypatch, capsys):
    """An interrupt after two chunks: exit 130, those chunks on disk; rerun: only the rest runs, same table."""

    @contextlib.contextmanager
    def in_process(workers, scheduler):
        yield None  # evaluate() runs in-process, so the interrupt can be injected here

    monkeypatch.setattr(cli, "open_client", in_process)
    monkeypatch.setattr(report, "write_plots", lambda df, out: [])  # plots are the end-to-end test's; saves ~5 s
    argv = ["--spec", str(small_spec_path), "--runs", "12", "--chunk-size", "3", "--no-progress"]
    fresh = tmp_path / "fresh"
    assert main([*argv, "--out", str(fresh)]) == 0

    real, calls = engine.evaluate_chunk, []

    def interrupted(runs):
        calls.append(len(runs))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(runs)

    out = tmp_path / "out"
    monkeypatch.setattr(engine, "evaluate_chunk", interrupted)
    assert main([*argv, "--out", str(out)]) == 130
    assert len(list((out / "parts").glob("chunk-*.parquet"))) == 2
    assert "run the same command again to resume" in capsys.readouterr().err

    calls.clear()
    monkeypatch.setattr(engine, "evaluate_chunk", lambda runs: (calls.append(len(runs)), real(runs))[1])
    assert main([*argv, "--out", str(out)]) == 0
    assert calls == [3, 3]  # only the two chunks not on disk
    assert "resuming: 2 finished chunk(s)" in capsys.readouterr().err
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), pd.read_parquet(fresh / "runs.parquet"), check_exact=True)
