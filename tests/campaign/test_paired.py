"""Paired comparison: the figures against counts and medians computed here from the table; --config A --config B on
the same draws end to end (every row of both, one PNG, the tables of campaign.md)."""

from __future__ import annotations

import contextlib
import json
import math

import numpy as np
import pandas as pd
import pytest

from validation.campaign import cli, report
from validation.campaign.cli import main
from validation.campaign.paired import ALL_RUNS, PAIRED_METRICS, compare, pair_runs

pytestmark = pytest.mark.campaign

TUNED = "docs/tune/paper/tuned.toml"


def _table(n: int, seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    return pd.DataFrame(
        {
            "run_id": np.arange(n),
            "converged": rng.random(n) < 0.8,
            "reversed": rng.random(n) < 0.4,
            "e_rms_last_quarter": rng.lognormal(-2, 1, n),
            "tv_tau_r": rng.lognormal(3, 0.5, n),
            "finite": True,
            "along": rng.uniform(-30, 30, n),
            "heading": rng.uniform(-math.pi, math.pi, n),
        }
    )


def test_figures_equal_the_counts_and_medians_of_the_pairs():
    a = _table(400, 1)
    b = _table(400, 2).assign(along=a["along"], heading=a["heading"])  # the pairs share their draws
    b.loc[7, "finite"] = False  # a blow-up: infinite e RMS and chattering, never the median here
    figures = compare(a.sample(frac=1, random_state=3), b)  # pairing is by run id, not row order
    groups = [ALL_RUNS, "facing along, ahead", "facing along, behind", "facing away, ahead", "facing away, behind"]
    assert [(f.metric.name, f.group) for f in figures] == [(m.name, g) for m in PAIRED_METRICS for g in groups]
    facing, ahead = a["heading"].abs() <= math.pi / 2, a["along"] > 0
    masks = {
        ALL_RUNS: np.ones(400, bool),
        "facing along, ahead": facing & ahead,
        "facing along, behind": facing & ~ahead,
        "facing away, ahead": ~facing & ahead,
        "facing away, behind": ~facing & ~ahead,
    }
    for f in figures:
        m = masks[f.group]
        assert f.runs == m.sum()
        col = f.metric.column
        if f.metric.kind == "fraction":
            ya, yb = a[col][m], b[col][m]
            assert (f.a_only, f.b_only) == ((ya & ~yb).sum(), (yb & ~ya).sum())
            assert f.estimate == pytest.approx(yb.mean() - ya.mean(), abs=1e-15)
        else:
            vb = b[col].where(b["finite"], np.inf)[m]
            assert f.estimate == pytest.approx(np.median(vb) / np.median(a[col][m]), rel=1e-12)
        assert f.lower <= f.estimate <= f.upper
    assert figures == compare(a, b)  # seeded: the same figures every time


def test_pairs_need_the_same_runs():
    a = _table(10, 1)
    with pytest.raises(ValueError, match="1 run"):
        pair_runs(a, a.iloc[:-1])
    with pytest.raises(ValueError, match="more than once"):
        pair_runs(pd.concat([a, a.iloc[:1]]), a)


def test_two_configs_run_on_the_same_draws_end_to_end(small_spec_path, tmp_path, monkeypatch, capsys):
    @contextlib.contextmanager
    def in_process(workers, scheduler, say=None):
        yield None

    monkeypatch.setattr(cli, "open_client", in_process)
    monkeypatch.setattr(report, "write_plots", lambda df, out, prefix="": [])  # the comparison PNG stays
    out = tmp_path / "out"
    assert (
        main(
            [
                "--spec",
                str(small_spec_path),
                "--runs",
                "16",
                "--chunk-size",
                "5",
                "--out",
                str(out),
                "--no-progress",
                "--config",
                "default",
                "--config",
                TUNED,
                "--variant",
                "paper",
            ]
        )
        == 0
    )
    table = pd.read_parquet(out / "runs.parquet")
    assert list(table["controller"]) == ["default"] * 16 + ["tuned"] * 16
    a, b = (table[table["controller"] == c].reset_index(drop=True) for c in ("default", "tuned"))
    assert (a["controller_variant"] == "paper").all() and (b["controller_variant"] == "paper").all()
    assert set(a["variant"]) == {"paper", "corrected"}  # drawn, kept, overridden by --variant
    controller_cols = {"controller", "config_hash", "config_diff", "controller_hash", "controller_variant"}
    drawn = [c for c in a.columns if c not in controller_cols and c in b.columns and c not in report_metrics()]
    pd.testing.assert_frame_equal(a[drawn], b[drawn])  # common random numbers: the same draws, run by run
    assert (a["e_rms_last_quarter"] != b["e_rms_last_quarter"]).any()  # and another controller
    assert b["config_diff"].iloc[0].startswith("gains.k1=2.17941; gains.k2=0.393075")
    assert (out / "comparison.png").stat().st_size > 10_000
    md = (out / "campaign.md").read_text()
    for needle in (
        "## Paired comparison",
        "### `tuned` against `default` on the same 16 runs",
        "Newcombe",
        "paired bootstrap",
        "facing away, behind",
        "| gains.k1 | 2.17941 | 1.7 | 1/s |",
        "## Controller `tuned`",
        "--config docs/tune/paper/tuned.toml --variant paper --runs 16",
    ):
        assert needle in md, needle
    f = {(x.metric.name, x.group): x for x in compare(a, b)}[("converged", ALL_RUNS)]
    assert f"| **converged**, all runs | 16 | {100 * f.a:.1f} % | {100 * f.b:.1f} % |" in md

    capsys.readouterr()
    assert (
        main(
            [
                "--spec",
                str(small_spec_path),
                "--runs",
                "16",
                "--out",
                str(out),
                "--config",
                TUNED,
                "--variant",
                "paper",
                "--replay",
                "3",
            ]
        )
        == 0
    )
    row = json.loads((out / "replay_3.json").read_text())
    for k in ("controller", "config_hash", "e_rms_last_quarter", "tv_tau_r", "reversed"):
        assert row[k] == b.loc[3, k], k


def report_metrics() -> set[str]:
    from validation.campaign.metrics import METRICS

    return set(METRICS)


def test_compensation_and_forward_end_to_end(small_spec_path, tmp_path, monkeypatch):
    # One campaign, the same draws: the default controller compensating each run's drawn delay (the spec's
    # compensation = matched), one pinned uncompensated, the forward supervisor (pinned uncompensated too);
    # the table says what ran, campaign.md holds the delay-compensation table and the forward section.
    @contextlib.contextmanager
    def in_process(workers, scheduler, say=None):
        yield None

    monkeypatch.setattr(cli, "open_client", in_process)
    monkeypatch.setattr(report, "write_plots", lambda df, out, prefix="": [])
    spec = tmp_path / "matched.toml"
    spec.write_text(small_spec_path.read_text().replace("[draw]\n", '[draw]\ncompensation = { value = "matched" }\n'))
    nocomp, fwd = tmp_path / "nocomp.toml", tmp_path / "forward.toml"
    nocomp.write_text("[options]\ndelay_steps = 0\n")
    fwd.write_text("[options]\nforward = true\ndelay_steps = 0\n")
    out = tmp_path / "out"
    assert (
        main(
            [
                "--spec",
                str(spec),
                "--runs",
                "12",
                "--out",
                str(out),
                "--no-progress",
                "--config",
                "default",
                "--config",
                str(nocomp),
                "--config",
                str(fwd),
            ]
        )
        == 0
    )
    table = pd.read_parquet(out / "runs.parquet")
    a, b, f = (table[table["controller"] == c].reset_index(drop=True) for c in ("default", "nocomp", "forward"))
    assert (a["controller_delay_steps"] == a["delay"]).all() and set(a["delay"]) == {0, 1, 2}
    assert (b["controller_delay_steps"] == 0).all() and (f["controller_delay_steps"] == 0).all()
    undelayed = a["delay"] == 0  # compensating 0 periods is the uncompensated controller itself: the same rows
    assert (a["e_rms_last_quarter"][undelayed] == b["e_rms_last_quarter"][undelayed]).all()
    assert (a["e_rms_last_quarter"][~undelayed] != b["e_rms_last_quarter"][~undelayed]).all()
    # every run starts in approach (ctl_init); in these 60 s runs most have not handed over yet (median 88 s)
    assert (f["n_approach"] > 0).all() and ((f["mode_switches"] == 0) == f["t_handover"].isna()).all()
    assert (a["mode_switches"] == 0).all() and a["t_handover"].isna().all()
    md = (out / "campaign.md").read_text()
    for needle in (
        "## Delay compensation",
        "| true delay | `default`, compensation 0 | `default`, compensation 1 | `default`, compensation 2 | "
        "`nocomp`, compensation 0 |",
        "### Forward supervisor (`forward`)",
        "switches median / p99 / max",
        "| pinned: 0 |",
        "| the spec's compensation |",
    ):
        assert needle in md, needle
