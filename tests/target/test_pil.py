"""Processor in the loop: the generated controller cross-compiled for a Cortex-M4F and run in QEMU.

One PIL run (``validation.target.pil.run_pil``, about 4 s) feeds 1,500 recorded
closed-loop input vectors and 29 edge rows to the float32 and the double
controller on the emulated target; the tests check what it measured.
Without the toolchain the PIL tests skip, under CI=true they fail.
"""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

from codegen.precision import DOUBLE, FLOAT32, PRECISIONS
from symbolic.config import Config
from tests.toolchains import require_tools
from validation.host.api import STATUS
from validation.target.m4f import APT_PACKAGES, M4fError, ToolchainMissing, find_toolchain, makefile_flags
from validation.target.pil import run_pil
from validation.target.pil import main as pil_main
from validation.target.pil_error import MARGIN, U32, HostRun, Sensitivity, compare
from validation.target.pil_harness import parse_output
from validation.target.pil_inputs import COMPARE, ERROR, edge_inputs, write_inputs_c

pytestmark = pytest.mark.pil


def require_pil_toolchain():
    """find_toolchain(), or skip naming the apt packages; under CI=true, fail."""
    try:
        return find_toolchain()
    except ToolchainMissing as exc:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must install the PIL toolchain: {exc}")
        pytest.skip(str(exc))


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    require_pil_toolchain()
    return run_pil(tmp_path_factory.mktemp("pil"))


# --- the run's checks -------------------------------------------------------------------------


def test_pil_feeds_at_least_1000_recorded_vectors_and_edge_cases(report):
    assert report.n_recorded >= 1000
    _, kinds = edge_inputs()
    assert kinds.count(ERROR) >= 8 and kinds.count(COMPARE) >= 15
    assert report.f32.mask.sum() == report.n_recorded + kinds.count(COMPARE)


def test_float32_on_m4f_is_within_the_error_model_of_host_double(report):
    # Tolerance: MARGIN (4) x the first-order effect of rounding every input
    # to float32, u (sum |dy/dx_j| |x_j| + |y|), u = 2^-24, plus the 2 ks dt
    # switching jump where |S| is inside its own float32 band; derivation
    # and measured headroom in validation/target/pil_error.py.
    assert not report.f32.problems("f32 API"), report.f32.problems("f32 API")[:10]
    assert not report.f32_raw.problems("f32 step"), report.f32_raw.problems("f32 step")[:10]


def test_the_float32_error_is_real_and_mostly_input_rounding(report):
    # The comparison sees float32 results (not a double build by mistake):
    # errors reach a sizeable part of the first-order bound, and rounding the
    # inputs alone (host double at float32-rounded inputs) is the larger part
    # (measured: 55-86 % of the largest error per output; asserted >= 40 %).
    rec = slice(0, report.n_recorded)
    off = ~np.column_stack([report.f32.switching[rec], np.zeros((report.n_recorded, 3), bool)])
    worst = np.where(off, report.f32.ratio[rec], 0).max(axis=0)
    worst_in = np.where(off, report.f32_input_only.ratio[rec], 0).max(axis=0)
    assert np.all(worst > 0.2), worst
    assert np.all(worst_in >= 0.4 * worst), (worst_in, worst)


def test_double_on_m4f_matches_host_double(report):
    # Same rule with u = 2^-53: newlib's soft-float sin/cos vs glibc's differ by an ulp at most.
    assert not report.f64.problems("f64 API"), report.f64.problems("f64 API")[:10]


def test_status_bits_agree_with_host_on_every_compared_row(report):
    m = report.f32.mask
    assert np.array_equal(report.f32.status_target[m], report.f32.status_host[m])
    assert np.array_equal(report.f64.status_target[m], report.f64.status_host[m])
    # The edge rows do reach the guards: singular guard, reverse and saturation bits occur.
    bits = int(np.bitwise_or.reduce(report.f32.status_target[m]))
    for name in ("SINGULAR_GUARD", "YAW_GAIN_LOW", "REVERSE", "SATURATED"):
        assert bits & STATUS[name], name


def test_refused_rows_leave_state_untouched_on_m4f(report):
    assert not [p for p in report.problems if "refused rows" in p]
    n = report.n_recorded
    _, kinds = edge_inputs()
    err = np.array([k == ERROR for k in kinds])
    assert np.all(report.harness[FLOAT32].api_status[n:][err] == 1)


def test_measured_stack_within_stated_bound(report):
    for prec in PRECISIONS:
        measured = report.harness[prec].stack["ctl_step"]
        # Floor: ctl_step saves at least d8-d15 and its core registers (about 90 B), so a painting that
        # saw nothing fails. Measured 312 B (float32, fused sin/cos: no libm frame) and 880 B (double);
        # 136 B for float32 once the step is also compiled into the API's file (lever B).
        assert 64 < measured <= report.stack_stated[prec], (prec, measured, report.stack_stated[prec])


def test_systick_counts_instructions_over_40(report):
    # QEMU -icount shift=0: 1 ns per instruction, SysTick at 25 MHz.
    for h in report.harness.values():
        assert h.instructions_per_tick == 40.0


