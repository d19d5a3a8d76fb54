"""Dask for the campaign: a LocalCluster started and stopped around a command, or an existing scheduler; its faults.

Public interface: ``open_client(workers: int | None, scheduler: str | None)``,
a context manager yielding a ``distributed.Client``. With ``scheduler`` None
it starts a ``distributed.LocalCluster`` of ``workers`` worker processes
(default: one per core), one thread each (the C loop keeps its core busy; threads
would only share it), the scheduler's HTTP server on a free port (the fixed
8787 may be taken by another cluster on the machine), and stops it on
exit; with ``scheduler`` (``tcp://HOST:PORT``) it connects to that cluster and
leaves it running. Workers there need the package installed and a C compiler;
they build their C themselves (:mod:`.build_cache`). Every command that opens
a client takes the same ``--workers N`` and ``--scheduler ADDRESS`` pair
(:func:`add_cluster_arguments`, :func:`check_cluster_arguments`).

Connecting says ``connecting to ADDRESS`` first and fails at once on a
refused connection or an unknown host (a plain TCP connect tells, before
Dask's retries would wait out their whole timeout), else within Dask's
connect timeout (``distributed.comm.timeouts.connect``, 30 s by default).

:class:`ClusterWatch` is what a running batch checks about once a second: a
worker lost (reported once), no worker left (a bounded wait for one to come
back, then :class:`AllWorkersLost`), the scheduler gone (:class:`SchedulerLost`).
"""

from __future__ import annotations

import logging
import math
import os
import re
import socket
import sys
import time
from argparse import ArgumentParser, Namespace
from contextlib import contextmanager
from typing import Any, Callable, Iterator

from symbolic import cli

__all__ = [
    "INSTALL_HINT",
    "SCHEDULER_FORM",
    "WORKER_WAIT",
    "SchedulerUnreachable",
    "ClusterFault",
    "AllWorkersLost",
    "SchedulerLost",
    "ChunkKilledWorkers",
    "ClusterWatch",
    "require_dask",
    "open_client",
    "default_workers",
    "add_cluster_arguments",
    "check_cluster_arguments",
    "connect_timeout",
]

INSTALL_HINT = "python -m pip install 'uuv-dsmc[campaign]'  (dask[distributed], pandas, pyarrow, tqdm)"
#: What --scheduler accepts: PROTOCOL://HOST:PORT, HOST a name, an IPv4 address or a bracketed IPv6 address
#: (tcp://[::1]:8786); the port is required (Dask refuses an address without one) and must be <= 65535.
SCHEDULER_FORM = re.compile(r"^(tcp|tls|inproc|ws|wss)://(\[[0-9A-Fa-f:.]+(?:%[\w.-]+)?\]|[^\s/:\[\]]+):(\d{1,5})/?$")
#: Seconds a batch waits for a worker when it has none (all lost, or none joined yet) before it gives up.
#: A nanny restarts a killed worker in 1-3 s here; a worker restarted by a supervisor on another machine
#: takes longer. An upper bound, not a timeout on the work: while one worker lives the batch goes on.
WORKER_WAIT = 60.0
#: Seconds between the watch's checks of the workers (and the progress bar's refreshes).
WATCH_PERIOD = 1.0
#: Seconds the scheduler may take to answer the watch before it counts as gone.
SCHEDULER_ANSWER = 10.0


class SchedulerUnreachable(OSError):
    """``--scheduler ADDRESS`` answered no connection (the commands print it and exit 2)."""


class ClusterFault(RuntimeError):
    """The cluster failed a batch: the message says what happened (the commands print it and exit 1)."""


class AllWorkersLost(ClusterFault):
    """No worker for longer than the wait: every one was lost (or none joined) and none came back."""


class SchedulerLost(ClusterFault):
    """The scheduler stopped answering in the middle of a batch."""


class ChunkKilledWorkers(ClusterFault):
    """The worker running a task died every time Dask tried it, until Dask gave up (``KilledWorker``, after
    ``distributed.scheduler.allowed-failures`` + 1 deaths). Dask counts a death against every task its worker
    held, so the task named may be one that ran next to the one that kills."""


#: Longest --worker-wait [s].
MAX_WORKER_WAIT = 3600.0


def add_cluster_arguments(ap: ArgumentParser, max_workers: int) -> None:
    """``--workers N`` (a local cluster's size, 1 to ``max_workers``), ``--scheduler ADDRESS`` (an existing cluster)
    and ``--worker-wait S`` (how long a command left without any worker waits for one, :class:`ClusterWatch`)."""
    ap.add_argument(
        "--workers",
        type=int,
        default=None,
        help=f"local Dask worker processes, 1 to {max_workers} (default: one per core; not with --scheduler)",
    )
    ap.add_argument(
        "--scheduler",
        default=None,
        help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a local cluster "
        "the command starts and stops)",
    )
    ap.add_argument(
        "--worker-wait",
        type=float,
        default=WORKER_WAIT,
        metavar="SECONDS",
        help=f"how long the command, left without any Dask worker, waits for one before it stops, keeping "
        f"what finished (default {WORKER_WAIT:g}; at most {MAX_WORKER_WAIT:g})",
    )


