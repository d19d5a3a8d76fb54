"""A persistent mutation worker: heavy imports once, then per mutant its source fresh, C regenerated, tests in-process.

One worker per core, each in its own copy of the project (:class:`runner.Workspace`).
Per mutant (:func:`Worker.run`):

1. the mutant is written into the copy on disk (cosmic-ray's ``use_mutation`` for
   Python, a text edit of the C template) and restored afterwards;
2. every module of the project (``symbolic``, ``codegen``, ``validation``, ``tests``,
   ``tests_before``) is dropped from ``sys.modules``, so the mutated module and
   everything that imports it are loaded again from source; the third-party
   modules (NumPy, CasADi, SymPy, pytest, hypothesis) stay loaded, which is the
   whole saving. Bytecode is never written, so no stale ``.pyc`` can stand in
   for a mutated file;
3. the mutated module is imported (an exception there: ``incompetent``), then
   ``codegen.export.main`` writes the copy's ``generated/`` (an error:
   ``export``, the mutant cannot ship);
4. ``pytest.main`` in-process over the behaviour layers, ``-x``, the test
   items ordered cheapest killer first (:data:`PRIORITY`); the first failing
   test kills the mutant.

Compiles are cached by content (:class:`CompileCache`): a C file set compiled
once with the same compiler and flags gives the same library, so a build whose
C the mutant left unchanged costs a copy. The cache also tells whether every C
the tests compiled for a mutant is byte-identical to what they compiled for the
unmutated project (``c_same``); such mutants are not skipped: they run the same
tests, only their compiles are free.
"""

from __future__ import annotations

import contextlib
import filecmp
import hashlib
import importlib
import io
import os
import shutil
import signal
import sys
import time
from pathlib import Path

#: Module names of the project, dropped before each mutant.
PROJECT_PACKAGES = ("symbolic", "codegen", "validation", "tests", "tests_before")
#: Behaviour tests newer than --before's revision, so not among BEFORE:
#: the API under MemorySanitizer (clang, seconds), which sees an element of the law's input vector left
#: unset that held 0 by chance in every other test (the survivors of api.c.in's in[6]/in[7] line); and the
#: vp flag's threshold: the compiled spellings on every float32 (6 s) and symbolic.guards.vp_sq_threshold
#: against its definition for 306 vp_min, with vp_below_min in both branches (1 s), without which the
#: full run of 2026-12-16 let mutants of vp_sq_threshold and vp_below_min survive.
NEWER_TESTS = (
    "tests/target/test_fuzz.py::test_fuzz_loop_is_clean_under_memory_sanitizer",
    "tests/generated_c/test_vp_flag.py",
    "tests/symbolic/test_vp_threshold.py",
)
#: The behaviour layers run per mutant. Not run: the freshness tests
#: (tests/codegen/test_export.py, tests/symbolic/test_config_doc.py: they compare
#: generated files with the generator and pass on any regenerated copy), the
#: proof, the closed loop and PIL (minutes per mutant, QEMU).
AFTER = (
    "tests/symbolic/test_config.py",
    "tests/generated_c/test_sil.py",
    "tests/generated_c/test_api.py",
    "tests/oracle",
    "tests/generated_c/test_state_box.py",
    "tests/generated_c/test_api_properties.py",
    # The API under ASan + UBSan (host gcc, seconds): sees an index one past an
    # array that no comparison of outputs can (the value read is overwritten).
    "tests/target/test_fuzz.py::test_fuzz_loop_is_clean_under_sanitizers",
    "tests/target/test_fuzz.py::test_fuzz_loop_reaches_every_outcome",
    *NEWER_TESTS,
)
#: The first, cheap pass of each mutant (the usual killers: the pins, the oracle's
#: double comparisons, C against CasADi and the NumPy spec); only a mutant it
#: lets through pays for collecting and running all of AFTER.
FIRST = (
    "tests/symbolic/test_config.py",
    "tests/oracle/test_oracle_c.py::test_double_rhs_and_step_equal_the_oracle",
    "tests/generated_c/test_sil.py",
)
#: The same layers before the oracle and the pinned values (the test files of ``--before``).
BEFORE = tuple(
    p.replace("tests/", "tests_before/", 1) for p in AFTER if not p.startswith("tests/oracle") and p not in NEWER_TESTS
)
#: Order of the test items, cheapest killer first (a stable sort; unlisted items last,
#: in pytest's order). test_config's pins (pure Python, milliseconds) kill the
#: config mutants; the oracle's comparison of the default build (two compiles)
#: sees every term and guard of the default law, its corrected-sat and tanh
#: builds the variants' and the boundary layers' code; test_sil and test_api
#: follow (a sample of 30: the oracle's default comparison killed 8 of 17, test_sil
#: 6, the others 3); the hypothesis properties (seconds each) come last. Compiles
#: are cached, so a build shared by two ranks is compiled once.
PRIORITY = (
    "tests/symbolic/test_config.py",
    "tests_before/symbolic/test_config.py",
    "tests/oracle/test_oracle_c.py::test_double_rhs_and_step_equal_the_oracle[default]",
    "tests/oracle/test_oracle_c.py::test_double_rhs_and_step_equal_the_oracle",
    "tests/generated_c/test_sil.py",
    "tests_before/generated_c/test_sil.py",
    "tests/generated_c/test_api.py",
    "tests_before/generated_c/test_api.py",
    "tests/oracle",
    "tests/generated_c/test_state_box.py",
    "tests_before/generated_c/test_state_box.py",
)


