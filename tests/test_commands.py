"""One command shape over every entry point: the same exit codes (symbolic.cli.Exit), the same answer to a bad flag
and to Ctrl-C, and uuv-dsmc's table naming them all.

- every ``python -m`` entry point of the packages is in :data:`validation.console.COMMANDS`, and runs its main;
- a bad flag: exit 2, one line on stderr, no traceback (through ``python -m``, and through ``uuv-dsmc``);
- a real SIGINT to the long-running ones, sent to the process group as a terminal's Ctrl-C is: exit 130, no
  traceback, nothing half-written in their outputs, no temporary folder and no child process left behind.

The commands of the last part run four at a time (their outputs are separate folders) and are stopped two to five
seconds into their work; the file takes about 40 s of CPU, most of it Python importing the commands.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import pickle
import signal
import subprocess
import sys
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from codegen.paths import GENERATED
from symbolic.cli import Exit
from validation.console import COMMANDS
from validation.console import main as uuv_dsmc

ROOT = Path(__file__).resolve().parent.parent
BY_MODULE = {c.module: c for c in COMMANDS}


def _entry_points() -> set[str]:
    """Every module ``python -m`` runs: packages with a __main__.py, modules with a ``__name__ == "__main__"`` block."""
    found = set()
    for top in ("symbolic", "codegen", "validation"):
        for path in (ROOT / top).rglob("*.py"):
            if "__pycache__" in path.parts or "csrc" in path.parts:
                continue
            parts = path.relative_to(ROOT).with_suffix("").parts
            if path.name == "__main__.py":
                found.add(".".join(parts[:-1]))
            elif 'if __name__ == "__main__":' in path.read_text():
                found.add(".".join(parts))
    return found - {"validation.console"}  # the dispatcher itself


def test_uuv_dsmc_names_every_entry_point_once():
    assert len({c.name for c in COMMANDS}) == len({c.module for c in COMMANDS}) == len(COMMANDS)
    assert set(BY_MODULE) == _entry_points()


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c.name)
def test_each_subcommand_runs_the_main_of_its_python_m_form(command):
    spec = importlib.util.find_spec(command.module)
    runs = command.module + (".__main__" if spec.submodule_search_locations is not None else "")
    module, _, function = command.main.partition(":")
    assert importlib.import_module(runs).main is getattr(importlib.import_module(module), function)


def _clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return {**env, "PYTHONPATH": str(ROOT), **extra}


#: What a command needs besides the bad flag, so that the bad flag is what it refuses.
REQUIRED = {"validation.tune.floor": ["--tuned", "tuned.toml"]}


@pytest.fixture(scope="module")
def bad_flag_runs() -> dict[str, subprocess.CompletedProcess]:
    """``python -m MODULE --no-such-flag`` for every entry point, two at a time (importing is most of their cost)."""

    def run(module: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", module, *REQUIRED.get(module, []), "--no-such-flag"],
            cwd=ROOT,
            env=_clean_env(),
            capture_output=True,
            text=True,
            timeout=120,
        )

    with ThreadPoolExecutor(2) as ex:
        return dict(zip(BY_MODULE, ex.map(run, BY_MODULE)))


@pytest.mark.parametrize("module", BY_MODULE)
def test_a_bad_flag_is_exit_2_with_one_line(module, bad_flag_runs):
    proc = bad_flag_runs[module]
    assert proc.returncode == Exit.USAGE, proc.stderr
    assert proc.stdout == "" and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.startswith(f"python -m {module}: error: unrecognized arguments: --no-such-flag")


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c.name)
def test_a_bad_flag_through_uuv_dsmc_names_the_subcommand(command, capsys):
    assert uuv_dsmc([command.name, *REQUIRED.get(command.module, []), "--no-such-flag"]) == Exit.USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"uuv-dsmc {command.name}: error: unrecognized arguments")


def test_uuv_dsmc_help_lists_every_command_and_refuses_an_unknown_one(capsys):
    assert uuv_dsmc(["--help"]) == Exit.OK
    out = capsys.readouterr().out
    for c in COMMANDS:
        assert f"  {c.name} " in out and f"python -m {c.module}\n" in out
    assert uuv_dsmc(["frobnicate"]) == Exit.USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown command 'frobnicate'" in err
    assert uuv_dsmc([]) == Exit.USAGE  # no command: the help on stderr
    assert "usage: uuv-dsmc" in capsys.readouterr().err


# --- Ctrl-C ----------------------------------------------------------------------------------------------------------

#: Runs MODULE as ``python -m`` does (runpy), after importing it once: the signal is meant for the work, not for
#: Python's first second of imports (a Ctrl-C there is Python's own: a traceback, and death by SIGINT).
#: Runs a command as a terminal's foreground job would: with Python's own Ctrl-C handler, even where pytest itself
#: was started in the background of a non-interactive shell (SIGINT ignored there, and SIG_IGN is inherited).
LAUNCHER = """
import importlib, importlib.util, pathlib, runpy, signal, sys, warnings
signal.signal(signal.SIGINT, signal.default_int_handler)
warnings.filterwarnings("ignore", "'.*' found in sys.modules", RuntimeWarning)  # runpy: imported above on purpose
module, ready = sys.argv[1], sys.argv[2]
spec = importlib.util.find_spec(module)
importlib.import_module(module + (".__main__" if spec.submodule_search_locations is not None else ""))
pathlib.Path(ready).touch()
sys.argv = [module, *sys.argv[3:]]
runpy.run_module(module, run_name="__main__", alter_sys=True)
"""

TUNE_SPEC = """
[campaign]
duration = 600.0
[tune]
training_runs = 4
validation_runs = 4
popsize = 4
budget = 8
"""


@dataclass(frozen=True)
class Interrupted:
    """A long-running invocation, stopped ``after`` seconds into its work (its imports done)."""

    module: str
    argv: tuple[str, ...]  # OUT: a fresh folder for the command's outputs
    after: float = 2.0


#: Cheap invocations that run far longer than ``after`` (the work each is stopped in is in the comment).
INTERRUPTED = (
    Interrupted("symbolic.prove", ("--report", "OUT/report.md")),  # the chain (~20 s)
    Interrupted("validation", ("--out", "OUT/gen", "--samples", "100")),  # export, build, closed loop (~40 s)
    Interrupted("validation.reproduce", ("--scenario", "sinusoid", "--out", "OUT")),  # 2 runs with cross-check
    Interrupted("validation.pil", ()),  # build and QEMU (~20 s)
    Interrupted("validation.target.trace", ("--rows", "50", "--plot", "OUT/cycles.png")),  # QEMU's trace
    Interrupted("validation.fuzz", ("--steps", "100000000")),  # builds, then a minute of fuzzing
    Interrupted(
        "validation.formal", ("--precision", "double", "--analysis", "domain", "--libfuzzer-runs", "0", "--out", "OUT")
    ),  # Frama-C/Eva (~1 min)
    Interrupted("validation.formal.sweep", ()),  # builds, then a minute of the sweep's processes
    Interrupted("validation.fmu", ("--plot", "OUT")),  # the FMU's build and checks (~30 s)
    Interrupted(
        "validation.campaign",
        ("--runs", "100000", "--workers", "1", "--chunk-size", "5", "--out", "OUT", "--no-progress"),
        after=5.0,
    ),  # cluster start, then chunks
    Interrupted("validation.campaign.bench", ("--runs", "20000", "--skip-scaling")),  # cluster, runs
    Interrupted("validation.tune", ("--spec", "OUT/spec.toml", "--workers", "1", "--out", "OUT"), after=4.0),
    Interrupted(
        "validation.tune.floor", ("--tuned", str(ROOT / "docs" / "tune" / "paper" / "tuned.toml"), "--workers", "1")
    ),  # held-out runs
    Interrupted("validation.bench", ("--quick", "--no-prove", "--out", "OUT")),  # builds and timings
    Interrupted("validation.forward", ("--runs", "40", "--out", "OUT", "--no-progress")),  # builds, then the runs
    Interrupted("validation.delay", ("--runs", "20", "--out", "OUT")),  # builds, then the cells' runs
    # builds and QEMU's traces: ~10 s idle (one --n alone finished within the 2 s on an idle machine)
    Interrupted("validation.delay.cycles", ("--rows", "50", "--n", "1", "2", "10")),
    # the workers' copies, reference export and baseline tests (minutes); the template's mutants need no cosmic-ray
    Interrupted("validation.mutation", ("--files", "template", "--no-before", "--workers", "1", "--out", "OUT")),
)


@dataclass
class Stopped:
    returncode: int | None
    stdout: str
    stderr: str
    out: Path
    tmp: Path
    left_running: list[int] = field(default_factory=list)


def _group_members(pgid: int) -> list[int]:
    """Processes still in the process group ``pgid`` (zombies excluded)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


