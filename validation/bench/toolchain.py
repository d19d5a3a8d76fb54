"""The host compile flags of the bench executables, and running a tool that must succeed."""

from __future__ import annotations

import subprocess

from validation.host.build import HOST_FLAGS, BuildError

#: validation.host.build.HOST_FLAGS without -fPIC/-shared: the SIL flags, for executables.
BENCH_FLAGS = tuple(f for f in HOST_FLAGS if f not in ("-fPIC", "-shared"))


def run_checked(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    """Run ``cmd``, capturing its output; a non-zero exit is a BuildError with its stderr."""
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise BuildError(f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stderr.strip()}")
    return proc
