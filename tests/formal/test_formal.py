"""validation.formal: Frama-C/Eva proves the C API's promises with no alarm, can fail, and libFuzzer finds nothing.

The Eva analyses are the real ones of ``python -m validation.formal`` (both
precisions, every input bit pattern / the stated domain, the state box), one
module-scoped run each. The test that the analysis can fail plants an integer
division by a possibly-zero value in a copy of the driver. libFuzzer runs the
fixed 10^6 executions per precision CI asks for.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from codegen.paths import DEFAULT_OUT as GENERATED
from codegen.precision import FLOAT32, PRECISIONS
from tests.cli import forbid, refused
from tests.toolchains import require_tools
from validation.formal import __main__ as cli
from validation.formal.eva import ANALYSES, run_eva
from validation.formal.libfuzzer import branch_coverage, build_target, run_target

pytestmark = pytest.mark.formal

PREFIXES = tuple(p.prefix for p in PRECISIONS)
RUNS = 1_000_000  # the CI minimum per precision
SEED = 20150622


@pytest.mark.parametrize("prefix", PREFIXES)
@pytest.mark.parametrize("analysis", sorted(ANALYSES))
def test_eva_proves_the_api(prefix, analysis):
    require_tools("frama-c")
    r = run_eva(prefix, analysis, GENERATED)
    assert r.alarms == 0, "\n".join(r.alarm_lines())
    valid, unknown, invalid = r.assertions
    # Measured: 'any' reaches 8 assertions, 'domain' 9 (err_numeric_unreachable added): all must be proven.
    assert unknown == 0 and invalid == 0 and valid >= (9 if analysis == "domain" else 8), r.assertions
    assert r.proven


def test_eva_reports_a_planted_division_by_zero(tmp_path):
    # Not vacuous: a copy of the driver that divides by the low status bits
    # (0 for every accepted step) must give an alarm at that line.
    require_tools("frama-c")
    text = (GENERATED / FLOAT32.eva_driver).read_text()
    anchor = "    ret = uuv_dsmc_f32_ctl_step(pst, pm, pr, dt, po);\n"
    assert text.count(anchor) == 1
    planted = tmp_path / "planted_eva.c"
    planted.write_text(text.replace(anchor, anchor + "    ret = 100u / (ret & 3u); /* planted */\n"))
    # Precision 0: the planted alarm does not need the partitioning, and the run is short.
    r = run_eva(FLOAT32.prefix, "any", GENERATED, driver=planted, extra=("-eva-precision", "0"))
    assert r.alarms >= 1
    assert any("planted_eva.c" in a and "division by zero" in a for a in r.alarm_lines()), r.alarm_lines()


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory):
    require_tools("clang", "gcc", "gcov")
    return tmp_path_factory.mktemp("libfuzzer")


@pytest.mark.parametrize("prefix", PREFIXES)
def test_libfuzzer_finds_no_broken_promise(fuzz_dir, prefix):
    exe = build_target(prefix, GENERATED, fuzz_dir / "build")
    res = run_target(exe, prefix, RUNS, SEED, fuzz_dir / f"corpus_{prefix}")
    assert res.clean, res.problem()
    assert res.runs >= RUNS
    api, step = branch_coverage(prefix, GENERATED, res.corpus, fuzz_dir / "build")
    # Measured 88.5 % (API) and 90-92 % (step) at this seed; the untaken ones are
    # unreachable from these inputs (docs/formal.md lists them: ctl_init(NULL),
    # a NaN position error, CasADi's null-output tests, ERR_NUMERIC, which needs
    # a state outside the box). 85 % leaves room for libFuzzer's corpus choice
    # while a target that stopped reaching the step (about 30 %) fails.
    assert api.percent >= 85.0 and step.percent >= 85.0, (api, step)


@pytest.mark.parametrize("argv, flag", [
    (["--libfuzzer-runs", "-1"], "--libfuzzer-runs"),
    (["--libfuzzer-runs", "x"], "--libfuzzer-runs"),
    (["--jobs", "0"], "--jobs"),
    (["--seed", "0"], "--seed"),
    (["--precision", "half"], "--precision"),
    (["--analysis", "all"], "--analysis"),
    (["--generated", "/nonexistent"], "--generated"),
])  # fmt: skip
def test_bad_arguments_are_refused_before_any_work(monkeypatch, capsys, argv, flag):
    forbid(monkeypatch, cli, "run_eva", "build_target", "run_target")
    err = refused(cli.main, argv, capsys)
    assert flag in err and "Traceback" not in err
