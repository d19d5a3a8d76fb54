"""Builds of the C the oracle is compared with: generated/ as committed, and two exports of other options."""

from __future__ import annotations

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


# (name, options of the export, the same options for the oracle). generated/ is
# the default law (paper, sign); the two others cover the corrected F2 law and
# both boundary layers, the options the committed C does not hold.
BUILDS = {
    "default": ({}, {}),
    "corrected-sat": ({"variant": "corrected", "switching": "sat"}, {"variant": "corrected", "switching": "sat"}),
    "paper-tanh": ({"switching": "tanh"}, {"switching": "tanh"}),
}


@pytest.fixture(scope="session", params=list(BUILDS))
def build(request, tmp_path_factory) -> Build:
    name = request.param
    opts, law_opts = BUILDS[name]
    src = GENERATED
    if opts:
        src = tmp_path_factory.mktemp(f"export_{name}")
        export(Config().with_options(**opts), src)
    where = tmp_path_factory.mktemp(f"build_{name}")
    return Build(name, spec.LAW.with_(**law_opts), compile_generated(src, where / "raw"), compile_api(src, where / "api"))
