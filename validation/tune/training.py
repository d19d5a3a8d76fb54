"""The tuner on the campaign engine: run sets drawn from a campaign spec, every candidate on the same runs, one batch.

Every candidate runs the same training runs (``spec.draw(i, seed)``, i <
training_runs) with its configuration as the run's controller; the held-out
set draws other runs at another seed; the paper's three scenarios are runs
too (:func:`paper_runs`), so every figure comes from the one engine. One call
of :func:`validation.campaign.engine.evaluate` carries all candidates' runs:
a generation is one Dask batch, and the workers export and compile each
candidate's C themselves (cached by source hash).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Sequence

from symbolic.config import Config
from validation.campaign.cluster import WORKER_WAIT
from validation.campaign.engine import evaluate
from validation.campaign.spec import PLANT_FACTORS, SENSORS, CampaignSpec, RunSpec
from validation.sim.plant import PLANT_FACTOR
from validation.sim.references import get_reference
from validation.sim.simulate import InitialOffset, Setup

from .figures import engine_figures
from .objective import objective
from .search import EvaluateBatch
from .settings import TuneSettings

__all__ = [
    "PAPER_SCENARIOS",
    "PAPER_SEED",
    "draw_runs",
    "paper_runs",
    "with_controller",
    "evaluate_figures",
    "training_evaluator",
]

PAPER_SCENARIOS = ("circle", "dubins", "sinusoid")
#: The disturbance seed of ``python -m validation.reproduce`` (its --seed default).
PAPER_SEED = Setup.__dataclass_fields__["seed"].default


def draw_runs(spec: CampaignSpec, count: int, seed: int) -> list[RunSpec]:
    """Runs 0..count-1 of campaign ``spec`` at campaign seed ``seed``."""
    return [spec.draw(i, seed) for i in range(count)]


def paper_runs(spec: CampaignSpec) -> list[RunSpec]:
    """Section 4's three runs as RunSpecs: the paper's start, plant +10 %, disturbances (45) seed 2015, dt 0.01,
    no measurement noise, delay, lag or current, double precision
    (on an external plant: its own parameters, no (45))."""
    start = InitialOffset()  # 15 m behind, 10 m left, -0.3 rad: the start of the paper's figures in reproduce
    template = spec.draw(0, 0)
    return [
        dataclasses.replace(
            template,
            run_id=i,
            scenario=name,
            precision="double",
            dt=0.01,
            duration=get_reference(name).duration,
            disturbance_scale=1.0,
            noise_scale=0.0,
            delay=0,
            lag=0.0,
            along=-start.behind,
            cross=start.left,
            heading=start.heading,
            disturbance_seed=PAPER_SEED,
            reproduce_disturbance=True,
            current_speed=0.0,
            current_direction=0.0,
            **{f"f_{n}": PLANT_FACTOR for n in PLANT_FACTORS},
            **{f"noise_{s}": 0.0 for s in SENSORS},
        )
        for i, name in enumerate(PAPER_SCENARIOS)
    ]


def with_controller(runs: Sequence[RunSpec], cfg: Config) -> list[RunSpec]:
    """The runs with controller ``cfg``, variant included: the tuned configuration is the whole controller,
    so a variant drawn by the spec gives way to the configuration's own. Its delay compensation is what each
    run's ``compensation`` asks ('matched': the run's delay; 'config': ``cfg``'s own delay_steps), as the
    campaign's draw applies it, so a tuning with a compensating spec tunes the compensated controller."""
    return [dataclasses.replace(r, controller=r.compensated(cfg), variant=cfg.options.variant) for r in runs]


def evaluate_figures(
    configs: Sequence[Config],
    runs: Sequence[RunSpec],
    client: Any = None,
    progress: bool = False,
    chunk_size: int | None = None,
    worker_wait: float = WORKER_WAIT,
) -> list[list[dict[str, Any]]]:
    """Figures of every run for every configuration: all in one engine batch, split back per configuration.

    ``chunk_size`` None: one task per configuration, so each worker compiles a candidate's C once (a
    build, ~2 s, costs more than its 24 training runs, ~1 s; a chunk spanning two candidates would
    compile on two workers). The held-out check of two configurations on hundreds of runs passes smaller
    chunks, for progress and load balance. ``worker_wait``: how long a cluster left without any worker waits
    for one before :class:`~validation.campaign.cluster.AllWorkersLost` (the engine's cluster watch).
    """
    batch = [r for cfg in configs for r in with_controller(runs, cfg)]
    chunk = max(1, len(runs)) if chunk_size is None else chunk_size
    rows = engine_figures(evaluate(batch, client=client, chunk_size=chunk, progress=progress, worker_wait=worker_wait))
    n = len(runs)
    return [rows[i * n : (i + 1) * n] for i in range(len(configs))]


def training_evaluator(
    spec: CampaignSpec, settings: TuneSettings, seed: int, client: Any = None, worker_wait: float = WORKER_WAIT
) -> EvaluateBatch:
    """``configs -> J`` over the training set of ``spec`` (one engine batch per call)."""
    runs = draw_runs(spec, settings.training_runs, seed)

    def evaluate_batch(configs: list[Config]) -> list[float]:
        per = evaluate_figures(configs, runs, client, worker_wait=worker_wait)
        return [
            objective(rows, settings.weights, c.options.tau_u_max, c.options.tau_r_max) for c, rows in zip(configs, per)
        ]

    return evaluate_batch
