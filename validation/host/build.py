"""Compile generated C with the system compiler (software-in-the-loop builds).

The compiler is ``$CC`` if set, else the first of cc, gcc, clang on PATH.
Missing compiler or failing build raise :class:`BuildError` with the command
and the compiler's own message, never a bare subprocess traceback.
"""

from __future__ import annotations

import shlex
import subprocess
from pathlib import Path

from codegen.compiler import BuildError, find_compiler

__all__ = ["BuildError", "HOST_FLAGS", "find_compiler", "build_shared"]

# -ffp-contract=off: no fused multiply-add, so the C performs the very
# roundings CasADi's virtual machine performs and SIL comparisons stay at
# the level of libm differences. -std=c99: what the emitted code targets.
HOST_FLAGS = ("-O2", "-std=c99", "-ffp-contract=off", "-fPIC", "-shared")


def build_shared(sources: list[Path], out: Path, extra_flags: tuple[str, ...] = ()) -> Path:
    """Compile ``sources`` into the shared library ``out``; returns ``out``."""
    for src in sources:
        if not Path(src).is_file():
            raise BuildError(f"C source {src} does not exist; run `python -m codegen.export` first")
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [find_compiler(), *HOST_FLAGS, *extra_flags, *map(str, sources), "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"compile failed ({shlex.join(cmd)}):\n{proc.stderr.strip()}")
    return out
