"""The FMU's binary rebuilt the way an importer builds a source FMU: fmpy's CMake project, fed by fmpy
from the FMU's own description (FMI 2 SourceFiles, FMI 3 buildDescription.xml), all warnings on.

Checks that sources/ is complete and that the build description says what
to compile; the rebuilt FMU then goes through the same closed-loop check.
Needs cmake (``apt-get install cmake``).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

__all__ = ["cmake_unavailable", "RebuildError", "rebuild_from_sources"]


class RebuildError(RuntimeError):
    """cmake failed on the FMU's sources (with its output)."""


def cmake_unavailable() -> str | None:
    return None if shutil.which("cmake") else "cmake is not installed (apt-get install cmake)"


def rebuild_from_sources(fmu: Path, out: Path) -> tuple[Path, str]:
    """``out/uuv_dsmc_rebuilt.fmu``: ``fmu`` with binaries/ replaced by fmpy's CMake build of sources/;
    returns it and the build's compiler warnings (empty if none)."""
    import fmpy
    from fmpy.build import create_cmake_settings

    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="uuv_dsmc_rebuild_") as tmp_name:
        tmp = Path(tmp_name)
        unzipped, build = tmp / "fmu", tmp / "build"
        build.mkdir()
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(unzipped)
        shutil.rmtree(unzipped / "binaries")
        create_cmake_settings(unzipped, build, all_warnings=True)
        source = Path(fmpy.__file__).parent / "c-code"
        log = []
        for cmd in (
            ["cmake", "-S", str(source), "-B", str(build)],
            ["cmake", "--build", str(build), "--target", "install", "--config", "Release"],
        ):
            proc = subprocess.run(cmd, capture_output=True, text=True)
            log.append(proc.stdout + proc.stderr)
            if proc.returncode != 0:
                raise RebuildError(f"{' '.join(cmd)} failed:\n{log[-1].strip()}")
        target = out / "uuv_dsmc_rebuilt.fmu"
        with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for p in sorted(unzipped.rglob("*")):
                if p.is_file():
                    zf.write(p, p.relative_to(unzipped).as_posix())
    warnings = "\n".join(ln for ln in "".join(log).splitlines() if "warning:" in ln)
    return target, warnings
