"""The campaign on real Dask processes (a `dask scheduler` and `dask worker` subprocesses on 127.0.0.1): a worker
killed by its pid, every worker killed (with and without one coming back), a chunk that kills its worker
every time, a real SIGINT, an unreachable scheduler. Each fault ends within its bound, with exit code and one line,
and the resumed table equals the clean one bit for bit."""

from __future__ import annotations

import contextlib
import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import dask
import pandas as pd
import pytest

from validation.campaign import cli, report
from validation.campaign.cluster import SCHEDULER_ANSWER
from validation.campaign.cli import main

from .processes import HOOKS, START_TIMEOUT, Cluster, free_port, wait_for_parts

pytestmark = pytest.mark.campaign

#: Each chunk of the hooked workers sleeps this long [s]: 12 chunks of 2 runs then take ~2 s on two workers,
#: a window in which a kill or an interrupt lands while chunks are in flight (the runs themselves cost ~1 ms).
CHUNK_SLEEP = "0.3"
#: --worker-wait of the test that lets it expire [s].
SHORT_WAIT = 2.0
#: Bound of a fault's end past its documented wait [s] (the issue's target: the wait + 10 s).
SLACK = 10.0


@pytest.fixture(scope="module")
def cluster():
    """One scheduler for the module; allowed-failures 1 (Dask's default is 3) so a chunk that kills its worker
    is given up after 2 deaths instead of 4: the same path, ~6 s less of worker restarts; worker-saturation 1
    (default 1.1) so a one-thread worker holds one task at a time and Dask blames the chunk that kills."""
    c = Cluster(
        {"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1", "DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION": "1.0"}
    )
    yield c
    c.close()


@pytest.fixture
def workers(cluster):
    yield cluster
    cluster.kill_workers()


@pytest.fixture(autouse=True)
def no_plots(monkeypatch):
    # the plots are test_cli's (end to end); here they would cost ~5 s a finished campaign on the loaded machine
    monkeypatch.setattr(report, "write_plots", lambda df, out, prefix="": [])


def _argv(spec: Path, out: Path, *extra: str) -> list[str]:
    return ["--spec", str(spec), "--chunk-size", "2", "--out", str(out), "--no-progress", *extra]


@pytest.fixture(scope="module")
def clean(small_spec_path, tmp_path_factory):
    """The small campaign's table from the command run in-process without Dask: what every faulty run must give."""

    @contextlib.contextmanager
    def in_process(workers, scheduler, say=None):
        yield None

    out = tmp_path_factory.mktemp("clean")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cli, "open_client", in_process)
        mp.setattr(report, "write_plots", lambda df, out, prefix="": [])
        assert main(_argv(small_spec_path, out)) == 0
    return pd.read_parquet(out / "runs.parquet")


def _same(out: Path, clean: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), clean, check_exact=True)


class _Command:
    """The command as a subprocess, its stderr read as it comes with each line's arrival time."""

    def __init__(self, argv: list[str], **kw):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "validation.campaign", *argv],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            **kw,
        )
        self.lines: list[tuple[float, str]] = []
        self._reader = _in_thread(lambda: self.lines.extend((time.monotonic(), line) for line in self.proc.stderr))

    def wait(self) -> tuple[int, str]:
        """Exit status and stderr (a hang is a failure: it must end within START_TIMEOUT)."""
        rc = self.proc.wait(timeout=START_TIMEOUT)
        self._reader.join(timeout=START_TIMEOUT)
        return rc, "".join(line for _, line in self.lines)

    def when(self, prefix: str) -> float:
        """When the first line starting with ``prefix`` arrived (monotonic clock)."""
        return next(t for t, line in self.lines if any(seg.startswith(prefix) for seg in line.split("\r")))


def _in_thread(fn) -> threading.Thread:
    t = threading.Thread(target=fn, daemon=True)
    t.start()
    return t


def _resume(err: str) -> list[str]:
    """The arguments of the resume command the failure printed."""
    m = re.search(r"resume with: (python -m validation\.campaign .*)$", err, re.M)
    assert m, err
    return shlex.split(m.group(1))[3:]


def test_a_worker_killed_by_pid_is_reported_once_and_the_table_is_clean(
    workers, small_spec_path, tmp_path, clean, capsys
):
    # each worker its own build cache: no shared filesystem, so each builds its loops and exports the corrected
    # variant's C (a configuration other than the default) itself
    victim, _ = (
        workers.start_worker(
            hooks={"UUV_DSMC_TEST_CHUNK_SLEEP": CHUNK_SLEEP, "UUV_DSMC_CACHE": str(tmp_path / f"cache{i}")}
        )
        for i in (1, 2)
    )
    workers.wait_for_workers(2)
    out = tmp_path / "out"

    def kill():
        wait_for_parts(out)
        victim.kill()

    killer = _in_thread(kill)
    assert main(_argv(small_spec_path, out, "--scheduler", workers.address)) == 0
    killer.join()
    err = capsys.readouterr().err
    assert victim.poll() is not None
    assert len(re.findall(r"^lost Dask worker tcp://127\.0\.0\.1:\d+", err, re.M)) == 1, err
    assert list((tmp_path / "cache2").glob("controller-*"))  # the survivor exported the corrected law's C
    _same(out, clean)


