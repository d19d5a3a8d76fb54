"""`python -m validation.campaign`: a robustness campaign of the compiled controller on Dask, or one run replayed.

    python -m validation.campaign [--spec FILE.toml] [--runs N] [--workers N] [--scheduler ADDRESS]
                                  [--out DIR] [--seed N] [--replay RUN_ID] [--chunk-size N] [--no-progress]

Writes into --out: runs.parquet (one row per run: every drawn parameter and
every metric), campaign.md (summary with 95 % Wilson intervals, worst runs,
REVERSE confusion table) and PNG plots. Finished chunks are written to
--out/parts/ as they complete; Ctrl-C keeps them and the same command
resumes from them. ``--replay RUN_ID`` re-runs one run in-process and writes
the Figs. 4-6 panels of ``validation.reproduce`` for it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sys
import time
from pathlib import Path

from symbolic import cli

from .cluster import add_cluster_arguments, check_cluster_arguments, open_client, require_dask
from .spec import SpecError, load_spec

__all__ = ["DEFAULT_OUT", "MAX_RUNS", "MAX_WORKERS", "main"]

DEFAULT_OUT = Path("out/campaign")
#: Most runs one command accepts: the merged table (~60 columns, ~0.5 kB a row in memory) of 2 x 10^6
#: runs is ~1 GB, which the final merge and the report hold at once.
MAX_RUNS = 2_000_000
#: Most local worker processes --workers accepts.
MAX_WORKERS = 256
TABLE = "runs.parquet"


def _parser() -> argparse.ArgumentParser:
    ap = cli.parser("python -m validation.campaign", __doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, default=None,
                    help="campaign spec TOML (default: the shipped default.toml; 'basin.toml' names the basin family)")
    ap.add_argument("--runs", type=int, default=None, help=f"number of runs, 1 to {MAX_RUNS:,} (default: the spec's)")
    add_cluster_arguments(ap, MAX_WORKERS)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    ap.add_argument("--seed", type=int, default=None, help="campaign seed, >= 0 (default: the spec's)")
    ap.add_argument("--replay", type=int, default=None, metavar="RUN_ID",
                    help="re-run this run alone and write its Figs. 4-6 panels (0 <= RUN_ID < runs)")
    ap.add_argument("--chunk-size", type=int, default=None, help="runs per Dask task, >= 1 (default 50)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap  # fmt: skip


def _campaign_key(spec_text: str, runs: int, seed: int, chunk: int) -> str:
    return hashlib.sha256(json.dumps([spec_text, runs, seed, chunk]).encode()).hexdigest()[:16]


@cli.command
def main(argv: list[str] | None = None) -> int:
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
    try:
        require_dask()
    except ImportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        spec = load_spec(args.spec)
    except SpecError as exc:
        print(f"error: --spec: {exc}", file=sys.stderr)
        return 2
    runs = args.runs if args.runs is not None else spec.runs
    seed = args.seed if args.seed is not None else spec.seed
    if args.replay is not None and args.replay >= runs:
        ap.error(f"--replay {args.replay}: must be a run id in [0, {runs - 1}] (this campaign has {runs} runs)")
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: --out {args.out}: cannot write ({exc.strerror or exc})", file=sys.stderr)
        return 2
    spec = spec.with_(runs=runs, seed=seed)
    if args.replay is not None:
        from .replay import replay

        return replay(spec, args.replay, args.out)
    return _campaign(spec, args)


def _campaign(spec, args) -> int:
    import pandas as pd

    from validation.host.build import BuildError

    from . import engine
    from .report import write_report

    chunk = args.chunk_size or engine.CHUNK_SIZE
    runs = spec.all_runs()  # drawn chunk by chunk as they are submitted
    parts = args.out / "parts"
    key = _campaign_key(repr(spec), spec.runs, spec.seed, chunk)
    meta = parts / "campaign.json"
    done: list[int] = []
    if meta.is_file() and json.loads(meta.read_text()).get("key") == key:
        done = sorted(int(p.stem.split("-")[1]) for p in parts.glob("chunk-*.parquet"))
        if done:
            print(f"resuming: {len(done)} finished chunk(s) found in {parts}", file=sys.stderr)
    else:
        shutil.rmtree(parts, ignore_errors=True)
        parts.mkdir(parents=True)
        meta.write_text(json.dumps({"key": key, "runs": spec.runs, "seed": spec.seed, "chunk_size": chunk}))

    def write_part(i: int, frame: pd.DataFrame) -> None:
        with cli.replacing(parts / f"chunk-{i:06d}.parquet") as tmp:  # whole or absent, even under Ctrl-C
            frame.to_parquet(tmp, index=False)

    t0 = time.perf_counter()
    where = args.scheduler or f"a local cluster of {args.workers or 'one worker per core'}"
    print(f"campaign: {spec.runs:,} runs of {spec.source}, seed {spec.seed}, chunks of {chunk}, on {where}", file=sys.stderr)
    try:
        with engine.interruptible(), open_client(args.workers, args.scheduler) as client:
            engine.evaluate(runs, client, chunk, progress=not args.no_progress, on_chunk=write_part, skip_chunks=done,
                            collect=False)  # the rows are in the part files  # fmt: skip
    except KeyboardInterrupt:
        n = len(list(parts.glob("chunk-*.parquet")))
        print(f"\ninterrupted: {n} finished chunk(s) kept in {parts}; run the same command again to resume",
              file=sys.stderr)  # fmt: skip
        return 130
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # --scheduler unreachable, or --out filled up
        where = f"--scheduler {args.scheduler}" if args.scheduler is not None else f"--out {args.out}"
        print(f"error: {where}: {exc}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    files = sorted(parts.glob("chunk-*.parquet"))
    table = pd.concat([pd.read_parquet(p) for p in files], ignore_index=True)
    table = table.sort_values("run_id", kind="stable").reset_index(drop=True)
    out_table = args.out / TABLE
    table.to_parquet(out_table, index=False)
    shutil.rmtree(parts)
    print(f"{len(table):,} runs in {wall:.1f} s ({len(table) / wall:,.0f} runs/s); wrote {out_table}")
    for path in write_report(table, spec, args.out, wall, args.spec):
        print(f"wrote {path}")
    return 0
