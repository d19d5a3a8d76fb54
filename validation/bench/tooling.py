"""The time of `python -m symbolic.prove` and `python -m codegen.export`, each run in a temporary folder."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from codegen.paths import SOURCE_ROOT

from .report import Row
from .sizes import Sizes

#: The folder holding the packages (a checkout or site-packages): on PYTHONPATH of the timed commands,
#: so that they time this code even when it is imported from a checkout without an install.
REPO = SOURCE_ROOT

#: The timed commands' row keys and what the table calls them.
TOOLS = (("time_prove", "python -m symbolic.prove"), ("time_export", "python -m codegen.export --out <tmp>"))


def time_module(args: list[str], cwd: Path) -> tuple[float | None, str]:
    """Wall time of ``python -m ARGS`` run from ``cwd`` (outputs land there, never in generated/)."""
    if importlib.util.find_spec(args[0]) is None:
        return None, "n/a (not available)"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", *args], cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        return wall, f"exit status {proc.returncode}: {(proc.stderr.strip().splitlines() or [''])[-1]}"
    return wall, ""


def time_tooling(sz: Sizes) -> dict[str, tuple[float | None, str]]:
    """{row key: (seconds or None, note)}; the note is empty when the command ran and succeeded."""
    with tempfile.TemporaryDirectory(prefix="uuv_bench_cwd_") as cwd:
        if sz.prove:
            prove = time_module(["symbolic.prove"], Path(cwd))
        else:
            prove = None, "skipped (--no-prove / --quick)"
        export = time_module(["codegen.export", "--out", str(Path(cwd) / "export")], Path(cwd))
    return {"time_prove": prove, "time_export": export}


def tooling_rows(times: dict[str, tuple[float | None, str]], ref_ns: float) -> list[Row]:
    """'tooling': seconds, and as a ratio the same time counted in our C double steps."""
    rows = []
    for key, what in TOOLS:
        t, note = times[key]
        rows.append(
            Row(
                key,
                "tooling",
                what,
                t,
                "s",
                ratio=(t * 1e9 / ref_ns) if t else None,
                note=(note + "; " if note else "") + "ratio = time in C double steps" if t else note,
            )
        )
    return rows