def check_cluster_arguments(ap: ArgumentParser, args: Namespace, max_workers: int) -> None:
    """``ap.error`` (exit 2, one line naming the option and its allowed values) for a bad --workers/--scheduler pair."""
    if args.workers is not None and not 1 <= args.workers <= max_workers:
        ap.error(f"--workers {args.workers}: must be in [1, {max_workers}] local worker processes")
    if not (math.isfinite(args.worker_wait) and 0 < args.worker_wait <= MAX_WORKER_WAIT):
        ap.error(f"--worker-wait {args.worker_wait:g}: must be in (0, {MAX_WORKER_WAIT:g}] seconds")
    if args.scheduler is not None:
        form = SCHEDULER_FORM.match(args.scheduler)
        if not form or not 1 <= int(form.group(3)) <= 65535:
            ap.error(
                f"--scheduler {args.scheduler!r}: must be a scheduler address PROTOCOL://HOST:PORT "
                "(PORT 1 to 65535; an IPv6 HOST in brackets), e.g. tcp://10.0.0.5:8786 or tcp://[::1]:8786"
            )
        if args.workers is not None:
            ap.error(
                "--workers: not with --scheduler (it sizes a local cluster; an existing cluster has its own workers)"
            )


def require_dask() -> None:
    """ImportError with the install command if the campaign's optional dependencies are missing."""
    missing = []
    for mod in ("distributed", "pandas", "pyarrow", "tqdm"):
        try:
            __import__(mod)
        except ImportError:
            missing.append(mod)
    if missing:
        raise ImportError(f"the campaign needs {', '.join(missing)}; install with: {INSTALL_HINT}")


