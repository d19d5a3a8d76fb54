"""The API fuzz loop under AddressSanitizer + UBSan (host gcc) and under MemorySanitizer (clang): clean on the
generated code, loud on broken code."""

from __future__ import annotations

import shutil

import pytest

from codegen.export import export
from symbolic.config import Config, Options
from tests.toolchains import require_tools
from validation.target.fuzz import build_fuzzer, run_fuzzer
from validation.host.sil import GENERATED

pytestmark = pytest.mark.sil

STEPS = 200_000  # per precision; about 0.2 s with the sanitizers
SEED = 20150622


@pytest.fixture(scope="module")
def fuzz_exe(tmp_path_factory):
    require_tools("gcc")
    return build_fuzzer(tmp_path_factory.mktemp("fuzz"))


@pytest.fixture(scope="module")
def fuzz_run(fuzz_exe):
    return run_fuzzer(fuzz_exe, STEPS, SEED)


def test_fuzz_loop_is_clean_under_sanitizers(fuzz_run):
    assert fuzz_run.returncode == 0, fuzz_run.stderr[-3000:]
    assert not fuzz_run.sanitizer_report, fuzz_run.stderr[-3000:]
    assert fuzz_run.stderr == ""


def test_fuzz_loop_reaches_every_outcome(fuzz_run):
    # Not vacuous: both precisions see accepted steps, refused inputs, null
    # pointers, ERR_NUMERIC from finite inputs, saturation and the guard.
    counts = fuzz_run.counts
    assert set(counts) == {"uuv_dsmc", "uuv_dsmc_f32"}
    for prefix, c in counts.items():
        assert c["steps"] == STEPS
        assert c["accepted"] > STEPS // 5 and c["err_input"] > STEPS // 10, (prefix, c)
        for key in ("err_numeric", "saturated", "singular_guard", "nulls"):
            assert c[key] > 100, (prefix, key, c)
        assert c["accepted"] > c["saturated"], (prefix, c)


def test_fuzz_loop_catches_a_state_changed_on_error(tmp_path):
    # A mutant API that touches the state before refusing a step (the
    # ERR_NUMERIC branch): the loop must report the violation.
    require_tools("gcc")
    src = tmp_path / "src"
    shutil.copytree(GENERATED, src)
    api = src / "uuv_dsmc_f32_api.c"
    refuse = "return fail(st, out, UUV_DSMC_ERR_NUMERIC);"
    assert api.read_text().count(refuse) == 1
    api.write_text(api.read_text().replace(refuse, "{ st->steps += 1u; " + refuse + " }"))
    run = run_fuzzer(build_fuzzer(tmp_path / "build", source_dir=src), STEPS, SEED)
    assert run.returncode == 1 and "state changed on error" in run.stderr, run.stderr[-2000:]


def test_fuzz_loop_checks_asymmetric_surge_limits(tmp_path):
    # The export of +239 N ahead, -133 N astern (issue 25): clean, saturating often (at -133 N too). The same
    # export checked against the symmetric limits of tau_u_max = 239 alone must fail: the loop reads the lower
    # limit from the configuration (fuzz_state.h), not from -TAU_U_MAX.
    require_tools("gcc")
    twin = Config(options=Options(tau_u_max=239.0, tau_u_min=-133.0))
    export(twin, tmp_path / "c")
    run = run_fuzzer(build_fuzzer(tmp_path / "build", source_dir=tmp_path / "c", cfg=twin), STEPS // 4, SEED)
    assert run.returncode == 0 and not run.sanitizer_report, run.stderr[-3000:]
    assert all(c["saturated"] > 1000 for c in run.counts.values()), run.counts
    wrong = Config(options=Options(tau_u_max=239.0))
    run = run_fuzzer(build_fuzzer(tmp_path / "wrong", source_dir=tmp_path / "c", cfg=wrong), STEPS // 4, SEED)
    assert run.returncode == 1 and "SATURATED 1 with tau (-133," in run.stderr, run.stderr[-2000:]


@pytest.mark.parametrize(
    "selftest, report",
    [
        ("selftest-asan", "AddressSanitizer: stack-buffer-overflow"),
        ("selftest-ubsan", "runtime error: signed integer overflow"),
    ],
)
def test_sanitizers_are_active(fuzz_exe, selftest, report):
    # The fuzz build's own deliberate bugs must abort it: the flags are in effect.
    run = run_fuzzer(fuzz_exe, 1, SEED, selftest=selftest)
    assert run.returncode != 0 and run.sanitizer_report and report in run.stderr, run.stderr[-2000:]


@pytest.fixture(scope="module")
def msan_exe(tmp_path_factory):
    require_tools("clang")
    return build_fuzzer(tmp_path_factory.mktemp("fuzz_msan"), memory=True)


def test_fuzz_loop_is_clean_under_memory_sanitizer(msan_exe):
    run = run_fuzzer(msan_exe, STEPS, SEED)
    assert run.returncode == 0 and not run.sanitizer_report and run.stderr == "", run.stderr[-3000:]
    assert {c["steps"] for c in run.counts.values()} == {STEPS} and len(run.counts) == 2


def test_memory_sanitizer_is_active(msan_exe):
    run = run_fuzzer(msan_exe, 1, SEED, selftest="selftest-msan")
    assert run.returncode != 0 and "MemorySanitizer: use-of-uninitialized-value" in run.stderr, run.stderr[-2000:]


@pytest.mark.parametrize("api, zero", [("uuv_dsmc_api.c", "0.0"), ("uuv_dsmc_f32_api.c", "0.0f")])
def test_memory_sanitizer_catches_an_input_element_left_unset(api, zero, tmp_path):
    # The mutation run's survivor (docs/mutation/survivors.md): ctl_step leaves in[7] (yd of the reference
    # origin, 0) unset. The law then reads stack garbage that held 0 in every other test; MemorySanitizer
    # must name it, with its origin in ctl_step.
    require_tools("clang")
    src = tmp_path / "src"
    shutil.copytree(GENERATED, src)
    path = src / api
    written = f"in[6] = {zero}; in[7] = {zero};"
    assert path.read_text().count(written) == 1
    path.write_text(path.read_text().replace(written, f"in[6] = {zero};"))
    run = run_fuzzer(build_fuzzer(tmp_path / "build", source_dir=src, memory=True), STEPS, SEED)
    assert run.returncode != 0 and "MemorySanitizer: use-of-uninitialized-value" in run.stderr, run.stderr[-2000:]
    assert "ctl_step" in run.stderr, run.stderr[-2000:]
