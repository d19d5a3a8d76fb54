"""`python -m validation.formal.sweep`: every float32 |psi| <= PSI_MAX through the sin/cos helper, both spellings.

    python -m validation.formal.sweep [--generated DIR] [--jobs J] [--chunks N] [--slice]

The float32 Eva proof reads the helper of ``codegen/sincos.py`` with its
``__FRAMAC__`` branches: range compares, and clamps of the reduced argument
r, rl and of the results that Eva cannot relate to psi by intervals. The
proof covers the compiled code only if those branches change nothing, i.e.
if both spellings give the same bits for every input the API lets through
(|psi| <= PSI_MAX). This command checks that for every one of them, about
2.35e9 float32 values with both signs, and also that each result is within
``codegen.sincos.ULP_BOUND`` ulps of double libm. Exit 0 if no value
differs and the bound holds, 1 otherwise, 2 on bad arguments; Ctrl-C stops
(130), reporting the chunks that finished. ``--slice`` runs CI's fixed
slice instead (the edges and 2^21 seeded values; tests/generated_c/test_sincos.py).
"""

from __future__ import annotations

import argparse
import re
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from codegen.paths import DEFAULT_OUT
from codegen.precision import FLOAT32
from codegen.sincos import PSI_LIMIT, ULP_BOUND
from symbolic import cli

__all__ = ["DRIVER", "SweepResult", "helper_text", "build_sweep", "run_slice", "run_sweep", "main"]

DRIVER = Path(__file__).resolve().parent / "csrc" / "sincos_sweep.c"
NAME = "uuv_dsmc_f32_sincos"
#: The Makefile's host flags that matter here (no FMA contraction: the helper's fmaf are its only fused
#: operations; -O2 as built), and its warnings as errors.
FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror")
#: Bit pattern of PSI_MAX as a float32: the sweep walks [0, TOP] and the same with the sign bit set.
TOP = int(np.float32(PSI_LIMIT).view(np.uint32))


@dataclass(frozen=True)
class SweepResult:
    n: int  # values checked
    differ: int  # values where the two spellings differ (or sin(-0) is not -0)
    libm_bad: int  # values beyond PSI_MAX where the helper is not libm
    max_s: float  # largest sin error [float32 ulp] against double libm, and where
    worst_s: float
    max_c: float
    worst_c: float
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.differ == 0 and self.libm_bad == 0 and self.max_s <= ULP_BOUND and self.max_c <= ULP_BOUND

    @classmethod
    def parse(cls, line: str, seconds: float = 0.0) -> SweepResult:
        n, differ, libm_bad, max_s, worst_s, max_c, worst_c = line.split()
        return cls(
            int(n),
            int(differ),
            int(libm_bad),
            float(max_s),
            float.fromhex(worst_s),
            float(max_c),
            float.fromhex(worst_c),
            seconds,
        )

    def merged(self, other: SweepResult) -> SweepResult:
        s = max((self.max_s, self.worst_s), (other.max_s, other.worst_s))
        c = max((self.max_c, self.worst_c), (other.max_c, other.worst_c))
        return SweepResult(
            self.n + other.n,
            self.differ + other.differ,
            self.libm_bad + other.libm_bad,
            s[0],
            s[1],
            c[0],
            c[1],
            self.seconds + other.seconds,
        )

    def summary(self) -> str:
        return (
            f"{self.n:,} values: {self.differ} where the __FRAMAC__ spelling differs, {self.libm_bad} beyond "
            f"PSI_MAX not libm's; max error sin {self.max_s:.3f} ulp (x = {_hex(self.worst_s)}), "
            f"cos {self.max_c:.3f} ulp (x = {_hex(self.worst_c)}), bound {ULP_BOUND}"
        )


def _hex(x: float) -> str:
    """A float32 value in C's hex notation, without the double's trailing zeros (0x1.2d9deep+1)."""
    return re.sub(r"\.?0+p", "p", x.hex())


def helper_text(c_text: str, framac: bool) -> str:
    """The helper from the generated float32 C, its __FRAMAC__ branches on or off, renamed sc_fc or sc_cc."""
    m = re.search(
        rf"^#if defined\(__GNUC__\) && defined\(__OPTIMIZE__\).*?^static inline void {NAME}\(.*?^\}}\n",
        c_text,
        re.M | re.S,
    )
    if m is None:
        raise ValueError(f"{NAME} not found in the generated float32 C")
    text = m.group(0).replace("#ifdef __FRAMAC__", "#if 1" if framac else "#if 0")
    return text.replace(NAME, "sc_fc" if framac else "sc_cc")


