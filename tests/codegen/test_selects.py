"""codegen.rewrite.selects: CasADi's if_else as one select and its conditions as int, bit for bit CasADi's values.

Two kinds of check. On CasADi-shaped text: what is folded, and what must not be
(an operand overwritten before the addition, a half read elsewhere). On
compiled C: Functions built from if_else (a floor, a clamp, a sign-like choice
of two constants, conditions combined with && and ||), emitted through
codegen.emit.emit_c (the pass included), are compared bit for bit with
CasADi's own evaluation on every pair of special values (zeros of both signs,
NaN, infinities, ties), so a dropped +0 (a -0 that CasADi maps to +0) or a
changed comparison shows.
"""

from __future__ import annotations

import ctypes
import itertools
import math

import casadi as ca
import numpy as np
import pytest

from codegen.emit import CodegenOptions, emit_c
from codegen.rewrite import RewriteError
from codegen.rewrite.selects import typed_selects
from symbolic.config import Config
from validation.host.build import build_shared
from validation.host.sil import CompiledFunction
from tests.toolchains import require_tools

pytestmark = pytest.mark.codegen

_HEAD = "static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {\n"
_TAIL = "\n  return 0;\n}\n"


def _body(*lines: str) -> str:
    return _HEAD + "\n".join(["  (void)iw; (void)w; (void)mem;", "  casadi_real a0, a1, a2, a3, a4;", *lines]) + _TAIL


def test_if_else_becomes_one_select_with_its_condition_written_in():
    text, st = typed_selects(
        _body(
            "  a0=arg[0][0];",
            "  a1=arg[0][1];",
            "  a2=(a0<=a1);",
            "  a3=(a2?a1:0);",
            "  a2=(!a2);",
            "  a2=(a2?a0:0);",
            "  a3=(a3+a2);",
            "  if (res[0]!=0) res[0][0]=a3;",
        )
    )
    assert "  a1=arg[0][1];\n  a3=((a0<=a1)?a1:a0)+0;\n" in text, text
    assert "(!" not in text and "a2" not in text and "const int" not in text  # negation and condition slot gone
    assert (st.conditions, st.inlined, st.folded, st.removed) == (0, 1, 1, 1)


def test_no_fold_when_an_operand_is_overwritten_before_the_addition():
    # a0 is reassigned between if_else_zero(c, a0) and the addition: the select would read the new a0.
    # The condition reads a0 too, so where it is used after the reassignment it is kept as a named int.
    text, st = typed_selects(
        _body(
            "  a0=arg[0][0];",
            "  a1=arg[0][1];",
            "  a2=(a0<=a1);",
            "  a3=(a2?a0:0);",
            "  a2=(!a2);",
            "  a0=(a1*a1);",
            "  a2=(a2?a1:0);",
            "  a3=(a3+a2);",
            "  if (res[0]!=0) res[0][0]=a3;",
            "  if (res[0]!=0) res[0][1]=a0;",
        )
    )
    assert st.folded == 0
    assert (
        "  a3=((a0<=a1)?a0:0);\n  const int b0=(!(a0<=a1));\n  a0=(a1*a1);\n  a2=(b0?a1:0);\n  a3=(a3+a2);\n" in text
    ), text


def test_no_fold_when_a_half_is_read_elsewhere():
    text, st = typed_selects(
        _body(
            "  a0=arg[0][0];",
            "  a1=arg[0][1];",
            "  a2=(a0<a1);",
            "  a3=(a2?a1:0);",
            "  a2=(!a2);",
            "  a2=(a2?a0:0);",
            "  a4=(a3+a2);",
            "  if (res[0]!=0) res[0][0]=a4;",
            "  if (res[0]!=0) res[0][1]=a3;",
        )
    )
    assert st.folded == 0 and "a4=(a3+a2);" in text


