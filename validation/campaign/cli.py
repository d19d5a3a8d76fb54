"""`python -m validation.campaign`: a robustness campaign of the compiled controller(s) on Dask, or one run replayed.

    python -m validation.campaign [--spec FILE.toml] [--config FILE.toml|default ...] [--variant paper|corrected]
                                  [--plant builtin|MODULE:FACTORY|FILE.fmu] [--runs N] [--seed N]
                                  [--workers N | --scheduler ADDRESS] [--worker-wait S] [--out DIR] [--fresh]
                                  [--chunk-size N] [--replay RUN_ID] [--no-progress]

Writes into --out: runs.parquet (one row per run and controller: every drawn
parameter, the controller, every metric), campaign.md (summary with 95 %
intervals, worst runs, REVERSE confusion table; with two or more --config the
paired comparison of each against the first) and PNG plots. Finished chunks
are written to --out/parts/ as they complete; Ctrl-C or a cluster fault keeps
them, and the same command resumes from them. ``--replay RUN_ID`` re-runs one
run in-process and writes the Figs. 4-6 panels of ``validation.reproduce`` for it.
``--plant`` simulates an external plant instead of the built-in model (1): a
Python plant (``module:factory``) or a plant FMU (docs/plants.md).

Exit status: 0 done; 1 the cluster failed the campaign (finished chunks kept, a
resume command printed); 2 bad arguments, spec, configuration or --out (nothing
computed); 130 interrupted (finished chunks kept).
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
import uuid
from pathlib import Path
from typing import Any

from symbolic import cli
from symbolic.config import VARIANTS, ConfigError
from validation.sim.plants.protocol import PlantError
from validation.sim.plants.ref import parse_plant

from .cluster import (
    ClusterFault,
    SchedulerUnreachable,
    add_cluster_arguments,
    check_cluster_arguments,
    open_client,
    require_dask,
)
from .controllers import DEFAULT_NAME, Controller, load_controller, unique_labels
from .spec import SpecError, load_spec

__all__ = ["DEFAULT_OUT", "MAX_RUNS", "MAX_WORKERS", "MAX_CONTROLLERS", "main"]

DEFAULT_OUT = Path("out/campaign")
#: Most rows one command accepts (runs x controllers): the merged table (~60 columns, ~0.5 kB a row in memory) of
#: 2 x 10^6 rows is ~1 GB, which the final merge and the report hold at once.
MAX_RUNS = 2_000_000
#: Most local worker processes --workers accepts.
MAX_WORKERS = 256
#: Most --config one campaign compares (the comparison's PNG keeps each challenger apart up to about this many).
MAX_CONTROLLERS = 8


def _parser() -> argparse.ArgumentParser:
    ap = cli.parser("python -m validation.campaign", __doc__.splitlines()[0])
    ap.add_argument(
        "--spec",
        type=Path,
        default=None,
        help="campaign spec TOML (default: the shipped default.toml; 'basin.toml' names the basin family)",
    )
    ap.add_argument(
        "--config",
        action="append",
        default=None,
        metavar="FILE.toml|default",
        help="controller configuration (vehicle, gains, options, as for python -m codegen.export); "
        "'default' is the default one; repeat to compare controllers on the same draws, each "
        f"against the first (at most {MAX_CONTROLLERS}; default: --config default)",
    )
    ap.add_argument(
        "--variant",
        choices=VARIANTS,
        default=None,
        help="run this law variant in every run of every controller (default: a configuration that sets "
        "[options] variant runs it, one that does not runs the variant each run draws)",
    )
    ap.add_argument(
        "--plant",
        default=None,
        metavar="builtin|MODULE:FACTORY|FILE.fmu",
        help="the simulated vehicle: the built-in model (1) (default), a Python plant (module:factory, "
        "importable on every worker) or a plant FMU (FMI 2 or 3 Co-Simulation); docs/plants.md",
    )
    ap.add_argument("--runs", type=int, default=None, help=f"number of runs, 1 to {MAX_RUNS:,} (default: the spec's)")
    add_cluster_arguments(ap, MAX_WORKERS)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    ap.add_argument(
        "--fresh",
        action="store_true",
        help="discard the finished runs --out holds (another campaign's, or this one's) and start over",
    )
    ap.add_argument("--seed", type=int, default=None, help="campaign seed, >= 0 (default: the spec's)")
    ap.add_argument(
        "--replay",
        type=int,
        default=None,
        metavar="RUN_ID",
        help="re-run this run alone and write its Figs. 4-6 panels (0 <= RUN_ID < runs; one --config)",
    )
    ap.add_argument("--chunk-size", type=int, default=None, help="runs per Dask task, >= 1 (default 50)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def _out_writable(out: Path) -> str | None:
    """Why ``out`` cannot be written (None: it can), without creating anything."""
    p = out.absolute()
    while not p.exists():
        p = p.parent
    if not p.is_dir():
        return f"{p} is not a folder"
    if not os.access(p, os.W_OK | os.X_OK):
        return f"{p} is not writable"
    return None


def _resume_command(argv: list[str]) -> str:
    """The command that resumes: this one, without --fresh (which would discard what was kept)."""
    return shlex.join(["python", "-m", "validation.campaign", *[a for a in argv if a != "--fresh"]])


@cli.command
def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = _parser()
    args = ap.parse_args(argv)
    # Every argument is checked before any spec is read or any worker started.
    if args.runs is not None and not 1 <= args.runs <= MAX_RUNS:
        ap.error(f"--runs {args.runs}: must be in [1, {MAX_RUNS}]")
    check_cluster_arguments(ap, args, MAX_WORKERS)
    if args.seed is not None and args.seed < 0:
        ap.error(f"--seed {args.seed}: must be >= 0")
    if args.replay is not None and args.replay < 0:
        ap.error(f"--replay {args.replay}: must be a run id >= 0")
    if args.chunk_size is not None and args.chunk_size < 1:
        ap.error(f"--chunk-size {args.chunk_size}: must be >= 1 runs per task")
    names = args.config or [DEFAULT_NAME]
    if len(names) > MAX_CONTROLLERS:
        ap.error(f"--config: {len(names)} given, at most {MAX_CONTROLLERS} controllers per campaign")
    if args.replay is not None and len(names) > 1:
        ap.error("--replay: replays one controller's run; give one --config")
    why = _out_writable(args.out)
    if why is not None:
        ap.error(f"--out {args.out}: cannot write ({why})")
    try:
        require_dask()
    except ImportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return cli.Exit.USAGE
    notes: list[str] = []
    try:
        controllers = unique_labels([load_controller(n, args.variant, notes) for n in names])
    except ConfigError as exc:
        print(f"error: --config: {exc}", file=sys.stderr)
        return cli.Exit.USAGE
    for note in notes:  # the controller is used; the user told what of the file model (1) leaves out
        print(f"warning: --config {note}", file=sys.stderr)
    try:
        spec = load_spec(args.spec)
    except SpecError as exc:
        print(f"error: --spec: {exc}", file=sys.stderr)
        return cli.Exit.USAGE
    try:
        spec = spec.with_(plant=parse_plant(args.plant))
    except PlantError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return cli.Exit.USAGE
    runs = args.runs if args.runs is not None else spec.runs
    seed = args.seed if args.seed is not None else spec.seed
    if runs * len(controllers) > MAX_RUNS:
        ap.error(f"--runs {runs} x {len(controllers)} controllers: at most {MAX_RUNS:,} rows in one campaign")
    if args.replay is not None and args.replay >= runs:
        ap.error(f"--replay {args.replay}: must be a run id in [0, {runs - 1}] (this campaign has {runs} runs)")
    spec = spec.with_(runs=runs, seed=seed)
    if args.replay is not None:
        from .replay import replay

        args.out.mkdir(parents=True, exist_ok=True)
        return replay(spec, args.replay, args.out, controllers[0])
    return _campaign(spec, controllers, args, argv)


def _campaign(spec, controllers: list[Controller], args: argparse.Namespace, argv: list[str]) -> int:
    from validation.host.build import BuildError

    from . import engine
    from .build_cache import row_code_digest
    from .report import Timing, write_report
    from .store import CampaignMismatch, Store, campaign_identity, todo_ranges

    chunk = args.chunk_size or engine.CHUNK_SIZE
    store = Store(args.out)
    identity = campaign_identity(spec, row_code_digest())
    if not args.fresh:
        try:
            store.check(identity)
        except CampaignMismatch as exc:
            print(f"error: {exc}", file=sys.stderr)
            return cli.Exit.USAGE
    todo = {c.key: todo_ranges([] if args.fresh else store.done(c.key), spec.runs, chunk) for c in controllers}
    to_compute = sum(b - a for t in todo.values() for a, b in t)
    reused = spec.runs * len(controllers) - to_compute
    where = args.scheduler or f"a local cluster of {args.workers or 'one worker per core'}"
    who = ", ".join(f"`{c.label}`" for c in controllers)
    print(
        f"campaign: {spec.runs:,} runs of {spec.source}, seed {spec.seed}, controller(s) {who}; "
        + (f"{reused:,} finished runs reused, " if reused else "")
        + (f"{to_compute:,} to compute in chunks of {chunk} on {where}" if to_compute else "nothing to compute"),
        file=sys.stderr,
    )
    token = uuid.uuid4().hex[:8]  # Dask task keys unique to this invocation (a scheduler may serve several)
    plan: dict[str, tuple[Controller, int, int]] = {}

    def chunks():
        longest = max(len(t) for t in todo.values())
        for i in range(longest):  # the controllers interleaved: an interrupted comparison holds pairs
            for c in controllers:
                if i < len(todo[c.key]):
                    a, b = todo[c.key][i]
                    name = f"{token}-{c.key}-{a}"
                    plan[name] = (c, a, b)
                    yield engine.Chunk(
                        name,
                        f"runs {a}-{b - 1} of `{c.label}`",
                        b - a,
                        lambda c=c, a=a, b=b: [c.apply(spec.draw(j, spec.seed)) for j in range(a, b)],
                    )

    def write_part(ch: Any, frame: Any) -> None:
        c, a, b = plan.pop(ch.name)
        cols = c.columns()
        frame.insert(0, "controller", cols.pop("controller"))
        store.write(c.key, a, b, frame.assign(**cols))

    t0 = time.perf_counter()
    if to_compute:
        resume = _resume_command(argv)
        try:
            with engine.interruptible(), open_client(args.workers, args.scheduler) as client:
                if args.fresh:
                    n = store.discard()
                    if n:
                        print(f"--fresh: discarded {n:,} finished runs in {args.out}", file=sys.stderr)
                store.begin(identity, controllers)
                engine.evaluate_chunks(
                    chunks(),
                    to_compute,
                    client,
                    write_part,
                    progress=not args.no_progress,
                    worker_wait=args.worker_wait,
                )
        except KeyboardInterrupt:
            print(f"\ninterrupted: {_kept(store)}; resume with: {resume}", file=sys.stderr)
            return cli.Exit.INTERRUPTED
        except SchedulerUnreachable as exc:
            print(f"error: --scheduler {args.scheduler}: {exc}; nothing was computed or written", file=sys.stderr)
            return cli.Exit.USAGE
        except ClusterFault as exc:
            print(f"error: {exc}; {_kept(store)}; resume with: {resume}", file=sys.stderr)
            return cli.Exit.FAILED
        except BuildError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return cli.Exit.USAGE
        except OSError as exc:  # --out filled up, or lost its permissions
            print(f"error: --out {args.out}: {exc}; {_kept(store)}", file=sys.stderr)
            return cli.Exit.USAGE
    compute_s = time.perf_counter() - t0 if to_compute else 0.0
    t1 = time.perf_counter()
    try:
        table, kept = store.merge(identity, controllers, spec.runs)
        merge_s = time.perf_counter() - t1
        timing = Timing(computed=to_compute, reused=reused, compute_s=compute_s, merge_s=merge_s)
        extra = (["--variant", args.variant] if args.variant else []) + (["--plant", args.plant] if args.plant else [])
        paths = write_report(table, spec, args.out, controllers, timing, args.spec, extra)
    except KeyboardInterrupt:  # rows are only ever renamed into place: all on disk; a rerun redoes the report
        print(
            f"\ninterrupted while merging or writing the report: {_kept(store)}; finish with: {_resume_command(argv)}",
            file=sys.stderr,
        )
        return cli.Exit.INTERRUPTED
    report_s = time.perf_counter() - t1
    if to_compute:
        print(
            f"computed {to_compute:,} runs in {compute_s:.1f} s ({to_compute / compute_s:,.0f} runs/s; cluster start "
            f"and the workers' C builds included)" + (f"; {reused:,} reused" if reused else "")
        )
    else:
        print(f"computed no run: all {len(table):,} were on disk")
    print(f"merged {len(table):,} rows into {store.table}, wrote the report: {report_s:.1f} s")
    for line in kept:
        print(line)
    for path in paths:
        print(f"wrote {path}")
    return cli.Exit.OK


def _kept(store) -> str:
    n = store.rows_held()
    return f"{n:,} finished runs kept in {store.out}" if n else f"no finished run to keep in {store.out}"
