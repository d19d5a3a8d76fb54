"""Readers of CasADi's emitted C: the facts other modules take from its text, each found by its exact shape.

Like the passes, each reader refuses text of another shape with a
:class:`~codegen.rewrite.base.RewriteError` naming it.
"""

from __future__ import annotations

import re

from .base import Mismatch, excerpt, named_pass

__all__ = [
    "define_value",
    "work_size",
    "locals_per_function",
    "forwarded_body",
    "body_symbol",
    "function_definition",
    "helper_definition",
    "called_helpers",
    "fused_helper_called",
    "inline_helper_definition",
]

#: ``static int casadi_fN(...) {`` to its closing ``}`` at column 0: CasADi's evaluation function.
_EVALUATION = re.compile(r"static int (casadi_f\d+)\(.*?\) \{\n(.*?)\n\}\n", re.S)
#: ``  casadi_real a0, a1, ...;``: the declarations of a body's work slots.
_SLOT_DECLS = re.compile(r"^  casadi_real ([^;]*);", re.M)
#: ``  const int bK=...;``: a condition codegen.rewrite.selects keeps named.
_NAMED_CONDITION = re.compile(r"^  const int b\d+=", re.M)
#: ``#define CASADI_PREFIX(ID) NAME_ ## ID``: the prefix of CasADi's internal symbols in an object file.
_CASADI_PREFIX = re.compile(r"#define CASADI_PREFIX\(ID\) (\w+) ## ID")


@named_pass
def define_value(text: str, macro: str) -> int:
    """The integer of ``#define MACRO N`` in a header (CasADi's ``NAME_SZ_ARG``, the API's ``PREFIX_STACK_BYTES``)."""
    m = re.search(rf"^#define {re.escape(macro)} (\d+)$", text, re.M)
    if not m:
        raise Mismatch(f"expected '#define {macro} N'", excerpt(text, f"#define {macro}"))
    return int(m.group(1))


def work_size(h_text: str, function: str, what: str) -> int:
    """CasADi's ``#define FUNCTION_SZ_WHAT N`` (what: ARG, RES, IW or W): the work array the C needs."""
    return define_value(h_text, f"{function}_SZ_{what}")


@named_pass
def locals_per_function(c_text: str) -> dict[str, int]:
    """Locals declared in each ``casadi_fN``: its ``casadi_real`` slots and its named ``const int`` conditions."""
    counts = {}
    for fn, body in _EVALUATION.findall(c_text):
        decls = _SLOT_DECLS.findall(body)
        counts[fn] = sum(len(d.split(",")) for d in decls) + len(_NAMED_CONDITION.findall(body))
    if not counts:
        raise Mismatch("expected at least one casadi_fN body", excerpt(c_text, "static int casadi_f"))
    return counts


@named_pass
def forwarded_body(c_text: str, entry: str) -> str:
    """The ``casadi_fN`` that CasADi's exported ``int ENTRY(const casadi_real** arg, ...){`` forwards to."""
    head = rf"int {entry}\(const casadi_real\*\* arg[^)]*\)\{{\n"
    m = re.search(head + r"  return (casadi_f\d+)\(arg, res, iw, w, mem\);\n\}", c_text)
    if not m:
        raise Mismatch(f"expected {entry} to forward to a casadi_fN body", excerpt(c_text, f"int {entry}("))
    return m.group(1)


@named_pass
def body_symbol(c_text: str, entry: str) -> str:
    """The object-file symbol (``PREFIX_fN``) of the static body ``entry`` forwards to."""
    p = _CASADI_PREFIX.search(c_text)
    if not p:
        raise Mismatch("expected '#define CASADI_PREFIX(ID) NAME ## ID'", excerpt(c_text, "CASADI_PREFIX"))
    return p.group(1) + forwarded_body(c_text, entry)[len("casadi_") :]


@named_pass
def function_definition(c_text: str, fn: str) -> str:
    """The definition ``static int casadi_fN(const casadi_real** arg, ...`` ... ``}`` of the body ``fn``."""
    m = re.search(rf"^static int {fn}\(const casadi_real\*\* arg, .*?\n\}}\n", c_text, re.M | re.S)
    if not m:
        raise Mismatch(f"expected the definition of {fn}", excerpt(c_text, f"static int {fn}("))
    return m.group(0)


@named_pass
def helper_definition(c_text: str, name: str) -> str:
    """The definition of CasADi's helper ``casadi_NAME`` (one line, or up to its closing brace at column 0)."""
    head = rf"^casadi_real casadi_{name}\(casadi_real x(?:, casadi_real y)?\) \{{"
    m = re.search(head + r"(?: [^\n]*\}\n|\n.*?\n\}\n)", c_text, re.M | re.S)
    if not m:
        raise Mismatch(f"casadi_{name} is called but not defined", excerpt(c_text, f"casadi_{name}("))
    return m.group(0)


def called_helpers(text: str, helpers: tuple[str, ...]) -> list[str]:
    """The helpers H of ``helpers`` that ``text`` calls as ``casadi_H(``, in the order of ``helpers``."""
    return [h for h in helpers if re.search(rf"\bcasadi_{h}\(", text)]


def fused_helper_called(text: str) -> str | None:
    """The name ``NAME_sincos`` of the fused sin/cos helper ``text`` calls (codegen.rewrite.float32), or None."""
    m = re.search(r"\b(\w+_sincos)\(", text)
    return m.group(1) if m else None


@named_pass
def inline_helper_definition(c_text: str, name: str) -> str:
    """The fused helper ``name`` as the float32 pass wrote it: its comment, attributes and ``static inline`` body."""
    m = re.search(rf"^/\* {name}: .*?^static inline void {name}\(.*?^\}}\n", c_text, re.M | re.S)
    if not m:
        raise Mismatch(f"{name} is called but not defined", excerpt(c_text, f"{name}("))
    return m.group(0)
