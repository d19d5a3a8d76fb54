"""Passes that build the benchmark's diagnostic variants of the step (validation.bench; never in generated/).

Each changes one thing of the guards-off double C, to show what limits the step's time.
"""

from __future__ import annotations

import re

from .base import named_pass, sub_exactly

__all__ = ["tau_from_dt", "trig_as_products"]

#: ``res[1][j]=aK;``: the writes of tau, the step's output 1 (after frame.unchecked_outputs or not).
_TAU_WRITE = re.compile(r"res\[1\]\[(\d)\]=a\d+;")
_COS = re.compile(r"(a\d+)=cos\((a\d+)\);")
_SIN = re.compile(r"(a\d+)=sin\((a\d+)\);")


@named_pass
def tau_from_dt(c_text: str) -> str:
    """The two writes ``res[1][j]=aK;`` of tau as ``res[1][j]=arg[4][0];`` (dt): the same arithmetic, but the
    driver's chained mode, which feeds tau_r back into the next call's input address, no longer waits for
    the law's chain."""
    return sub_exactly(_TAU_WRITE, r"res[1][\1]=arg[4][0];", c_text, 2, "writes of tau 'res[1][j]=aK;'", "res[1]")


@named_pass
def trig_as_products(c_text: str) -> str:
    """The one ``aX=cos(aY);`` and the one ``aX=sin(aY);`` as ``aX=(aY*5.0e-1);`` and ``aX=(aY*2.5e-1);``: no
    libm sincos call, the same dependency on psi and the same statements after it."""
    text = sub_exactly(_COS, r"\1=(\2*5.0e-1);", c_text, 1, "cos call 'aX=cos(aY);'", "cos(")
    return sub_exactly(_SIN, r"\1=(\2*2.5e-1);", text, 1, "sin call 'aX=sin(aY);'", "sin(")
