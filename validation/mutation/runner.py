"""Run mutants on a pool of persistent workers, each in its own temporary copy of the project.

The project's own files are never touched. Per worker (:mod:`.worker`): a copy
of the tracked files with the before-tests beside (``tests_before/``, the test
files of revision ``before_rev``), one process that imports the heavy modules
once and then, per mutant, writes the mutated file into its copy, reloads the
project's modules from source, regenerates generated/ and runs the behaviour
layers in-process. The pool gives each mutant ``timeout`` seconds: a worker
that has not answered by then is killed (the mutant is ``timeout``, killed by
it) and replaced; a worker that dies (a mutated C crashing the process) is
replaced too and the mutant is ``killed`` by the crash. Workers are recycled
after :data:`RECYCLE` mutants (each reload keeps some memory).

Every mutant ends as one of: ``killed`` (by which test), ``export`` (the
mutated project cannot export its C), ``incompetent`` (the mutated module does
not import, or cosmic-ray applied nothing), ``timeout``, ``survived``.
"""

from __future__ import annotations

import csv
import filecmp
import multiprocessing as mp
import shutil
import subprocess
import tempfile
import time
from collections import deque
from dataclasses import dataclass, field
from multiprocessing.connection import wait
from pathlib import Path

from symbolic import cli

from .python_mutants import MUTATED_FILES, PyMutant
from .template import TextMutant
from .worker import AFTER, BEFORE, serve

__all__ = ["AFTER", "BEFORE", "Outcome", "Pool", "Workspace", "mutated_text"]

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = "codegen/templates/api.c.in"
#: A worker is replaced after this many mutants: each reload of the project's
#: modules (CasADi Functions, loaded libraries) keeps a little memory.
RECYCLE = 80


@dataclass
class Outcome:
    mutant: str  # file: label
    kind: str  # "python" or "template"
    c_changed: bool | None  # the default export differs from the unmutated one
    c_same: bool | None  # every C the tests compiled is byte-identical to the unmutated run's
    after: str  # "killed", "survived", "export", "incompetent", "timeout"
    after_by: str  # first failing test (or the export / import error)
    before: str  # the same, for the tests before the oracle, or "not run"
    before_by: str
    seconds: float
    diff: str


def mutant_path(m: PyMutant | TextMutant) -> str:
    return m.path if isinstance(m, PyMutant) else TEMPLATE


def mutated_text(m: PyMutant | TextMutant, orig: str) -> str | None:
    """The mutated source of ``m``'s file (cosmic-ray's mutate_code for Python), None if nothing was mutated."""
    if isinstance(m, TextMutant):
        return m.apply(orig)
    from cosmic_ray.mutating import mutate_code
    from cosmic_ray.plugins import get_operator

    return mutate_code(orig, get_operator(m.operator)(**dict(m.operator_args)), m.occurrence)


def _diff_line(orig: str, mutated: str | None) -> str:
    if mutated is None:
        return "(no mutation applied)"
    for x, y in zip(orig.split("\n"), mutated.split("\n")):
        if x != y:
            return f"{x.strip()}  ->  {y.strip()}"
    return "(whitespace)"


class Workspace:
    """A copy of the project's tracked files in a temporary folder, with the before-tests beside (none: None)."""

    def __init__(self, before_rev: str | None, keep: bool = False):
        self.dir = Path(tempfile.mkdtemp(prefix="uuv_mutation_"))
        self.keep = keep
        try:
            files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout.split(
                b"\0"
            )
            for f in filter(None, files):
                src, dst = ROOT / f.decode(), self.dir / f.decode()
                if src.is_file():
                    dst.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(src, dst)
            self.unchanged: set[str] = set()
            if before_rev is not None:  # the tests as they were at before_rev, as package tests_before
                tar = subprocess.run(
                    ["git", "archive", before_rev, "tests"], cwd=ROOT, capture_output=True, check=True
                ).stdout
                with tempfile.TemporaryDirectory() as t:
                    subprocess.run(["tar", "-x", "-C", t], input=tar, check=True)
                    shutil.copytree(Path(t) / "tests", self.dir / "tests_before")
                self.unchanged = {
                    p
                    for p in (str(f.relative_to(self.dir)) for f in (self.dir / "tests").rglob("test_*.py"))
                    if (self.dir / p.replace("tests/", "tests_before/", 1)).is_file()
                    and filecmp.cmp(self.dir / p, self.dir / p.replace("tests/", "tests_before/", 1), shallow=False)
                }
        except BaseException:  # Ctrl-C or a failed git command during the copy: no half copy left in TMPDIR
            shutil.rmtree(self.dir, ignore_errors=True)
            raise

    def restore(self) -> None:
        """The mutable files as in the project (a killed worker may have left one mutated)."""
        for rel in (*MUTATED_FILES, TEMPLATE):
            shutil.copy2(ROOT / rel, self.dir / rel)

    def close(self) -> None:
        if not self.keep:
            shutil.rmtree(self.dir, ignore_errors=True)


def _unanswered(fate: str, by: str, since: float) -> dict:
    """The result of a mutant whose worker gave none (it died, or did not answer in time): ``fate`` by ``by``."""
    return {
        "c_changed": None,
        "c_same": None,
        "after": fate,
        "after_by": by,
        "before": "not run",
        "before_by": "",
        "seconds": time.perf_counter() - since,
    }


class WorkerError(RuntimeError):
    """A worker could not start (its baseline failed) or failed on its own, not because of a mutant."""


