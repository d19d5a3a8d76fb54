"""Check the Lyapunov argument of Theorem 1 by computation, on the law codegen emits.

    python -m symbolic.prove [--report FILE.md] [--config FILE.toml] [--samples N]

Prints a summary; with ``--report`` also writes the Markdown report. Exit
status 0 if every statement that should hold holds (the paper's printed steps
under its assumptions, the corrected law's (44), the error dynamics, the
anchors to law_quantities, the SMT proofs of (44)'s sign, the numeric
cross-check), 1 otherwise, naming the first failing lemma.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m symbolic.prove", description=__doc__.split("\n")[0])
    ap.add_argument("--report", type=Path, help="write the Markdown report here")
    ap.add_argument("--config", type=Path, help="TOML configuration (default: the paper's values)")
    ap.add_argument("--samples", type=int, default=100_000, help="random states of the numeric cross-check (>= 1e5 in CI)")
    ap.add_argument("--seed", type=int, default=20150622)
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    from symbolic.config import load_config

    from .proof.report import markdown, summary
    from .proof.runner import run_proof

    run = run_proof(load_config(args.config), samples=args.samples, seed=args.seed)
    seconds = time.perf_counter() - t0
    print(summary(run, seconds))
    if args.report:
        args.report.write_text(markdown(run, seconds))
        print(f"report: {args.report}")
    return 1 if run.failures() else 0


if __name__ == "__main__":
    sys.exit(main())
