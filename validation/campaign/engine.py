"""Runs of a campaign through the C closed loop, in chunks, in-process or on a Dask cluster.

Public interface (the tuner, ``validation.tune``, relies on it):

* ``evaluate(runs: Sequence[RunSpec], client: distributed.Client | None = None,
  chunk_size: int = CHUNK_SIZE, progress: bool = True) -> pandas.DataFrame``:
  one row per run, in the order of ``runs``: the run's columns
  (:meth:`RunSpec.columns`: run id, every drawn parameter) and every metric
  (:data:`validation.campaign.metrics.METRICS`). ``client`` None runs
  in-process (tests); otherwise chunks of ``chunk_size`` runs are Dask tasks,
  retried by Dask on a lost worker. Results do not depend on the client, the
  number of workers or the chunking: every run is computed from its RunSpec alone.
* ``evaluate_chunks(chunks, total, client, on_chunk, progress, worker_wait)``: the
  batch underneath, over any :class:`Chunk` s (the campaign command's: run ranges
  of several controllers), handing each chunk's frame to ``on_chunk`` as it finishes.
* :func:`simulate` runs one RunSpec and returns its metrics and, unless
  ``traces=False``, its arrays (replay, the tuner's plots, tests).

On a cluster a batch never hangs: a lost worker is reported once (Dask reruns
its chunks), a batch left without workers waits ``worker_wait`` seconds
(:data:`~validation.campaign.cluster.WORKER_WAIT`) for one and then raises
:class:`~validation.campaign.cluster.AllWorkersLost`, a chunk that kills its
workers raises :class:`~validation.campaign.cluster.ChunkKilledWorkers`, a
scheduler gone :class:`~validation.campaign.cluster.SchedulerLost` (all
:class:`~validation.campaign.cluster.ClusterFault`).

Everything per step happens in the C loop (``validation/sim/csrc/campaign_loop.c``):
the disturbance and sensor noise are drawn there from a counter-based
generator keyed by the run's seeds, and the metrics are accumulated there,
so a campaign run returns a few dozen numbers, not 60,000-sample traces.

Workers build the C they need themselves (:mod:`.build_cache`), so a cluster
without a shared filesystem works.
"""

from __future__ import annotations

import asyncio
import queue
import signal
import sys
import threading
import time
import uuid
from concurrent.futures import CancelledError
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Sequence

import numpy as np
import pandas as pd

from symbolic import cli
from validation.sim.campaign_loop import Draws, LoopResult
from validation.sim.disturbances import bias
from validation.sim.plant import MATH, PlantSpec, current_velocity, plant_parameters
from validation.sim.plants.bind import bind_plant
from validation.sim.plants.protocol import COEFFICIENTS
from validation.sim.plants.ref import parameter_values
from validation.sim.references import get_reference
from validation.sim.simulate import InitialOffset, Setup

from .build_cache import loop_for
from .cluster import WORKER_WAIT, ChunkKilledWorkers, ClusterWatch, SchedulerLost
from .metrics import fallback_windows, row_metrics, windows_of
from .spec import RunSpec

__all__ = [
    "CHUNK_SIZE",
    "Simulated",
    "Chunk",
    "setup_of",
    "draws_of",
    "external_plant",
    "simulate",
    "run_row",
    "evaluate_chunk",
    "evaluate_chunks",
    "evaluate",
    "interruptible",
]

#: Runs per Dask task: ~50 runs of 600 s at dt 0.01 take ~1 s, so the
#: scheduler's ~2 ms a task is far below 1 % and a lost worker loses little.
CHUNK_SIZE = 50


@dataclass
class Simulated:
    """One run: its setup (reference, plant, period), reference samples, the loop's result and the metrics row.

    ``lam`` is the disturbance noise the plant received (None without traces):
    drawn by the C loop, or validation.reproduce's when the run asks for it.
    """

    run: RunSpec
    setup: Setup
    t: np.ndarray
    ref: np.ndarray
    lam: np.ndarray | None
    result: LoopResult
    metrics: dict[str, Any]  # METRICS
    wall_time: float  # [s] of the C call(s) alone


