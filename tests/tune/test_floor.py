"""The latency floor: hand-computed on the paper's paths, and what a converging law really leaves on a delayed run."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from symbolic.config import Config, Gains
from validation.campaign.engine import evaluate
from validation.campaign.spec import load_spec
from validation.tune.limits import below_level, by_period_and_delay, floor_count, latency_floor, median_evaluator
from validation.tune.training import paper_runs, with_controller

pytestmark = pytest.mark.tune

RUNS = {r.scenario: r for r in paper_runs(load_spec(None))}


def test_no_delay_no_floor():
    assert latency_floor(dataclasses.replace(RUNS["circle"], delay=0, dt=0.1)) == 0.0


@pytest.mark.parametrize("dt, delay", [(0.01, 1), (0.05, 1), (0.1, 2)])
def test_on_the_circle_the_floor_is_the_chord_of_the_arc_flown_in_delay_dt(dt, delay):
    # circle R = 100 m at 1 m/s: the chord of an arc of length s is 2 R sin(s / 2R), the same at every t
    s = delay * dt
    expected = 2 * 100.0 * math.sin(s / 200.0)
    # the floor is an RMS of ~15,000 equal chords computed from sin/cos of t: rounding only
    assert latency_floor(dataclasses.replace(RUNS["circle"], dt=dt, delay=delay)) == pytest.approx(expected, rel=1e-9)


def test_on_the_sinusoid_the_floor_follows_its_speed_between_1_and_sqrt2():
    f = latency_floor(dataclasses.replace(RUNS["sinusoid"], dt=0.1, delay=2))
    # speed sqrt(1 + cos^2(0.01 t)) is in [1, sqrt 2] m/s; over 0.2 s the path is straight to 1e-5 m
    assert 0.2 < f < 0.2 * math.sqrt(2)


def test_floor_count_and_groups():
    runs = [dataclasses.replace(RUNS["circle"], dt=dt, delay=d) for dt, d in ((0.1, 0), (0.1, 1), (0.1, 2), (0.01, 1))]
    assert floor_count(runs, 0.05) == 2  # 0.1 and 0.2 m; not 0 and 0.01 m
    start = [{"e_rms_last_quarter": x} for x in (0.3, 0.2, 0.25, 0.1)]
    tuned = [{"e_rms_last_quarter": x} for x in (0.01, 0.1, 0.2, 0.02)]
    groups = by_period_and_delay(runs, start, tuned)
    assert [(g["dt"], g["delay"], g["runs"]) for g in groups] == [(0.01, 1, 1), (0.1, 0, 1), (0.1, 1, 1), (0.1, 2, 1)]
    assert [g["tuned"] for g in groups] == [0.02, 0.01, 0.1, 0.2]
    with pytest.raises(ValueError, match="rows"):
        by_period_and_delay(runs, start[:2], tuned)


def test_a_converging_law_on_a_delayed_run_sits_on_the_floor(tmp_path, monkeypatch):
    """Why the floor limits the median: gains that settle (here the first tuning's, docs/tuning.md) on the circle
    at dt 0.1 s with 2 periods of delay, no noise or disturbance, end with e RMS = the floor, 0.2 m."""
    monkeypatch.setenv("UUV_DSMC_CACHE", str(tmp_path / "cache"))
    gains = Gains(
        k1=0.7385,
        k2=0.6203,
        k3=0.04343,
        c1=4.86,
        c2=1.696,
        ks1=0.01834,
        ks2=0.1497,
        ws1=11.28,
        ws2=1.673,
        gamma1=4.855,
        gamma2=1.622,
        gamma3=0.1052,
    )
    run = dataclasses.replace(RUNS["circle"], dt=0.1, delay=2, disturbance_scale=0.0)
    e = float(evaluate(with_controller([run], Config(gains=gains)), progress=False)["e_rms_last_quarter"][0])
    # measured 0.2000 against the floor 0.19999; 2 % leaves room for another law variant's settling, while any
    # gain-dependent residual of the size the median target needs (0.04 m) would fail it
    assert e == pytest.approx(latency_floor(run), rel=0.02)


@pytest.mark.parametrize(
    "argv, words",
    [
        ([], ["--tuned", "required"]),
        (["--tuned", "t.toml", "--seed", "-1"], ["--seed -1", "[0, 2^31)"]),
        (["--tuned", "t.toml", "--workers", "0"], ["--workers 0", "[1, 64]"]),
        (["--tuned", "t.toml", "--worker-wait", "-1"], ["--worker-wait -1", "(0, 3600]"]),
        (["--tuned", "t.toml", "--scheduler", "10.0.0.5:8786"], ["--scheduler", "PROTOCOL://HOST:PORT"]),
        (["--tuned", "t.toml", "--scheduler", "tcp://10.0.0.5"], ["--scheduler", "PROTOCOL://HOST:PORT"]),
        (["--tuned", "t.toml", "--scheduler", "tcp://10.0.0.5:99999"], ["--scheduler", "PORT 1 to 65535"]),
        (["--tuned", "t.toml", "--scheduler", "tcp://10.0.0.5:8786", "--workers", "2"], ["--workers", "--scheduler"]),
        (["--tuned", "t.toml", "--bound", "-1"], ["--bound -1", "[0, 100000]"]),
    ],
)
def test_floor_command_refuses_bad_arguments(argv, words, capsys, monkeypatch):
    from tests.cli import forbid, refused
    from validation.tune import floor

    forbid(monkeypatch, floor, "floor_table")
    err = refused(floor.main, argv, capsys)
    assert all(w in err for w in words) and "Traceback" not in err


def test_floor_command_runs_on_the_cluster_it_is_given(monkeypatch):
    """--scheduler reaches open_client as the address (an existing cluster), --workers as None."""
    from contextlib import contextmanager

    from validation.campaign import cluster
    from validation.tune import floor

    asked = []

    class Reached(Exception):
        pass

    @contextmanager
    def fake_client(workers, scheduler):
        asked.append((workers, scheduler))
        raise Reached
        yield  # pragma: no cover - a generator, never resumed

    monkeypatch.setattr(cluster, "open_client", fake_client)
    tuned = Path(__file__).resolve().parents[2] / "docs" / "tune" / "paper" / "tuned.toml"
    with pytest.raises(Reached):
        floor.main(["--tuned", str(tuned), "--scheduler", "tcp://10.0.0.5:8786"])
    assert asked == [(None, "tcp://10.0.0.5:8786")]


def test_a_cluster_fault_is_exit_1_with_one_line(monkeypatch, capsys):
    """Every worker lost (or the scheduler) while the floor's runs are out: one error line, exit 1, no traceback
    (the tuner's own case runs on real processes: tests/tune/test_cluster_faults.py)."""
    from contextlib import contextmanager

    from validation.campaign import cluster
    from validation.tune import floor

    @contextmanager
    def no_cluster(workers, scheduler):
        yield None

    def lost(*args, **kwargs):
        raise cluster.AllWorkersLost("every Dask worker was lost and none came back within 2 s")

    monkeypatch.setattr(cluster, "open_client", no_cluster)
    monkeypatch.setattr(floor, "floor_table", lost)
    tuned = Path(__file__).resolve().parents[2] / "docs" / "tune" / "paper" / "tuned.toml"
    assert floor.main(["--tuned", str(tuned), "--worker-wait", "2"]) == 1
    err = capsys.readouterr().err
    assert err.strip() == "error: every Dask worker was lost and none came back within 2 s", err


@pytest.mark.parametrize("command", ["floor", "tune"])
def test_an_unreachable_scheduler_is_exit_2_naming_it(command, tmp_path, capsys):
    """A --scheduler nobody answers at: one line naming the flag and the address, exit 2, no traceback."""
    pytest.importorskip("distributed")  # before dask.config.set: its exit would drop the defaults distributed adds
    import dask
    from validation.tune import cli, floor

    tuned = Path(__file__).resolve().parents[2] / "docs" / "tune" / "paper" / "tuned.toml"
    argv = {
        "floor": (floor.main, ["--tuned", str(tuned)]),
        "tune": (cli.main, ["--budget", "1", "--out", str(tmp_path / "o")]),
    }[command]
    address = "tcp://127.0.0.1:1"  # port 1 (tcpmux): nothing listens there on a test machine
    # Dask's connect timeout (30 s by default) shortened: the refusal, not the wait, is under test.
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        code = argv[0]([*argv[1], "--scheduler", address])
    err = capsys.readouterr().err
    assert code == 2
    assert f"--scheduler {address}: cannot connect" in err and "Traceback" not in err


def test_floor_command_names_a_missing_configuration(tmp_path, capsys):
    from validation.tune import floor

    assert floor.main(["--tuned", str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err
    assert "none.toml" in err and "Traceback" not in err


def test_the_bound_minimises_the_median_of_the_runs_it_is_given(monkeypatch):
    """The bound's objective is the target's figure on the held-out runs themselves: the median of their e RMS over
    the last quarter, per candidate, in one engine batch."""
    from validation.tune import training

    runs = [dataclasses.replace(RUNS["circle"], dt=0.1, delay=d) for d in (0, 1, 2)]
    seen = []

    def fake(configs, runs_, client=None, **_kw):
        seen.append((len(configs), list(runs_)))
        return [[{"e_rms_last_quarter": x} for x in rows] for rows in ([0.3, 0.01, 0.02], [0.5, 0.4, 0.1])]

    monkeypatch.setattr(training, "evaluate_figures", fake)
    assert median_evaluator(runs)([Config(), Config()]) == [0.02, 0.4]
    assert seen == [(2, runs)]


def test_below_level_counts_the_runs_a_median_needs():
    runs = [dataclasses.replace(RUNS["circle"], dt=0.1, delay=d) for d in (0, 1, 2, 0)]  # floors 0, 0.1, 0.2, 0 m
    rows = [{"e_rms_last_quarter": x} for x in (0.01, 0.1, 0.3, 0.06)]
    # at 0.05 m: two runs have no floor above it, one of them (0.01) is below; the 0.1 m run is not "free"
    assert below_level(runs, rows, 0.05) == {"below": 1, "free": 2, "free_below": 1}
    assert below_level(runs, rows, 0.15) == {"below": 3, "free": 3, "free_below": 3}