def default_workers() -> int:
    """One worker process per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def connect_timeout() -> float:
    """Dask's connect timeout [s] (``distributed.comm.timeouts.connect``)."""
    import dask
    from dask.utils import parse_timedelta

    return float(parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"), default="s"))


def _say(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _probe(address: str, timeout: float) -> None:
    """SchedulerUnreachable at once if nothing listens at ``address`` (refused) or its host is unknown.

    Dask retries a refused connection with backoff until its timeout; a plain
    TCP connect tells in milliseconds. Anything else (a host that does not
    answer, a TLS handshake) is left to Dask's own connect and its timeout.
    """
    form = SCHEDULER_FORM.match(address)
    if form is None or form.group(1) == "inproc":
        return
    host, port = form.group(2).strip("[]"), int(form.group(3))
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except ConnectionRefusedError:
        raise SchedulerUnreachable(f"cannot connect: connection refused, nothing listens at {host}:{port}") from None
    except socket.gaierror as exc:
        raise SchedulerUnreachable(f"cannot connect: unknown host {host!r} ({exc.strerror or exc})") from None
    except TimeoutError:
        raise SchedulerUnreachable(f"cannot connect: no answer from {host}:{port} within {timeout:g} s") from None
    except OSError as exc:  # unreachable network, ...
        raise SchedulerUnreachable(f"cannot connect to {host}:{port} ({exc.strerror or exc})") from None


def _handshake(address: str, timeout: float) -> None:
    """SchedulerUnreachable unless a Dask scheduler at ``address`` answers within ``timeout`` seconds.

    ``Client(address, timeout=...)`` waits for ever on a port that accepts TCP
    but never speaks (measured with distributed 2026.11: a listening socket that
    never reads); one identity request under ``asyncio.wait_for`` is bounded.
    """
    import asyncio

    from distributed.core import rpc
    from distributed.security import Security

    async def identity() -> dict:
        r = rpc(address, connection_args=Security().get_connection_args("client"))
        try:
            return await r.identity()
        finally:
            await r.close_rpc()

    try:
        asyncio.run(asyncio.wait_for(identity(), timeout))
    except TimeoutError:
        raise SchedulerUnreachable(
            f"cannot connect: {address} accepts connections but no Dask scheduler answered within {timeout:g} s"
        ) from None
    except OSError as exc:
        raise SchedulerUnreachable(f"cannot connect: no Dask scheduler answered at {address} ({exc})") from None


@contextmanager
def open_client(
    workers: int | None, scheduler: str | None, say: Callable[[str], None] = _say
) -> Iterator["distributed.Client"]:  # noqa: F821
    """A Client on a fresh LocalCluster (``scheduler`` None) or on the cluster at ``scheduler``.

    :class:`SchedulerUnreachable` if ``scheduler`` does not answer: at once when the
    connection is refused or the host unknown, else after :func:`connect_timeout`
    (a port that accepts TCP but is no scheduler included); ``say`` gets the line
    "connecting to ..." first.
    """
    with _quiet_dask_client(), _client(workers, scheduler, say) as client:
        yield client


@contextmanager
def _quiet_dask_client() -> Iterator[None]:
    """Dask's own log lines on the client side off: a lost worker, a fetch it retries, a scheduler gone (whose
    reconnection Dask logs as a traceback when the client closes) are reported once by the command
    (:class:`ClusterWatch`, the exceptions it raises), not as Dask's lines in the middle of the progress bar."""
    names = ["distributed", *(n for n in logging.root.manager.loggerDict if n.startswith("distributed."))]
    logs = [logging.getLogger(n) for n in names]
    levels = [log.level for log in logs]
    for log in logs:
        if log.level < logging.CRITICAL:  # Dask's config sets some children's levels (distributed.client: warning)
            log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for log, level in zip(logs, levels):
            log.setLevel(level)


@contextmanager
def _client(workers: int | None, scheduler: str | None, say: Callable[[str], None]) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    if scheduler is not None:
        timeout = connect_timeout()
        say(f"connecting to {scheduler} (up to {timeout:g} s) ...")
        _probe(scheduler, timeout)
        _handshake(scheduler, timeout)
        try:
            client = Client(scheduler, timeout=timeout)
        except OSError as exc:  # distributed raises OSError (a timeout) for an address nobody answers at
            raise SchedulerUnreachable(
                f"cannot connect: no Dask scheduler answered within {timeout:g} s ({exc})"
            ) from exc
        with client:
            yield client
        return
    n = workers if workers is not None else default_workers()
    with cli.spawned_children_ignore_sigint(_WORKER_LOGS):
        cluster = None
        try:
            # A Ctrl-C while the cluster starts is held, not lost: the cluster is closed once up, then it stops us.
            with cli.interrupts_deferred():
                cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=logging.ERROR,
                )
        except KeyboardInterrupt:
            if cluster is not None:
                cluster.close()
            raise
        with cluster, Client(cluster) as client:
            yield client


class ClusterWatch:
    """What a batch checks about its cluster while it waits for results (:meth:`check`, about once a second).

    ``say`` gets each event once (the campaign prints it above its progress
    bar): a worker lost; no worker left and how long it waits for one; a
    worker back. :meth:`check` raises :class:`AllWorkersLost` after
    ``worker_wait`` seconds without any worker and :class:`SchedulerLost` if
    the scheduler does not answer within :data:`SCHEDULER_ANSWER` seconds.
    ``threads`` is the cluster's thread count at the last check.
    """

    def __init__(
        self,
        client: Any,
        worker_wait: float = WORKER_WAIT,
        say: Callable[[str], None] = _say,
        refresh: Callable[[], None] | None = None,
    ):
        self.client, self.worker_wait, self.say, self.refresh = client, worker_wait, say, refresh
        self.known: set[str] = set()
        self.lost: set[str] = set()
        self.alone_since: float | None = None
        self.ever = False
        self.threads = 0
        self._last = -1e9
        self.check(force=True)

    def _workers(self) -> dict[str, int]:
        try:
            return self.client.nthreads(callback_timeout=SCHEDULER_ANSWER)
        except (OSError, TimeoutError):
            raise SchedulerLost(
                f"the Dask scheduler {self._address()} stopped answering (no answer within {SCHEDULER_ANSWER:g} s)"
            ) from None

    def _address(self) -> str:
        try:
            return str(self.client.scheduler.address)
        except AttributeError:  # pragma: no cover - a client without a scheduler comm
            return "(unknown)"

    def check(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last < WATCH_PERIOD:
            return
        self._last = now
        if self.refresh is not None:
            self.refresh()  # the progress bar's clock moves even when nothing finishes
        workers = self._workers()
        for w in sorted(self.known - set(workers)):
            if w not in self.lost:
                self.lost.add(w)
                self.say(f"lost Dask worker {w}: Dask reruns its unfinished chunks on the others")
        self.known = set(workers)
        self.threads = sum(workers.values())
        if workers:
            if self.alone_since is not None:
                alone = now - self.alone_since
                self.say(f"{len(workers)} Dask worker(s) connected after {alone:.0f} s without one: going on")
            self.alone_since = None
            self.ever = True
            return
        if self.alone_since is None:
            self.alone_since = now
            what = "every Dask worker is lost" if self.ever else f"no Dask worker is connected to {self._address()}"
            self.say(f"{what}: waiting up to {self.worker_wait:g} s for one (--worker-wait)")
        elif now - self.alone_since > self.worker_wait:
            what = "every Dask worker was lost" if self.ever else "no Dask worker connected"
            raise AllWorkersLost(f"{what} and none came back within {self.worker_wait:g} s")


#: The worker processes' own Dask log level (a line of their interpreter's wrapper), unless the user's
#: environment sets one: critical, because what a worker logs at error level is a shutdown race (a heartbeat to
#: a scheduler already closed by Ctrl-C, printed as a traceback) or what the command reports itself (a task's
#: exception reaches the client; a lost worker is :class:`ClusterWatch`'s line).
_WORKER_LOGS = 'export DASK_DISTRIBUTED__LOGGING__DISTRIBUTED="${DASK_DISTRIBUTED__LOGGING__DISTRIBUTED:-critical}"'
