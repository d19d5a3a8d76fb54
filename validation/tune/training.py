"""The tuner on the campaign engine: training and held-out run sets drawn from a campaign spec, one Dask batch per call.

Every candidate runs the same training runs (``spec.draw(i, seed)``, i <
training_runs), with its gains put into the run's controller configuration;
the held-out set draws other runs at another seed. One call of
:func:`validation.campaign.engine.evaluate` carries all candidates' runs, so
a generation is one Dask batch; the workers export and compile each
candidate's C themselves (cached by source hash).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Sequence

from symbolic.config import Config
from validation.campaign.engine import evaluate

from .figures import FIGURES
from .objective import objective
from .search import EvaluateBatch
from .settings import TuneSettings

__all__ = ["draw_runs", "with_controller", "engine_figures", "evaluate_figures", "training_evaluator"]


def draw_runs(spec: Any, count: int, seed: int) -> list[Any]:
    """Runs 0..count-1 of campaign ``spec`` at campaign seed ``seed``."""
    return [spec.draw(i, seed) for i in range(count)]


def with_controller(runs: Sequence[Any], cfg: Config) -> list[Any]:
    """The runs with controller configuration ``cfg`` (a variant draw of the spec, if any, is kept)."""
    out = []
    for r in runs:
        c = cfg if r.controller.options.variant == cfg.options.variant else cfg.with_options(variant=r.controller.options.variant)
        out.append(dataclasses.replace(r, controller=c))
    return out


def engine_figures(frame: Any) -> list[dict[str, Any]]:
    """The engine's table as one dict per run under the names of :data:`FIGURES`."""
    missing = [name for name in FIGURES if name not in frame.columns]
    if missing:
        raise KeyError(f"the campaign engine's table lacks column(s) {', '.join(missing)} the tuner needs")
    return [dict(zip(FIGURES, row)) for row in frame[list(FIGURES)].itertuples(index=False, name=None)]


def evaluate_figures(configs: Sequence[Config], runs: Sequence[Any], client: Any = None,
                     progress: bool = False) -> list[list[dict[str, Any]]]:
    """Figures of every run for every configuration: all in one engine batch, split back per configuration."""
    batch = [r for cfg in configs for r in with_controller(runs, cfg)]
    rows = engine_figures(evaluate(batch, client=client, progress=progress))
    n = len(runs)
    return [rows[i * n:(i + 1) * n] for i in range(len(configs))]


def training_evaluator(spec: Any, settings: TuneSettings, seed: int, client: Any = None) -> EvaluateBatch:
    """``configs -> J`` over the training set of ``spec`` (one engine batch per call)."""
    runs = draw_runs(spec, settings.training_runs, seed)

    def evaluate_batch(configs: list[Config]) -> list[float]:
        per = evaluate_figures(configs, runs, client)
        return [objective(rows, settings.weights, c.options.tau_u_max, c.options.tau_r_max) for c, rows in zip(configs, per)]

    return evaluate_batch
