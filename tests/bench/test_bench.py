"""The benchmark runs and its table has every row: `python -m validation.bench --quick`.

Benchmarks are not tests: nothing here asserts a time or a ratio target; only
that every row is there, in the Markdown and the JSON, with a positive finite
value (or an explicit n/a where a tool or module is absent, or a row is
skipped in --quick).
"""

from __future__ import annotations

import json
import math
import os

import pytest

from validation.bench import ROW_KEYS, main

pytestmark = pytest.mark.bench

# Rows that are n/a only when a tool or another engineer's module is absent, or skipped in --quick.
MAY_BE_NA = {"ir_c_double", "ir_c_float32", "ir_c_double_noguards", "ir_sympy_peer", "ir_m4f", "ir_m4f_double",
             "size_m4f_float32", "time_prove"}  # fmt: skip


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
            assert key in MAY_BE_NA and (r["note"].startswith("n/a") or r["note"].startswith("skipped")), r
            continue
        assert math.isfinite(r["value"]) and r["value"] > 0, r
        if r["ratio"] is not None:
            assert math.isfinite(r["ratio"]) and r["ratio"] > 0, r
        for bound in ("lo", "hi"):
            if r[bound] is not None:
                assert math.isfinite(r[bound]) and r[bound] > 0, r
    assert rows["c_double"]["ratio"] == 1.0
    # The peer was checked to compute our numbers before it was timed.
    assert data["details"]["agreement_max_rel_diff"]["sympy_peer"] <= 1e-9
    assert {t["target"] for t in data["targets"]} and "| target | value | goal | met |" in md
    assert data["machine"]["cpu"] and data["command"].startswith("python -m validation.bench")
