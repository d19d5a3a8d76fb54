"""`python -m validation.tune`: tune the gains with CMA-ES on the campaign engine, check them on held-out runs.

    python -m validation.tune [--config VEHICLE.toml] [--spec CAMPAIGN.toml] [--budget N] [--workers N]
                              [--scheduler ADDRESS] [--out DIR] [--seed N] [--resume]

Writes into --out: tuned.toml (load it with --config anywhere, e.g.
``python -m codegen.export --config tuned.toml``), tune.md, convergence.png,
circle_paper_vs_tuned.png, history.csv, evaluations.csv and the search state
(cma_state.pkl) after every generation; Ctrl-C keeps every finished
generation, and --resume continues from the last one.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from symbolic.config import ConfigError, load_config
from validation.campaign.cluster import SchedulerUnreachable, add_cluster_arguments, check_cluster_arguments

__all__ = ["DEFAULT_OUT", "MAX_WORKERS", "main"]

DEFAULT_OUT = Path("out/tune")
#: More local worker processes than this would only contend for the cores of one machine; a bigger
#: cluster is reached with --scheduler.
MAX_WORKERS = 64
MAX_BUDGET = 1_000_000
_INSTALL = "python -m pip install 'uuv-dsmc[tune]' (cma, dask[distributed], pandas)"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m validation.tune", description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=None, help="vehicle and start gains, TOML (default: the paper's)")
    ap.add_argument("--spec", type=Path, default=None, help="campaign spec, TOML, with an optional [tune] table (default: the default spec)")
    ap.add_argument("--budget", type=int, default=None, help=f"candidate evaluations, 1 to {MAX_BUDGET:,} (default: [tune] budget)")
    add_cluster_arguments(ap, MAX_WORKERS)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    ap.add_argument("--seed", type=int, default=0, help="campaign seed of the training set and of CMA-ES, >= 0 (default 0)")
    ap.add_argument("--resume", action="store_true", help="continue the tuning in --out from its last finished generation")
    return ap


def _check_args(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    if args.budget is not None and not 1 <= args.budget <= MAX_BUDGET:
        ap.error(f"--budget {args.budget}: must be in [1, {MAX_BUDGET:,}] candidate evaluations")
    check_cluster_arguments(ap, args, MAX_WORKERS)
    if args.seed < 0 or args.seed >= 2**31:
        ap.error(f"--seed {args.seed}: must be in [0, 2^31) (numpy seeds are non-negative integers)")
    state = args.out / "cma_state.pkl"
    if args.out.exists() and not args.out.is_dir():
        ap.error(f"--out {args.out}: is a file, not a folder")
    if args.resume and not state.is_file():
        ap.error(f"--resume: {state} does not exist (no finished generation to continue from)")
    if not args.resume and state.exists():
        ap.error(f"--out {args.out}: holds a tuning state; pass --resume to continue it, or choose another --out")


def _command(argv: list[str]) -> str:
    return shlex.join(["python", "-m", "validation.tune", *argv])


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = _parser()
    args = ap.parse_args(argv)
    _check_args(ap, args)
    try:
        from .settings import SettingsError, load_settings
        settings = load_settings(args.spec)
        cfg = load_config(args.config)
    except (ConfigError, SettingsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        import cma  # noqa: F401
        import distributed  # noqa: F401
        import pandas  # noqa: F401
    except ImportError as exc:
        print(f"error: the tuner needs {exc.name}: {_INSTALL}", file=sys.stderr)
        return 2
    from validation.campaign.spec import load_spec

    try:
        spec = load_spec(args.spec)
    except (ValueError, OSError) as exc:
        print(f"error: --spec: {exc}", file=sys.stderr)
        return 2
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: --out {args.out}: cannot write ({exc.strerror or exc})", file=sys.stderr)
        return 2
    from .run import run_tuning
    from .search import ResumeError

    budget = settings.budget if args.budget is None else args.budget
    try:
        return run_tuning(cfg, spec, settings, budget, args, _command(argv))
    except ResumeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SchedulerUnreachable as exc:
        print(f"error: --scheduler {args.scheduler}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\ninterrupted: every finished generation is kept in {args.out}; continue with "
              f"{_command([*argv, '--resume']) if not args.resume else _command(argv)}", file=sys.stderr)
        return 130
