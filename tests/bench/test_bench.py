"""The benchmark runs and its table has every row: `python -m validation.bench --quick`.

Benchmarks are not tests: nothing here asserts a time or a ratio target; only
that every row is there, in the Markdown and the JSON, with a positive finite
value (or an explicit n/a where a tool or module is absent, or a row is
skipped in --quick).
"""

from __future__ import annotations

import importlib.util
import json
import math
import os

import pytest

from validation.bench import ROW_KEYS, main

pytestmark = pytest.mark.bench

# Rows that are n/a only when a tool or another engineer's module is absent, or skipped in --quick.
MAY_BE_NA = {
    "ir_c_double",
    "ir_c_float32",
    "ir_c_double_noguards",
    "ir_sympy_peer",
    "ir_m4f",
    "ir_m4f_double",
    "size_m4f_float32",
    "time_prove",
    "cycles_m4f_ctl_step",
    "cycles_m4f_ctl_step_longest",
    "campaign_loop_only",
    "campaign_inprocess",
    "campaign_dask_1",
    "campaign_dask_2",
}
# The SymForce peer's rows: n/a with the reason where SymForce (an optional extra, in `test`) is absent.
SYMFORCE_KEYS = {
    "symforce_peer",
    "chain_symforce_peer",
    "rec_symforce_peer",
    "ops_symforce_peer",
    "ir_symforce_peer",
    "size_symforce_peer",
    "pow_symforce_peer",
}
# A count that may legitimately be 0 (a SymForce release that prints x^(-1/2) as 1/sqrt(x)).
MAY_BE_ZERO = {"pow_symforce_peer"}


def test_bench_quick_has_every_row(tmp_path):
    out = tmp_path / "bench"
    assert main(["--quick", "--out", str(out)]) == 0
    data = json.loads((out / "bench.json").read_text())
    md = (out / "bench.md").read_text()
    rows = {r["key"]: r for r in data["rows"]}
    assert tuple(r["key"] for r in data["rows"]) == ROW_KEYS
    for key in ROW_KEYS:
        r = rows[key]
        assert f"| {r['group']} | {r['what']} |" in md, key
        if r["value"] is None:
            # CI installs valgrind and the M4F toolchain: there only --quick's skips may be missing.
            assert os.environ.get("CI") != "true" or r["note"].startswith("skipped"), r
            if key in SYMFORCE_KEYS:
                assert importlib.util.find_spec("symforce") is None or "C++" in r["note"] or "Eigen" in r["note"], r
                assert r["note"].startswith("n/a (") and r["note"] != "n/a ()", r
                continue
            assert key in MAY_BE_NA and (r["note"].startswith("n/a") or r["note"].startswith("skipped")), r
            continue
        assert math.isfinite(r["value"]) and (r["value"] > 0 or (key in MAY_BE_ZERO and r["value"] == 0)), r
        if r["ratio"] is not None:
            assert math.isfinite(r["ratio"]) and r["ratio"] > 0, r
        for bound in ("lo", "hi"):
            if r[bound] is not None:
                assert math.isfinite(r[bound]) and r[bound] > 0, r
    assert rows["c_double"]["ratio"] == 1.0
    # The peers were checked to compute our numbers before they were timed (limit: impls.AGREEMENT_LIMITS).
    agreement = data["details"]["agreement_max_rel_diff"]
    assert agreement["sympy_peer"] <= 1e-9
    assert (rows["symforce_peer"]["value"] is None) == ("symforce_peer" not in agreement)
    if rows["symforce_peer"]["value"] is not None:
        assert agreement["symforce_peer"] <= 1e-9
        assert "agrees to" in rows["symforce_peer"]["note"] and "this peer =" in rows["chain_symforce_peer"]["note"]
    targets = {
        t["target"].split(" (")[0] + (" chained" if "chained" in t["target"] else ""): t for t in data["targets"]
    }
    assert "C double step <= 0.6x SymForce chained" in targets and "C double step <= 0.6x SymForce" in targets
    # The M4F cycle rows state their time at 168 MHz, and the target states the worst case.
    if rows["cycles_m4f_ctl_step"]["value"] is not None:
        assert "us at 168 MHz" in rows["cycles_m4f_ctl_step"]["note"]
        assert rows["cycles_m4f_ctl_step"]["value"] <= rows["cycles_m4f_ctl_step_longest"]["value"]
        assert any("stated worst case: longest call" in t["target"] for t in data["targets"])
        assert (out / "m4f_cycles.png").stat().st_size > 10_000 and "(m4f_cycles.png)" in md
    assert {t["target"] for t in data["targets"]} and "| target | value | goal | met |" in md
    assert data["machine"]["cpu"] and data["command"].startswith("python -m validation.bench")