@dataclass
class _Slot:
    ws: Workspace
    proc: mp.process.BaseProcess | None = None
    conn: object = None
    done: int = 0
    job: tuple | None = None  # (mutant, name, kind, diff, t0)
    busy_since: float = field(default=0.0)


class Pool:
    """``workers`` persistent worker processes; :meth:`run` yields an Outcome per mutant as each finishes."""

    def __init__(self, workers: int, before_rev: str, before: bool, timeout: float, keep: bool = False):
        self.ctx = mp.get_context("spawn")
        self.timeout = timeout
        self.before = before
        self.cache = Path(tempfile.mkdtemp(prefix="uuv_mutation_cc_"))
        self.slots: list[_Slot] = []
        self.keep = keep
        try:
            for _ in range(workers):  # one by one, so that a Ctrl-C during the copies leaves none of them behind
                self.slots.append(_Slot(Workspace(before_rev if before else None, keep)))
            for s in self.slots:  # start all, then wait for all: the baselines run in parallel
                self._spawn(s)
            for s in self.slots:
                self._ready(s, max(timeout, 600.0))
        except BaseException:  # Ctrl-C or a failed baseline: leave no process and no copy behind
            self.close()
            raise

    @property
    def dirs(self) -> list[Path]:
        return [s.ws.dir for s in self.slots]

    def _spawn(self, s: _Slot) -> None:
        s.ws.restore()
        parent, child = self.ctx.Pipe()
        s.proc = self.ctx.Process(
            target=serve,
            args=(child, str(s.ws.dir), str(self.cache), str(ROOT), self.before, s.ws.unchanged),
            daemon=True,
        )
        s.proc.start()
        child.close()
        s.conn, s.done, s.job = parent, 0, None

    def _ready(self, s: _Slot, timeout: float) -> None:
        if not s.conn.poll(timeout):
            self._kill(s)
            raise WorkerError(f"a worker did not get ready in {timeout:.0f} s (see {s.ws.dir}/_worker.log)")
        try:
            msg = s.conn.recv()
        except EOFError:
            raise WorkerError(f"a worker died while starting (see {s.ws.dir}/_worker.log)") from None
        if "error" in msg:
            raise WorkerError(msg["error"])
        self.stale = msg["stale"]

    def _kill(self, s: _Slot) -> None:
        if s.proc is not None and s.proc.is_alive():
            s.proc.kill()
        if s.proc is not None:
            s.proc.join(10)
        s.proc = None

    def _restart(self, s: _Slot) -> None:
        self._kill(s)
        self._spawn(s)
        self._ready(s, max(self.timeout, 600.0))

    def close(self) -> None:
        for s in self.slots:
            if s.proc is not None and s.proc.is_alive() and s.job is None:
                try:
                    s.conn.send(None)
                    s.proc.join(10)
                except (BrokenPipeError, OSError):
                    pass
            self._kill(s)
            s.ws.close()
        shutil.rmtree(self.cache, ignore_errors=True)

    def _submit(self, s: _Slot, m) -> Outcome | None:
        path = mutant_path(m)
        orig = (ROOT / path).read_text()
        kind = "python" if isinstance(m, PyMutant) else "template"
        name = f"{path}: {m.label}"
        mutated = mutated_text(m, orig)
        diff = _diff_line(orig, mutated)
        if mutated is None:
            why = "cosmic-ray applied no mutation"
            return Outcome(name, kind, None, None, "incompetent", why, "incompetent", why, 0.0, diff)
        s.conn.send((path, mutated))
        s.job, s.busy_since = (m, name, kind, diff), time.perf_counter()
        return None

    def _finish(self, s: _Slot, res: dict) -> Outcome:
        _m, name, kind, diff = s.job
        s.job, s.done = None, s.done + 1
        if "error" in res:
            raise WorkerError(res["error"])
        return Outcome(
            name,
            kind,
            res["c_changed"],
            res["c_same"],
            res["after"],
            res["after_by"],
            res["before"],
            res["before_by"],
            res["seconds"],
            diff,
        )

    def run(self, mutants):
        """Yield one Outcome per mutant, in the order they finish."""
        pending = deque(mutants)
        while pending or any(s.job for s in self.slots):
            for s in self.slots:
                while s.job is None and pending:
                    if s.done >= RECYCLE:
                        s.conn.send(None)
                        self._restart(s)
                    out = self._submit(s, pending.popleft())
                    if out is not None:
                        yield out
            busy = [s for s in self.slots if s.job]
            if not busy:
                continue
            now = time.perf_counter()
            left = min(s.busy_since + self.timeout - now for s in busy)
            ready = wait([s.conn for s in busy], timeout=max(left, 0.0))
            for s in busy:
                if s.conn in ready:
                    try:
                        res = s.conn.recv()
                    except EOFError:  # the process died under the mutant (a crash in its C)
                        s.proc.join(10)
                        code = s.proc.exitcode
                        by = f"crash: the test process died (exit code {code})"
                        out = self._finish(s, _unanswered("killed", by, s.busy_since))
                        self._restart(s)
                        yield out
                        continue
                    yield self._finish(s, res)
                elif time.perf_counter() - s.busy_since >= self.timeout:
                    out = self._finish(s, _unanswered("timeout", f"no answer in {self.timeout:g} s", s.busy_since))
                    self._restart(s)
                    yield out


def write_results(outcomes: list[Outcome], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with cli.replacing(path) as part, part.open("w", newline="") as fh:  # whole or the previous one
        w = csv.writer(fh)
        w.writerow(Outcome.__dataclass_fields__)
        for o in outcomes:
            w.writerow([getattr(o, k) for k in Outcome.__dataclass_fields__])
