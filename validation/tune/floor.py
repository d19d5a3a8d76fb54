"""`python -m validation.tune.floor`: what limits the held-out median, measured (docs/tuning.md).

    python -m validation.tune.floor --tuned TOML [--config START.toml] [--variant paper|corrected]
                                    [--spec CAMPAIGN.toml] [--plant builtin|MODULE:FACTORY|FILE.fmu] [--seed N]
                                    [--workers N] [--scheduler ADDRESS] [--bound N] [--out DIR]

The held-out runs of a tuning (seed + validation_seed_offset), again with one
limit removed at a time (:data:`~.limits.CONDITIONS`), for the start and the
tuned gains: a table of medians and of the runs below 1/3 of the start's
median. ``--bound N``: then N evaluations of CMA-ES minimising the held-out
median itself, from the tuned gains (:func:`~.limits.bound_search`), its
state in --out (resumed if it holds one). The measurements are
:mod:`validation.tune.limits`'.
"""

from __future__ import annotations

import sys
from pathlib import Path

from symbolic import cli
from validation.campaign.cluster import (
    ClusterFault,
    SchedulerUnreachable,
    add_cluster_arguments,
    check_cluster_arguments,
)

from .cli import add_plant_argument, plant_spec
from .job import MAX_WORKERS
from .limits import bound_search, floor_count, floor_table

__all__ = ["DEFAULT_OUT", "main"]

DEFAULT_OUT = Path("out/tune_bound")
MAX_BOUND = 100_000


@cli.command
def main(argv: list[str] | None = None) -> int:
    """``python -m validation.tune.floor --tuned TOML``: the floor measurement of docs/tuning.md, as a table."""
    ap = cli.parser("python -m validation.tune.floor", __doc__.splitlines()[0])
    ap.add_argument("--tuned", type=Path, required=True, help="tuned configuration (a tuned.toml)")
    cli.add_config_arguments(ap, help="start configuration (default: the paper's)")
    ap.add_argument("--spec", type=Path, default=None, help="campaign spec (default: the default spec)")
    add_plant_argument(ap)
    ap.add_argument(
        "--seed", type=int, default=0, help="the tuning's --seed, >= 0: held-out runs at seed + validation_seed_offset"
    )
    add_cluster_arguments(ap, MAX_WORKERS)
    ap.add_argument(
        "--bound",
        type=int,
        default=0,
        metavar="N",
        help=f"then N evaluations (1 to {MAX_BOUND}) of CMA-ES minimising the held-out median itself, from "
        "the tuned gains: the lowest median a tuning could reach on these runs (default 0: off)",
    )
    ap.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_OUT,
        help=f"folder of the --bound search's state and tables; resumed if it holds one (default {DEFAULT_OUT})",
    )
    args = ap.parse_args(argv)
    if not 0 <= args.bound <= MAX_BOUND:
        ap.error(f"--bound {args.bound}: must be in [0, {MAX_BOUND}] evaluations")
    if args.seed < 0 or args.seed >= 2**31:
        ap.error(f"--seed {args.seed}: must be in [0, 2^31)")
    check_cluster_arguments(ap, args, MAX_WORKERS)
    from validation.campaign import cluster
    from validation.campaign.spec import load_spec

    from .search import ResumeError
    from .settings import SettingsError, load_settings
    from .training import draw_runs

    try:
        settings, spec = load_settings(args.spec), load_spec(args.spec)
    except (SettingsError, ValueError, OSError) as exc:
        raise cli.UsageError(f"--spec: {exc}") from None
    spec = plant_spec(spec, args.plant)
    start = cli.configuration(args)
    tuned = cli.load_config_argument("--tuned", args.tuned, args.variant)
    runs = draw_runs(spec, settings.validation_runs, args.seed + settings.validation_seed_offset)
    print(f"{len(runs)} held-out runs (seed {args.seed + settings.validation_seed_offset}); ", end="", flush=True)
    try:
        with cluster.open_client(args.workers, args.scheduler) as client:
            table = floor_table(start, tuned, runs, client, args.worker_wait)
            level = table[0]["level"]
            print(
                f"{floor_count(runs, level)} of them have a latency floor above {level:.4f} m "
                "(1/3 of the start's median)\n"
            )
            _table(table, level)
            if args.bound:
                try:
                    args.out.mkdir(parents=True, exist_ok=True)
                except OSError as exc:
                    raise cli.UsageError(f"--out {args.out}: cannot write ({exc.strerror or exc})") from None
                try:
                    bound = bound_search(tuned, runs, level, args.bound, settings, args.out, client, args.worker_wait)
                except ResumeError as exc:
                    raise cli.UsageError(f"--out {args.out}: {exc}") from None
                _print_bound(bound, runs, level, args.out)
    except SchedulerUnreachable as exc:
        raise cli.UsageError(f"--scheduler {args.scheduler}: {exc}") from None
    except ClusterFault as exc:  # every worker lost, the scheduler gone: the bound's finished generations are kept
        kept = (
            f"; the bound's finished generations are kept in {args.out} (the same command resumes)"
            if args.bound
            else ""
        )
        print(f"error: {exc}{kept}", file=sys.stderr)
        return cli.Exit.FAILED
    return cli.Exit.OK


def _table(table: list[dict[str, float | str]], level: float) -> None:
    print(f"| condition | start median [m] | tuned median [m] | tuned / start | runs <= {level:.4f} m: start | tuned |")
    print("|---|---|---|---|---|---|")
    for row in table:
        print(
            f"| {row['condition']} | {row['start']:.4f} | {row['tuned']:.4f} | {row['tuned'] / row['start']:.2f} | "
            f"{row['start_below']} | {row['tuned_below']} |"
        )


def _print_bound(bound, runs, level: float, out: Path) -> None:
    from .variables import active_variables, gain_values

    res, counts = bound.result, bound.counts
    print(
        f"\nbound ({res.history[-1].evaluations} evaluations on the held-out runs themselves, state in {out}): "
        f"median {res.start_value:.4f} -> {res.best_value:.4f} m, {res.best_value / (3 * level):.3f} of the start "
        f"gains' median (target <= 1/3); {counts['below']} runs <= {level:.4f} m, of them {counts['free_below']} of "
        f"the {counts['free']} runs whose latency floor is not above it (a median at or below it needs at least "
        f"{(len(runs) + 1) // 2} of the {len(runs)})"
    )
    print("gains: " + ", ".join(f"{k} {v:.4g}" for k, v in gain_values(res.best, active_variables(res.best)).items()))


if __name__ == "__main__":
    sys.exit(main())
