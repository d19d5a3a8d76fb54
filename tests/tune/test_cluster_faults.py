"""The tuner on real Dask processes (a `dask scheduler` and a `dask worker` subprocess on 127.0.0.1): every worker
lost and the scheduler lost each end the command within their bound with exit 1, one error line that says what
--out keeps and the command to carry on with, and no traceback."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tests.campaign.processes import START_TIMEOUT, Cluster
from validation.campaign.cluster import SCHEDULER_ANSWER, WATCH_PERIOD

from .test_command import SPEC

pytestmark = pytest.mark.tune

#: Each chunk of the hooked worker sleeps this long [s] before it runs: the first generation is then in flight for
#: half a minute, a window the kill lands in whatever the machine's load (the runs themselves take ~1 s).
CHUNK_SLEEP = "30"
#: --worker-wait of the test that lets it expire [s].
SHORT_WAIT = 2.0
#: Bound of a fault's end past its documented wait [s], as in tests/campaign/test_cluster_faults.py.
SLACK = 10.0


class _Tune:
    """`python -m validation.tune` as a subprocess; its stdout and stderr lines read as they come, with their times."""

    def __init__(self, argv: list[str]):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "validation.tune", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.out: list[tuple[float, str]] = []
        self.err: list[tuple[float, str]] = []
        self._readers = [
            threading.Thread(target=lambda: self.out.extend((time.monotonic(), ln) for ln in self.proc.stdout)),
            threading.Thread(target=lambda: self.err.extend((time.monotonic(), ln) for ln in self.proc.stderr)),
        ]
        for t in self._readers:
            t.daemon = True
            t.start()

    def wait_for_stdout(self, prefix: str) -> None:
        deadline = time.monotonic() + START_TIMEOUT
        while not any(ln.startswith(prefix) for _, ln in self.out):
            assert self.proc.poll() is None, "".join(ln for _, ln in self.err)
            assert time.monotonic() < deadline, f"no line {prefix!r} within {START_TIMEOUT} s"
            time.sleep(0.05)

    def wait(self) -> tuple[int, str]:
        rc = self.proc.wait(timeout=START_TIMEOUT)
        for t in self._readers:
            t.join(timeout=START_TIMEOUT)
        return rc, "".join(ln for _, ln in self.err)

    def when(self, prefix: str) -> float:
        return next(t for t, ln in self.err if ln.startswith(prefix))


@pytest.fixture
def cluster(tmp_path):
    c = Cluster()
    c.start_worker(hooks={"UUV_DSMC_TEST_CHUNK_SLEEP": CHUNK_SLEEP, "UUV_DSMC_CACHE": str(tmp_path / "cache")})
    c.wait_for_workers(1)
    yield c
    c.close()


def _started(cluster: Cluster, tmp_path: Path, *extra: str) -> tuple[_Tune, list[str]]:
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    argv = ["--spec", str(spec), "--scheduler", cluster.address, "--out", str(tmp_path / "out"), *extra]
    tune = _Tune(argv)
    tune.wait_for_stdout("tuning ")  # the cluster is connected; the first generation is submitted next
    time.sleep(2.0)  # and is then in flight: its chunk sleeps CHUNK_SLEEP s on the worker
    return tune, argv


def _one_error_line(err: str) -> str:
    assert "Traceback" not in err, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, err
    return errors[0]


def test_every_worker_lost_ends_after_the_wait_with_one_line(cluster, tmp_path):
    tune, argv = _started(cluster, tmp_path, "--worker-wait", str(SHORT_WAIT))
    cluster.kill_workers()
    killed = time.monotonic()
    rc, err = tune.wait()
    assert rc == 1, err
    assert tune.when("error:") - killed <= SHORT_WAIT + WATCH_PERIOD + SLACK, err
    line = _one_error_line(err)
    assert "every Dask worker was lost" in line and f"within {SHORT_WAIT:g} s" in line, line
    # nothing finished, so the way on is the same command, not a --resume that would find no state
    assert "no generation finished; run it again with python -m validation.tune" in line, line
    assert "--resume" not in line, line


def test_the_scheduler_lost_ends_within_its_answer_bound_with_one_line(cluster, tmp_path):
    tune, argv = _started(cluster, tmp_path)
    cluster.scheduler.kill()
    cluster.scheduler.wait()
    killed = time.monotonic()
    rc, err = tune.wait()
    assert rc == 1, err
    assert tune.when("error:") - killed <= SCHEDULER_ANSWER + WATCH_PERIOD + SLACK, err
    line = _one_error_line(err)
    # either path names the scheduler: the watch's "stopped answering", or Dask's cancelling the chunks in flight
    assert "Dask scheduler" in line, line
    assert "no generation finished; run it again with python -m validation.tune" in line, line