def test_conditions_combine_in_one_expression_and_are_cast_where_read_as_numbers():
    text, _ = typed_selects(
        _body(
            "  a0=arg[0][0];",
            "  a1=arg[0][1];",
            "  a2=(a0<a1);",
            "  a3=(a1<=a0);",
            "  a2=(a2&&a3);",
            "  a3=(a0==a1);",
            "  a2=(a2||a3);",
            "  if (res[0]!=0) res[0][0]=a2;",
        )
    )
    assert "res[0][0]=((casadi_real)(((a0<a1)&&(a1<=a0))||(a0==a1)));" in text, text


def test_a_select_on_and_or_not_becomes_nested_selects():
    text, _ = typed_selects(
        _body(
            "  a0=arg[0][0];",
            "  a1=arg[0][1];",
            "  a2=(a0<a1);",
            "  a3=(a1<=a0);",
            "  a2=(a2&&a3);",
            "  a3=(a0==a1);",
            "  a3=(!a3);",
            "  a2=(a2||a3);",
            "  a4=(a2?a0:0);",
            "  if (res[0]!=0) res[0][0]=a4;",
        )
    )
    # (p && q) || !r ? x : 0  ==  p ? (q ? x : (r ? 0 : x)) : (r ? 0 : x)
    assert "a4=((a0<a1)?((a1<=a0)?a0:((a0==a1)?0:a0)):((a0==a1)?0:a0));" in text, text


def test_an_unknown_line_is_refused():
    with pytest.raises(RewriteError, match="typed_selects: unexpected line"):
        typed_selects(_body("  a0=arg[0][0];", "  for (;;) {}"))


# Built from if_else as guards.py builds its floors and clamps; each output exercises one shape.
def _select_function() -> ca.Function:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    lo, hi = -2.0, 3.0
    outs = [
        ca.if_else(x <= y, y, x),  # a floor: one fold, both operands variables
        ca.if_else(x > hi, hi, ca.if_else(x < lo, lo, x)),  # a clamp: nested folds, the inner without +0
        ca.if_else(ca.logic_and(x >= 0, y < 0), 0.5, -0.5),  # two nonzero constants: no +0
        ca.if_else(ca.logic_or(x < y, x == 0), x * y, x - y),  # && / || as & / |
        x - ca.if_else(ca.logic_and(x > 1, y > 0), x, 0),  # if_else_zero alone (anti-windup)
        ca.sqrt(ca.if_else(x * x <= y, y, x * x)),  # a select feeding sqrt: sqrt(-0) is -0, so the +0 matters
    ]
    return ca.Function("sel", [x, y], [ca.cse(ca.vertcat(*outs))], ["x", "y"], ["out"])


_SPECIAL = (0.0, -0.0, 1.0, -1.0, 3.0, -2.0, 0.5, 2.5, math.inf, -math.inf, math.nan, 5e-324)


def test_compiled_selects_match_casadi_bit_for_bit(tmp_path):
    require_tools("gcc")
    f = _select_function()
    files = emit_c([f], Config(), CodegenOptions(name="sel"), "test of codegen.selects")
    text = files["sel.c"]
    body = text.split("static int casadi_f0(", 1)[1].split("return 0;", 1)[0]
    assert "+0;" in body and "?" in body and "&&" not in body and "||" not in body, body
    for name, body in files.items():
        (tmp_path / name).write_text(body)
    lib = build_shared([tmp_path / "sel.c"], tmp_path / "libsel.so")
    c = CompiledFunction(ctypes.CDLL(str(lib)), "sel", (1, 1), (6,))
    bad = []
    for xv, yv in itertools.product(_SPECIAL, repeat=2):
        got = c(np.array([xv]), np.array([yv]))[0]
        want = np.array(f(xv, yv)).ravel()
        # Bits equal, -0 and +0 told apart; NaN where CasADi has NaN (payloads aside: no tolerance otherwise).
        mism = ~((got.view(np.uint64) == want.view(np.uint64)) | (np.isnan(got) & np.isnan(want)))
        if mism.any():
            bad.append((xv, yv, got[mism].tolist(), want[mism].tolist()))
    assert not bad, bad[:10]