def build_sweep(source_dir: Path, build_dir: Path) -> Path:
    """The sweep executable for the helper in the float32 C of ``source_dir`` (RuntimeError if it does not build)."""
    build_dir.mkdir(parents=True, exist_ok=True)
    c_text = (Path(source_dir) / FLOAT32.source).read_text()
    header = build_dir / "sincos_helpers.h"
    header.write_text(f"#define LIM {PSI_LIMIT!r}f\n" + helper_text(c_text, False) + helper_text(c_text, True))
    exe = build_dir / "sincos_sweep"
    cmd = ["gcc", *FLAGS, f"-I{build_dir}", str(DRIVER), "-o", str(exe), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"sweep build failed ({' '.join(cmd)}):\n{proc.stderr[-2000:]}")
    return exe


def run_slice(exe: Path, dump: Path | None = None) -> SweepResult:
    """CI's fixed slice (edges and 2^21 seeded values); ``dump`` receives x, sin, cos of each as uint32."""
    t0 = time.perf_counter()
    proc = subprocess.run(
        [str(exe), "slice", *([str(dump)] if dump else [])], capture_output=True, text=True, check=True
    )
    return SweepResult.parse(proc.stdout, time.perf_counter() - t0)


def _chunks(n: int) -> list[tuple[int, int]]:
    edges = np.linspace(0, TOP + 1, n + 1).astype(np.int64)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]


def run_sweep(exe: Path, jobs: int = 2, chunks: int = 32, progress=print) -> tuple[SweepResult, int]:
    """Every float32 |x| <= PSI_MAX in ``chunks`` bit ranges, ``jobs`` processes at a time:
    (merged result, chunks done).

    On Ctrl-C the running processes are stopped and the finished chunks returned (the caller says so).
    """
    todo = _chunks(chunks)
    total, done = None, 0
    running: list[tuple[subprocess.Popen, float]] = []
    t0 = time.perf_counter()
    try:
        while todo or running:
            while todo and len(running) < jobs:
                lo, hi = todo.pop(0)
                running.append(
                    (
                        subprocess.Popen([str(exe), "range", str(lo), str(hi)], stdout=subprocess.PIPE, text=True),
                        time.perf_counter(),
                    )
                )
            proc, started = running.pop(0)
            out, _ = proc.communicate()
            if proc.returncode == -signal.SIGINT:  # a terminal's Ctrl-C reached the chunk's process first
                raise KeyboardInterrupt
            if proc.returncode != 0:
                raise RuntimeError(f"sweep chunk failed (exit {proc.returncode})")
            part = SweepResult.parse(out, time.perf_counter() - started)
            total = part if total is None else total.merged(part)
            done += 1
            elapsed = time.perf_counter() - t0
            eta = elapsed / done * (done + len(todo) + len(running)) - elapsed
            progress(f"  {done}/{chunks} chunks, {total.n:,} values, {total.n / elapsed:,.0f}/s, ETA {eta:.0f} s")
    except KeyboardInterrupt:
        for proc, _ in running:
            proc.kill()
            proc.wait()
        raise
    assert total is not None
    return total, done


def _positive(lo: int, hi: int):
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer in [{lo}, {hi}], got {text!r}") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"must be in [{lo}, {hi}], got {n}")
        return n

    return parse


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.formal.sweep", __doc__.splitlines()[0])
    cli.add_generated_argument(ap, DEFAULT_OUT, "the generated C whose float32 sin/cos helper is swept")
    ap.add_argument("--jobs", type=_positive(1, 64), default=2, help="processes at once, 1 to 64 (default 2)")
    ap.add_argument(
        "--chunks", type=_positive(1, 4096), default=32, help="bit ranges the sweep is cut into (default 32)"
    )
    ap.add_argument("--slice", action="store_true", help="CI's fixed slice (edges, 2^21 seeded values) instead")
    args = ap.parse_args(argv)
    source = cli.generated_folder(args.generated, [FLOAT32.source], ap)
    with tempfile.TemporaryDirectory(prefix="uuv_dsmc_sweep_") as tmp:
        try:
            exe = build_sweep(source, Path(tmp))
        except (RuntimeError, ValueError, OSError) as exc:
            raise cli.UsageError(str(exc)) from None
        what = "the slice" if args.slice else f"every float32 |x| <= {PSI_LIMIT:g} (both signs), {args.jobs} jobs"
        print(f"== sin/cos helper of {source / FLOAT32.source}: {what} ==", flush=True)
        t0 = time.perf_counter()
        try:
            if args.slice:
                res = run_slice(exe)
            else:
                res, _ = run_sweep(exe, args.jobs, args.chunks, progress=lambda s: print(s, flush=True))
        except KeyboardInterrupt:
            print("\ninterrupted: no result (the chunks above finished)", file=sys.stderr)
            return cli.Exit.INTERRUPTED
        except (RuntimeError, OSError, subprocess.CalledProcessError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return cli.Exit.FAILED
    print(f"{res.summary()}; {time.perf_counter() - t0:.1f} s wall")
    print("RESULT: " + ("the __FRAMAC__ clamps change nothing and the bound holds" if res.ok else "FAILED"))
    return cli.Exit.OK if res.ok else cli.Exit.FAILED


if __name__ == "__main__":
    sys.exit(main())