def test_every_worker_lost_ends_after_the_wait_keeping_chunks_and_the_resume_gives_the_clean_table(
    workers, small_spec_path, tmp_path, clean, capsys
):
    for _ in range(2):
        workers.start_worker(hooks={"UUV_DSMC_TEST_CHUNK_SLEEP": CHUNK_SLEEP})
    workers.wait_for_workers(2)
    out = tmp_path / "out"
    # with the progress bar: its clock must keep moving while nothing finishes
    argv = [
        a
        for a in _argv(small_spec_path, out, "--scheduler", workers.address, "--worker-wait", str(SHORT_WAIT))
        if a != "--no-progress"
    ]
    cmd = _Command(argv)
    wait_for_parts(out)
    workers.kill_workers()
    killed = time.monotonic()
    rc, err = cmd.wait()
    assert rc == 1, err
    took = cmd.when("error:") - killed  # the command's own bound; its interpreter's exit comes after (< START_TIMEOUT)
    with capsys.disabled():  # the report's figure (pytest -s)
        print(f"all workers lost: error line {took:.1f} s after the kill, --worker-wait {SHORT_WAIT:g}")
    assert took <= SHORT_WAIT + SLACK, f"ended {took:.1f} s after the last worker died (wait {SHORT_WAIT} s)"
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "every Dask worker was lost" in errors[0] and "kept in" in errors[0], err
    assert f"waiting up to {SHORT_WAIT:g} s" in err
    # the bar's frames after the loss: same count, elapsed time still growing
    frames = re.findall(r"(\d+)/24 \[(\d\d):(\d\d)", err.split("every Dask worker is lost")[-1])
    assert len({int(m) * 60 + int(s) for n, m, s in frames if n == frames[-1][0]}) >= 2, err[-2000:]
    kept = len(list((out / "parts").glob("*/runs-*.parquet")))
    assert 1 <= kept < 12

    workers.start_worker()
    workers.wait_for_workers(1)
    capsys.readouterr()
    assert main(_resume(err)) == 0
    assert f"{2 * kept} finished runs reused" in capsys.readouterr().err
    _same(out, clean)


def test_every_worker_lost_then_one_back_within_the_wait_finishes(workers, small_spec_path, tmp_path, clean, capsys):
    for _ in range(2):
        workers.start_worker(hooks={"UUV_DSMC_TEST_CHUNK_SLEEP": CHUNK_SLEEP})
    workers.wait_for_workers(2)
    out = tmp_path / "out"

    def kill_then_restart():
        wait_for_parts(out)
        workers.kill_workers()
        time.sleep(1.5)  # long enough for the campaign to see no worker
        workers.start_worker()

    helper = _in_thread(kill_then_restart)
    assert main(_argv(small_spec_path, out, "--scheduler", workers.address, "--worker-wait", "45")) == 0
    helper.join()
    err = capsys.readouterr().err
    assert "every Dask worker is lost: waiting up to 45 s" in err and "connected after" in err, err
    _same(out, clean)


def test_a_chunk_that_kills_its_worker_every_time_ends_with_one_line(workers, small_spec_path, tmp_path, clean, capsys):
    # two workers, each killed by chunk 4-5 when it runs it: Dask gives up after the second death (allowed-failures
    # 1); without a nanny nothing restarts them, so both start at once (a nanny's restarts cost ~3 s each)
    for _ in range(2):
        workers.start_worker(hooks={"UUV_DSMC_TEST_KILL_RUN": "5"})
    workers.wait_for_workers(2)
    out = tmp_path / "out"
    t0 = time.monotonic()
    cmd = _Command(_argv(small_spec_path, out, "--scheduler", workers.address))
    rc, err = cmd.wait()
    assert rc == 1, err
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, err
    assert "chunk runs 4-5 of `default`: the worker running it died every time" in errors[0], errors[0]
    assert "KilledWorker" in errors[0]
    assert "resume with: python -m validation.campaign" in errors[0]
    with capsys.disabled():  # the report's figure (pytest -s)
        print(f"KilledWorker: error line {cmd.when('error:') - t0:.1f} s after the start")

    assert all(w.poll() is not None for w in workers.workers)  # both killed by the chunk
    workers.kill_workers()
    workers.start_worker()
    workers.wait_for_workers(1)
    assert main(_resume(err)) == 0
    _same(out, clean)


