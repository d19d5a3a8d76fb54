"""validation.formal: Frama-C/Eva proves the C API's promises with no alarm, can fail, and libFuzzer finds nothing.

The Eva analyses are the real ones of ``python -m validation.formal`` (both
precisions, every input bit pattern / the stated domain, the state box), one
module-scoped run each. The test that the analysis can fail plants an integer
division by a possibly-zero value in a copy of the driver. libFuzzer runs the
fixed 10^6 executions per precision CI asks for.
"""

from __future__ import annotations

import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from codegen.export import export
from codegen.paths import DEFAULT_OUT as GENERATED
from codegen.precision import FLOAT32, PRECISIONS
from symbolic.config import Config, Options
from tests.cli import forbid, refused
from tests.toolchains import require_tools
from validation.formal import __main__ as cli
from validation.formal.eva import ANALYSES, DEFAULT_SHAPE, EXPECTED, EXPECTED_BY_SHAPE, EvaResult, code_shape, run_eva
from validation.formal.libfuzzer import branch_coverage, build_target, run_target

pytestmark = pytest.mark.formal

PREFIXES = tuple(p.prefix for p in PRECISIONS)
RUNS = 1_000_000  # the CI minimum per precision
SEED = 20150622


def test_dead_code_in_the_accepted_branch_is_not_proven(tmp_path, capsys, eva_runs):
    # (Placed first and asking for eva_runs: the four real analyses start in the background while this runs.)
    # The hole: Eva neither proves nor counts what it finds unreachable, so a step whose
    # accepted branch holds dead code had no alarm, nothing unknown, and was PROVEN. A copy of the
    # float32 API with one planted statement that no accepted step reaches (dt > 0 there) must now
    # be exit 1, named by ctl_step's coverage alone (its properties are all still proven).
    require_tools("frama-c")
    src = tmp_path / "generated"
    shutil.copytree(GENERATED, src)
    api = src / "uuv_dsmc_f32_api.c"
    anchor = "    for (i = 0; i < 5; ++i) st->ctrl[i] = ctrl_next[i];\n"
    text = api.read_text()
    assert text.count(anchor) == 1
    api.write_text(text.replace(anchor, "    if (dt < 0.0f) st->steps = 0u; /* planted: dead */\n" + anchor))
    argv = [
        "--precision",
        "float32",
        "--analysis",
        "any",
        "--libfuzzer-runs",
        "0",
        "--generated",
        str(src),
        "--out",
        str(tmp_path / "out"),
    ]
    assert cli.main(argv) == 1
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "uuv_dsmc_f32" in ln and " any " in ln)
    verdict = line.split("NOT PROVEN: ", 1)[1]
    assert verdict.startswith("uuv_dsmc_f32_ctl_step: ") and "floor 91.7 %" in verdict and ";" not in verdict, line


@pytest.fixture(scope="module")
def eva_runs():
    """The four real analyses (both precisions x any/domain), two at a time from the first test that asks: each is
    one single-threaded Frama-C process of one to two minutes and CI has two cores, so the module takes about half
    the wall time it would in sequence (the planted-dead-code analysis runs beside them)."""
    require_tools("frama-c")
    with ThreadPoolExecutor(2) as pool:
        runs = {
            (prefix, analysis): pool.submit(run_eva, prefix, analysis, GENERATED)
            for analysis in sorted(ANALYSES)
            for prefix in PREFIXES
        }
        yield runs
        for run in runs.values():  # a run no selected test asked for (pytest -k) is not waited for
            run.cancel()


