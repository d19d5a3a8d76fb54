"""The float32 sinf/cosf pair rewrite of the emitted text (codegen.rewrite.float32), and codegen.sincos's exact fmaf."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.rewrite.float32 import fuse_sincos
from codegen.sincos import fmaf

pytestmark = pytest.mark.codegen

_BODY = """static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  casadi_real a00, a01, a02;
  casadi_real a03;
  a00=arg[0][2];
  a01=cosf(a00);
%(between)s  a00=sinf(a00);
  res[0][0]=a01+a00;
  return 0;
}
"""


def test_a_pair_of_one_argument_becomes_one_call():
    text, n = fuse_sincos(_BODY % {"between": "  a02=(a01*a01);\n"}, "f_sincos")
    assert n == 1
    assert "cosf(" not in text and "sinf(" not in text
    assert "  f_sincos(a00, &sc_s, &sc_c);\n  a01=sc_c;\n  a02=(a01*a01);\n  a00=sc_s;\n" in text
    assert "  casadi_real a03;\n  casadi_real sc_s, sc_c;" in text  # declared after CasADi's declarations


def test_an_argument_changed_between_the_calls_is_left_to_libm():
    body = _BODY % {"between": "  a00=(a00+a01);\n"}
    text, n = fuse_sincos(body, "f_sincos")
    assert n == 0 and text == body


def test_fmaf_rounds_once():
    # (1 + 2^-12)^2 = 1 + 2^-11 + 2^-24 is a float32 tie; + 2^-60 puts the exact sum above it, so fmaf
    # rounds up. Through double the 2^-60 is lost first and the tie goes to even (1 + 2^-11): wrong.
    a = np.float32(1 + 2**-12)
    got = fmaf(a, a, np.float32(2**-60))
    assert got == np.float32(1 + 2**-11 + 2**-23)
    assert np.float32(float(a) * float(a) + 2**-60) == np.float32(1 + 2**-11)  # the double-rounded value
    # Signed zeros as IEEE 754 gives them in round to nearest.
    z, nz, one = np.float32(0.0), np.float32(-0.0), np.float32(1.0)
    assert np.signbit(fmaf(nz, one, nz)) and not np.signbit(fmaf(z, one, nz)) and not np.signbit(fmaf(one, one, -one))
