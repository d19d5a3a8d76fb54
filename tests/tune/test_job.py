"""TuneJob, the typed job run_tuning takes: frozen, and refusing what no tuning can run."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from symbolic.config import Config
from validation.campaign.spec import load_spec
from validation.tune.job import TuneJob
from validation.tune.settings import load_settings

pytestmark = pytest.mark.tune


def _job(**kw) -> TuneJob:
    return TuneJob(
        config=Config(),
        spec=load_spec(None),
        settings=load_settings(None),
        budget=kw.pop("budget", 4),
        out=Path("out"),
        **kw,
    )


def test_a_job_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        _job().budget = 5  # type: ignore[misc]


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"budget": 0}, "budget 0"),
        ({"seed": -1}, "seed -1"),
        ({"workers": 2, "scheduler": "tcp://10.0.0.5:8786"}, "workers and scheduler"),
    ],
)
def test_a_job_no_tuning_can_run_is_refused(kw, words):
    with pytest.raises(ValueError, match=words):
        _job(**kw)