def _interrupt(case: Interrupted, base: Path) -> Stopped:
    folder = base / case.module.replace(".", "_")
    out, tmp = folder / "out", folder / "tmp"
    out.mkdir(parents=True)
    tmp.mkdir()
    (out / "spec.toml").write_text(TUNE_SPEC)
    ready = folder / "ready"
    argv = [a.replace("OUT", str(out)) for a in case.argv]
    env = _clean_env(TMPDIR=str(tmp), UUV_DSMC_CACHE=str(folder / "cache"), MPLBACKEND="Agg")
    proc = subprocess.Popen(
        [sys.executable, "-c", LAUNCHER, case.module, str(ready), *argv],
        cwd=folder,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    left: list[int] = []
    try:
        t0 = time.monotonic()
        while not ready.exists() and proc.poll() is None and time.monotonic() - t0 < 120:
            time.sleep(0.05)
        time.sleep(case.after)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole foreground group
        stdout, stderr = proc.communicate(timeout=120)
        deadline = time.monotonic() + 20  # a cluster's workers, a compiler: they stop on their own, a moment later
        while (left := _group_members(proc.pid)) and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        if proc.poll() is None or _group_members(proc.pid):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()
    return Stopped(proc.returncode, stdout, stderr, out, tmp, left)


@pytest.fixture(scope="module")
def stopped(tmp_path_factory) -> dict[str, Stopped]:
    base = tmp_path_factory.mktemp("interrupted")
    with ThreadPoolExecutor(4) as ex:
        return dict(zip((c.module for c in INTERRUPTED), ex.map(lambda c: _interrupt(c, base), INTERRUPTED)))


def _whole(path: Path) -> bool:
    """Whether ``path`` is a complete file of its kind (what can be checked from the file alone)."""
    data = path.read_bytes()
    if path.suffix == ".png":
        return data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(b"IEND\xaeB`\x82")
    if path.suffix in (".fmu", ".zip"):
        return zipfile.is_zipfile(path) and zipfile.ZipFile(path).testzip() is None
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        return pq.read_table(path).num_rows > 0
    if path.suffix == ".json":
        json.loads(data)
        return True
    if path.suffix == ".pkl":
        pickle.loads(data)
        return True
    if path.parent.name == "gen":  # an export: exactly the committed C (default configuration)
        return data == (GENERATED / path.name).read_bytes()
    return True  # text: written whole by symbolic.cli (tests/symbolic/test_cli.py)


def test_the_interrupted_list_is_the_long_running_commands():
    """Every entry point is stopped here but the four that finish within about a second of their imports."""
    assert set(BY_MODULE) - {c.module for c in INTERRUPTED} == {
        "codegen.export",
        "codegen.fmu",
        "symbolic.config_doc",
        "validation.vehicle_fmu",
    }


@pytest.mark.parametrize("case", INTERRUPTED, ids=lambda c: c.module)
def test_ctrl_c_is_exit_130_and_leaves_nothing_half_written(case, stopped):
    s = stopped[case.module]
    assert s.returncode == Exit.INTERRUPTED, f"exit {s.returncode}\n{s.stderr[-3000:]}"
    assert "Traceback" not in s.stderr, s.stderr[-3000:]
    assert "interrupted" in s.stderr
    files = [p for p in s.out.rglob("*") if p.is_file() and p.name != "spec.toml"]
    partial = [p.name for p in files if p.name.startswith(".") or ".part" in p.name or p.suffix == ".tmp"]
    assert not partial, partial
    assert all(_whole(p) for p in files), [p.name for p in files if not _whole(p)]
    gen = {p.name for p in files if p.parent.name == "gen"}
    assert gen in (set(), {p.name for p in GENERATED.iterdir() if p.is_file()}), "a half-written export"
    assert not [p.name for p in s.tmp.iterdir() if p.name.startswith("uuv")], "a temporary folder was left"
    assert not s.left_running, f"processes left running: {s.left_running}"
