"""The tuning job: what ``python -m validation.tune`` asks :func:`~.run.run_tuning` to do, as one frozen value."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from symbolic.config import Config
from validation.campaign.cluster import WORKER_WAIT
from validation.campaign.spec import CampaignSpec

from .settings import TuneSettings

__all__ = ["MAX_WORKERS", "TuneJob"]

#: More local worker processes than this would only contend for the cores of one machine; a bigger
#: cluster is reached with --scheduler (validation.tune and validation.tune.floor alike).
MAX_WORKERS = 64


@dataclass(frozen=True)
class TuneJob:
    """One tuning: the start configuration, the campaign and its [tune] settings, where and on what it runs.

    ``command`` is the command line, written into tune.md, tuned.toml and the
    plots; ``config_path``/``spec_path`` name the files for the report (None:
    the paper's defaults, the default spec).
    """

    config: Config
    spec: CampaignSpec
    settings: TuneSettings
    budget: int
    out: Path
    seed: int = 0
    resume: bool = False
    workers: int | None = None  # a local cluster's size (None: one per core)
    scheduler: str | None = None  # an existing cluster's address instead
    worker_wait: float = WORKER_WAIT  # [s] left without any worker, how long it waits for one before it stops
    config_path: Path | None = None
    spec_path: Path | None = None
    command: str = "python -m validation.tune"

    def __post_init__(self) -> None:
        if self.budget < 1:
            raise ValueError(f"budget {self.budget}: must be >= 1 candidate evaluations")
        if self.seed < 0:
            raise ValueError(f"seed {self.seed}: must be >= 0")
        if self.workers is not None and self.scheduler is not None:
            raise ValueError("workers and scheduler: one or the other (a local cluster's size, or an existing cluster)")
