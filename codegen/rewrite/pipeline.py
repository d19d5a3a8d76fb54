"""The export's rewriting of CasADi's C: the passes over the source and the header, in their order."""

from __future__ import annotations

from .analysis import eva_split_hints
from .float32 import float32_math, fused_sincos
from .frame import (
    drop_version_declaration,
    drop_version_function,
    replace_banner,
    required_inputs,
    silence_unused_parameters,
)
from .helpers import branch_free_sign, inline_min_max
from .selects import typed_selects

__all__ = ["SOURCE_PASSES", "HEADER_PASSES", "rewrite_source", "rewrite_header"]

#: The source's passes in the order they run (float32_math and fused_sincos for casadi_real = float only).
SOURCE_PASSES = (
    drop_version_function,
    silence_unused_parameters,
    required_inputs,
    inline_min_max,
    branch_free_sign,
    typed_selects,
    float32_math,
    fused_sincos,
    eva_split_hints,
    replace_banner,
)
HEADER_PASSES = (replace_banner, drop_version_declaration)


def rewrite_source(c_text: str, real: str, name: str, banner: str) -> str:
    """CasADi's ``NAME.c`` for ``casadi_real = real`` ('double' or 'float') through every source pass.

    The banner goes in last: its numbers are documentation, not C constants
    (the float32 pass would suffix them).
    """
    text = drop_version_function(c_text)
    text = silence_unused_parameters(text)
    text = required_inputs(text)
    text = inline_min_max(text, real)
    text = branch_free_sign(text, real)
    text, _ = typed_selects(text)
    if real == "float":
        text = float32_math(text)
        text = fused_sincos(text, f"{name}_sincos")
    text = eva_split_hints(text)
    return replace_banner(text, banner)


def rewrite_header(h_text: str, banner: str) -> str:
    """CasADi's ``NAME.h`` with the export's banner and without the version function's declaration."""
    return drop_version_declaration(replace_banner(h_text, banner))
