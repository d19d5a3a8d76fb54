"""``python -m validation.mutation``: mutation score of the law, guards, config defaults and C API template.

    python -m validation.mutation [--sample N] [--seed S] [--files law guards config template ...]
                             [--before REV | --no-before] [--workers N] [--timeout S]
                             [--out DIR] [--only FILE] [--list] [--keep]

Enumerates every mutant (cosmic-ray's operators over symbolic/law.py,
symbolic/guards.py and the defaults in symbolic/config.py; validation.mutation.template
over codegen/templates/api.c.in), runs all of them or a seeded sample of N, and
writes results.csv and summary.md (score before and after, each survivor with its
diff) into --out. The mutants run on --workers persistent worker processes
(validation.mutation.worker: heavy imports once, the mutated module reloaded from
source per mutant, C regenerated and compiled, the tests in-process). One
progress line per mutant with rate and ETA; Ctrl-C stops the run and keeps
every mutant that finished.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

from symbolic import cli

from .python_mutants import python_mutants
from .report import summary_markdown
from .runner import ROOT, TEMPLATE, Pool, WorkerError, mutant_path, write_results
from .template import template_mutants

FILES = {"law": "symbolic/law.py", "guards": "symbolic/guards.py", "config": "symbolic/config.py", "template": TEMPLATE}
DEFAULT_OUT = Path("out/mutation")
#: The test files before the oracle and the pinned contract values: main when this work began.
DEFAULT_BEFORE = "4ad1ac7"


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def all_mutants(files: list[str]) -> list:
    """The mutants of ``files`` (keys of :data:`FILES`); the Python ones need cosmic-ray, the template's do not."""
    wanted = [FILES[f] for f in files if f != "template"]
    muts = [m for m in python_mutants(ROOT) if m.path in wanted] if wanted else []
    if "template" in files:
        muts += template_mutants((ROOT / TEMPLATE).read_text())
    return muts


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.mutation", description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, default=0, help="run a seeded random sample of N mutants (default 0: all)")
    ap.add_argument("--seed", type=int, default=16, help="seed of the sample, >= 0 (default 16)")
    ap.add_argument(
        "--files", nargs="+", choices=list(FILES), default=list(FILES), help="what to mutate (default: all)"
    )
    ap.add_argument(
        "--before",
        default=DEFAULT_BEFORE,
        help=f"git revision of the tests scored as 'before' (default {DEFAULT_BEFORE})",
    )
    ap.add_argument(
        "--no-before", action="store_true", help="score only the current tests (no rerun of the before-tests)"
    )
    ap.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help=f"worker processes, 1 to 64 (default: the cores, {os.cpu_count() or 1})",
    )
    ap.add_argument(
        "--timeout",
        type=float,
        default=300.0,
        help="seconds for one mutant (export, build, tests), 10 to 3600 (default 300)",
    )
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    ap.add_argument(
        "--only",
        type=Path,
        default=None,
        help="run only the mutants named in this file, one a line as --list prints them (e.g. a run's survivors)",
    )
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--keep", action="store_true", help="keep the temporary project copy")
    args = ap.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    if args.sample < 0:
        ap.error(f"--sample {args.sample}: must be >= 0 (0 runs every mutant)")
    if args.seed < 0:
        ap.error(f"--seed {args.seed}: must be >= 0")
    if not 1 <= args.workers <= 64:
        ap.error(f"--workers {args.workers}: must be in [1, 64]")
    if not 10 <= args.timeout <= 3600:
        ap.error(f"--timeout {args.timeout:g}: must be in [10, 3600] s")
    wanted = None
    if args.only is not None:
        try:
            wanted = {ln.strip() for ln in args.only.read_text().splitlines() if ln.strip()}
        except OSError as exc:
            ap.error(f"--only {args.only}: cannot read it ({exc.strerror})")
    if not (ROOT / ".git").exists() or not (ROOT / "tests").is_dir():
        # the mutants are scored by the project's tests in a copy of its git checkout (and its history for --before)
        raise cli.UsageError(
            f"the mutation tool runs in a git checkout of the project with its tests/; {ROOT} is not one"
        )
    if not args.no_before:
        found = subprocess.run(
            ["git", "cat-file", "-e", f"{args.before}^{{commit}}"], cwd=ROOT, capture_output=True, check=False
        )
        if found.returncode != 0:
            raise cli.UsageError(
                f"--before {args.before}: no such commit in {ROOT} (a shallow clone? fetch its history), "
                "or score only the current tests with --no-before"
            )
    if any(f != "template" for f in args.files):
        try:
            import cosmic_ray  # noqa: F401
        except ImportError:
            raise cli.UsageError(
                "cosmic-ray is not installed (pip install -e '.[mutation]'); --files template needs none"
            ) from None

    muts = all_mutants(args.files)
    total = len(muts)
    if wanted is not None:
        names = {f"{mutant_path(m)}: {m.label}" for m in muts}
        if missing := sorted(wanted - names):
            print(
                f"error: --only {args.only}: {len(missing)} names are no mutant of --files, e.g. {missing[0]!r}",
                file=sys.stderr,
            )
            return 2
        muts = [m for m in muts if f"{mutant_path(m)}: {m.label}" in wanted]
    # Run in a seeded random order: any prefix (a run stopped with Ctrl-C) is a uniform sample too.
    muts = random.Random(args.seed).sample(muts, args.sample if 0 < args.sample < len(muts) else len(muts))
    if args.list:
        for m in muts:
            print(f"{mutant_path(m)}: {m.label}")
        print(f"{len(muts)} of {total} mutants")
        return 0

    # Stop cleanly on Ctrl-C and on SIGTERM, also when started in the background
    # (where a non-interactive shell sets SIGINT to ignored).
    signal.signal(signal.SIGINT, cli.interrupt_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    print(
        f"{len(muts)} of {total} mutants; {args.workers} workers preparing their project copies "
        f"(reference export, baseline of the tests) ...",
        flush=True,
    )
    outcomes = []
    t0 = time.perf_counter()
    load0, baseline, stale = os.getloadavg()[0], 0.0, []
    # the workers (restarted ones too) leave a Ctrl-C to the command, which stops them and keeps what finished
    with cli.spawned_children_ignore_sigint():
        pool = None
        try:
            pool = Pool(args.workers, args.before, not args.no_before, args.timeout, keep=args.keep)
            baseline, stale = time.perf_counter() - t0, pool.stale
            print(f"baseline passes ({baseline:.0f} s); workspaces {', '.join(map(str, pool.dirs))}", flush=True)
            t0 = time.perf_counter()
            for i, o in enumerate(pool.run(muts), start=1):
                outcomes.append(o)
                write_results(outcomes, args.out / "results.csv")
                rate = i / (time.perf_counter() - t0)
                eta = (len(muts) - i) / rate
                by = f" by {o.after_by}" if o.after not in ("survived",) else ""
                print(
                    f"[{i}/{len(muts)}] {o.after:11s} {o.seconds:5.1f} s  {o.mutant}  {o.diff[:70]}{by[:110]}  "
                    f"| {rate * 60:.1f}/min, ETA {eta / 60:.1f} min",
                    flush=True,
                )
        except KeyboardInterrupt:
            code = cli.Exit.INTERRUPTED
            print(f"\ninterrupted: keeping the {len(outcomes)} finished mutants", file=sys.stderr)
        except WorkerError as exc:
            code = cli.Exit.FAILED
            print(f"error: {exc}", file=sys.stderr)
            if not outcomes:
                return code
        else:
            code = cli.Exit.OK
        finally:
            if pool is not None:
                pool.close()
    wall = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    with cli.interrupts_deferred():  # a second Ctrl-C waits for the two files, written whole
        cli.write_text(
            args.out / "summary.md",
            summary_markdown(outcomes, total, args, wall, baseline, (load0, os.getloadavg()[0]), stale),
        )
        write_results(outcomes, args.out / "results.csv")
    print(f"wrote {args.out / 'summary.md'} and {args.out / 'results.csv'}")
    return code
