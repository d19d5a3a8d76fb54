"""The two precisions the controller is emitted in, and the one place that builds C names and file names.

Every module that names a precision, a generated file or a C symbol of the
controller takes it from here: ``Precision.name`` is the user-facing spelling
(``--precision double|float32`` of the FMU and of the formal checks, the
campaign spec's ``precision = "double"|"float32"``), ``Precision.prefix`` the
C prefix of its files and symbols (``uuv_dsmc``, ``uuv_dsmc_f32``).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "BASE",
    "STATUS_HEADER",
    "ANALYSIS_DIR",
    "Precision",
    "DOUBLE",
    "FLOAT32",
    "PRECISIONS",
    "NAMES",
    "by_name",
    "by_prefix",
]

#: The C prefix of every file and symbol of the controller (the double precision's own prefix).
BASE = "uuv_dsmc"
#: The status bits shared by both precisions' APIs.
STATUS_HEADER = f"{BASE}_status.h"
#: Subfolder of generated/ with the Frama-C/Eva drivers: analysis input, not firmware (they need Frama-C's headers).
ANALYSIS_DIR = "analysis"


@dataclass(frozen=True)
class Precision:
    """One emitted precision: its name, its C type and what the C spells with it, and its file and symbol names."""

    name: str  # 'double' | 'float32': the spelling of every command-line option and spec field
    real: str  # the C type (CasADi's casadi_real)
    size: int  # bytes of the C type
    suffix: str  # of a floating literal in the C type
    fabs: str  # <math.h> absolute value of the C type
    real_max: str  # <float.h> largest finite value of the C type
    tag: str  # what the prefix adds to BASE: '' or '_f32'

    @property
    def prefix(self) -> str:
        """C prefix of this precision's files and symbols."""
        return BASE + self.tag

    @property
    def PREFIX(self) -> str:  # noqa: N802 (the C macro prefix)
        return self.prefix.upper()

    def symbol(self, name: str) -> str:
        """The C symbol ``PREFIX_name`` (``ctl_step``, ``step_status``, ...)."""
        return f"{self.prefix}_{name}"

    @property
    def source(self) -> str:
        """The CasADi functions' C file."""
        return f"{self.prefix}.c"

    @property
    def header(self) -> str:
        return f"{self.prefix}.h"

    @property
    def api_source(self) -> str:
        """The C API's implementation (includes a copy of the step's body, codegen/one_unit.py)."""
        return f"{self.prefix}_api.c"

    @property
    def api_header(self) -> str:
        return f"{self.prefix}_api.h"

    @property
    def sources(self) -> tuple[str, str]:
        """The two C files that make up this precision's controller: the functions and the API."""
        return (self.source, self.api_source)

    @property
    def files(self) -> tuple[str, ...]:
        """Every firmware file of this precision, sources and headers."""
        return (self.source, self.header, self.api_source, self.api_header)

    @property
    def shared_library(self) -> str:
        """The shared library ``make shared`` builds of this precision's sources (generated/Makefile)."""
        return f"lib{self.prefix}.so"

    @property
    def eva_driver(self) -> str:
        """The Frama-C/Eva driver of the API, relative to generated/."""
        return f"{ANALYSIS_DIR}/{self.prefix}_eva.c"

    def literal(self, x: float) -> str:
        """``x`` as a C literal of this precision (shortest repr, with the suffix)."""
        return f"{x!r}{self.suffix}"


DOUBLE = Precision("double", "double", 8, "", "fabs", "DBL_MAX", "")
FLOAT32 = Precision("float32", "float", 4, "f", "fabsf", "FLT_MAX", "_f32")
#: Both precisions, in the order the export writes and the tools report them.
PRECISIONS = (DOUBLE, FLOAT32)
#: Their names, the allowed values of every ``--precision`` option and of the campaign's precision factor.
NAMES = tuple(p.name for p in PRECISIONS)


def by_name(name: str) -> Precision:
    """The precision called ``name`` ('double' or 'float32'); ValueError naming the allowed ones otherwise."""
    for p in PRECISIONS:
        if p.name == name:
            return p
    raise ValueError(f"precision {name!r}: one of {', '.join(NAMES)}")


def by_prefix(prefix: str) -> Precision:
    """The precision whose C prefix is ``prefix`` ('uuv_dsmc' or 'uuv_dsmc_f32'); ValueError otherwise."""
    for p in PRECISIONS:
        if p.prefix == prefix:
            return p
    raise ValueError(f"C prefix {prefix!r}: one of {', '.join(p.prefix for p in PRECISIONS)}")
