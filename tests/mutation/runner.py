"""Run mutants in a temporary copy of the project: apply, regenerate generated/ there, run the fast layers.

Per mutant, in the copy (the project's own files are never touched):
1. apply the mutant (cosmic-ray's ``use_mutation`` for Python, a text edit for
   the C template), restored afterwards;
2. ``python -m codegen.export`` into the copy's generated/ (a mutant that
   cannot even export is killed there: ``export``);
3. the behaviour layers ``AFTER`` with ``pytest -x`` (the freshness tests are not
   among them: a regenerated generated/ is always fresh); a failure kills it;
4. for a killed mutant, the same layers as they were before the oracle
   (``BEFORE``, the test files of revision ``before_rev`` copied into the
   workspace as ``tests_before/``), to score the suite before and after.
"""

from __future__ import annotations

import contextlib
import csv
import filecmp
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from .python_mutants import PyMutant
from .template import TextMutant

__all__ = ["AFTER", "BEFORE", "Outcome", "Workspace"]

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = "codegen/templates/api.c.in"

#: The behaviour layers run per mutant, fastest killers first (pytest -x stops at
#: the first failure). Not run: the freshness tests (tests/codegen/test_export.py,
#: tests/symbolic/test_config_doc.py: they compare generated files with the
#: generator and pass on any regenerated copy), the proof, the closed loop and PIL
#: (minutes per mutant).
AFTER = (
    "tests/symbolic/test_config.py",
    "tests/generated_c/test_sil.py",
    "tests/generated_c/test_api.py",
    "tests/oracle",
    "tests/generated_c/test_state_box.py",
    "tests/generated_c/test_api_properties.py",
)
#: The same layers before the oracle and the pinned values (from ``before_rev``).
BEFORE = tuple(p.replace("tests/", "tests_before/", 1) for p in AFTER if not p.startswith("tests/oracle"))


@dataclass
class Outcome:
    mutant: str  # file: label
    kind: str  # "python" or "template"
    c_changed: bool | None  # default generated/ differs from the unmutated export
    after: str  # "killed", "survived", "export", "timeout"
    after_by: str  # first failing test (or the export error's last line)
    before: str  # "killed", "survived", "not run"
    before_by: str
    seconds: float
    diff: str


def _run(cmd: list[str], cwd: Path, timeout: float) -> tuple[int | None, str]:
    env = {**os.environ, "PYTHONPATH": str(cwd), "PYTHONDONTWRITEBYTECODE": "1"}
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, "timeout"
    return p.returncode, p.stdout + p.stderr


def _first_failure(out: str) -> str:
    for line in out.splitlines():
        if line.startswith(("FAILED ", "ERROR ")):
            return line.split(" - ")[0]
    tail = [ln for ln in out.splitlines() if ln.strip()]
    return tail[-1][:200] if tail else "?"


