"""The timing-only diagnostic variants of the guards-off C: each rewrite hits exactly what it names.

They are text rewrites of the emitted C (validation/bench/impls.py); a CasADi
release that emitted the statements in another shape must stop the bench with
the pattern's name, not time a variant that silently kept the original
statement.
"""

from __future__ import annotations

import pytest

from codegen.emit import CodegenOptions, emit_c
from codegen.functions import step_function
from symbolic.config import Config
from validation.bench.impls import _tau_from_dt, _trig_as_products
from validation.host.build import BuildError


@pytest.fixture(scope="module")
def ng_text() -> str:
    cfg = Config().with_options(guards=False)
    return emit_c([step_function(cfg, "bench_ng_step")], cfg, CodegenOptions(name="bench_ng"), "test")["bench_ng.c"]


def test_tau_from_dt_rewrites_both_tau_writes_only(ng_text):
    cut = _tau_from_dt(ng_text)
    assert cut.count("res[1][0]=arg[4][0];") == 1 and cut.count("res[1][1]=arg[4][0];") == 1
    # ctrl_next is still written from the law's arithmetic: only the fed-back output changes.
    assert [ln for ln in cut.splitlines() if "res[0][" in ln] == [ln for ln in ng_text.splitlines() if "res[0][" in ln]


def test_trig_as_products_leaves_no_libm_trig(ng_text):
    assert "cos(" in ng_text and "sin(" in ng_text
    notrig = _trig_as_products(ng_text)
    assert "cos(" not in notrig and "sin(" not in notrig
    assert len(notrig.splitlines()) == len(ng_text.splitlines())


@pytest.mark.parametrize("rewrite, what", [(_tau_from_dt, "writes of tau"), (_trig_as_products, "cos calls")])
def test_rewrite_of_unexpected_shape_names_the_pattern(rewrite, what):
    with pytest.raises(BuildError, match=what):
        rewrite("static int casadi_f0(void) { return 0; }\n")
