"""The system C compiler and the strict flags the emitted C is built with.

Here, not in validation/, because ``codegen.fmu`` compiles the FMU binary
and codegen may import nothing above symbolic/ (tests/test_layout.py);
``validation.host.build`` re-exports :func:`find_compiler` and :class:`BuildError`.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

__all__ = ["BuildError", "find_compiler", "strict_host_flags"]

TEMPLATES = Path(__file__).resolve().parent / "templates"


class BuildError(RuntimeError):
    """No C compiler, a missing source, or a compile that failed."""


def find_compiler() -> str:
    """Path of the C compiler to use (``$CC`` if set, else cc, gcc, clang), or BuildError naming what was tried."""
    cc = os.environ.get("CC")
    candidates = [cc] if cc else ["cc", "gcc", "clang"]
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    raise BuildError(
        f"no C compiler found (tried {', '.join(candidates)}); install one, e.g. `apt-get install gcc`, or set CC"
    )


def strict_host_flags() -> tuple[str, ...]:
    """WARN + HOST_FLAGS of the generated Makefile, read from its template so the two cannot drift."""
    text = (TEMPLATES / "Makefile.in").read_text()
    warn = re.search(r"^WARN\s*=\s*(.*)$", text, flags=re.M)
    host = re.search(r"^HOST_FLAGS\s*=\s*\$\$\(WARN\)\s*(.*)$", text, flags=re.M)
    if not (warn and host):
        raise BuildError("codegen/templates/Makefile.in no longer defines WARN and HOST_FLAGS = $(WARN) ...")
    return tuple(warn.group(1).split() + host.group(1).split())
