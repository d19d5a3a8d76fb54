"""The executed instruction stream of the float32 ``ctl_step`` on the Cortex-M4F (QEMU), and its cycle estimate.

    python -m validation.target.trace [--rows N] [--build DIR] [--plot FILE.png] [--config FILE.toml]

This QEMU (7.2, Debian) has no TCG plugins, so the stream comes from its
debug log: ``-singlestep -d exec,nochain`` makes every translation block one
instruction and logs each execution with its address. ``csrc/pil/trace.c``
calls ``uuv_dsmc_f32_ctl_step`` once per input row from a single call site;
the addresses from its entry to the return to that call site are one call
(libm's sinf/cosf included). ``arm-none-eabi-objdump -d`` of the same image
decodes them, and :mod:`validation.target.cycles` prices them with the
Cortex-M4 TRM's timings. Inputs are the PIL's (``pil_inputs``): the recorded
closed-loop rows (mean and longest) and the edge rows (longest, stated apart).
The controller objects are built with ``M4F_FLAGS`` of ``generated/Makefile``,
as in the PIL. ``--config FILE.toml`` exports that configuration (e.g.
``[options] forward = true``, ``delay_steps = 2``) into the build folder and
traces its ctl_step over rows of its own whole state (:mod:`.pil_inputs`).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from codegen.export import source_folder
from codegen.precision import FLOAT32
from symbolic import cli
from symbolic.config import Config
from symbolic.guards import status_flag_names
from validation.host.sil import GENERATED
from .cycles import ASSUMPTIONS, P_NOMINAL, P_RANGE, CallCycles, Insn, parse_objdump, stream_cost
from .m4f import M4fError, Toolchain, ToolchainMissing, find_toolchain, makefile_flags
from .pil_harness import CSRC_PIL, LINK_FLAGS
from .pil_inputs import edge_inputs, recorded_inputs, write_inputs_c

__all__ = [
    "CLOCK_HZ",
    "ENTRY",
    "TraceImage",
    "CycleReport",
    "build_trace_image",
    "trace_image_of",
    "trace_calls",
    "cycle_report",
    "plot_cycles",
    "main",
]

#: The clock the issue sizes the part at (an STM32F4-class Cortex-M4F).
CLOCK_HZ = 168e6
ENTRY = FLOAT32.symbol("ctl_step")
_SOURCES = FLOAT32.sources


@dataclass(frozen=True)
class TraceImage:
    elf: Path
    entry: int  # address of ctl_step
    ret: int  # address after the call site in trace.c's main
    insns: dict[int, Insn]


def _objdump() -> str:
    tool = shutil.which("arm-none-eabi-objdump")
    if tool is None:
        raise ToolchainMissing(
            "the cycle estimate needs arm-none-eabi-objdump: install with `apt-get install gcc-arm-none-eabi`"
        )
    return tool


def build_trace_image(
    tc: Toolchain, rows: np.ndarray, build_dir: Path, generated: Path = GENERATED, n_flags: int = 4
) -> TraceImage:
    """trace.elf: csrc/pil/trace.c over ``rows`` (float32), the controller, startup.c; decoded with objdump."""
    build_dir = Path(build_dir)
    flags = makefile_flags(Path(generated) / "Makefile")
    inc = (f"-I{generated}", f"-I{CSRC_PIL}", f"-I{build_dir}")
    c_inputs, _ = write_inputs_c(rows, len(rows), build_dir, "float", n_flags)
    objs = [tc.compile(CSRC_PIL / n, build_dir / n.replace(".c", ".o"), flags + inc) for n in ("trace.c", "startup.c")]
    objs.append(tc.compile(c_inputs, build_dir / "pil_inputs.o", flags + inc))
    objs += [tc.compile(Path(generated) / n, build_dir / n.replace(".c", ".o"), flags + inc) for n in _SOURCES]
    elf = tc.link(
        objs,
        build_dir / "trace.elf",
        (*flags, *LINK_FLAGS, f"-T{CSRC_PIL / 'm4f.ld'}", "-nostdlib"),
        ("-lm", "-lc", "-lgcc"),
    )
    return trace_image_of(elf, ENTRY)


def trace_image_of(elf: Path, entry: str) -> TraceImage:
    """The :class:`TraceImage` of a linked harness whose ``main`` calls ``entry`` from exactly one site."""
    text = subprocess.run([_objdump(), "-d", str(elf)], capture_output=True, text=True, check=True).stdout
    insns = parse_objdump(text)
    m = re.search(rf"^([0-9a-f]+) <{entry}>:", text, re.M)
    main = re.search(r"^[0-9a-f]+ <main>:\n(.*?)(?:\n\n|\Z)", text, re.S | re.M)
    calls = re.findall(rf"^\s*([0-9a-f]+):.*\tbl\s+[0-9a-f]+ <{entry}>", main.group(1), re.M) if main else []
    if not m or len(calls) != 1:
        raise M4fError(f"{elf}: expected {entry} and one call of it in main, found {len(calls)} call sites")
    site = int(calls[0], 16)
    return TraceImage(elf, int(m.group(1), 16), site + insns[site].size, insns)


_EXEC = re.compile(rb"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/")


def trace_calls(
    tc: Toolchain,
    img: TraceImage,
    n_calls: int,
    timeout: float = 600.0,
    on_call: Callable[[list[Insn], int], None] | None = None,
) -> list[CallCycles]:
    """Run trace.elf in QEMU with one instruction per block, cut the logged addresses into calls, price each.

    ``on_call(stream, return_address)``, if given, sees every call's executed instructions (for the tests).
    """
    # one instruction per translation block, each block's execution logged: the executed addresses in order
    cmd = tc.qemu_command(img.elf, ("-singlestep", "-d", "exec,nochain", "-D", "/dev/stdout"))
    calls: list[CallCycles] = []
    current: list[Insn] | None = None
    t0 = time.perf_counter()
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            m = _EXEC.match(line)
            if not m:
                continue
            pc = int(m.group(1), 16) & ~1
            if current is None:
                if pc == img.entry:
                    current = [img.insns[pc]]
                continue
            if pc == img.ret:
                calls.append(stream_cost(current, pc))
                if on_call is not None:
                    on_call(current, pc)
                current = None
                continue
            ins = img.insns.get(pc)
            if ins is None:
                proc.kill()
                raise M4fError(f"executed address {pc:#x} is not in the disassembly of {img.elf}")
            current.append(ins)
            if time.perf_counter() - t0 > timeout:
                proc.kill()
                raise M4fError(f"the trace run took longer than {timeout:g} s")
        rc = proc.wait()
        err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    if rc != 0 or len(calls) != n_calls:
        raise M4fError(f"trace run: exit status {rc}, {len(calls)} of {n_calls} calls traced\n{err.strip()[-500:]}")
    return calls


@dataclass
class CycleReport:
    """Cycles per call of the float32 ctl_step: recorded rows and edge rows, at P = 1, 2, 3."""

    recorded: list[CallCycles]
    edge: list[CallCycles]
    edge_labels: tuple[str, ...]
    seconds: float = 0.0
    assumptions: tuple[str, ...] = ASSUMPTIONS

    def cycles(self, which: str = "recorded", p: int = P_NOMINAL, fp_pipelined: bool = False) -> np.ndarray:
        return np.array([c.at(p, fp_pipelined) for c in getattr(self, which)], dtype=float)

    @property
    def mean_fp_pipelined(self) -> float:
        """The optimistic variant: VLDR/VSTR pipelined as LDR/STR are (TRM 3.3.2 states it for LDR/STR only)."""
        return float(self.cycles(fp_pipelined=True).mean())

    @property
    def mean(self) -> float:
        return float(self.cycles().mean())

    @property
    def longest(self) -> float:
        return float(self.cycles().max())

    @property
    def literal_loads_mean(self) -> float:
        return float(np.mean([c.literal_loads for c in self.recorded]))

    @property
    def instructions_mean(self) -> float:
        return float(np.mean([c.instructions for c in self.recorded]))

    def by_kind(self) -> dict[str, float]:
        """Mean fixed cycles per call by instruction class over the recorded rows ('branch refills': their count)."""
        keys = sorted({k for c in self.recorded for k in c.by_kind})
        return {k: float(np.mean([c.by_kind.get(k, 0) for c in self.recorded])) for k in keys}

    def lines(self) -> list[str]:
        lo, hi = (self.cycles("recorded", p) for p in P_RANGE)
        e = self.cycles("edge")
        w = int(np.argmax(e)) if len(e) else 0
        us = 1e6 / CLOCK_HZ
        L = [
            "== float32 ctl_step on the Cortex-M4F: cycle estimate (TRM timings over the QEMU instruction trace) ==",
            f"  {len(self.recorded)} recorded closed-loop rows: mean {self.mean:.0f} cycles ({self.mean * us:.2f} us "
            f"at {CLOCK_HZ / 1e6:.0f} MHz), longest {self.longest:.0f} ({self.longest * us:.2f} us); "
            f"{self.instructions_mean:.0f} instructions a call",
            f"  pipeline refill P = {P_RANGE[0]}..{P_RANGE[1]}: mean {lo.mean():.0f}..{hi.mean():.0f}, "
            f"longest {lo.max():.0f}..{hi.max():.0f}",
            f"  if VLDR/VSTR pipelined as LDR/STR do (not assumed): mean {self.mean_fp_pipelined:.0f}",
            f"  if every literal-pool load (LDR/VLDR [pc, #imm]) lost a cycle to fetch contention (not assumed): "
            f"mean {self.mean + self.literal_loads_mean:.0f} ({self.literal_loads_mean:.0f} such loads a call)",
            "  target mean <= 1,000 cycles (<= 6 us at 168 MHz): "
            + ("met" if self.mean <= 1000 else f"MISSED by {self.mean - 1000:.0f}"),
        ]
        if len(e):
            L.append(f"  {len(e)} edge rows: longest {e[w]:.0f} cycles ({e[w] * us:.2f} us; {self.edge_labels[w]})")
        L.append("  mean cycles per call by class: " + ", ".join(f"{k} {v:.0f}" for k, v in self.by_kind().items()))
        L.append("  assumptions:")
        L += [f"    - {a}" for a in self.assumptions]
        return L


def plot_cycles(path: Path, per_call: np.ndarray, by_kind: dict[str, float], refills: float, title: str = "") -> Path:
    """PNG: histogram of estimated cycles per call (the 1,000-cycle target marked) and the mean by instruction class."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 3.8), layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax, bx = fig.subplots(1, 2, width_ratios=(3, 2))
    per_call = np.asarray(per_call, dtype=float)
    # Bins of whole cycles (at least 1 wide, about 40 of them): calls that nearly all take one path stay visible.
    lo, hi = float(per_call.min()), float(per_call.max())
    width = max(1.0, np.ceil((hi - lo) / 40))
    ax.hist(
        per_call, bins=np.arange(lo - width / 2, hi + width, width), color="#4c72b0", label=f"calls ({lo:.0f}-{hi:.0f})"
    )
    ax.axvline(1000, color="#c44e52", ls="--", label="target mean 1,000")
    ax.axvline(
        per_call.mean(), color="k", label=f"mean {per_call.mean():.0f} ({per_call.mean() * 1e6 / CLOCK_HZ:.1f} us)"
    )
    ax.set_xlabel(f"estimated cycles per call (P = {P_NOMINAL}, zero wait states)")
    ax.set_ylabel("calls")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or f"float32 ctl_step on the Cortex-M4F, {len(per_call)} recorded rows", fontsize=10)
    parts = {k: v for k, v in by_kind.items() if k != "branch refills"}
    parts["branch refills (P each)"] = refills * P_NOMINAL
    names = sorted(parts, key=parts.get)
    bx.barh(names, [parts[n] for n in names], color="#55a868")
    bx.set_xlabel("mean cycles per call")
    bx.tick_params(axis="y", labelsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with cli.replacing(path) as tmp:  # whole or absent, even under Ctrl-C
        canvas.print_png(str(tmp))
    return path


def cycle_report(build_dir: Path, n_rows: int | None = None, generated: Path = GENERATED, cfg=None) -> CycleReport:
    """Trace ctl_step over the PIL's recorded rows (every k-th, to about ``n_rows``; None: all) and its edge rows."""
    t0 = time.perf_counter()
    tc = find_toolchain()
    _objdump()
    build_dir = Path(build_dir)
    rec = recorded_inputs(cfg, build_dir / "closed_loop").rows()
    if n_rows is not None and n_rows < len(rec):
        rec = rec[np.linspace(0, len(rec) - 1, n_rows).astype(int)]
    edge, _ = edge_inputs(cfg)
    rows = np.vstack([rec, edge.rows()])
    n_flags = len(status_flag_names((cfg or Config()).options))
    img = build_trace_image(tc, rows, build_dir / "trace", generated, n_flags)
    calls = trace_calls(tc, img, len(rows))
    return CycleReport(calls[: len(rec)], calls[len(rec) :], edge.labels, time.perf_counter() - t0)


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.target.trace", __doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=None, help="recorded rows to trace, evenly spread (default: all 1,500)")
    ap.add_argument("--build", type=Path, default=None, help="build folder (default: a temporary one)")
    ap.add_argument("--plot", type=Path, default=None, help="write the histogram of cycles per call to this PNG")
    cli.add_config_arguments(ap, help="configuration to export and trace (default: the committed C of the paper's)")
    args = ap.parse_args(argv)
    cfg = cli.configuration(args)
    if args.rows is not None and args.rows < 1:
        ap.error(f"--rows = {args.rows}: must be >= 1")
    if args.plot is not None and args.plot.suffix.lower() != ".png":
        ap.error(f"--plot {args.plot}: must name a .png file")
    n = args.rows if args.rows is not None else "all 1,500"
    print(f"tracing ctl_step in QEMU over {n} recorded rows and the edge rows ...", file=sys.stderr)
    try:
        if args.build is not None:
            gen = source_folder(cfg, GENERATED, GENERATED, args.build / "generated")
            rep = cycle_report(args.build, args.rows, gen, cfg)
        else:
            with tempfile.TemporaryDirectory(prefix="uuv_dsmc_trace_") as tmp:
                gen = source_folder(cfg, GENERATED, GENERATED, Path(tmp) / "generated")
                rep = cycle_report(Path(tmp), args.rows, gen, cfg)
    except ToolchainMissing as exc:
        raise cli.UsageError(str(exc)) from None
    except M4fError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return cli.Exit.FAILED
    print("\n".join(rep.lines()))
    if args.plot is not None:
        kinds = rep.by_kind()
        print(f"  wrote {plot_cycles(args.plot, rep.cycles(), kinds, kinds.get('branch refills', 0.0))}")
    print(f"  ({rep.seconds:.1f} s)")
    return cli.Exit.OK


if __name__ == "__main__":
    sys.exit(main())
