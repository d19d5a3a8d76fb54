"""Resumption never deletes work silently: another campaign is refused naming the difference (exit 2) unless
--fresh; a prefix or an extension of the finished runs reuses them; runs outside a campaign are kept in parts/;
the throughput counts only the runs this invocation computed. In-process (no Dask): the rules are the store's."""

from __future__ import annotations

import contextlib

import pandas as pd
import pytest

from validation.campaign import cli, engine, report
from validation.campaign.cli import main
from validation.campaign.store import todo_ranges

pytestmark = pytest.mark.campaign


@pytest.fixture(autouse=True)
def in_process(monkeypatch):
    """No Dask (evaluate_chunks runs the chunks in this process) and no plots (test_cli's): the rules are the point."""

    @contextlib.contextmanager
    def client(workers, scheduler, say=None):
        yield None

    monkeypatch.setattr(cli, "open_client", client)
    monkeypatch.setattr(report, "write_plots", lambda df, out, prefix="": [])


@pytest.fixture
def counted(monkeypatch):
    """The runs each chunk computes, in order."""
    real, calls = engine.evaluate_chunk, []

    def chunk(runs):
        calls.append([r.run_id for r in runs])
        return real(runs)

    monkeypatch.setattr(engine, "evaluate_chunk", chunk)
    return calls


def _argv(spec, out, *extra):
    return ["--spec", str(spec), "--chunk-size", "4", "--out", str(out), "--no-progress", *extra]


def _table(out) -> pd.DataFrame:
    return pd.read_parquet(out / "runs.parquet")


def test_todo_ranges_fill_the_gaps_at_chunk_boundaries():
    assert todo_ranges([], 10, 4) == [(0, 4), (4, 8), (8, 10)]
    assert todo_ranges([(0, 6)], 10, 4) == [(6, 8), (8, 10)]
    assert todo_ranges([(2, 3), (5, 12)], 10, 4) == [(0, 2), (3, 4), (4, 5)]
    assert todo_ranges([(0, 10)], 10, 4) == []


def test_another_seed_is_refused_naming_it_and_fresh_discards(small_spec_path, tmp_path, capsys, counted):
    out = tmp_path / "out"
    assert main(_argv(small_spec_path, out, "--runs", "8")) == 0
    before = _table(out)
    capsys.readouterr()
    assert main(_argv(small_spec_path, out, "--runs", "8", "--seed", "8")) == 2
    err = capsys.readouterr().err
    assert "seed = 7 there, 8 here" in err and "--fresh" in err and "8 finished runs" in err, err
    pd.testing.assert_frame_equal(_table(out), before)  # untouched
    counted.clear()
    assert main(_argv(small_spec_path, out, "--runs", "8", "--seed", "8", "--fresh")) == 0
    assert "--fresh: discarded 8 finished runs" in capsys.readouterr().err
    assert sum(map(len, counted)) == 8 and (_table(out)["seed"] == 8).all()


def test_another_spec_is_refused_naming_the_factor(small_spec_path, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(_argv(small_spec_path, out, "--runs", "4")) == 0
    other = tmp_path / "other.toml"
    other.write_text(small_spec_path.read_text().replace("0.02, 0.05, 0.1", "0.02, 0.05"))
    capsys.readouterr()
    assert main(_argv(other, out, "--runs", "4")) == 2
    err = capsys.readouterr().err
    assert "draw.dt = choice [0.02, 0.05, 0.1] there, choice [0.02, 0.05] here" in err, err


def test_an_interrupted_campaign_resumes_and_a_prefix_and_an_extension_reuse_what_matches(
    small_spec_path, tmp_path, capsys, counted, monkeypatch
):
    fresh = tmp_path / "fresh"
    assert main(_argv(small_spec_path, fresh, "--runs", "20")) == 0
    clean = _table(fresh)

    out = tmp_path / "out"
    counting = engine.evaluate_chunk  # the fixture's

    def interrupted(runs):
        if runs[0].run_id == 8:
            raise KeyboardInterrupt  # Ctrl-C during the third chunk (the real signal: test_cluster_faults)
        return counting(runs)

    monkeypatch.setattr(engine, "evaluate_chunk", interrupted)
    counted.clear()
    assert main(_argv(small_spec_path, out, "--runs", "20")) == 130
    err = capsys.readouterr().err
    assert "interrupted: 8 finished runs kept in" in err and "resume with: python -m validation.campaign" in err, err

    monkeypatch.setattr(engine, "evaluate_chunk", counting)
    counted.clear()
    assert main(_argv(small_spec_path, out, "--runs", "6")) == 0  # a prefix of the 8 finished: nothing to compute
    cap = capsys.readouterr()
    assert counted == [] and "computed no run" in cap.out
    assert "2 finished runs outside this campaign kept in" in cap.out and "runs 6-7 of `default`" in cap.out, cap.out
    pd.testing.assert_frame_equal(_table(out), clean.iloc[:6], check_exact=True)

    assert main(_argv(small_spec_path, out, "--runs", "20")) == 0  # the extension: only runs 8-19 are computed
    cap = capsys.readouterr()
    assert counted == [[8, 9, 10, 11], [12, 13, 14, 15], [16, 17, 18, 19]], counted
    assert "computed 12 runs in" in cap.out and "8 reused" in cap.out
    md = (out / "campaign.md").read_text()
    assert "This invocation computed 12 of the 20 rows (8 reused" in md
    assert not (out / "parts").exists()  # all merged: nothing left outside
    pd.testing.assert_frame_equal(_table(out), clean, check_exact=True)


def test_a_controller_dropped_from_a_rerun_is_kept_not_deleted(small_spec_path, tmp_path, capsys):
    cfg = tmp_path / "corrected.toml"
    cfg.write_text('[options]\nvariant = "corrected"\n')
    out = tmp_path / "out"
    assert main(_argv(small_spec_path, out, "--runs", "4", "--config", "default", "--config", str(cfg))) == 0
    both = _table(out)
    capsys.readouterr()
    assert main(_argv(small_spec_path, out, "--runs", "4")) == 0
    cap = capsys.readouterr()
    assert "4 finished runs outside this campaign kept in" in cap.out and "`corrected`" in cap.out, cap.out
    assert "computed no run" in cap.out
    assert main(_argv(small_spec_path, out, "--runs", "4", "--config", "default", "--config", str(cfg))) == 0
    assert "computed no run" in capsys.readouterr().out  # both controllers' rows came back from disk
    pd.testing.assert_frame_equal(_table(out), both, check_exact=True)


def test_a_table_an_earlier_version_wrote_is_not_overwritten(small_spec_path, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    pd.DataFrame({"run_id": [0, 1]}).to_parquet(out / "runs.parquet")
    assert main(_argv(small_spec_path, out, "--runs", "4")) == 2
    assert "does not say which campaign it holds" in capsys.readouterr().err
    assert main(_argv(small_spec_path, out, "--runs", "4", "--fresh")) == 0
