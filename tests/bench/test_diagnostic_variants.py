"""The timing-only diagnostic variants of the guards-off C: each rewrite hits exactly what it names.

They are text rewrites of the emitted C (codegen/rewrite/diagnostic.py); a CasADi
release that emitted the statements in another shape must stop the bench with
the pattern's name, not time a variant that silently kept the original
statement.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from codegen.emit import CodegenOptions, emit_c
from codegen.functions import step_function
from symbolic.config import Config
from validation.bench.c_timing import diagnostic_rows
from codegen.rewrite import RewriteError
from codegen.rewrite.diagnostic import tau_from_dt, trig_as_products
from validation.bench.impls import AGREEMENT_LIMITS, Impl, _impl_list


@pytest.fixture(scope="module")
def ng_text() -> str:
    cfg = Config().with_options(guards=False)
    return emit_c([step_function(cfg, "bench_ng_step")], cfg, CodegenOptions(name="bench_ng"), "test")["bench_ng.c"]


def test_tau_from_dt_rewrites_both_tau_writes_only(ng_text):
    cut = tau_from_dt(ng_text)
    assert cut.count("res[1][0]=arg[4][0];") == 1 and cut.count("res[1][1]=arg[4][0];") == 1
    # ctrl_next is still written from the law's arithmetic: only the fed-back output changes.
    assert [ln for ln in cut.splitlines() if "res[0][" in ln] == [ln for ln in ng_text.splitlines() if "res[0][" in ln]


def test_trig_as_products_leaves_no_libm_trig(ng_text):
    assert "cos(" in ng_text and "sin(" in ng_text
    notrig = trig_as_products(ng_text)
    assert "cos(" not in notrig and "sin(" not in notrig
    assert len(notrig.splitlines()) == len(ng_text.splitlines())


@pytest.mark.parametrize(
    "rewrite, what",
    [
        (tau_from_dt, "tau_from_dt: expected 2 writes of tau"),
        (trig_as_products, "trig_as_products: expected 1 cos call"),
    ],
)
def test_rewrite_of_unexpected_shape_names_the_pattern(rewrite, what):
    with pytest.raises(RewriteError, match=what):
        rewrite("static int casadi_f0(void) { return 0; }\n")


def test_diagnostic_rows_compare_each_variant_with_the_chained_row_it_varies():
    """diag_ng_* against the chained guards-off C (the SymForce row's reference), the others against the default C."""
    impls = [
        Impl("diag_nonull", "x", Path("x.c"), "s", ""),
        Impl("diag_ng_cut", "y", Path("y.c"), "s", "", timing_only="tau = dt"),
    ]
    c_ns = {"diag_nonull": [50.0], "diag_ng_cut": [40.0]}
    # Chained times chosen so that each ratio (to 60 ns guards on, 40 ns guards off) is distinct: 0.50 and 1.00.
    c_chain = {"c_double": [60.0], "c_double_noguards": [40.0], "diag_nonull": [30.0], "diag_ng_cut": [40.0]}
    nonull, cut = diagnostic_rows(impls, c_ns, c_chain, ref_ns=50.0)
    assert nonull.note == "chained 30.0 ns (0.50x our chained C double)"
    assert cut.note.startswith("chained 40.0 ns (1.00x our chained C double, guards off); timing only")
    assert "(tau = dt)" in cut.note and nonull.ratio == 1.0 and cut.ratio == 0.8


def test_every_variant_that_must_agree_has_an_agreement_limit(tmp_path):
    """check_agreement refuses one without a limit; the timing-only ones are the only variants left out."""
    symforce = Impl("symforce_peer", "SymForce", tmp_path / "w.cpp", "s", "s", cxx=True)
    impls = _impl_list(tmp_path, tmp_path / "noguards", "sympy_step", symforce)
    checked = {im.key for im in impls if not im.timing_only}
    assert checked - {"c_double"} <= AGREEMENT_LIMITS.keys()
    assert {im.key for im in impls if im.timing_only} == {"diag_ng_cut", "diag_ng_notrig"}
