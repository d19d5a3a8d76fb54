"""Check the Lyapunov argument of Theorem 1 by computation, on the law codegen emits.

    python -m symbolic.prove [--report FILE.md] [--config FILE.toml] [--samples N] [--seed N]

Prints a summary; with ``--report`` also writes the Markdown report. Exit
status 0 if every statement that should hold holds (the paper's printed steps
under its assumptions, the corrected law's (44), the error dynamics, the
anchors to law_quantities, the SMT proofs of (44)'s sign, the numeric
cross-check), 1 otherwise, naming the first failing lemma.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from . import cli


#: Bounds of --samples: one state already exercises every comparison of the
#: numeric cross-check (CI runs >= 1e5); 10^6 states take about 1.2 GB and 20 s,
#: so the cap keeps a run within memory.
MIN_SAMPLES = 1
MAX_SAMPLES = 10_000_000


def report_problem(path: Path) -> str | None:
    """Why the report cannot be written to ``path`` (None if it can), found before the proof runs.

    The file is opened for appending as the report will be (nothing is written; a file
    the check creates is removed again), so an unwritable place is found even where
    permission bits say nothing (root, read-only mounts).
    """
    if path.is_dir():
        return "is a folder, not a file"
    if not path.parent.is_dir():
        what = "is not a folder" if path.parent.exists() else "does not exist"
        return f"folder {path.parent} {what}"
    existed = path.exists()
    try:
        # O_NONBLOCK: a FIFO without a reader is refused, not waited for.
        os.close(os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NONBLOCK, 0o644))
    except OSError as exc:
        return f"cannot write ({exc.strerror or exc})"
    if not existed:
        path.unlink(missing_ok=True)
    return None


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m symbolic.prove", __doc__.split("\n")[0])
    ap.add_argument("--report", type=Path, help="write the Markdown report here")
    # no --variant: the proof checks both variants of the law whatever the configuration's
    cli.add_config_arguments(ap, variant=False)
    ap.add_argument(
        "--samples",
        type=int,
        default=100_000,
        help=f"random states of the numeric cross-check, {MIN_SAMPLES} to {MAX_SAMPLES:,} "
        "(default 100,000; >= 1e5 in CI)",
    )
    ap.add_argument(
        "--seed", type=int, default=20150622, help="seed of the cross-check's states, >= 0 (default 20150622)"
    )
    args = ap.parse_args(argv)
    if not MIN_SAMPLES <= args.samples <= MAX_SAMPLES:
        ap.error(
            f"--samples {args.samples}: must be in [{MIN_SAMPLES}, {MAX_SAMPLES}] (states of the numeric cross-check)"
        )
    if args.seed < 0:
        ap.error(f"--seed {args.seed}: must be >= 0 (numpy seeds are non-negative integers)")
    why = None if args.report is None else report_problem(args.report)
    if why is not None:
        ap.error(f"--report {args.report}: {why}")

    t0 = time.perf_counter()
    cfg = cli.configuration(args)

    from .proof.report import markdown, summary
    from .proof.runner import run_proof

    run = run_proof(cfg, samples=args.samples, seed=args.seed)
    seconds = time.perf_counter() - t0
    print(summary(run, seconds))
    if args.report:
        try:
            cli.write_text(args.report, markdown(run, seconds))
        except OSError as exc:
            raise cli.UsageError(f"--report {args.report}: cannot write ({exc.strerror or exc})") from None
        print(f"report: {args.report}")
    return cli.Exit.FAILED if run.failures() else cli.Exit.OK


if __name__ == "__main__":
    sys.exit(main())