def setup_of(run: RunSpec) -> Setup:
    """The :class:`Setup` of ``run``: drawn plant, (45) scaled by disturbance_scale, the current, its start and seed."""
    nominal = run.controller.vehicle
    b = tuple(run.disturbance_scale * x for x in bias(nominal))
    current = current_velocity(MATH, run.current_speed, run.current_direction)
    plant = PlantSpec(run.plant_params(nominal), b, current)  # type: ignore[arg-type]
    offset = InitialOffset(behind=-run.along, left=run.cross, heading=run.heading)
    return Setup(
        get_reference(run.scenario),
        plant,
        dt=run.dt,
        duration=run.duration,
        offset=offset,
        seed=run.disturbance_seed,
        noise_std=run.disturbance_scale,
    )


@lru_cache(maxsize=16)
def _reference_samples(scenario: str, dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n + 1) * dt
    ref = get_reference(scenario).ref(t)
    t.flags.writeable = ref.flags.writeable = False  # shared between runs
    return t, ref


def draws_of(run: RunSpec) -> Draws:
    """What the C loop draws for ``run``: (45)'s noise from key disturbance_seed, the sensors' from noise_seed.

    Both keys come from SeedSequence([campaign seed, run id]) alone (:meth:`CampaignSpec.draw`), and every
    number is a function of (key, stream, step), so a run is the same on any worker, in any chunk. An external
    plant receives no (45) (it is a force inside model (1)), so none is drawn for it.
    """
    lam_std = run.disturbance_scale if run.plant.builtin else 0.0
    return Draws(run.disturbance_seed, lam_std, run.noise_seed, run.noise_std)


def external_plant(run: RunSpec, cache_dir: Path | None = None):
    """This thread's bound external plant of ``run`` with the run's values of its exposed parameters (None: the
    built-in plant): coefficients x the drawn factors, the drawn current, every other one nominal."""
    if run.plant.builtin:
        return None
    plant = bind_plant(run.plant, cache_dir)
    factors = {n: getattr(run, f"f_{n}") for n in COEFFICIENTS}
    current = {"current_speed": run.current_speed, "current_direction": run.current_direction}
    plant.configure(parameter_values(run.plant, factors, current))
    return plant


def simulate(run: RunSpec, record_ctrl: bool = False, cache_dir: Path | None = None, traces: bool = True) -> Simulated:
    """Run ``run`` through the campaign loop of its controller (built or taken from the cache).

    ``traces`` False: metrics only, no per-sample arrays (what a campaign run needs; ``result``'s arrays are None).
    """
    loop = loop_for(run.controller, cache_dir)
    setup = setup_of(run)
    n = setup.n_steps
    t, ref = _reference_samples(run.scenario, run.dt, n)
    lam = setup.noise() if run.reproduce_disturbance else None
    p = np.array(plant_parameters(setup.plant))
    x0 = np.array(setup.offset.plant_state(setup.reference), dtype=float)
    windows = windows_of(run.duration)
    plant = external_plant(run, cache_dir)

    def one_pass(w):
        try:
            return loop.run(
                run.precision,
                run.dt,
                t,
                ref,
                lam,
                x0,
                p,
                delay=run.delay,
                lag=run.lag,
                record_ctrl=record_ctrl,
                draws=draws_of(run),
                windows=w,
                traces=traces or record_ctrl,
                plant=None if plant is None else plant.interface,
            )
        except RuntimeError:
            if plant is None:
                raise
            raise plant.failure() from None

    t0 = time.perf_counter()
    res = one_pass(windows)
    again = fallback_windows(res.acc, windows, res.completed * run.dt)
    if again is not None:  # stopped before a window: its figures over what it reached, from a second pass
        res = one_pass(again)
    wall = time.perf_counter() - t0
    metrics = row_metrics(res.acc, run.dt, n, run.converged_e_rms)
    return Simulated(run, setup, t, ref, lam if lam is not None else res.lam, res, metrics, wall)


def run_row(run: RunSpec) -> dict[str, Any]:
    """The table row of ``run``: its columns and metrics (no traces)."""
    return {**run.columns(), **simulate(run, traces=False).metrics}


def evaluate_chunk(runs: Sequence[RunSpec]) -> list[dict[str, Any]]:
    """Rows (columns + metrics) of ``runs``, one after the other: the body of one Dask task."""
    return [run_row(r) for r in runs]


