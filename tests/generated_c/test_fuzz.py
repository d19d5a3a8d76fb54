"""The API fuzz loop under AddressSanitizer + UBSan (host gcc): clean on the generated code, loud on broken code."""

from __future__ import annotations

import shutil

import pytest

from tests.toolchains import require_tools
from validation.fuzz import build_fuzzer, run_fuzzer
from validation.sil import GENERATED

pytestmark = pytest.mark.sil

STEPS = 200_000  # per precision; about 0.2 s with the sanitizers
SEED = 20150622


@pytest.fixture(scope="module")
def fuzz_run(tmp_path_factory):
    require_tools("gcc")
    exe = build_fuzzer(tmp_path_factory.mktemp("fuzz"))
    return run_fuzzer(exe, STEPS, SEED)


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


def _mutant(tmp_path, old: str, new: str):
    src = tmp_path / "src"
    shutil.copytree(GENERATED, src)
    api = src / "uuv_dsmc_f32_api.c"
    text = api.read_text()
    assert old in text, old
    api.write_text(text.replace(old, new))
    return build_fuzzer(tmp_path / "build", source_dir=src)


def test_fuzz_loop_catches_a_missing_numeric_check(tmp_path):
    require_tools("gcc")
    exe = _mutant(tmp_path, " || !all_finite(ctrl_next, 5))", ")")
    run = run_fuzzer(exe, STEPS, SEED)
    assert run.returncode == 1 and "violation" in run.stderr, run.stderr[-2000:]


@pytest.mark.parametrize("old, new, sanitizer", [
    # index past a local array: UBSan's bounds check
    ("for (i = 0; i < 5; ++i) st->ctrl[i] = ctrl_next[i];", "for (i = 0; i <= 5; ++i) st->ctrl[i] = ctrl_next[i];",
     "runtime error: index 5 out of bounds"),
    # read past an array through a pointer: only AddressSanitizer sees it
    ("for (i = 0; i < n; ++i) {", "for (i = 0; i <= n; ++i) {", "AddressSanitizer: stack-buffer-overflow"),
])  # fmt: skip
def test_sanitizers_are_active(tmp_path, old, new, sanitizer):
    require_tools("gcc")
    run = run_fuzzer(_mutant(tmp_path, old, new), 1000, SEED)
    assert run.returncode != 0 and run.sanitizer_report and sanitizer in run.stderr, run.stderr[-2000:]
