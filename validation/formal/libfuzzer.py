"""libFuzzer on each precision's C API (clang, -fsanitize=fuzzer,address,undefined),
and gcov branch coverage of its corpus.

The target (csrc/libfuzzer.c) checks the API's promises after every call and
aborts on a broken one, which libFuzzer reports with the input that did it.
Coverage: the corpus libFuzzer kept is replayed through the same target built
with gcc --coverage (no libFuzzer, no sanitizers), and ``gcov -b`` counts the
branches of the API and of the generated step that were taken.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from codegen.precision import FLOAT32, by_prefix
from symbolic.config import Config
from symbolic.signals import controller_state
from validation.host.build import BuildError
from validation.host.state_header import write_state_header

__all__ = ["TARGET", "FuzzResult", "Coverage", "max_len", "build_target", "run_target", "branch_coverage"]

TARGET = Path(__file__).resolve().parent / "csrc" / "libfuzzer.c"
# -ffp-contract=off as for every host build (validation.host.build.HOST_FLAGS): the roundings of CasADi's VM.
_FLAGS = ("-std=c99", "-g", "-ffp-contract=off")
_SANITIZE = ("-O1", "-fsanitize=fuzzer,address,undefined", "-fno-sanitize-recover=undefined")
MAX_LEN = 200  # 20 values of 9 bytes and a flags byte, with room to spare (the paper's law: 5 state entries)


def max_len(cfg: Config | None = None) -> int:
    """libFuzzer's -max_len for ``cfg``: 13 inputs, the state's entries and tau_last, 9 bytes each, a flags byte,
    and the 19 bytes of room the paper law's 200 had."""
    return max(MAX_LEN, 9 * (13 + len(controller_state(cfg or Config())) + 2) + 1 + 19)


#: What the target prints at exit: calls of ctl_step, those inside the domain, accepted steps.
_COUNTS = re.compile(r"fuzz counts: calls (\d+) inside (\d+) accepted (\d+)")


def _sources(source_dir: Path, prefix: str) -> list[str]:
    p = by_prefix(prefix)
    return [str(Path(source_dir) / p.api_source), str(Path(source_dir) / p.source)]


def _define(prefix: str) -> list[str]:
    return ["-DFUZZ_F32"] if by_prefix(prefix) == FLOAT32 else []


def build_target(prefix: str, source_dir: Path, build_dir: Path, cfg: Config | None = None) -> Path:
    """The libFuzzer executable of one precision of the export of ``cfg`` (default configuration) in ``source_dir``
    (BuildError without clang or libclang-rt, or when the export's state is not ``cfg``'s)."""
    clang = shutil.which("clang")
    if clang is None:
        raise BuildError("clang not found (Debian: apt-get install clang libclang-rt-14-dev)")
    build_dir.mkdir(parents=True, exist_ok=True)
    write_state_header(cfg or Config(), build_dir)
    exe = build_dir / f"libfuzzer_{prefix}"
    cmd = [
        clang,
        *_FLAGS,
        *_SANITIZE,
        *_define(prefix),
        f"-I{build_dir}",
        f"-I{source_dir}",
        str(TARGET),
        *_sources(source_dir, prefix),
        "-lm",
        "-o",
        str(exe),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"libFuzzer build failed ({' '.join(cmd)}):\n{proc.stderr[-2000:]}")
    return exe


@dataclass(frozen=True)
class FuzzResult:
    prefix: str
    runs: int
    seconds: float
    returncode: int
    corpus: Path
    log: str

    @property
    def clean(self) -> bool:
        return self.returncode == 0 and "ERROR:" not in self.log and "promise broken" not in self.log

    @property
    def rate(self) -> float:
        return self.runs / self.seconds if self.seconds > 0 else float("nan")

    @property
    def counts(self) -> tuple[int, int, int]:
        """(calls of ctl_step, calls inside the domain, accepted steps), from the target's last report."""
        found = _COUNTS.findall(self.log)
        return tuple(map(int, found[-1])) if found else (0, 0, 0)  # type: ignore[return-value]

    def problem(self) -> str:
        lines = [ln for ln in self.log.splitlines() if "promise broken" in ln or "ERROR" in ln or "runtime error" in ln]
        return "; ".join(lines[:3]) or self.log[-500:]


