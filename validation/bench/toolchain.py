"""The host compile flags of the bench executables, and running a tool that must succeed."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from validation.host.build import HOST_FLAGS, BuildError

#: validation.host.build.HOST_FLAGS without -fPIC/-shared: the SIL flags, for executables.
BENCH_FLAGS = tuple(f for f in HOST_FLAGS if f not in ("-fPIC", "-shared"))


def run_checked(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    """Run ``cmd``, capturing its output; a non-zero exit is a BuildError with its stderr."""
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise BuildError(f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stderr.strip()}")
    return proc


#: BENCH_FLAGS for the C++ peer (SymForce's header-only output): same optimisation and FP contraction,
#: C++14 for Eigen, and -DNDEBUG so Eigen's run-time asserts are off (our C has none either).
BENCH_CXX_FLAGS = tuple("-std=c++14" if f.startswith("-std=") else f for f in BENCH_FLAGS) + ("-DNDEBUG",)


def find_cxx_compiler() -> str | None:
    """The C++ compiler for the SymForce peer ($CXX, else g++, c++, clang++), or None."""
    cxx = os.environ.get("CXX")
    for name in [cxx] if cxx else ["g++", "c++", "clang++"]:
        path = shutil.which(name)
        if path:
            return path
    return None


def eigen_include() -> Path | None:
    """A folder holding Eigen/Core: the copy inside CasADi's wheel, else the system's."""
    import casadi

    for d in (Path(casadi.__file__).parent / "include" / "eigen3", Path("/usr/include/eigen3")):
        if (d / "Eigen" / "Core").is_file():
            return d
    return None
