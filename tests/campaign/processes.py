"""Real Dask processes for the campaign's fault tests: `dask scheduler` and `dask worker` subprocesses on 127.0.0.1."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

HOOKS = Path(__file__).with_name("worker_hooks.py")
#: Seconds a scheduler or worker may take to come up on the loaded 2-core CI machine (~1-3 s when quiet).
START_TIMEOUT = 60.0
#: Seconds a first chunk may take: a worker with its own cache builds its loops first (~5 s quiet; over 60 s
#: measured at load average 11). A guard against a hang only: a passing test waits what the chunk takes.
FIRST_CHUNK_TIMEOUT = 240.0


def free_port() -> int:
    """A TCP port on 127.0.0.1 nothing listens at (now)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(extra: dict[str, str] | None) -> dict[str, str]:
    env = dict(os.environ)
    # the venv's python first: workers import the project from this worktree
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env.update(extra or {})
    return env


class Cluster:
    """A scheduler subprocess and the worker subprocesses a test starts (all killed by :meth:`close`)."""

    def __init__(self, scheduler_env: dict[str, str] | None = None):
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.scheduler = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(self.port),
                "--no-dashboard",
            ],
            env=_env(scheduler_env),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        self.workers: list[subprocess.Popen] = []
        deadline = time.monotonic() + START_TIMEOUT
        while True:
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=1).close()
                break
            except OSError:
                if time.monotonic() > deadline or self.scheduler.poll() is not None:
                    self.close()
                    raise RuntimeError("the dask scheduler did not start") from None
                time.sleep(0.1)

    def start_worker(self, hooks: dict[str, str] | None = None) -> subprocess.Popen:
        """A one-thread worker without a nanny (the process is the worker: killing its pid kills it for good);
        ``hooks``: the environment of :mod:`tests.campaign.worker_hooks`, preloaded when given."""
        cmd = [
            sys.executable,
            "-m",
            "distributed.cli.dask_worker",
            self.address,
            "--nthreads",
            "1",
            "--no-dashboard",
            "--no-nanny",
        ]
        if hooks is not None:
            cmd += ["--preload", str(HOOKS)]
        p = subprocess.Popen(cmd, env=_env(hooks), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.workers.append(p)
        return p

    def wait_for_workers(self, n: int) -> None:
        from distributed import Client

        with Client(self.address, timeout=START_TIMEOUT) as c:
            c.wait_for_workers(n, timeout=START_TIMEOUT)

    def kill_workers(self) -> None:
        for p in self.workers:
            if p.poll() is None:
                p.kill()
                p.wait()
        self.workers.clear()

    def close(self) -> None:
        self.kill_workers()
        if self.scheduler.poll() is None:
            self.scheduler.kill()
            self.scheduler.wait()


def wait_for_parts(out: Path, n: int = 1, timeout: float = FIRST_CHUNK_TIMEOUT) -> None:
    """Until ``out``/parts holds ``n`` finished chunk files (AssertionError after ``timeout`` seconds)."""
    deadline = time.monotonic() + timeout
    while len(list((out / "parts").glob("*/runs-*.parquet"))) < n:
        assert time.monotonic() < deadline, f"no {n} finished chunk(s) in {out}/parts after {timeout} s"
        time.sleep(0.05)