def _frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    return pd.DataFrame(rows).reset_index(drop=True)


@dataclass(frozen=True)
class Chunk:
    """One Dask task: ``size`` runs that ``draw()`` returns (drawn on the client when submitted), named ``label``
    in messages and ``name`` in Dask's task keys (unique within a batch)."""

    name: str
    label: str
    size: int
    draw: Callable[[], list[RunSpec]]


class Progress:
    """The batch's progress bar (tqdm on stderr) or nothing; :meth:`say` prints a line above it."""

    def __init__(self, total: int, enabled: bool):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", file=sys.stderr, smoothing=0.1, dynamic_ncols=True)

    def update(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def refresh(self) -> None:
        if self.bar is not None:
            self.bar.refresh()

    def say(self, line: str) -> None:
        if self.bar is not None:
            self.bar.write(line, file=sys.stderr)
        else:
            print(line, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def evaluate_chunks(
    chunks: Iterable[Chunk],
    total: int,
    client: Any | None,
    on_chunk: Callable[[Chunk, pd.DataFrame], None],
    progress: bool = True,
    worker_wait: float = WORKER_WAIT,
) -> None:
    """Run ``chunks`` (``total`` runs in all) and hand each one's frame to ``on_chunk`` on the client as it finishes.

    ``chunks`` may be lazy: they are taken as they are submitted, at most
    :data:`IN_FLIGHT` per worker thread pending at a time. ``client`` None runs
    them in this process, in order. On a cluster the batch watches it
    (:class:`~validation.campaign.cluster.ClusterWatch`): a lost worker is
    reported once, a batch without any worker waits ``worker_wait`` seconds for
    one, then raises AllWorkersLost; a chunk that killed its workers until
    Dask gave up raises ChunkKilledWorkers; a scheduler gone, SchedulerLost.
    On any exception (KeyboardInterrupt included) the pending tasks are
    cancelled and it propagates; every chunk handed to ``on_chunk`` is complete.
    """
    bar = Progress(total, progress)

    def finished(c: Chunk, rows: list[dict[str, Any]]) -> None:
        on_chunk(c, _frame(rows))
        bar.update(len(rows))

    try:
        if client is None:
            for c in chunks:
                finished(c, evaluate_chunk(c.draw()))
                if INTERRUPTED.is_set():
                    raise KeyboardInterrupt
        else:
            _on_cluster(client, iter(chunks), finished, ClusterWatch(client, worker_wait, bar.say, bar.refresh))
    finally:
        bar.close()


def evaluate(
    runs: Sequence[RunSpec],
    client: Any | None = None,
    chunk_size: int = CHUNK_SIZE,
    progress: bool = True,
    *,
    on_chunk: Callable[[int, pd.DataFrame], None] | None = None,
    skip_chunks: Sequence[int] = (),
    collect: bool = True,
    worker_wait: float = WORKER_WAIT,
) -> pd.DataFrame:
    """Rows of ``runs`` in their order (see the module docstring).

    ``runs`` may be lazy (:meth:`CampaignSpec.all_runs`): chunks are drawn as
    they are submitted (:func:`evaluate_chunks`, which also says what happens
    on a cluster fault). ``on_chunk(index, frame)`` is called on the client as
    each chunk finishes; ``skip_chunks`` are chunk indices not to run;
    ``collect`` False returns an empty frame (the rows went to ``on_chunk``).
    """
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size {chunk_size!r}: must be an integer >= 1")
    n = len(runs)
    skip = set(skip_chunks)
    todo = [i for i in range(-(-n // chunk_size)) if i not in skip]
    token = uuid.uuid4().hex[:12]  # task keys unique per call: a client may evaluate many batches

    def chunk(i: int) -> Chunk:
        first, stop = i * chunk_size, min((i + 1) * chunk_size, n)
        return Chunk(
            f"{token}-{i}", f"runs {first}-{stop - 1}", stop - first, lambda: [runs[j] for j in range(first, stop)]
        )

    frames: dict[int, pd.DataFrame] = {}
    index = {}

    def finished(c: Chunk, frame: pd.DataFrame) -> None:
        i = index[c.name]
        if collect:
            frames[i] = frame
        if on_chunk is not None:
            on_chunk(i, frame)

    def chunks() -> Iterator[Chunk]:
        for i in todo:
            c = chunk(i)
            index[c.name] = i
            yield c

    total = sum(min(chunk_size, n - i * chunk_size) for i in todo)
    evaluate_chunks(chunks(), total, client, finished, progress, worker_wait)
    if not frames:
        return pd.DataFrame()
    return pd.concat([frames[i] for i in sorted(frames)], ignore_index=True)


#: The flag every Ctrl-C of a command sets (:data:`symbolic.cli.INTERRUPTED`); the batch loop checks it as it waits.
INTERRUPTED = cli.INTERRUPTED


@contextmanager
def interruptible() -> Iterator[None]:
    """Ctrl-C raises KeyboardInterrupt *and* sets :data:`INTERRUPTED`, which the batch loop checks as it waits.

    An interrupt that lands while the interpreter runs a callback (Dask's gc
    callback, for one) is printed and swallowed there; the flag makes the
    campaign stop within a poll period anyway, and a block entered after such
    an interrupt (the command's own handler set the flag) stops at once.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if INTERRUPTED.is_set():
        raise KeyboardInterrupt
    previous = signal.signal(signal.SIGINT, cli.interrupt_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        INTERRUPTED.clear()


#: Pending chunks per worker thread: enough to keep every worker busy while results travel back.
IN_FLIGHT = 4
#: Seconds the batch loop waits for a finished task before it checks the cluster and the interrupt flag.
POLL = 0.25


def _on_cluster(
    client: Any, todo: Iterator[Chunk], finished: Callable[[Chunk, list], None], watch: ClusterWatch
) -> None:
    """Submit ``todo`` with a bounded window; report each chunk as it completes; cancel the rest on any exception.

    A finished task's rows are fetched in a thread of their own, neither here nor in Dask's one callback
    thread: a task whose worker dies after it finished is recomputed and its fetch waits for that, which
    must keep neither this loop from watching the cluster nor the other tasks' results (a KilledWorker
    among them) from arriving.
    """
    from distributed.scheduler import KilledWorker

    ready: queue.Queue = queue.Queue()  # (future, rows, exception)
    futures: dict[Any, Chunk] = {}

    def fetch(fut: Any) -> None:
        try:
            ready.put((fut, fut.result(), None))
        except BaseException as exc:  # the task's error, KilledWorker, a cancellation: judged by the batch loop
            ready.put((fut, None, exc))

    def done(fut: Any) -> None:  # in Dask's callback thread: never block it
        if fut.status in ("error", "cancelled"):
            fetch(fut)  # result() raises at once
        else:
            threading.Thread(target=fetch, args=(fut,), daemon=True, name="campaign-fetch").start()

    def fill() -> None:
        while len(futures) < IN_FLIGHT * max(1, watch.threads):
            c = next(todo, None)
            if c is None:
                return
            # pure=False: a chunk is identified by its name, not by hashing its arguments
            fut = client.submit(evaluate_chunk, c.draw(), pure=False, key=f"campaign-chunk-{c.name}")
            futures[fut] = c
            fut.add_done_callback(done)

    try:
        fill()
        while futures:
            try:
                fut, rows, exc = ready.get(timeout=POLL)
            except queue.Empty:
                fut = None
            if INTERRUPTED.is_set():  # a Ctrl-C whose KeyboardInterrupt was swallowed (see interruptible)
                raise KeyboardInterrupt
            watch.check()
            if fut is None or fut not in futures:
                fill()  # a worker may have joined: the window grows with the cluster
                continue
            if isinstance(exc, KilledWorker):
                raise ChunkKilledWorkers(
                    f"chunk {futures[fut].label}: the worker running it died every time Dask "
                    f"tried, and Dask gave up on it (KilledWorker: {exc})"
                ) from None
            if isinstance(exc, (CancelledError, asyncio.CancelledError)):
                raise SchedulerLost(
                    f"lost the Dask scheduler (or it was restarted): it cancelled chunk {futures[fut].label}"
                )
            if exc is not None:
                raise exc  # a run raised: its exception, with the worker's traceback
            finished(futures.pop(fut), rows)
            fill()
    except BaseException:
        client.cancel(list(futures))
        raise
