"""Dask for the campaign: a LocalCluster started and stopped around a command, or an existing scheduler.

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
"""

from __future__ import annotations

import logging
import os
import re
import signal
import threading
from argparse import ArgumentParser, Namespace
from contextlib import contextmanager
from typing import Iterator

__all__ = ["INSTALL_HINT", "SCHEDULER_FORM", "SchedulerUnreachable", "require_dask", "open_client", "default_workers",
           "add_cluster_arguments", "check_cluster_arguments"]

INSTALL_HINT = "python -m pip install 'uuv-dsmc[campaign]'  (dask[distributed], pandas, pyarrow, tqdm)"
#: What --scheduler accepts; the port is required (Dask refuses an address without one) and must be <= 65535.
SCHEDULER_FORM = re.compile(r"^(tcp|tls|inproc|ws|wss)://[^\s/:]+:(\d{1,5})/?$")


class SchedulerUnreachable(OSError):
    """``--scheduler ADDRESS`` answered no connection (the commands print it and exit 2)."""


def add_cluster_arguments(ap: ArgumentParser, max_workers: int) -> None:
    """``--workers N`` (a local cluster's size, 1 to ``max_workers``) and ``--scheduler ADDRESS`` (an existing cluster)."""
    ap.add_argument("--workers", type=int, default=None,
                    help=f"local Dask worker processes, 1 to {max_workers} (default: one per core; not with --scheduler)")
    ap.add_argument("--scheduler", default=None,
                    help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a local cluster "
                         "the command starts and stops)")  # fmt: skip


def check_cluster_arguments(ap: ArgumentParser, args: Namespace, max_workers: int) -> None:
    """``ap.error`` (exit 2, one line naming the option and its allowed values) for a bad --workers/--scheduler pair."""
    if args.workers is not None and not 1 <= args.workers <= max_workers:
        ap.error(f"--workers {args.workers}: must be in [1, {max_workers}] local worker processes")
    if args.scheduler is not None:
        form = SCHEDULER_FORM.match(args.scheduler)
        if not form or not 1 <= int(form.group(2)) <= 65535:
            ap.error(f"--scheduler {args.scheduler!r}: must be a scheduler address PROTOCOL://HOST:PORT "
                     "(PORT 1 to 65535), e.g. tcp://10.0.0.5:8786")
        if args.workers is not None:
            ap.error("--workers: not with --scheduler (it sizes a local cluster; an existing cluster has its own workers)")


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


@contextmanager
def open_client(workers: int | None, scheduler: str | None) -> Iterator["distributed.Client"]:  # noqa: F821
    """A Client on a fresh LocalCluster (``scheduler`` None) or on the cluster at ``scheduler``.

    :class:`SchedulerUnreachable` if ``scheduler`` does not answer (Dask's connect timeout).
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler)
        except OSError as exc:  # distributed raises OSError (a timeout) for an address nobody answers at
            raise SchedulerUnreachable(f"cannot connect ({exc})") from exc
        with client:
            yield client
        return
    n = workers if workers is not None else default_workers()
    with _sigint_ignored_by_children():
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR,
        )  # fmt: skip
    with cluster, Client(cluster) as client:
        yield client


@contextmanager
def _sigint_ignored_by_children() -> Iterator[None]:
    """Start processes with SIGINT ignored (inherited, and kept by Python at their start).

    Ctrl-C reaches the whole foreground process group: the workers would
    each die with a KeyboardInterrupt traceback while the command is still
    cancelling. Ignoring it there leaves the interrupt to the command, which
    cancels the pending tasks and closes the cluster (its nannies stop the
    workers); restarted workers inherit the nannies' disposition.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