def test_controller_only_image_links_no_double_routine(report):
    assert report.doubles_in_ctl_only == []
    # The same check finds the software double routines in the double harness image.
    assert {"__aeabi_dmul", "__aeabi_dadd", "sin", "cos"} <= set(report.doubles_in_f64_harness)


def test_instruction_counts_are_measured(report):
    # Issue 5's targets (<= 800 instructions, <= 3 KB) are figures of the PIL
    # run (python -m validation.pil prints them against the targets), not
    # test assertions. Checked here: the counting itself is sane, since double
    # on this single-precision FPU is software and must cost > 10x float32.
    inst = report.instructions(FLOAT32)
    assert 0 < inst["step"][0] < inst["ctl_step"][0]
    assert report.instructions(DOUBLE)["step"][0] > 10 * inst["step"][0]


# --- the pieces, without QEMU -----------------------------------------------------------------


def test_missing_toolchain_fails_under_ci_and_skips_elsewhere(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(ToolchainMissing, match=" ".join(APT_PACKAGES)):
        find_toolchain()
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="apt-get install"):
        require_pil_toolchain()
    monkeypatch.setenv("CI", "false")
    with pytest.raises(pytest.skip.Exception, match="apt-get install"):
        require_pil_toolchain()


def test_cli_reports_a_missing_toolchain(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("PATH", "/nonexistent")
    assert pil_main(["--build", str(tmp_path)]) == 2
    assert "apt-get install" in capsys.readouterr().err


def test_target_flags_come_from_the_generated_makefile():
    flags = makefile_flags()
    assert {"-mcpu=cortex-m4", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-O2", "-Werror"} <= set(flags)
    assert not any("$(" in f for f in flags)


def test_input_rows_reach_c_bit_exactly(tmp_path):
    # NaN payloads, -0, denormals and Inf survive the C array unchanged (host gcc reads them back).
    require_tools("gcc")
    rows = np.zeros((2, 18))
    rows[0, :6] = [np.nan, -0.0, 1e-40, np.inf, -np.inf, 0.1]
    rows[1, :3] = [3.4e38, -1.1754943508222875e-38, 1e-45]
    src, _ = write_inputs_c(rows, 2, tmp_path, "float")
    main = tmp_path / "main.c"
    main.write_text(
        '#include <stdio.h>\n#include "pil_inputs.h"\n'
        "int main(void){unsigned i,j;for(i=0;i<PIL_N;i++)for(j=0;j<PIL_WORDS;j++)"
        'printf("%08x\\n",pil_in[i][j]);return 0;}\n'
    )
    exe = tmp_path / "rt"
    subprocess.run(["gcc", "-std=c99", f"-I{tmp_path}", str(main), str(src), "-o", str(exe)], check=True)
    back = np.array(
        [int(v, 16) for v in subprocess.run([str(exe)], capture_output=True, text=True).stdout.split()], dtype=np.uint32
    )
    assert np.array_equal(back, rows.astype(np.float32).view(np.uint32).ravel())


def test_incomplete_harness_output_is_an_error():
    text = "K 100000 5000\nA 0 0 3f800000 00000000 00000000 00000000 00000000 00000000 00000000\n"
    with pytest.raises(M4fError, match="incomplete"):
        parse_output(text, FLOAT32, 1)


def test_error_model_flags_an_error_beyond_the_bound():
    # One row, sensitivities of size 1: the bound is MARGIN u (1 + |y|) per output.
    cfg = Config()
    rows = np.zeros((1, 18))
    rows[0, 17] = 0.01
    y = np.array([[100.0, 10.0, 50.0, 1.0, 5.0]])
    sens = Sensitivity(y, np.ones((1, 5)), np.array([[1.0, 1.0]]), np.ones((1, 2)))
    host = HostRun(np.zeros(1, np.uint32), y[:, :2], y)
    ok = y * (1 + 0.5 * MARGIN * U32)
    assert not compare(ok, np.zeros(1), host, sens, rows, np.array([True]), U32, cfg).problems("t")
    bad = y.copy()
    bad[0, 2] *= 1 + 3 * MARGIN * U32
    probs = compare(bad, np.zeros(1), host, sens, rows, np.array([True]), U32, cfg).problems("t")
    assert len(probs) == 1 and "F1_hat" in probs[0]
    # A status difference is a problem too.
    assert compare(y, np.array([4]), host, sens, rows, np.array([True]), U32, cfg).problems("t")


def test_the_cycle_trace_counts_the_instructions_the_pil_counts(report, tmp_path):
    # Two independent counts of the float32 ctl_step on the same 1,500 recorded rows: SysTick under
    # -icount (the PIL, null call subtracted) and the addresses of QEMU's -singlestep exec log between
    # entry and return (validation.target.trace). The PIL subtracts a null stand-in's call, whose own
    # body (a return value and bx lr, 2 instructions) the trace does not subtract; SysTick totals are
    # whole ticks of 40 instructions over the batch (+-0.03 per call): 3 instructions is the tolerance.
    from validation.target.trace import cycle_report

    cyc = cycle_report(tmp_path)
    assert len(cyc.recorded) == report.n_recorded
    pil_mean, _ = report.instructions(FLOAT32)["ctl_step"]
    assert abs(cyc.instructions_mean - pil_mean) <= 3, (cyc.instructions_mean, pil_mean)
