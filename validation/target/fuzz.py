"""The API fuzz loop (``csrc/fuzz/api_fuzz.c``) on the host, under AddressSanitizer + UBSan and under MemorySanitizer.

    python -m validation.fuzz [--steps N] [--seed N] [--config FILE.toml]

The loop checks the API's contract itself (see the C file's header) and
exits 1 at the first violation; the sanitizers abort on the first memory
error or undefined behaviour (``-fno-sanitize-recover=all``). The second
build, with clang's MemorySanitizer, reports a read of a value never
written that decides a branch or reaches the output: the one fault class
the first build cannot see (an element of the law's input vector left
unset passed every other test, holding 0 by chance: docs/mutation/survivors.md).
Without clang the command says so and runs the first build only.
``--config FILE.toml`` exports that configuration (its controller state,
status bits and error-path contract; e.g. ``[options] forward = true``,
``delay_steps = 2``) and fuzzes it instead of the committed C.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from codegen.export import source_folder
from codegen.precision import PRECISIONS
from symbolic import cli
from symbolic.config import Config
from validation.host.build import BuildError, find_compiler
from validation.host.sil import GENERATED
from validation.host.state_header import write_state_header

__all__ = ["FUZZ_SOURCE", "SANITIZE", "MSAN", "FuzzRun", "build_fuzzer", "run_fuzzer", "main"]

FUZZ_SOURCE = Path(__file__).resolve().parent / "csrc" / "fuzz" / "api_fuzz.c"
SOURCES = tuple(name for p in PRECISIONS for name in p.sources)
SANITIZE = ("-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer")
# Origins: the report names where the unset value came from (the API's input vector, not the law).
MSAN = ("-fsanitize=memory", "-fsanitize-memory-track-origins=2", "-fno-omit-frame-pointer")
# -O1 -g: sanitizer reports with lines; -ffp-contract=off as the SIL builds.
FLAGS = ("-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off")

_SANITIZER_REPORT = re.compile(
    r"runtime error:|AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|MemorySanitizer"
)
_SUMMARY = re.compile(
    r"^(\w+): steps (\d+) accepted (\d+) err_input (\d+) err_numeric (\d+) "
    r"saturated (\d+) singular_guard (\d+) nulls (\d+)$",
    re.M,
)


@dataclass(frozen=True)
class FuzzRun:
    returncode: int
    stdout: str
    stderr: str

    @property
    def sanitizer_report(self) -> bool:
        return bool(_SANITIZER_REPORT.search(self.stderr))

    @property
    def counts(self) -> dict[str, dict[str, int]]:
        """prefix -> {steps, accepted, err_input, err_numeric, saturated, singular_guard, nulls}."""
        keys = ("steps", "accepted", "err_input", "err_numeric", "saturated", "singular_guard", "nulls")
        return {m[0]: dict(zip(keys, map(int, m[1:]))) for m in _SUMMARY.findall(self.stdout)}


def build_fuzzer(
    build_dir: Path,
    source_dir: Path = GENERATED,
    sanitize: bool = True,
    memory: bool = False,
    cfg: Config | None = None,
) -> Path:
    """Compile the fuzz loop with the API sources of ``source_dir`` (the export of ``cfg``, default configuration)
    into ``build_dir/api_fuzz``.

    ``memory``: with clang's MemorySanitizer instead (``build_dir/api_fuzz_msan``; BuildError without clang).
    """
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    write_state_header(cfg or Config(), build_dir)
    if memory:
        cc = shutil.which("clang")
        if cc is None:
            raise BuildError("MemorySanitizer needs clang (Debian: apt-get install clang libclang-rt-14-dev)")
        exe, flags = build_dir / "api_fuzz_msan", MSAN
    else:
        cc, exe, flags = find_compiler(), build_dir / "api_fuzz", SANITIZE if sanitize else ()
    cmd = [
        cc,
        *FLAGS,
        *flags,
        f"-I{build_dir}",
        f"-I{source_dir}",
        str(FUZZ_SOURCE),
        *(str(Path(source_dir) / s) for s in SOURCES),
        "-lm",
        "-o",
        str(exe),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"fuzz build failed ({shlex.join(cmd)}):\n{proc.stderr.strip()}")
    return exe


def run_fuzzer(exe: Path, steps: int, seed: int, timeout: float = 120.0, selftest: str | None = None) -> FuzzRun:
    """Run the loop; ``selftest`` ('selftest-asan', 'selftest-ubsan', 'selftest-msan') runs a deliberate bug instead."""
    # detect_leaks: the loop allocates nothing, so any leak report is real;
    # abort_on_error=0: exit with a status instead of a core dump.
    env = dict(
        os.environ,
        ASAN_OPTIONS="detect_leaks=1:abort_on_error=0",
        UBSAN_OPTIONS="print_stacktrace=1",
        MSAN_OPTIONS="abort_on_error=0",
    )
    cmd = [str(exe), str(steps), str(seed), *([selftest] if selftest else [])]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    return FuzzRun(proc.returncode, proc.stdout, proc.stderr)


#: Bounds of --steps (per precision): about 0.35 us per step and precision
#: with the sanitizers, so 10^8 steps take about a minute.
MAX_STEPS = 100_000_000
#: The C loop reads the seed with strtoull.
MAX_SEED = 2**64 - 1


def _timeout(steps: int) -> float:
    """Seconds allowed for a run of ``steps`` per precision: 120 s, or 20 us per step for long runs."""
    return max(120.0, 2e-5 * steps)


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.fuzz", __doc__.splitlines()[0])
    ap.add_argument(
        "--steps",
        type=int,
        default=200_000,
        help=f"random API calls per precision, 1 to {MAX_STEPS:,} (default 200,000)",
    )
    ap.add_argument(
        "--seed", type=int, default=20150622, help="seed of the loop's generator, 0 to 2^64-1 (default 20150622)"
    )
    cli.add_config_arguments(ap, help="configuration to export and fuzz (default: the committed C of the paper's)")
    args = ap.parse_args(argv)
    if not 1 <= args.steps <= MAX_STEPS:
        ap.error(f"--steps {args.steps}: must be in [1, {MAX_STEPS}] (API calls per precision)")
    if not 0 <= args.seed <= MAX_SEED:
        ap.error(f"--seed {args.seed}: must be in [0, 2^64-1]")
    timeout = _timeout(args.steps)
    cfg = cli.configuration(args)
    status = cli.Exit.OK
    with tempfile.TemporaryDirectory(prefix="uuv_dsmc_fuzz_") as tmp:
        source = source_folder(cfg, GENERATED, GENERATED, Path(tmp) / "generated")
        for memory, what in ((False, "AddressSanitizer + UBSan"), (True, "MemorySanitizer")):
            try:
                exe = build_fuzzer(Path(tmp), source, memory=memory, cfg=cfg)
            except BuildError as exc:
                if memory and shutil.which("clang") is None:
                    print(f"{what}: skipped ({exc})", file=sys.stderr)
                    continue
                raise cli.UsageError(str(exc)) from None
            print(f"{what}:", flush=True)
            try:
                run = run_fuzzer(exe, args.steps, args.seed, timeout=timeout)
            except subprocess.TimeoutExpired:
                print(
                    f"error: the fuzz loop ({what}) did not finish {args.steps} steps within {timeout:.0f} s",
                    file=sys.stderr,
                )
                return cli.Exit.FAILED
            sys.stdout.write(run.stdout)
            sys.stderr.write(run.stderr)
            sys.stdout.flush()
            # the loop exits 1 at a contract violation, a sanitizer with its own status: a check failed either way
            status = status or (cli.Exit.FAILED if run.returncode else cli.Exit.OK)
    return status