@pytest.mark.parametrize("prefix", PREFIXES)
@pytest.mark.parametrize("analysis", sorted(ANALYSES))
def test_eva_proves_the_api(prefix, analysis, eva_runs):
    r = eva_runs[(prefix, analysis)].result()
    assert r.alarms == 0, "\n".join(r.alarm_lines())
    # The verdict's own table (validation.formal.eva.EXPECTED): every property valid and as many as
    # measured ('any' 8 assertions, 'domain' 9 with err_numeric_unreachable), ctl_step's and the law's
    # statement coverage at their floors.
    assert r.proven, r.shortfalls()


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
    calls, inside, accepted = res.counts
    print(
        f"{prefix}: {res.runs:,} inputs, {calls:,} calls of ctl_step, {inside:,} inside the domain, "
        f"{accepted:,} accepted"
    )
    # Each input makes an in-domain call from a state in the box (which the API must accept) and a
    # free one: at least half inside, and all of those accepted.
    assert calls > RUNS // 2 and inside >= calls / 2 and accepted >= calls / 2, res.counts
    covered = [c for c in branch_coverage(prefix, GENERATED, res.corpus, fuzz_dir / "build") if c.branches]
    # The API file holds the step's body (codegen/one_unit.py), so it is the one with branches
    # (the generated step file's own functions are not called). Measured 85.6-85.7 % at this seed; the
    # untaken ones are unreachable from these inputs (docs/formal.md lists them: ctl_init(NULL),
    # a NaN position error, CasADi's null-output tests, ERR_NUMERIC, which needs a state outside
    # the box). 85 % leaves room for libFuzzer's corpus choice while a target that stopped
    # reaching the step (about 30 %) fails.
    assert [c.file for c in covered] == [f"{prefix}_api.c"], covered
    assert covered[0].percent >= 85.0, covered


def test_libfuzzer_target_holds_asymmetric_surge_limits(fuzz_dir):
    # The export of +239 N ahead, -133 N astern (issue 25), float32 (the precision whose constants round):
    # no promise broken with the target's limits read from the configuration (fuzz_state.h's FUZZ_TAU_U_LO).
    # 10^5 executions, a tenth of the default configuration's run: the target's code is the same, only the
    # limits' bounds differ, and every execution makes an in-domain call from a state in the box.
    twin = Config(options=Options(tau_u_max=239.0, tau_u_min=-133.0))
    export(twin, fuzz_dir / "twin")
    prefix = FLOAT32.prefix
    exe = build_target(prefix, fuzz_dir / "twin", fuzz_dir / "build_twin", twin)
    res = run_target(exe, prefix, RUNS // 10, SEED, fuzz_dir / "corpus_twin", cfg=twin)
    assert res.clean, res.problem()
    calls, _, accepted = res.counts
    assert accepted >= calls / 2, res.counts


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--libfuzzer-runs", "-1"], "--libfuzzer-runs"),
        (["--libfuzzer-runs", "x"], "--libfuzzer-runs"),
        (["--jobs", "0"], "--jobs"),
        (["--seed", "0"], "--seed"),
        (["--precision", "half"], "--precision"),
        (["--analysis", "all"], "--analysis"),
        (["--generated", "/nonexistent"], "--generated"),
    ],
)
def test_bad_arguments_are_refused_before_any_work(monkeypatch, capsys, argv, flag):
    forbid(monkeypatch, cli, "run_eva", "build_target", "run_target")
    err = refused(cli.main, argv, capsys)
    assert flag in err and "Traceback" not in err


def _result(prefix="uuv_dsmc_f32", analysis="any", alarms=0, props=None, cover=None, shape=DEFAULT_SHAPE):
    exp = EXPECTED_BY_SHAPE[shape][(prefix, analysis)] if shape in EXPECTED_BY_SHAPE else EXPECTED[(prefix, analysis)]
    props = {c: (n, 0, 0) for c, n in exp.valid} if props is None else props
    if cover is None:
        cover = {fn: (int(floor * 10), 1000) for fn, floor in exp.coverage}  # exactly at the floors
    return EvaResult(prefix, analysis, alarms, props.get("Assertions", (0, 0, 0)), 1.0, [], "", props, cover, shape)


def test_the_verdict_holds_at_the_expectations_and_names_every_shortfall():
    # The verdict's table logic on results built by hand (no Frama-C): at the expectations it is
    # PROVEN; each way of falling short is named, the first (a dead accepted branch: the
    # state assertions vanish from the count, the law is never analysed) included.
    assert _result().proven and _result().shortfalls() == []
    exp = EXPECTED[("uuv_dsmc_f32", "any")]
    ctl, law = (fn for fn, _ in exp.coverage)
    want = dict(exp.valid)
    dead = _result(
        props={**{c: (n, 0, 0) for c, n in want.items()}, "Assertions": (want["Assertions"] - 3, 0, 0)},
        cover={ctl: (120, 182)},
    )
    why = dead.shortfalls()
    assert not dead.proven
    assert f"assertions: {want['Assertions'] - 3} valid, expected {want['Assertions']}" in why, why
    assert any(w.startswith(f"{ctl}: 120 of 182 statements reached") for w in why), why
    assert any(w.startswith(f"{law}: 0 of 0 statements reached (0.0 %)") for w in why), why
    unknown = _result(props={**{c: (n, 0, 0) for c, n in want.items()}, "Preconditions": (3, 2, 0)})
    assert "preconditions: 2 unknown, 0 invalid" in unknown.shortfalls()
    assert _result(alarms=4).shortfalls() == ["4 alarm(s)"]
    more = _result(props={**{c: (n, 0, 0) for c, n in want.items()}, "Assertions": (want["Assertions"] + 1, 0, 0)})
    assert f"assertions: {want['Assertions'] + 1} valid, expected {want['Assertions']}" in more.shortfalls()


