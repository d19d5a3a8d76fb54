"""Shared fixtures: the default configuration, its CasADi Functions, the compiled generated C."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.functions import controller_functions
from symbolic.config import Config
from validation.sil import CompiledController, compile_generated


@pytest.fixture(scope="session")
def cfg() -> Config:
    return Config()


@pytest.fixture(scope="session")
def casadi_functions(cfg):
    rhs, step = controller_functions(cfg)
    return {"rhs": rhs, "step": step}


@pytest.fixture(scope="session")
def compiled(tmp_path_factory) -> CompiledController:
    """generated/uuv_dsmc.c compiled with the host compiler (the committed file, not a fresh export)."""
    return compile_generated(build_dir=tmp_path_factory.mktemp("sil"))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20150622)