def _rank(nodeid: str) -> int:
    for i, prefix in enumerate(PRIORITY):
        if nodeid.startswith(prefix):
            return i
    return len(PRIORITY)


class _Order:
    """pytest plugin: cheapest killers first; records the first failure (the mutant's killer)."""

    def __init__(self):
        self.first: str = ""
        self.failed: list[str] = []  # every failing test id (a run without -x)

    def pytest_collection_modifyitems(self, items):
        items.sort(key=lambda it: _rank(it.nodeid))  # stable: pytest's order within a rank

    def pytest_collectreport(self, report):
        if report.failed and not self.first:
            self.first = f"ERROR {report.nodeid} (collection)"

    def pytest_runtest_logreport(self, report):
        if report.failed and not self.first:
            self.first = f"{'FAILED' if report.when == 'call' else 'ERROR'} {report.nodeid}"
        if report.failed and report.nodeid not in self.failed:
            self.failed.append(report.nodeid)


class CompileCache:
    """``build_shared`` by content: same compiler, flags, sources and headers beside them -> the same library."""

    def __init__(self, folder: Path):
        self.folder = folder
        folder.mkdir(parents=True, exist_ok=True)
        self.used: set[str] = set()

    def key(self, build, sources, extra_flags) -> str | None:
        h = hashlib.sha256()
        h.update(repr((build.find_compiler(), build.HOST_FLAGS, tuple(extra_flags))).encode())
        dirs = sorted({Path(s).resolve().parent for s in sources})
        for s in sources:
            if not Path(s).is_file():
                return None  # the real build_shared reports it
            h.update(b"\0src\0" + Path(s).name.encode() + b"\0" + Path(s).read_bytes())
        for d in dirs:  # the headers a source may include with "..."
            for hdr in sorted(d.glob("*.h")):
                h.update(b"\0hdr\0" + hdr.name.encode() + b"\0" + hdr.read_bytes())
        return h.hexdigest()

    def install(self) -> None:
        """Wrap the freshly imported validation.host.build.build_shared (before anything imports the name)."""
        build = importlib.import_module("validation.host.build")
        real = build.build_shared

        def build_shared(sources, out, extra_flags=()):
            key = self.key(build, sources, extra_flags)
            if key is None:
                return real(sources, out, extra_flags)
            self.used.add(key)
            hit = self.folder / f"{key}.so"
            if not hit.exists():
                real(sources, out, extra_flags)  # a failing compile raises, and is not cached
                tmp = self.folder / f"{key}.{os.getpid()}.tmp"
                shutil.copyfile(out, tmp)
                os.replace(tmp, hit)
                return out
            Path(out).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(hit, out)
            return out

        build.build_shared = build_shared


def _purge() -> None:
    for name in [n for n in sys.modules if n.split(".")[0] in PROJECT_PACKAGES]:
        del sys.modules[name]
    importlib.invalidate_caches()


def _module_name(path: str) -> str:
    return path.removesuffix(".py").replace("/", ".")


def _one_line(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}".splitlines()[0][:200]