def test_the_verdict_reads_the_expectations_of_the_configurations_code_shape():
    # The export of another structure (forward: more statements, more properties) has its own line;
    # the default's line would call its run short, and a shape never measured is never PROVEN.
    fwd = _result(shape="forward")
    assert fwd.proven, fwd.shortfalls()
    as_default = EvaResult(fwd.prefix, fwd.analysis, 0, fwd.assertions, 1.0, [], "", fwd.properties, fwd.coverage)
    assert not as_default.proven and any("expected" in w for w in as_default.shortfalls())
    unmeasured = EvaResult(
        fwd.prefix, fwd.analysis, 0, fwd.assertions, 1.0, [], "", fwd.properties, fwd.coverage, "switching=tanh"
    )
    assert not unmeasured.proven and "shaped 'switching=tanh'" in unmeasured.shortfalls()[-1]
    assert code_shape(Config()) == DEFAULT_SHAPE
    assert code_shape(Config().with_options(forward=True, delay_steps=2)) == "forward, delay_steps=2"
    stiff = Config.from_mapping({"gains": {"k1": 4.0}, "options": {"tau_u_max": 500.0}})
    assert code_shape(stiff) == DEFAULT_SHAPE  # numbers only: the same statements


def test_the_shapes_table_of_docs_formal_md_is_the_expectations():
    # docs/formal.md's "Other configurations" rows hold the counts EXPECTED_BY_SHAPE expects of each shape.
    text = (Path(__file__).resolve().parents[2] / "docs" / "formal.md").read_text()
    table = text.split("<!-- shapes table:", 1)[1].split("\n\n", 1)[0]
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in table.splitlines() if ln.startswith("| `")]
    assert len(rows) == sum(len(v) for k, v in EXPECTED_BY_SHAPE.items() if k != DEFAULT_SHAPE)
    for cells in rows:
        shape = cells[0].rsplit("(`", 1)[1].rstrip("`)")
        prefix = {"double": "uuv_dsmc", "float32": "uuv_dsmc_f32"}[cells[1]]
        valid = dict(EXPECTED_BY_SHAPE[shape][(prefix, cells[2])].valid)
        assert cells[3] == "0" and (int(cells[4]), int(cells[5])) == (valid["Assertions"], valid["Preconditions"]), (
            cells
        )


def test_every_analysis_has_expectations_with_a_floor_for_the_step_and_the_law():
    for prefix in PREFIXES:
        for analysis in ANALYSES:
            exp = EXPECTED[(prefix, analysis)]
            assert [fn for fn, _ in exp.coverage] == [f"{prefix}_ctl_step", "step_status_body"]
            assert all(floor > 50.0 for _, floor in exp.coverage) and dict(exp.valid)["Assertions"] > 0


def test_the_verdict_table_of_docs_formal_md_is_the_expectations():
    # docs/formal.md shows the measured run next to EXPECTED: its expected columns cannot drift from the code.
    text = (Path(__file__).resolve().parents[2] / "docs" / "formal.md").read_text()
    table = text.split("<!-- verdict table:", 1)[1].split("\n\n", 1)[0]
    rows = [ln for ln in table.splitlines() if ln.startswith(("| double", "| float32"))]
    assert len(rows) == len(EXPECTED)
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        prefix = {"double": "uuv_dsmc", "float32": "uuv_dsmc_f32"}[cells[0]]
        exp = EXPECTED[(prefix, cells[1])]
        valid = dict(exp.valid)
        assert cells[3].endswith(f"({valid['Assertions']})") and cells[4].endswith(f"({valid['Preconditions']})"), row
        assert [c.rsplit("(", 1)[1] for c in cells[5:7]] == [f"{floor:.1f} %)" for _, floor in exp.coverage], row
