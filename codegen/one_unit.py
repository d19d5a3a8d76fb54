"""The step's body for the C API's own translation unit: ``ctl_step`` and the step compiled as one.

``PREFIX_step_status`` lives in ``PREFIX.c`` behind CasADi's calling convention
(arrays of input and output pointers, ``res[i] != 0`` tests on every output).
Called across translation units, the compiler must build those arrays in
``ctl_step``, read the inputs back through them and test every output pointer
(about 80 cycles a call on a Cortex-M4F, docs/benchmarks-symforce-cycles.md).
:func:`step_body_copy` takes the body of that function (``casadi_fN``) and the
helpers it calls from the emitted ``PREFIX.c`` text, as ``static`` functions
with names of their own, for ``PREFIX_api.c``: called once there, the compiler
inlines it, and the pointer arrays and tests fold away. Nothing is rewritten in
the statements, so the API computes exactly what ``PREFIX_step_status``
computes; ``PREFIX.c`` keeps every CasADi function for its other callers, and
users link the same files as before (``PREFIX.c`` and ``PREFIX_api.c``).
"""

from __future__ import annotations

import re

__all__ = ["BODY_NAME", "OneUnitError", "step_body_copy"]

#: The name of the copied body in PREFIX_api.c.
BODY_NAME = "step_status_body"

_HELPERS = ("sq", "sign", "fabs", "fmax", "fmin")


class OneUnitError(RuntimeError):
    """The emitted C does not have the shape the copy expects."""


def _helper(c_text: str, name: str) -> str:
    """The definition of ``casadi_NAME`` as emitted (one line, or up to the closing brace at column 0)."""
    m = re.search(rf"^casadi_real casadi_{name}\(casadi_real x(?:, casadi_real y)?\) \{{(?: [^\n]*\}}\n|\n.*?\n\}}\n)", c_text, re.M | re.S)
    if not m:
        raise OneUnitError(f"casadi_{name} is called but not defined in the emitted C")
    return m.group(0)


def step_body_copy(c_text: str, entry: str) -> str:
    """``static`` copies of ``entry``'s body (as :data:`BODY_NAME`) and of the helpers it calls, for PREFIX_api.c."""
    fwd = re.search(rf"int {entry}\(const casadi_real\*\* arg[^)]*\)\{{\n  return (casadi_f\d+)\(arg, res, iw, w, mem\);\n\}}", c_text)
    if not fwd:
        raise OneUnitError(f"{entry} does not forward to a casadi_fN body in the emitted C")
    fn = fwd.group(1)
    body = re.search(rf"^static int {fn}\(const casadi_real\*\* arg, .*?\n\}}\n", c_text, re.M | re.S)
    if not body:
        raise OneUnitError(f"the body {fn} of {entry} is not in the emitted C")
    text = body.group(0)
    used = [h for h in _HELPERS if re.search(rf"\bcasadi_{h}\(", text)]
    parts = [
        f"\n/* {entry} of the generated step's file, copied here by codegen.export (codegen/one_unit.py) as static\n"
        " * functions, so that the compiler inlines the step into ctl_step: the argument and result pointer\n"
        " * arrays and the res[i] != 0 tests fold away. The statements are those of the step's file. */\n"
    ]
    for h in used:
        parts.append("static " + _helper(c_text, h))
    fused = re.search(r"\b(\w+_sincos)\(", text)
    if fused:  # float32: the fused sin/cos helper (codegen/sincos.py), already static inline
        helper = re.search(rf"^/\* {fused.group(1)}: .*?^static inline void {fused.group(1)}\(.*?^\}}\n", c_text, re.M | re.S)
        if not helper:
            raise OneUnitError(f"{fused.group(1)} is called but not defined in the emitted C")
        parts.append(helper.group(0))
    parts.append(text)
    out = "\n".join(parts)
    out = re.sub(rf"\b{fn}\b", BODY_NAME, out)
    out = re.sub(rf"\bcasadi_({'|'.join(_HELPERS)})\(", rf"{BODY_NAME}_\1(", out)
    return out
