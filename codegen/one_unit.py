"""The step's body for the C API's own translation unit: ``ctl_step`` and the step compiled as one.

``PREFIX_step_status`` lives in ``PREFIX.c`` behind CasADi's calling convention
(arrays of input and output pointers, ``res[i] != 0`` tests on every output).
Called across translation units, the compiler must build those arrays in
``ctl_step``, read the inputs back through them and test every output pointer
(what that costs a call on a Cortex-M4F: step 5 of docs/benchmarks-symforce-cycles.md).
:func:`step_body_copy` takes the body of that function (``casadi_fN``) and the
helpers it calls from the emitted ``PREFIX.c`` text, as ``static`` functions
with names of their own, for ``PREFIX_api.c``: called once there, the compiler
inlines it, and the pointer arrays and tests fold away. Nothing is rewritten in
the statements, so the API computes exactly what ``PREFIX_step_status``
computes; ``PREFIX.c`` keeps every CasADi function for its other callers, and
users link the same files as before (``PREFIX.c`` and ``PREFIX_api.c``).
"""

from __future__ import annotations

from .rewrite.frame import rename_functions
from .rewrite.read import called_helpers, forwarded_body, function_definition, fused_helper_called, helper_definition
from .rewrite.read import inline_helper_definition

__all__ = ["BODY_NAME", "step_body_copy"]

#: The name of the copied body in PREFIX_api.c.
BODY_NAME = "step_status_body"

_HELPERS = ("sq", "sign", "fabs", "fmax", "fmin")


def step_body_copy(c_text: str, entry: str) -> str:
    """``static`` copies of ``entry``'s body (as :data:`BODY_NAME`) and of the helpers it calls, for PREFIX_api.c.

    A :class:`~codegen.rewrite.RewriteError` if the emitted C lacks the body, a helper it calls or the fused
    sin/cos helper.
    """
    fn = forwarded_body(c_text, entry)
    text = function_definition(c_text, fn)
    parts = [
        f"\n/* {entry} of the generated step's file, copied here by codegen.export (codegen/one_unit.py) as static\n"
        " * functions, so that the compiler inlines the step into ctl_step: the argument and result pointer\n"
        " * arrays and the res[i] != 0 tests fold away. The statements are those of the step's file. */\n"
    ]
    for h in called_helpers(text, _HELPERS):
        parts.append("static " + helper_definition(c_text, h))
    fused = fused_helper_called(text)
    if fused:  # float32: the fused sin/cos helper (codegen/sincos.py), already static inline
        parts.append(inline_helper_definition(c_text, fused))
    parts.append(text)
    return rename_functions("\n".join(parts), {fn: BODY_NAME}, _HELPERS, BODY_NAME)