def test_a_real_sigint_to_the_command_keeps_chunks_and_stops_its_local_cluster(
    small_spec_path, tmp_path, clean, workers, capsys
):
    out = tmp_path / "out"
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__PRELOAD=f"['{HOOKS}']", UUV_DSMC_TEST_CHUNK_SLEEP=CHUNK_SLEEP)
    # its own process group, as a shell's foreground job: the SIGINT reaches the command and its workers alike
    cmd = _Command(_argv(small_spec_path, out, "--workers", "1"), env=env, start_new_session=True)
    wait_for_parts(out)
    os.killpg(cmd.proc.pid, signal.SIGINT)
    t0 = time.monotonic()
    rc, err = cmd.wait()
    assert rc == 130, err
    took = cmd.when("interrupted:") - t0
    with capsys.disabled():  # the report's figure (pytest -s)
        print(f"SIGINT: 'interrupted' line {took:.1f} s after the signal, exit {time.monotonic() - t0:.1f} s")
    assert took < SLACK
    assert "Traceback" not in err and "interrupted:" in err and "kept in" in err, err
    deadline = time.monotonic() + SLACK  # the local cluster's processes end with it
    while True:
        try:
            os.killpg(cmd.proc.pid, 0)
        except ProcessLookupError:
            break
        assert time.monotonic() < deadline, "processes of the interrupted command's local cluster are still running"
        time.sleep(0.1)
    workers.start_worker()
    workers.wait_for_workers(1)
    resume = _resume(err)
    i = resume.index("--workers")
    assert main([*resume[:i], *resume[i + 2 :], "--scheduler", workers.address]) == 0  # its rows on the running cluster
    _same(out, clean)


def test_a_refused_connection_fails_within_5_s_and_writes_nothing(small_spec_path, tmp_path, capsys):
    out = tmp_path / "out"
    t0 = time.monotonic()
    assert main(_argv(small_spec_path, out, "--scheduler", f"tcp://127.0.0.1:{free_port()}")) == 2
    assert time.monotonic() - t0 < 5.0  # the bound
    err = capsys.readouterr().err
    assert "connecting to tcp://127.0.0.1:" in err and "connection refused" in err and "Traceback" not in err, err
    assert not out.exists()


def test_a_silent_scheduler_says_connecting_and_fails_after_the_connect_timeout(small_spec_path, tmp_path, capsys):
    """A port that accepts TCP but never speaks Dask: the command waits Dask's connect timeout (2 s here), no more."""
    out = tmp_path / "out"
    with socket.socket() as s, dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
        s.bind(("127.0.0.1", 0))
        s.listen(8)
        t0 = time.monotonic()
        assert main(_argv(small_spec_path, out, "--scheduler", f"tcp://127.0.0.1:{s.getsockname()[1]}")) == 2
        took = time.monotonic() - t0
    err = capsys.readouterr().err
    assert "connecting to tcp://127.0.0.1:" in err and "(up to 2 s)" in err and "Traceback" not in err, err
    assert took < 2.0 + SLACK
    assert not out.exists()


def test_the_scheduler_lost_ends_within_its_answer_bound_keeping_chunks_and_the_resume_gives_the_clean_table(
    small_spec_path, tmp_path, clean
):
    own = Cluster()  # its own scheduler: the module's serves the other tests
    try:
        for _ in range(2):
            own.start_worker(hooks={"UUV_DSMC_TEST_CHUNK_SLEEP": CHUNK_SLEEP})
        own.wait_for_workers(2)
        out = tmp_path / "out"
        cmd = _Command(_argv(small_spec_path, out, "--scheduler", own.address))
        wait_for_parts(out)
        own.scheduler.kill()
        own.scheduler.wait()
        killed = time.monotonic()
        rc, err = cmd.wait()
    finally:
        own.close()
    assert rc == 1, err
    assert cmd.when("error:") - killed <= SCHEDULER_ANSWER + SLACK, err
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    # either path names the scheduler: the watch's "stopped answering", or Dask's cancelling the chunks in flight
    assert len(errors) == 1 and "Dask scheduler" in errors[0] and "kept in" in errors[0], err
    kept = len(list((out / "parts").glob("*/runs-*.parquet")))
    assert 1 <= kept < 12
    with pytest.MonkeyPatch.context() as mp:  # the rest in-process, as the clean table was made
        mp.setattr(cli, "open_client", _in_process)
        resume = _resume(err)
        i = resume.index("--scheduler")
        assert main([*resume[:i], *resume[i + 2 :]]) == 0
    _same(out, clean)


@contextlib.contextmanager
def _in_process(workers, scheduler, say=None):
    yield None
