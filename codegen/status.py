"""The status bits of the C API: the one table that defines them, and ``uuv_dsmc_status.h`` rendered from it.

Two error bits (the step did nothing), then one condition bit per status flag
of the law, in the order of :data:`symbolic.guards.STATUS_FLAGS` (the order of
the step's ``flags`` output), then the flags an option adds
(:data:`symbolic.guards.FORWARD_FLAGS`: APPROACH, bit 6). Every bit has one
position in every configuration; a configuration's header defines the bits
its step can set (:func:`status_bits`), so the default header is the paper
law's six. The API template's flag-to-bit map, the header, the Eva driver's
masks and the Python mirror (``validation.host.api.STATUS``) are all read
from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from string import Template

from symbolic.config import Options
from symbolic.guards import FORWARD_FLAGS, STATUS_FLAGS, status_flag_names

from .precision import BASE

__all__ = [
    "StatusBit",
    "ERRORS",
    "CONDITIONS",
    "STATUS_BITS",
    "ERROR_MASK",
    "ALL_BITS",
    "EVERY_BIT",
    "status_bits",
    "all_bits",
    "bit",
    "bit_of_flag",
    "status_header",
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
    StatusBit(
        "ERR_INPUT",
        0,
        "null pointer, or an input outside the header's domain (NaN, Inf included; dt outside (0, DT_MAX])",
    ),
    StatusBit(
        "ERR_NUMERIC",
        1,
        "a NaN or overflow inside the step (unreachable for inputs in the domain and a state in the box)",
    ),
)

#: The header's comment of each status flag's bit (what the flag means in terms of the law).
_CONDITION_DOCS = {
    "singular_guard": "vp < vp_min or |vp cos(psi_e)| < rd_den_min: a floor replaced the paper's divisor",
    "yaw_gain_low": "effective yaw input gain 1 - d rd/d r below yaw_gain_min (or negative)",
    "reverse": "|psi_e| > pi/2: the vehicle tracks the reference backwards",
    "saturated": "tau_u or tau_r at its actuator limit (anti-windup active)",
    "approach": (
        "forward supervisor in its approach mode (line of sight, options.forward): the paper's law is not running"
    ),
}
_EVERY_FLAG = STATUS_FLAGS + FORWARD_FLAGS
if set(_CONDITION_DOCS) != set(_EVERY_FLAG):  # a new flag of the law needs its bit's documentation here
    raise RuntimeError(f"codegen.status documents {sorted(_CONDITION_DOCS)}, the law flags {list(_EVERY_FLAG)}")

_EVERY_CONDITION = tuple(
    StatusBit(flag.upper(), len(ERRORS) + i, _CONDITION_DOCS[flag], flag) for i, flag in enumerate(_EVERY_FLAG)
)
#: Every status bit of any configuration, each at its one position (APPROACH only where options.forward).
EVERY_BIT = ERRORS + _EVERY_CONDITION


def status_bits(options: Options | None = None) -> tuple[StatusBit, ...]:
    """The bits ctl_step of a configuration with ``options`` can set (None: the default's, the paper law's six)."""
    flags = status_flag_names(options or Options())
    return ERRORS + tuple(b for b in _EVERY_CONDITION if b.flag in flags)


def all_bits(options: Options | None = None) -> int:
    """The mask of :func:`status_bits`."""
    return sum(b.value for b in status_bits(options))


#: The default configuration's condition bits and status bits (the paper's law: no option's flag).
CONDITIONS = status_bits()[len(ERRORS) :]
STATUS_BITS = ERRORS + CONDITIONS
ERROR_MASK = sum(b.value for b in ERRORS)
#: Every bit the default configuration's ctl_step may set.
ALL_BITS = all_bits()


def bit(name: str) -> StatusBit:
    """The bit called ``name`` (``ERR_INPUT``, ..., ``SATURATED``, ``APPROACH``)."""
    for b in EVERY_BIT:
        if b.name == name:
            return b
    raise KeyError(f"no status bit {name!r} (bits: {', '.join(b.name for b in EVERY_BIT)})")


def bit_of_flag(flag: str) -> StatusBit:
    """The condition bit that reports the law's status flag ``flag``."""
    for b in _EVERY_CONDITION:
        if b.flag == flag:
            return b
    raise KeyError(f"no status bit reports the flag {flag!r} (flags: {', '.join(_EVERY_FLAG)})")


def status_header(options: Options | None = None) -> str:
    """The text of uuv_dsmc_status.h (without its generated-file line): the macros of ``options``' bits."""
    bits_here = status_bits(options)
    errors, conditions = bits_here[: len(ERRORS)], bits_here[len(ERRORS) :]
    ok = f"{BASE.upper()}_OK"
    mask = f"{BASE.upper()}_ERROR_MASK"
    width = max(len(n) for n in (ok, mask, *(b.macro for b in bits_here)))

    def define(name: str, value: str, doc: str = "") -> str:
        return f"#define {name.ljust(width)} {value}" + (f" /* {doc} */" if doc else "")

    def bits(group: tuple[StatusBit, ...]) -> str:
        return "\n".join(define(b.macro, f"(1u << {b.bit})", b.doc) for b in group)

    values = {
        "errors": bits(errors),
        "error_mask": define(mask, "(" + " | ".join(b.macro for b in errors) + ")"),
        "conditions": bits(conditions),
        "ok": define(ok, "0u"),
        "history_note": (
            ""
            if not (options and options.delay_steps)
            else "\n * With delay compensation, the history in the state still records the period\n"
            " * (tau_last, dt) when st and dt are valid (the API header)."
        ),
    }
    return Template((TEMPLATES / "status.h.in").read_text()).substitute(values)