class Worker:
    """The in-process steps of one mutant, in the project copy ``ws`` (cwd and first on sys.path)."""

    def __init__(self, ws: Path, cache: Path, before: bool):
        self.ws = ws
        self.before = before
        self.cache = CompileCache(cache)
        self.reference = ws / "_generated_unmutated"
        self.generated = ws / "generated"
        self.basetemp = ws / "_pytest"
        self.basetemp.mkdir(exist_ok=True)
        self.n = 0

    def export(self, out: Path) -> str:
        """codegen.export's command in-process; '' on success, else its error in one line."""
        err = io.StringIO()
        try:
            with contextlib.redirect_stderr(err):
                code = importlib.import_module("codegen.export").main(["--out", str(out)])
        except Exception as exc:  # a mutant may break the export anywhere
            return _one_line(exc)
        if code != 0:
            return (err.getvalue().strip().splitlines() or [f"exit {code}"])[-1][:200]
        return ""

    def pytest(self, selection, stop: bool = True, deselect=()) -> tuple[int, str, set[str], list[str]]:
        """Exit code, first failure, the compile keys and every failing test of one in-process pytest run."""
        import pytest

        _purge()
        self.cache.used = set()
        self.cache.install()
        self.n += 1
        order = _Order()
        args = [
            *(["-x"] if stop else []),
            "-q",
            "-p",
            "no:cacheprovider",
            "-o",
            "addopts=--strict-markers",
            "--basetemp",
            str(self.basetemp / str(self.n)),
            *(f"--deselect={d}" for d in deselect),
            *selection,
        ]
        code = int(pytest.main(args, plugins=[order]))
        shutil.rmtree(self.basetemp / str(self.n), ignore_errors=True)
        return code, order.first, set(self.cache.used), order.failed

    def prepare(self) -> dict:
        """The unmutated reference export; the baseline (both selections) when not yet recorded."""
        _purge()
        err = self.export(self.reference)
        if err:
            return {"error": f"the unmutated export failed: {err}"}
        keys_file, stale_file = self.ws / "_baseline_keys", self.ws / "_before_stale"
        if not keys_file.exists():
            code, first, keys, _ = self.pytest(AFTER)
            if code != 0:
                return {"error": f"the unmutated copy fails its tests: {first or f'pytest exit {code}'}"}
            stale = []
            if self.before:
                # The before-tests that fail on the unmutated project test an API contract
                # since changed (issue 12's input domain): they would kill every mutant,
                # so they are deselected from the before-runs and listed in the report.
                code, first, used, stale = self.pytest(BEFORE, stop=False)
                keys |= used
                if code not in (0, 1) or len(stale) > 20:
                    return {"error": f"the before-tests fail on the unmutated copy ({len(stale)}): {first}"}
            stale_file.write_text("\n".join(stale))
            keys_file.write_text("\n".join(sorted(keys)))
        self.baseline_keys = set(keys_file.read_text().split())
        self.stale = stale_file.read_text().split()
        return {"ok": True, "stale": self.stale}

    def run(self, path: str, unchanged: set[str]) -> dict:
        """One mutant, its file's mutated text already written at ``path`` in the copy."""
        t0 = time.perf_counter()
        res = {"c_changed": None, "c_same": None, "before": "not run", "before_by": ""}
        _purge()
        if path.endswith(".py"):
            try:
                importlib.import_module(_module_name(path))
            except Exception as exc:
                return {
                    **res,
                    "after": "incompetent",
                    "after_by": _one_line(exc),
                    "before": "incompetent",
                    "before_by": _one_line(exc),
                    "seconds": time.perf_counter() - t0,
                }
        err = self.export(self.generated)
        if err:
            # The export is the same before and after the oracle: killed there in both.
            return {
                **res,
                "after": "export",
                "after_by": err,
                "before": "export",
                "before_by": err,
                "seconds": time.perf_counter() - t0,
            }
        res["c_changed"] = not all(
            filecmp.cmp(self.reference / f.name, f, shallow=False)
            for f in self.generated.iterdir()
            if (self.reference / f.name).exists()
        )
        code, first, used, _ = self.pytest(FIRST)
        if code == 0:
            code, first, more, _ = self.pytest(AFTER)
            used |= more
        res["c_same"] = used <= self.baseline_keys
        res["after"] = "survived" if code == 0 else "killed"
        res["after_by"] = "" if code == 0 else (first or f"pytest exit {code}")
        killer = res["after_by"].removeprefix("FAILED ").removeprefix("ERROR ").split("::")[0].split(" ")[0]
        if code != 0 and killer in unchanged:
            # Killed by a test file byte-identical in the before-tests: so is the kill.
            res["before"], res["before_by"] = "killed", res["after_by"] + " (same file before)"
        elif code != 0 and self.before:
            code, first, _, _ = self.pytest(BEFORE, deselect=self.stale)
            res["before"] = "survived" if code == 0 else "killed"
            res["before_by"] = "" if code == 0 else (first or f"pytest exit {code}")
        res["seconds"] = time.perf_counter() - t0
        return res


def serve(conn, ws: str, cache: str, root: str, before: bool, unchanged: set[str]) -> None:
    """Worker process: answer (path, mutated text) requests on ``conn`` with a result dict, until None."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the run, and this process
    sys.dont_write_bytecode = True
    os.chdir(ws)
    sys.path[:] = [ws] + [p for p in sys.path if p and Path(p).resolve() != Path(root).resolve()]
    log = open(Path(ws) / "_worker.log", "a")
    os.dup2(log.fileno(), 1)  # pytest's and the compiler's output, not the parent's terminal
    os.dup2(log.fileno(), 2)
    import casadi, hypothesis, numpy, pytest, sympy  # noqa: E401, F401  (the heavy imports, once)

    _purge()
    where = Path(importlib.import_module("symbolic").__file__).resolve()
    if Path(ws).resolve() not in where.parents:
        conn.send({"error": f"symbolic imported from {where}, not from the workspace {ws}"})
        return
    w = Worker(Path(ws), Path(cache), before)
    conn.send(w.prepare())
    while True:
        req = conn.recv()
        if req is None:
            return
        path, mutated = req
        target = Path(ws) / path
        orig = target.read_text()
        try:
            target.write_text(mutated)
            out = w.run(path, unchanged)
        except Exception as exc:  # the worker's own failure, not the mutant's: say so
            out = {"error": f"worker failed on {path}: {_one_line(exc)}"}
        finally:
            target.write_text(orig)
        conn.send(out)
