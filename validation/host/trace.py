"""Every intermediate value of a generated step, in float64 or float32: did anything overflow or turn NaN?

An independent oracle for the C API's numeric promise ("any NaN or overflow
anywhere inside the step ends as an error bit"): the CasADi Function the C is
emitted from is replayed instruction by instruction in NumPy at the C's
precision, and every work value is checked. The replay reads CasADi's
instruction list, not the generated C, so a C helper that discards a NaN
(C99 fmin/fmax, a comparison in a guard) cannot hide it from this check.
In float32 the sines and cosines are those of the C's fused helper
(:func:`codegen.sincos.sincos_f32`, bit for bit), not NumPy's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from codegen.sincos import sincos_f32

__all__ = ["Trace", "trace_step"]

_UNARY: dict[int, Callable[[np.ndarray], np.ndarray]] = {
    ca.OP_ASSIGN: lambda x: x,
    ca.OP_NEG: np.negative,
    ca.OP_SQ: np.square,
    ca.OP_TWICE: lambda x: x + x,
    ca.OP_SQRT: np.sqrt,
    ca.OP_SIN: np.sin,
    ca.OP_COS: np.cos,
    ca.OP_TAN: np.tan,
    ca.OP_TANH: np.tanh,
    ca.OP_FABS: np.abs,
    ca.OP_SIGN: np.sign,
    ca.OP_NOT: np.logical_not,
    ca.OP_INV: np.reciprocal,
    ca.OP_EXP: np.exp,
    ca.OP_LOG: np.log,
    ca.OP_ATAN: np.arctan,
}
_BINARY: dict[int, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    ca.OP_ADD: np.add,
    ca.OP_SUB: np.subtract,
    ca.OP_MUL: np.multiply,
    ca.OP_DIV: np.divide,
    ca.OP_LT: np.less,
    ca.OP_LE: np.less_equal,
    ca.OP_EQ: np.equal,
    ca.OP_NE: np.not_equal,
    ca.OP_AND: np.logical_and,
    ca.OP_OR: np.logical_or,
    ca.OP_ATAN2: np.arctan2,
    ca.OP_COPYSIGN: np.copysign,
    # np.fmin/np.fmax are C99's (a NaN operand yields the other one): the replay
    # keeps the C's values, and the NaN is seen where it was made, before the helper.
    ca.OP_FMIN: np.fmin,
    ca.OP_FMAX: np.fmax,
    ca.OP_POW: np.power,
    ca.OP_CONSTPOW: np.power,
    ca.OP_IF_ELSE_ZERO: lambda c, x: np.where(c != 0, x, 0),
}


#: float32: the generated C takes sin and cos from one helper (codegen/sincos.py), not from libm.
_UNARY_F32: dict[int, Callable[[np.ndarray], np.ndarray]] = {
    ca.OP_SIN: lambda x: sincos_f32(x)[0],
    ca.OP_COS: lambda x: sincos_f32(x)[1],
}


@dataclass(frozen=True)
class Trace:
    outputs: list[np.ndarray]  # the Function's outputs, as the replay computed them
    nonfinite: bool  # some work value was NaN or +-Inf
    first_bad: int | None  # index of the first instruction that produced one


def trace_step(fn: ca.Function, inputs: Sequence[Sequence[float]], dtype: type = np.float64) -> Trace:
    """Replay ``fn`` (an SX Function) on ``inputs`` in ``dtype``; report any non-finite work value."""
    real = np.dtype(dtype).type
    unary = {**_UNARY, **(_UNARY_F32 if real is np.float32 else {})}
    args = [np.asarray(a, dtype=dtype).ravel() for a in inputs]
    outs = [np.zeros(fn.nnz_out(i), dtype=dtype) for i in range(fn.n_out())]
    w = np.zeros(fn.sz_w(), dtype=dtype)
    first_bad = None
    with np.errstate(all="ignore"):
        for k in range(fn.n_instructions()):
            op, i_in, i_out = fn.instruction_id(k), fn.instruction_input(k), fn.instruction_output(k)
            if op == ca.OP_INPUT:
                w[i_out[0]] = args[i_in[0]][i_in[1]]
                continue
            if op == ca.OP_OUTPUT:
                outs[i_out[0]][i_out[1]] = w[i_in[0]]
                continue
            if op == ca.OP_CONST:
                val = real(fn.instruction_constant(k))
            elif op in unary and len(i_in) == 1:
                val = real(unary[op](w[i_in[0]]))
            elif op in _BINARY:
                val = real(_BINARY[op](w[i_in[0]], w[i_in[1]]))
            else:
                raise NotImplementedError(f"CasADi operation {op} at instruction {k} has no replay")
            w[i_out[0]] = val
            if first_bad is None and not np.isfinite(val):
                first_bad = k
    return Trace(outs, first_bad is not None, first_bad)
