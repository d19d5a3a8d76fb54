"""Session fixtures of the closed-loop tests: the C loop built once, each paper scenario run once per engine."""

from __future__ import annotations

import pytest

from validation.sim.closed_loop import build_closed_loop
from validation.sim.references import REFERENCES, get_reference
from validation.sim.reproduce import run_scenario
from validation.sim.simulate import Setup


@pytest.fixture(scope="session")
def loop(cfg, tmp_path_factory):
    """The closed loop in C for the paper's plant, one RK4 step per control period."""
    plant = Setup.paper(get_reference("circle"), cfg).plant
    return build_closed_loop(cfg, plant, 1, tmp_path_factory.mktemp("closed_loop"))


@pytest.fixture(scope="session")
def paper_runs(cfg, casadi_functions, loop):
    """scenario -> ScenarioRun: full horizon, dt = 0.01 s, default start, C loop and CasADi loop (~2 s each)."""
    return {
        name: run_scenario(name, cfg, loop, casadi_functions["rhs"], casadi_functions["step"]) for name in REFERENCES
    }
