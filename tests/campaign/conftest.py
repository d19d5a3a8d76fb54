"""Fixtures of the campaign tests: a private build cache, a small fast spec."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from validation.campaign.spec import load_spec

#: A small campaign over every factor of the default spec, but 60 s runs at
#: dt >= 0.02 s, so one run costs ~1 ms of C and a 24-run campaign ~1 s.
SMALL_SPEC = """
[campaign]
runs = 24
seed = 7
duration = 60.0

[draw]
dt = { choice = [0.02, 0.05, 0.1] }
"""


@pytest.fixture(scope="session", autouse=True)
def build_cache(tmp_path_factory) -> Path:
    """Every build of the session (and of its Dask workers, which inherit the environment) in one private folder."""
    root = tmp_path_factory.mktemp("campaign_cache")
    old = os.environ.get("UUV_DSMC_CACHE")
    os.environ["UUV_DSMC_CACHE"] = str(root)
    yield root
    if old is None:
        os.environ.pop("UUV_DSMC_CACHE", None)
    else:
        os.environ["UUV_DSMC_CACHE"] = old


@pytest.fixture(scope="session")
def small_spec_path(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("spec") / "small.toml"
    p.write_text(SMALL_SPEC)
    return p


@pytest.fixture(scope="session")
def small_spec(small_spec_path):
    return load_spec(small_spec_path)


@pytest.fixture(scope="session")
def small_runs(small_spec):
    return [small_spec.draw(i, small_spec.seed) for i in range(small_spec.runs)]