class Workspace:
    """A copy of the project's tracked files in a temporary folder, with the before-tests beside."""

    def __init__(self, before_rev: str, keep: bool = False):
        self.dir = Path(tempfile.mkdtemp(prefix="uuv_mutation_"))
        self.keep = keep
        files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout.split(b"\0")
        for f in filter(None, files):
            src, dst = ROOT / f.decode(), self.dir / f.decode()
            if src.is_file():
                dst.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dst)
        # The tests as they were at before_rev, as package tests_before.
        tar = subprocess.run(["git", "archive", before_rev, "tests"], cwd=ROOT, capture_output=True, check=True).stdout
        with tempfile.TemporaryDirectory() as t:
            subprocess.run(["tar", "-x", "-C", t], input=tar, check=True)
            shutil.copytree(Path(t) / "tests", self.dir / "tests_before")
        self.unchanged = {
            p for p in (str(f.relative_to(self.dir)) for f in (self.dir / "tests").rglob("test_*.py"))
            if (self.dir / p.replace("tests/", "tests_before/", 1)).is_file()
            and filecmp.cmp(self.dir / p, self.dir / p.replace("tests/", "tests_before/", 1), shallow=False)
        }  # fmt: skip
        self.reference = self.dir / "_generated_unmutated"
        code, out = _run([sys.executable, "-m", "codegen.export", "--out", str(self.reference)], self.dir, 300)
        if code != 0:
            raise RuntimeError(f"the unmutated export failed:\n{out}")

    def close(self) -> None:
        if not self.keep:
            shutil.rmtree(self.dir, ignore_errors=True)

    def baseline(self, timeout: float) -> list[str]:
        """Both selections must pass on the unmutated copy; returns what failed."""
        bad = []
        for name, sel in (("after", AFTER), ("before", BEFORE)):
            code, out = self._pytest(sel, timeout)
            if code != 0:
                bad.append(f"{name}: {_first_failure(out)}")
        return bad

    def _pytest(self, selection, timeout):
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-o", "addopts=--strict-markers",
               *selection]  # fmt: skip
        return _run(cmd, self.dir, timeout)

    @contextlib.contextmanager
    def applied(self, mutant: PyMutant | TextMutant):
        if isinstance(mutant, PyMutant):
            from cosmic_ray.mutating import use_mutation
            from cosmic_ray.plugins import get_operator

            op = get_operator(mutant.operator)(**dict(mutant.operator_args))
            with use_mutation(self.dir / mutant.path, op, mutant.occurrence) as (orig, mutated):
                yield orig, mutated
        else:
            path = self.dir / TEMPLATE
            orig = path.read_text()
            try:
                mutated = mutant.apply(orig)
                path.write_text(mutated)
                yield orig, mutated
            finally:
                path.write_text(orig)

    def run(self, mutant: PyMutant | TextMutant, timeout: float) -> Outcome:
        t0 = time.perf_counter()
        kind = "python" if isinstance(mutant, PyMutant) else "template"
        name = f"{mutant.path if kind == 'python' else TEMPLATE}: {mutant.label}"
        with self.applied(mutant) as (orig, mutated):
            diff = _diff_line(orig, mutated)
            code, out = _run([sys.executable, "-m", "codegen.export"], self.dir, timeout)
            if code != 0:
                # The export is the same before and after the oracle: killed (or hung) in both.
                why = "timeout" if code is None else "export"
                by = _first_failure(out)
                return Outcome(name, kind, None, why, by, why, by, time.perf_counter() - t0, diff)
            changed = not all(
                filecmp.cmp(self.reference / f.name, f, shallow=False) for f in (self.dir / "generated").iterdir()
                if (self.reference / f.name).exists()
            )  # fmt: skip
            code, out = self._pytest(AFTER, timeout)
            after = "timeout" if code is None else ("survived" if code == 0 else "killed")
            by = _first_failure(out) if after != "survived" else ""
            before, before_by = "not run", ""
            killer = by.split("::")[0].removeprefix("FAILED ").removeprefix("ERROR ")
            if after == "killed" and killer in self.unchanged:
                # Killed by a test file that is byte-identical in the before-tests: so is the kill.
                before, before_by = "killed", by + " (same file before)"
            elif after == "killed":
                code, out = self._pytest(BEFORE, timeout)
                before = "timeout" if code is None else ("survived" if code == 0 else "killed")
                before_by = _first_failure(out) if before != "survived" else ""
        return Outcome(name, kind, changed, after, by, before, before_by, time.perf_counter() - t0, diff)


def _diff_line(orig: str, mutated: str | None) -> str:
    if mutated is None:
        return "(no mutation applied)"
    a, b = orig.split("\n"), mutated.split("\n")
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f"{x.strip()}  ->  {y.strip()}"
    return "(whitespace)"


def write_results(outcomes: list[Outcome], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(Outcome.__dataclass_fields__)
        for o in outcomes:
            w.writerow([getattr(o, k) for k in Outcome.__dataclass_fields__])
