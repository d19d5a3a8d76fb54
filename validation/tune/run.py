"""The tuning job behind the command: search on the training set, write tuned.toml, held-out check, report."""

from __future__ import annotations

import time

from symbolic import cli
from validation.campaign.cluster import open_client
from validation.campaign.engine import simulate

from .holdout import PLANT_MEDIAN_FRACTION, paired, summarise, targets
from .job import TuneJob
from .limits import by_period_and_delay, floor_count
from .report import (
    CIRCLE_PNG,
    CONVERGENCE_PNG,
    TUNED_TOML,
    Report,
    RunArrays,
    plot_circle,
    plot_convergence,
    write_report,
    write_tuned,
)
from .search import tune
from .training import PAPER_SCENARIOS, draw_runs, evaluate_figures, paper_runs, training_evaluator, with_controller
from .variables import active_variables

__all__ = ["HOLDOUT_CHUNK", "run_tuning"]

#: Held-out runs per Dask task: two configurations on ~200 runs each, so the progress bar moves and both
#: workers stay busy; the two builds per worker this costs are a few seconds against ~400 runs.
HOLDOUT_CHUNK = 25


def run_tuning(job: TuneJob) -> int:
    """Run ``job`` (exit status 0); Ctrl-C propagates as KeyboardInterrupt,
    every finished generation kept in its out."""
    cfg, spec, settings, out, command = job.config, job.spec, job.settings, job.out, job.command
    variables = active_variables(cfg)
    tag = f"spec={job.spec_path or 'default'}; training_runs={settings.training_runs}; weights={settings.weights}"
    if not spec.plant.builtin:  # a resume on another plant is refused (the tag is part of the search's fingerprint)
        tag += f"; plant={spec.plant.identity}"
    workers = job.scheduler or f"{job.workers or 'one per core'} local"
    print(
        f"tuning {', '.join(v.name for v in variables)} with CMA-ES: budget {job.budget} evaluations, "
        f"{settings.training_runs} training runs each, population {settings.popsize}; workers {workers}",
        flush=True,
    )
    with open_client(job.workers, job.scheduler) as client:
        result = tune(
            cfg,
            variables,
            training_evaluator(spec, settings, job.seed, client, job.worker_wait),
            job.budget,
            settings.popsize,
            settings.sigma0,
            job.seed,
            out,
            resume=job.resume,
            tag=tag,
            progress=lambda line: print(line, flush=True),
        )
        tune_s = sum(g.wall_time for g in result.history)
        toml = write_tuned(
            result.best,
            out / TUNED_TOML,
            f"Tuned by: {command}\nTraining objective J {result.best_value:.6g} "
            f"(start gains {result.start_value:.6g}).\n"
            "Export to C: python -m codegen.export --config tuned.toml --out DIR",
        )
        print(
            f"wrote {toml} (J {result.best_value:.4g}, start {result.start_value:.4g}); held-out check ...", flush=True
        )

        t0 = time.perf_counter()
        runs = draw_runs(spec, settings.validation_runs, job.seed + settings.validation_seed_offset)
        paper = paper_runs(spec)
        start_all, tuned_all = evaluate_figures(
            [cfg, result.best],
            runs + paper,
            client,
            progress=True,
            chunk_size=HOLDOUT_CHUNK,
            worker_wait=job.worker_wait,
        )
    n = len(runs)
    start_rows, tuned_rows = start_all[:n], tuned_all[:n]
    scen_start = [{"scenario": s, **row} for s, row in zip(PAPER_SCENARIOS, start_all[n:])]
    scen_tuned = [{"scenario": s, **row} for s, row in zip(PAPER_SCENARIOS, tuned_all[n:])]
    circle = [RunArrays.of(simulate(with_controller(paper[:1], c)[0])) for c in (cfg, result.best)]
    holdout_s = time.perf_counter() - t0

    a, b = summarise(start_rows), summarise(tuned_rows)
    # issue 25's target for a vehicle of your own (--plant): median <= 0.6 of the start gains'; issue 11's 1/3 otherwise
    fraction = 1 / 3 if spec.plant.builtin else PLANT_MEDIAN_FRACTION
    tg = targets(a, b, result.best.options.tau_u_max, result.best.options.tau_r_max, median_fraction=fraction)
    plot_convergence(result.history, out / CONVERGENCE_PNG, f"CMA-ES objective, {command}")
    plot_circle(
        circle[0],
        circle[1],
        out / CIRCLE_PNG,
        "circle (scenario 1) from the paper's start: paper gains vs tuned gains, plant +10 %, disturbances (45)",
    )
    md = write_report(
        Report(
            command=command,
            config_path=str(job.config_path or "paper (defaults)"),
            spec_path=str(job.spec_path or "default"),
            seed=job.seed,
            settings=settings,
            variables=variables,
            start=cfg,
            tuned=result.best,
            start_value=result.start_value,
            tuned_value=result.best_value,
            history=result.history,
            tune_seconds=tune_s,
            holdout_seconds=holdout_s,
            workers=workers,
            validation_start=a,
            validation_tuned=b,
            validation_paired=paired(start_rows, tuned_rows),
            targets=tg,
            scenarios_start=scen_start,
            scenarios_tuned=scen_tuned,
            plant=spec.plant,
            by_delay=by_period_and_delay(runs, start_rows, tuned_rows),
            floor_above_target=floor_count(runs, a.e_median * fraction),
            median_fraction=fraction,
        ),
        out,
    )
    for t in tg:
        print(
            f"  {t.name:32s} start {t.start:10.4g}  tuned {t.tuned:10.4g}  goal {t.goal:18s} "
            f"{'met' if t.met else 'NOT MET'}"
        )
    print(f"wrote {md}, {out / CONVERGENCE_PNG}, {out / CIRCLE_PNG}; tuning {tune_s:.0f} s, held-out {holdout_s:.0f} s")
    return cli.Exit.OK
