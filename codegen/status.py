"""The status bits of the C API: the one table that defines them, and ``uuv_dsmc_status.h`` rendered from it.

Two error bits (the step did nothing), then one condition bit per status flag
of the law, in the order of :data:`symbolic.guards.STATUS_FLAGS` (the order of
the step's ``flags`` output): the API template's flag-to-bit map, the header,
the Eva driver's masks and the Python mirror (``validation.host.api.STATUS``)
are all read from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from string import Template

from symbolic.guards import STATUS_FLAGS

from .precision import BASE

__all__ = [
    "StatusBit", "ERRORS", "CONDITIONS", "STATUS_BITS", "ERROR_MASK", "ALL_BITS", "bit", "bit_of_flag", "status_header",
]

TEMPLATES = Path(__file__).resolve().parent / "templates"


@dataclass(frozen=True)
class StatusBit:
    """One bit of the status word: its macro name (after ``UUV_DSMC_``), position, the law's flag it reports."""

    name: str
    bit: int
    doc: str  # the header's comment
    flag: str | None = None  # the entry of STATUS_FLAGS it reports; None for an error bit

    @property
    def macro(self) -> str:
        return f"{BASE.upper()}_{self.name}"

    @property
    def value(self) -> int:
        return 1 << self.bit


ERRORS = (
    StatusBit("ERR_INPUT", 0, "null pointer, or an input outside the header's domain "
              "(NaN, Inf included; dt outside (0, DT_MAX])"),
    StatusBit("ERR_NUMERIC", 1, "a NaN or overflow inside the step "
              "(unreachable for inputs in the domain and a state in the box)"),
)

#: The header's comment of each status flag's bit (what the flag means in terms of the law).
_CONDITION_DOCS = {
    "singular_guard": "vp < vp_min or |vp cos(psi_e)| < rd_den_min: a floor replaced the paper's divisor",
    "yaw_gain_low": "effective yaw input gain 1 - d rd/d r below yaw_gain_min (or negative)",
    "reverse": "|psi_e| > pi/2: the vehicle tracks the reference backwards",
    "saturated": "tau_u or tau_r at its actuator limit (anti-windup active)",
}
if set(_CONDITION_DOCS) != set(STATUS_FLAGS):  # a new flag of the law needs its bit's documentation here
    raise RuntimeError(f"codegen.status documents {sorted(_CONDITION_DOCS)}, the law flags {list(STATUS_FLAGS)}")

CONDITIONS = tuple(
    StatusBit(flag.upper(), len(ERRORS) + i, _CONDITION_DOCS[flag], flag) for i, flag in enumerate(STATUS_FLAGS)
)
STATUS_BITS = ERRORS + CONDITIONS
ERROR_MASK = sum(b.value for b in ERRORS)
#: Every bit ctl_step may set.
ALL_BITS = sum(b.value for b in STATUS_BITS)


def bit(name: str) -> StatusBit:
    """The bit called ``name`` (``ERR_INPUT``, ..., ``SATURATED``)."""
    for b in STATUS_BITS:
        if b.name == name:
            return b
    raise KeyError(f"no status bit {name!r} (bits: {', '.join(b.name for b in STATUS_BITS)})")


def bit_of_flag(flag: str) -> StatusBit:
    """The condition bit that reports the law's status flag ``flag``."""
    for b in CONDITIONS:
        if b.flag == flag:
            return b
    raise KeyError(f"no status bit reports the flag {flag!r} (flags: {', '.join(STATUS_FLAGS)})")


def status_header() -> str:
    """The text of uuv_dsmc_status.h (without its generated-file line): the macros of the table."""
    ok = f"{BASE.upper()}_OK"
    mask = f"{BASE.upper()}_ERROR_MASK"
    width = max(len(n) for n in (ok, mask, *(b.macro for b in STATUS_BITS)))

    def define(name: str, value: str, doc: str = "") -> str:
        return f"#define {name.ljust(width)} {value}" + (f" /* {doc} */" if doc else "")

    def bits(group: tuple[StatusBit, ...]) -> str:
        return "\n".join(define(b.macro, f"(1u << {b.bit})", b.doc) for b in group)

    values = {
        "errors": bits(ERRORS),
        "error_mask": define(mask, "(" + " | ".join(b.macro for b in ERRORS) + ")"),
        "conditions": bits(CONDITIONS),
        "ok": define(ok, "0u"),
    }
    return Template((TEMPLATES / "status.h.in").read_text()).substitute(values)
