"""Builds of the C the oracle is compared with: generated/ as committed, and two exports of other options."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import pytest

from codegen.export import export
from symbolic.config import Config
from validation.host.api import compile_api
from validation.host.sil import GENERATED, CompiledController, compile_generated

from . import spec


@dataclass(frozen=True)
class Build:
    """One exported controller: the oracle's options, the double raw functions and the API library."""

    name: str
    law: spec.Law
    raw: CompiledController
    api_lib: Path


# name -> (options, gains) of the export; the oracle gets the same values. generated/
# is the default law (paper, sgn, gamma_i = 1); the two others cover the corrected
# F2 law, both boundary layers and gains other than 1: the adaptation gains and
# k2 (at 1, a gain multiplied or raised to a power is the same number, and the rate
# of k2 + ye/E equals that of k2 ye/E, a mutant of Q1 the default build cannot see).
BUILDS = {
    "default": ({}, {}),
    "corrected-sat": (
        # vp_min above rd_den_min: below it, |vp cos psi_e| <= vp < vp_min <= rd_den_min
        # would raise the singular flag through the rd test alone, hiding its vp test.
        {"variant": "corrected", "switching": "sat", "vp_min": 0.1},
        {"gamma1": 2.0, "gamma2": 0.5, "gamma3": 3.0, "k2": 1.5},
    ),
    "paper-tanh": ({"switching": "tanh"}, {}),
    # Issue 25: asymmetric surge limits, the twin thrusters' +239 N ahead and -133 N astern.
    "asymmetric-surge": ({"tau_u_max": 239.0, "tau_u_min": -133.0}, {}),
}


@pytest.fixture(scope="session", params=list(BUILDS))
def build(request, tmp_path_factory) -> Build:
    name = request.param
    opts, gains = BUILDS[name]
    src = GENERATED
    if opts or gains:
        src = tmp_path_factory.mktemp(f"export_{name}")
        cfg = Config().with_options(**opts)
        export(dataclasses.replace(cfg, gains=dataclasses.replace(cfg.gains, **gains)), src)
    where = tmp_path_factory.mktemp(f"build_{name}")
    law = spec.LAW.with_(**opts, **gains)
    return Build(name, law, compile_generated(src, where / "raw"), compile_api(src, where / "api"))