def run_target(
    exe: Path, prefix: str, runs: int, seed: int, corpus: Path, timeout: float = 3600.0, cfg: Config | None = None
) -> FuzzResult:
    """``runs`` executions from ``seed``, growing the corpus folder; crash inputs land next to it."""
    corpus.mkdir(parents=True, exist_ok=True)
    cmd = [
        str(exe),
        f"-runs={runs}",
        f"-seed={seed}",
        f"-max_len={max_len(cfg)}",
        "-print_final_stats=1",
        f"-artifact_prefix={corpus.parent}/crash-{prefix}-",
        str(corpus),
    ]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    seconds = time.perf_counter() - t0
    log = proc.stdout + proc.stderr
    m = re.search(r"stat::number_of_executed_units:\s*(\d+)", log)
    done = int(m.group(1)) if m else 0
    return FuzzResult(prefix, done, seconds, proc.returncode, corpus, log)


@dataclass(frozen=True)
class Coverage:
    file: str
    branches: int
    taken: int  # taken at least once
    never_taken_lines: list[int]

    @property
    def percent(self) -> float:
        return 100.0 * self.taken / self.branches if self.branches else 100.0


def branch_coverage(
    prefix: str, source_dir: Path, corpus: Path, build_dir: Path, cfg: Config | None = None
) -> list[Coverage]:
    """gcov branch coverage of PREFIX_api.c and PREFIX.c over the corpus (gcc --coverage replay build)."""
    gcc, gcov = shutil.which("gcc"), shutil.which("gcov")
    if gcc is None or gcov is None:
        raise BuildError("gcc/gcov not found")
    work = build_dir / f"gcov_{prefix}"
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    srcs = []
    for s in [*_sources(source_dir, prefix), str(TARGET)]:
        dst = work / Path(s).name
        shutil.copy(s, dst)
        srcs.append(dst.name)
    for h in Path(source_dir).glob("*.h"):
        shutil.copy(h, work / h.name)
    write_state_header(cfg or Config(), work)
    exe = work / "replay"
    # One object per source, so that the notes are NAME.gcno whatever gcc names a linked build's.
    for src in srcs:
        cmd = [
            gcc,
            *_FLAGS,
            "-O0",
            "--coverage",
            "-DREPLAY_MAIN",
            *_define(prefix),
            "-I.",
            "-c",
            src,
            "-o",
            Path(src).with_suffix(".o").name,
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
        if proc.returncode != 0:
            raise BuildError(f"coverage build failed:\n{proc.stderr[-2000:]}")
    objs = [Path(s).with_suffix(".o").name for s in srcs]
    subprocess.run([gcc, "--coverage", *objs, "-lm", "-o", exe.name], cwd=work, capture_output=True, check=True)
    files = sorted(str(p.resolve()) for p in Path(corpus).iterdir() if p.is_file())
    for i in range(0, len(files), 500):  # a bounded command line
        subprocess.run([str(exe), *files[i : i + 500]], cwd=work, capture_output=True, check=True)
    out = []
    for name in (by_prefix(prefix).api_source, by_prefix(prefix).source):
        subprocess.run([gcov, "-b", "-c", name], cwd=work, capture_output=True, text=True, check=True)
        text = (work / f"{name}.gcov").read_text()
        total = taken = 0
        never: list[int] = []
        line_no = 0
        called = True
        for ln in text.splitlines():
            f = re.match(r"function (\S+) called (\d+)", ln)
            if f:
                # only the functions the API runs: the generated file also holds rhs and step, which it never calls
                called = int(f.group(2)) > 0
                continue
            m = re.match(r"\s*[-#=0-9*]+:\s*(\d+):", ln)
            if m:
                line_no = int(m.group(1))
                continue
            b = re.match(r"branch\s+\d+ (taken (\d+)|never executed)", ln)
            if b and called:
                total += 1
                if b.group(2) is not None and int(b.group(2)) > 0:
                    taken += 1
                elif not never or never[-1] != line_no:
                    never.append(line_no)
        out.append(Coverage(name, total, taken, never))
    return out
