"""Shared fixtures: the default configuration, its CasADi Functions, the compiled generated C."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.functions import controller_functions
from symbolic.config import Config
from validation.host.sil import CompiledController, compile_generated


@pytest.fixture(scope="session")
def cfg() -> Config:
    return Config()


@pytest.fixture(scope="session")
def casadi_functions(cfg):
    return {f.name().removeprefix("uuv_dsmc_"): f for f in controller_functions(cfg)}


@pytest.fixture(scope="session")
def compiled(tmp_path_factory) -> CompiledController:
    """generated/uuv_dsmc.c compiled with the host compiler (the committed file, not a fresh export)."""
    return compile_generated(build_dir=tmp_path_factory.mktemp("sil"))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20150622)
