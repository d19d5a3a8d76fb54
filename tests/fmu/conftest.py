"""Session fixtures of the FMU tests: the double FMU built once, the C loop of the circle built once."""

from __future__ import annotations

import importlib.util
import os

import pytest

from codegen.fmu import FMI_VERSIONS, build_fmu
from validation.fmu.slave import FmuController
from validation.sim.closed_loop import build_closed_loop
from validation.sim.references import get_reference
from validation.sim.simulate import Setup


@pytest.fixture(autouse=True, scope="session")
def _fmpy_installed():
    """Skip without fmpy; under CI=true (which installs the test extra, fmpy included) fail instead."""
    if importlib.util.find_spec("fmpy") is None:
        msg = "the FMU tests need fmpy: pip install 'uuv-dsmc[test]'"
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must install the test extra: {msg}")
        pytest.skip(msg)


@pytest.fixture(scope="session")
def fmus(cfg, tmp_path_factory):
    """FMI version -> uuv_dsmc.fmu of the default configuration, double precision."""
    return {v: build_fmu(cfg, tmp_path_factory.mktemp(f"fmu{v}"), "double", v).path for v in FMI_VERSIONS}


@pytest.fixture(scope="session")
def fmu2_path(fmus):
    return fmus["2"]


@pytest.fixture(scope="session")
def fmu3_path(fmus):
    return fmus["3"]


@pytest.fixture(params=FMI_VERSIONS, ids=lambda v: f"fmi{v}")
def fmu_path(request, fmus):
    """Each FMI version's FMU in turn: the behaviour tests hold for both."""
    return fmus[request.param]


@pytest.fixture(scope="session")
def circle(cfg) -> Setup:
    return Setup.paper(get_reference("circle"), cfg)


@pytest.fixture(scope="session")
def circle_loop(circle, cfg, tmp_path_factory):
    return build_closed_loop(cfg, circle.plant, circle.substeps, tmp_path_factory.mktemp("fmu_loop"))


@pytest.fixture
def ctl(fmu_path):
    """A fresh instance, instantiated (not initialised); freed after the test."""
    c = FmuController(fmu_path)
    yield c
    c.close()
