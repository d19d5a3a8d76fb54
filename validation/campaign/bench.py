"""`python -m validation.campaign.bench`: campaign throughput on a local Dask cluster, and where the time goes.

    python -m validation.campaign.bench [--runs N] [--scaling-runs N] [--skip-scaling]
                                        [--plant-runs N] [--python-runs N] [--fmu FILE] [--skip-plants]

The issue's targets, printed as figures (never asserted in a test):
10,000 runs of 600 s at dt = 0.01 s on the default local cluster in <= 120 s
end to end (cluster start and the workers' C builds included); 2 workers >=
1.8 x the throughput of 1. Each row also splits a run's cost: the C loop
alone (which draws the noise and accumulates the metrics itself), the whole
run inside a worker (that plus the run's setup and its table row in Python)
and the cluster's wall time per run per worker, so the Python and Dask
overheads are visible.

External plants (issue 25), on the very same draws as the built-in plant: the
test vehicle as a plant FMU (built, or ``--fmu FILE``) and as a Python plant,
against the built-in plant on those runs. Target: the FMU plant at >= 1/5 of
the built-in plant's runs per second (its doStep is called from the compiled
loop); the Python plant's rate is reported (its step is a ctypes callback into
Python every control period).

:func:`campaign_throughput` is the function ``validation.bench`` calls for its rows.
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

from symbolic import cli

from .cluster import default_workers, open_client, require_dask
from .spec import RunSpec, load_spec

__all__ = [
    "BENCH_DT",
    "BENCH_DURATION",
    "PYTHON_PLANT",
    "bench_runs",
    "timed_chunk",
    "campaign_throughput",
    "plant_rows",
    "main",
]

#: The test vehicle as a Python plant (validation.sim.vehicles.twin_plant).
PYTHON_PLANT = "validation.sim.vehicles.twin_plant:TwinPlant"

#: The target's runs: 600 s at dt = 0.01 s (60,000 control periods each), all else as the default spec draws it.
BENCH_DT, BENCH_DURATION = 0.01, 600.0
#: Runs timed piecewise inside the workers for the cost split (the split is an average; 100 runs fix it to ~5 %).
SPLIT_RUNS = 100


def bench_runs(runs: int, seed: int = 2015, plant: Any = None) -> list[RunSpec]:
    """The default campaign's first ``runs`` draws with dt = 0.01 s and 600 s runs (on ``plant``, a PlantRef:
    the built-in one by default)."""
    spec = load_spec(None)
    if plant is not None:
        spec = spec.with_(plant=plant)
    return [dataclasses.replace(spec.draw(i, seed), dt=BENCH_DT, duration=BENCH_DURATION) for i in range(runs)]


def timed_chunk(runs: Sequence[RunSpec]) -> tuple[int, float, float, float]:
    """(runs, seconds for the whole runs, seconds in the C loop alone, CPU seconds of this process for the whole
    runs) of ``runs`` on this process."""
    from .engine import simulate

    total = c_loop = cpu = 0.0
    for r in runs:
        c0, t0 = time.process_time(), time.perf_counter()
        sim = simulate(r, traces=False)
        r.columns()  # the rest of a table row (evaluate_chunk's run_row)
        total += time.perf_counter() - t0
        cpu += time.process_time() - c0
        c_loop += sim.wall_time
    return len(runs), total, c_loop, cpu


def campaign_throughput(workers: int, runs: int, chunk_size: int | None = None, plant: Any = None) -> dict[str, Any]:
    """``runs`` bench runs through :func:`~validation.campaign.engine.evaluate` on a fresh local cluster of ``workers``.

    Returns wall [s] end to end (cluster start and C builds included), the
    cluster start [s], runs per second, and per run [ms]: ``c_loop_ms`` (the C
    call alone: noise draws and metrics included), ``in_worker_ms`` (the whole run inside a worker) and
    ``cluster_ms`` (wall x workers / runs: what a run costs a worker-slot,
    scheduling and idle time included); ``in_worker_cpu_ms`` is the CPU time
    of the whole run inside a worker: on a shared machine the wall times
    above grow with the other processes' load, the CPU time far less, so it
    tells what a quiet core would take. ``plant``: the runs on that plant (a PlantRef; None: the built-in one).
    """
    from .engine import CHUNK_SIZE, evaluate

    todo = bench_runs(runs, plant=plant)
    t0 = time.perf_counter()
    with open_client(workers, None) as client:
        started = time.perf_counter() - t0
        table = evaluate(todo, client, chunk_size or CHUNK_SIZE, progress=False)
        wall = time.perf_counter() - t0
        sample = todo[: min(SPLIT_RUNS, runs)]
        per = max(1, len(sample) // workers)
        parts = client.gather(
            [client.submit(timed_chunk, sample[i : i + per], pure=False) for i in range(0, len(sample), per)]
        )
    n = sum(p[0] for p in parts)
    return {
        "workers": workers,
        "runs": len(table),
        "wall_s": wall,
        "cluster_start_s": started,
        "runs_per_s": len(table) / wall,
        "c_loop_ms": 1e3 * sum(p[2] for p in parts) / n,
        "in_worker_ms": 1e3 * sum(p[1] for p in parts) / n,
        "in_worker_cpu_ms": 1e3 * sum(p[3] for p in parts) / n,
        "cluster_ms": 1e3 * wall * workers / len(table),
    }


def plant_rows(workers: int, runs: int, python_runs: int, fmu: Path | None = None) -> list[dict[str, Any]]:
    """Throughput of the built-in plant, the test vehicle's plant FMU (``fmu``, or built here) and its Python plant
    on the same draws (the first ``runs`` bench runs; the Python plant on the first ``python_runs`` of them)."""
    from validation.sim.plants.ref import parse_plant

    with tempfile.TemporaryDirectory(prefix="uuv_bench_fmu_") as tmp:
        if fmu is None:
            from validation.sim.vehicles.build import build_twin_fmu

            fmu = build_twin_fmu(Path(tmp)).path
        rows = [
            dict(campaign_throughput(workers, runs), plant="built-in model (1)"),
            dict(campaign_throughput(workers, runs, plant=parse_plant(str(fmu))), plant=f"plant FMU {Path(fmu).name}"),
        ]
    if python_runs:
        rows.append(
            dict(
                campaign_throughput(workers, python_runs, plant=parse_plant(PYTHON_PLANT)),
                plant=f"Python plant {PYTHON_PLANT}",
            )
        )
    return rows


def _row(r: dict[str, Any]) -> str:
    return (
        f"| {r['workers']} | {r['runs']:,} | {r['wall_s']:.1f} | {r['cluster_start_s']:.1f} | {r['runs_per_s']:.1f} | "
        f"{r['c_loop_ms']:.1f} | {r['in_worker_ms']:.1f} | {r['in_worker_cpu_ms']:.1f} | {r['cluster_ms']:.1f} |"
    )


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.campaign.bench", __doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000, help="runs of the end-to-end target row, >= 1 (default 10000)")
    ap.add_argument(
        "--scaling-runs", type=int, default=1_000, help="runs of the 1- vs 2-worker rows, >= 1 (default 1000)"
    )
    ap.add_argument("--skip-scaling", action="store_true", help="only the end-to-end row")
    ap.add_argument(
        "--plant-runs",
        type=int,
        default=1_000,
        help="runs of the built-in vs plant FMU rows (the same draws), >= 1 (default 1000)",
    )
    ap.add_argument(
        "--python-runs",
        type=int,
        default=20,
        help="runs of the Python plant row (the first of those draws), >= 0 (default 20: ~1.5 s a run)",
    )
    ap.add_argument(
        "--fmu",
        type=Path,
        default=None,
        help="plant FMU of the FMU row (default: the test vehicle, built by python -m validation.vehicle_fmu)",
    )
    ap.add_argument("--skip-plants", action="store_true", help="no external-plant rows")
    args = ap.parse_args(argv)
    for flag, v in (("--runs", args.runs), ("--scaling-runs", args.scaling_runs), ("--plant-runs", args.plant_runs)):
        if not 1 <= v <= 1_000_000:
            ap.error(f"{flag} {v}: must be in [1, 1000000]")
    if not 0 <= args.python_runs <= args.plant_runs:
        ap.error(f"--python-runs {args.python_runs}: must be in [0, --plant-runs = {args.plant_runs}]")
    if args.fmu is not None and not args.fmu.is_file():
        ap.error(f"--fmu {args.fmu}: no such file")
    try:
        require_dask()
    except ImportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    cores = default_workers()
    print(
        f"campaign throughput: runs of {BENCH_DURATION:g} s at dt = {BENCH_DT:g} s (60,000 periods), default spec "
        f"otherwise; {cores} core(s)\n"
    )
    print(
        "| workers | runs | wall [s] | cluster start [s] | runs/s | C loop [ms/run] | in worker [ms/run] "
        "| in worker CPU [ms/run] | cluster [ms/run/worker] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    if not args.skip_scaling:
        for w in (1, 2):
            rows.append(campaign_throughput(w, args.scaling_runs))
            print(_row(rows[-1]), flush=True)
    main_row = campaign_throughput(cores, args.runs)
    print(_row(main_row), flush=True)
    print()
    ok = "met" if main_row["wall_s"] <= 120 else "MISSED"
    print(
        f"target: {args.runs:,} runs end to end on the default cluster ({cores} workers): {main_row['wall_s']:.1f} s "
        f"(target <= 120 s for 10,000 runs: {ok if args.runs == 10_000 else 'n/a, other run count'})"
    )
    if rows:
        ratio = rows[1]["runs_per_s"] / rows[0]["runs_per_s"]
        print(
            f"scaling: 2 workers / 1 worker throughput = {ratio:.2f}x (target >= 1.8x: "
            f"{'met' if ratio >= 1.8 else 'MISSED'})"
        )
    r = main_row
    print(
        f"per run: C loop {r['c_loop_ms']:.1f} ms, whole run in a worker {r['in_worker_ms']:.1f} ms "
        f"(+{r['in_worker_ms'] - r['c_loop_ms']:.1f} ms Python: setup, table row), cluster "
        f"{r['cluster_ms']:.1f} ms per worker-slot (+{r['cluster_ms'] - r['in_worker_ms']:.1f} ms Dask, start, idle); "
        f"CPU time of a run in a worker {r['in_worker_cpu_ms']:.1f} ms"
    )
    if not args.skip_plants:
        _plants(cores, args)
    return 0


def _plants(workers: int, args: Any) -> None:
    from validation.sim.plants.protocol import PlantError

    print(
        f"\nexternal plants on the same draws ({args.plant_runs:,} runs; the Python plant on the first "
        f"{args.python_runs:,} of them), {workers} workers:\n"
    )
    try:
        rows = plant_rows(workers, args.plant_runs, args.python_runs, args.fmu)
    except PlantError as exc:
        raise cli.UsageError(str(exc)) from None
    print(
        "| plant | runs | wall [s] | runs/s | C loop [ms/run] | in worker [ms/run] | in worker CPU [ms/run] | "
        "runs/s of the built-in plant's |"
    )
    print("|---|---|---|---|---|---|---|---|")
    base = rows[0]
    for r in rows:
        print(
            f"| {r['plant']} | {r['runs']:,} | {r['wall_s']:.1f} | {r['runs_per_s']:.1f} | {r['c_loop_ms']:.1f} | "
            f"{r['in_worker_ms']:.1f} | {r['in_worker_cpu_ms']:.1f} | {r['runs_per_s'] / base['runs_per_s']:.3f} |"
        )
    fmu = rows[1]["runs_per_s"] / base["runs_per_s"]
    print(
        f"\ntarget: plant FMU >= 1/5 of the built-in plant's runs/s: {fmu:.2f} ({'met' if fmu >= 0.2 else 'MISSED'}); "
        f"per run in the C loop {rows[1]['c_loop_ms'] / base['c_loop_ms']:.2f} x the built-in plant's"
    )
    if len(rows) > 2:
        py = rows[2]
        print(
            f"Python plant: {py['runs_per_s']:.2f} runs/s, {py['c_loop_ms'] / base['c_loop_ms']:.0f} x the built-in "
            f"plant's time per run in the loop ({1e3 * py['c_loop_ms'] / 60_000:.1f} us a control period)"
        )


if __name__ == "__main__":
    sys.exit(main())
