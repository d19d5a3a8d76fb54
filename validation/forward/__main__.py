"""`python -m validation.forward`: the forward-tracking candidates on the same draws of a campaign spec.

    python -m validation.forward [--spec FILE.toml] [--seed N] (--per-class N | --runs N | --ids I,J,...)
                                 [--duration S] [--candidate SPEC ...] [--out DIR] [--workers N] [--no-progress]

SPEC is ``KIND``, ``NAME=KIND`` or ``NAME=KIND:key=value,...`` with KIND one
of paper, supervisor ([forward] overrides as keys) and heading (beta); the
default compares paper, supervisor and heading:beta=1. ``--per-class N``
takes the first N run ids of each of the four start classes, ``--runs N``
the run ids 0..N-1, ``--ids`` the listed ones; ``--duration S`` runs every
draw for S seconds instead of its scenario's duration. Writes DIR/rows.parquet and DIR/summary.md and prints
the summary, and DIR/basin.png (reversed and converged by start) for the
first paper and the first supervisor candidate. Exit 0; 2 on bad arguments;
130 on Ctrl-C (finished chunks kept).
"""

from __future__ import annotations

import sys
from pathlib import Path

from symbolic import cli

DEFAULT_CANDIDATES = ("paper", "supervisor", "heading:beta=1")


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.forward", __doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, default=None, help="campaign spec (default: the default campaign)")
    ap.add_argument("--seed", type=int, default=None, help="campaign seed (default: the spec's)")
    size = ap.add_mutually_exclusive_group()
    size.add_argument("--per-class", type=int, default=None, help="first N run ids of each start class")
    size.add_argument("--runs", type=int, default=None, help="run ids 0..N-1 (default 400)")
    size.add_argument("--ids", type=str, default=None, help="comma-separated run ids")
    ap.add_argument(
        "--duration", type=float, default=None, help="run length [s] for every draw (default: the scenario's)"
    )
    ap.add_argument("--candidate", action="append", default=None, help="candidate SPEC (repeatable)")
    ap.add_argument("--out", type=Path, default=Path("out/forward"), help="output folder (default out/forward)")
    ap.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    ap.add_argument("--cache", type=Path, default=None, help="build folder (default DIR/build)")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    for flag, value, lo in (
        ("--per-class", args.per_class, 1),
        ("--runs", args.runs, 1),
        ("--workers", args.workers, 1),
        ("--seed", args.seed, 0),
    ):
        if value is not None and value < lo:
            ap.error(f"{flag} {value}: must be an integer >= {lo}")
    if args.duration is not None and not 0 < args.duration <= 1e5:
        ap.error(f"--duration {args.duration}: must be in (0, 100000] s")
    ids_given = None
    if args.ids is not None:
        try:
            ids_given = sorted({int(x) for x in args.ids.split(",") if x.strip()})
        except ValueError:
            ap.error(f"--ids {args.ids!r}: must be run ids (integers >= 0) separated by commas")
        if not ids_given or ids_given[0] < 0:
            ap.error(f"--ids {args.ids!r}: must be run ids (integers >= 0) separated by commas")

    from validation.campaign.spec import SpecError, load_spec

    from .candidates import parse_candidate
    from .compare import evaluate, stratified_ids, summary_markdown

    try:
        spec = load_spec(args.spec)
    except SpecError as exc:
        ap.error(f"--spec: {exc}")
    try:
        cands = [parse_candidate(c) for c in (args.candidate or DEFAULT_CANDIDATES)]
    except ValueError as exc:
        ap.error(f"--candidate: {exc}")
    if len({c.name for c in cands}) != len(cands):
        ap.error("--candidate: two candidates share a name; name them NAME=KIND:...")
    seed = spec.seed if args.seed is None else args.seed
    if ids_given is not None:
        ids = ids_given
    else:
        ids = stratified_ids(spec, args.per_class, seed) if args.per_class else list(range(args.runs or 400))
    args.out.mkdir(parents=True, exist_ok=True)
    cache = args.cache or args.out / "build"
    df, complete = evaluate(
        cands, spec, ids, seed, cache, workers=args.workers, progress=not args.no_progress, duration=args.duration
    )
    if df.empty:
        print("interrupted before any run finished", file=sys.stderr)
        return 130
    df.to_parquet(args.out / "rows.parquet")
    baseline = "paper" if any(c.kind == "paper" for c in cands) else None
    if baseline is not None:
        baseline = next(c.name for c in cands if c.kind == "paper")
    text = (
        f"Spec {spec.source}, seed {seed}, {len(ids)} run ids"
        + (f", every run {args.duration:g} s" if args.duration is not None else "")
        + ", candidates: "
        + "; ".join(f"{c.name} = {c.kind} {dict(c.params) or ''}".strip() for c in cands)
        + "\n\n"
        + summary_markdown(df, baseline)
    )
    (args.out / "summary.md").write_text(text)
    print(text)
    sup = next((c.name for c in cands if c.kind == "supervisor"), None)
    if baseline is not None and sup is not None:
        from .plots import basin_pair

        print(f"wrote {basin_pair(df, baseline, sup, args.out / 'basin.png')}")
    if not complete:
        print(f"interrupted: {len(df)} rows kept in {args.out / 'rows.parquet'}", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
