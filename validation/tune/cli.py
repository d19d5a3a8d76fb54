"""`python -m validation.tune`: tune the gains with CMA-ES on the campaign engine, check them on held-out runs.

    python -m validation.tune [--config VEHICLE.toml] [--variant paper|corrected] [--spec CAMPAIGN.toml]
                              [--plant builtin|MODULE:FACTORY|FILE.fmu] [--budget N] [--workers N]
                              [--scheduler ADDRESS] [--worker-wait S] [--out DIR] [--seed N] [--resume]

Writes into --out: tuned.toml (load it with --config anywhere, e.g.
``python -m codegen.export --config tuned.toml``), tune.md, convergence.png,
circle_paper_vs_tuned.png, history.csv, evaluations.csv and the search state
(cma_state.pkl) after every generation; Ctrl-C keeps every finished
generation, and --resume continues from the last one. ``--plant`` tunes on an
external plant (a Python plant or a plant FMU, docs/plants.md) instead of the
built-in model (1): every training and held-out run simulates it.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from symbolic import cli
from validation.campaign.cluster import (
    ClusterFault,
    SchedulerUnreachable,
    add_cluster_arguments,
    check_cluster_arguments,
)
from validation.sim.plants.protocol import PlantError
from validation.sim.plants.ref import parse_plant

from .job import MAX_WORKERS

__all__ = ["DEFAULT_OUT", "MAX_WORKERS", "add_plant_argument", "plant_spec", "main"]

DEFAULT_OUT = Path("out/tune")
MAX_BUDGET = 1_000_000
_INSTALL = "python -m pip install 'uuv-dsmc[tune]' (cma, dask[distributed], pandas)"


def _parser() -> argparse.ArgumentParser:
    ap = cli.parser("python -m validation.tune", __doc__.splitlines()[0])
    cli.add_config_arguments(ap, help="vehicle and start gains, TOML (default: the paper's)")
    ap.add_argument(
        "--spec",
        type=Path,
        default=None,
        help="campaign spec, TOML, with an optional [tune] table (default: the default spec)",
    )
    add_plant_argument(ap)
    ap.add_argument(
        "--budget", type=int, default=None, help=f"candidate evaluations, 1 to {MAX_BUDGET:,} (default: [tune] budget)"
    )
    add_cluster_arguments(ap, MAX_WORKERS)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    ap.add_argument(
        "--seed", type=int, default=0, help="campaign seed of the training set and of CMA-ES, >= 0 (default 0)"
    )
    ap.add_argument(
        "--resume", action="store_true", help="continue the tuning in --out from its last finished generation"
    )
    return ap


def add_plant_argument(ap: argparse.ArgumentParser) -> None:
    """``--plant``: the vehicle the runs simulate (the tuner and validation.tune.floor)."""
    ap.add_argument(
        "--plant",
        default=None,
        metavar="builtin|MODULE:FACTORY|FILE.fmu",
        help="the simulated vehicle: the built-in model (1) (default), a Python plant (module:factory) "
        "or a plant FMU; docs/plants.md",
    )


def plant_spec(spec, arg: str | None):
    """``spec`` simulating the plant ``--plant arg`` names; UsageError (one line) if it is unusable."""
    try:
        return spec.with_(plant=parse_plant(arg))
    except PlantError as exc:
        raise cli.UsageError(str(exc)) from None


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


@cli.command
def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = _parser()
    args = ap.parse_args(argv)
    _check_args(ap, args)
    from .settings import SettingsError, load_settings

    try:
        settings = load_settings(args.spec)
    except SettingsError as exc:
        raise cli.UsageError(str(exc)) from None
    cfg = cli.configuration(args)
    try:
        import cma  # noqa: F401
        import distributed  # noqa: F401
        import pandas  # noqa: F401
    except ImportError as exc:
        raise cli.UsageError(f"the tuner needs {exc.name}: {_INSTALL}") from None
    from validation.campaign.spec import load_spec

    try:
        spec = load_spec(args.spec)
    except (ValueError, OSError) as exc:
        raise cli.UsageError(f"--spec: {exc}") from None
    spec = plant_spec(spec, args.plant)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cli.UsageError(f"--out {args.out}: cannot write ({exc.strerror or exc})") from None
    from .job import TuneJob
    from .run import run_tuning
    from .search import ResumeError

    job = TuneJob(
        config=cfg,
        spec=spec,
        settings=settings,
        budget=settings.budget if args.budget is None else args.budget,
        out=args.out,
        seed=args.seed,
        resume=args.resume,
        workers=args.workers,
        scheduler=args.scheduler,
        worker_wait=args.worker_wait,
        config_path=args.config,
        spec_path=args.spec,
        command=_command(argv),
    )
    try:
        return run_tuning(job)
    except ResumeError as exc:
        raise cli.UsageError(str(exc)) from None
    except SchedulerUnreachable as exc:
        raise cli.UsageError(f"--scheduler {args.scheduler}: {exc}") from None
    except KeyboardInterrupt:
        print(f"\ninterrupted: {_kept(argv, args.out)}", file=sys.stderr)
        return cli.Exit.INTERRUPTED
    except ClusterFault as exc:  # every worker lost, the scheduler gone, a candidate that kills its workers
        print(f"error: {exc}; {_kept(argv, args.out)}", file=sys.stderr)
        return cli.Exit.FAILED


def _kept(argv: list[str], out: Path) -> str:
    """What --out keeps and the command that carries on from it: with --resume once a generation finished."""
    from .search import STATE_FILE

    if (out / STATE_FILE).is_file():
        args = argv if "--resume" in argv else [*argv, "--resume"]
        return f"every finished generation is kept in {out}; continue with {_command(args)}"
    return f"no generation finished; run it again with {_command([a for a in argv if a != '--resume'])}"
