"""`make shared` of the generated Makefile: one shared library per precision, loadable with ctypes, the same numbers."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from codegen.paths import GENERATED
from codegen.precision import PRECISIONS
from tests.toolchains import require_tools
from validation.host.api import CompiledApi, compile_api

pytestmark = pytest.mark.sil

GOOD = dict(eta=[1.0, 2.0, 0.3], nu=[1.0, 0.1, 0.05], ref=[0.0, 0.0, 1.0, 0.2, 0.01, 0.02], dt=0.01)


@pytest.fixture(scope="module")
def shared(tmp_path_factory):
    """``make shared`` in a copy of generated/ (a user's export folder), as the Makefile's header says."""
    require_tools("make", "cc")
    src = tmp_path_factory.mktemp("export") / "generated"
    shutil.copytree(GENERATED, src, ignore=shutil.ignore_patterns("build"))
    proc = subprocess.run(["make", "-C", str(src), "shared"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    again = subprocess.run(["make", "-C", str(src), "shared"], capture_output=True, text=True)
    assert "Nothing to be done" in again.stdout  # the objects are kept: a second make rebuilds nothing
    return src / "build" / "shared"


@pytest.fixture(scope="module")
def reference_lib(tmp_path_factory):
    return compile_api(build_dir=tmp_path_factory.mktemp("api"))


@pytest.mark.parametrize("precision", PRECISIONS, ids=lambda p: p.name)
def test_make_shared_builds_a_library_per_precision_that_steps(shared, reference_lib, precision):
    lib = shared / precision.shared_library
    assert lib.is_file()
    api = CompiledApi(lib, precision)  # ctl_init in the constructor
    res = api.step(GOOD["eta"], GOOD["nu"], GOOD["ref"], GOOD["dt"])
    # The Makefile's host flags differ from compile_api's only in warnings (-Wall ... -Werror), which change no
    # code: the step is the one validation's tests check, bit for bit.
    ref = CompiledApi(reference_lib, precision)
    want = ref.step(GOOD["eta"], GOOD["nu"], GOOD["ref"], GOOD["dt"])
    assert res.status == want.status == 0 and api.state.steps == 1
    assert res.tau.tolist() == want.tau.tolist() and res.state_after == want.state_after
