"""`python -m validation.pil`: processor in the loop on an emulated Cortex-M4F (QEMU mps2-an386).

Cross-compiles the float32 and the double controller with the generated
Makefile's flags and the harness of ``csrc/pil``, feeds both 1,500 input
vectors recorded from closed-loop runs plus edge cases, and checks the
target's results against the host's double build with the error model of
:mod:`validation.target.pil_error`. Prints sizes (text/data/bss) of the controller
objects, of the controller-only image and of the harness images, what the
controller contributes to a --gc-sections image, instructions per call
(SysTick under ``-icount shift=0``), the stack high-water mark against the
header's bound, and the float-vs-double error.

    python -m validation.pil [--build DIR] [--keep] [--generated DIR | --config FILE.toml]

``--config FILE.toml`` exports that configuration (e.g. ``[options] forward =
true``, ``delay_steps = 2``) into the build folder and measures it: the rows
then carry its whole controller state (recorded from its own closed loop,
edge rows at its ctl_init values plus rows of its own).

Exit status 0 when every check passes, 1 when one fails, 2 when the
toolchain or QEMU is missing (the message names the apt packages).
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codegen.export import source_folder
from codegen.precision import DOUBLE, FLOAT32, PRECISIONS, STATUS_HEADER, Precision
from codegen.rewrite import RewriteError
from codegen.rewrite.read import define_value
from symbolic import cli
from symbolic.config import Config
from symbolic.guards import status_flag_names
from symbolic.signals import controller_state

from validation.host.api import CompiledApi, compile_api
from .m4f import (
    M4fError,
    Sizes,
    Toolchain,
    ToolchainMissing,
    double_routines,
    find_toolchain,
    map_contributions,
    section_sizes,
)
from .pil_error import MARGIN, U32, U64, Comparison, HostRun, compare, error_row_problems, host_api, sensitivity
from .pil_harness import HarnessOutput, Images, build_images, run_harness
from .pil_inputs import COMPARE, ERROR, edge_inputs, recorded_inputs
from validation.host.sil import GENERATED, compile_generated

__all__ = ["TARGET_INSTRUCTIONS", "TARGET_TEXT", "PilReport", "run_pil", "main"]

TARGET_INSTRUCTIONS = 800  # float32 step on the M4F, per call (issue 5)
TARGET_TEXT = 3 * 1024  # bytes of controller text (issue 5)

CONTROLLER_OBJECTS = tuple(src.replace(".c", ".o") for src in FLOAT32.sources)


#: What run_pil reads from a --generated folder: the Makefile (M4F_FLAGS), both
#: precisions' functions and API (sources, headers; the API headers state the
#: stack bound) and the shared status header.
REQUIRED_SOURCES = ("Makefile", *(name for p in PRECISIONS for name in p.files), STATUS_HEADER)


def missing_sources(generated: Path) -> list[str]:
    """The files of REQUIRED_SOURCES that ``generated`` lacks (all of them if it is no folder)."""
    generated = Path(generated)
    if not generated.is_dir():
        return list(REQUIRED_SOURCES)
    return [n for n in REQUIRED_SOURCES if not (generated / n).is_file()]


def stated_stack_bytes(p: Precision, generated: Path = GENERATED) -> int:
    """The stack bound PREFIX_STACK_BYTES the API header states."""
    try:
        return define_value((Path(generated) / p.api_header).read_text(), f"{p.PREFIX}_STACK_BYTES")
    except RewriteError as exc:
        raise M4fError(f"{p.api_header} states no {p.PREFIX}_STACK_BYTES ({exc})") from exc


@dataclass
class PilReport:
    """Everything one PIL run measured and checked."""

    n_recorded: int
    edge_labels: tuple[str, ...]
    sizes: dict[str, Sizes]  # objects and images
    ctl_only_parts: dict[str, Sizes]  # controller / libm / libc / startup+main in the controller-only image
    ctl_only_symbols: list[tuple[str, int]]  # biggest text symbols of the controller-only image
    doubles_in_ctl_only: list[str]
    doubles_in_f64_harness: list[str]
    harness: dict[Precision, HarnessOutput]
    stack_stated: dict[Precision, int]
    f32: Comparison
    f32_raw: Comparison
    f64: Comparison
    f32_input_only: Comparison  # host double at float32-rounded inputs vs host double: input rounding alone
    f32_arith_only: Comparison  # target float32 vs host double at float32-rounded inputs: arithmetic alone
    host_ctrl: np.ndarray
    flags: tuple[str, ...] = ()
    source_hash: str = ""
    fused_sincos: bool = False  # the float32 step takes sin/cos from its in-line helper (codegen/sincos.py), not libm
    problems: list[str] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def controller_text(self) -> int:
        return self.ctl_only_parts["controller"].text

    def instructions(self, prec: Precision) -> dict[str, tuple[float, float]]:
        """name -> (mean over the recorded rows, longest call over them)."""
        h = self.harness[prec]
        rec = slice(0, self.n_recorded)
        out = {}
        for col, (name, null) in enumerate(
            (("ctl_step", "null_ctl"), ("step", "null_step"), ("step_status", "null_step"))
        ):
            out[name] = (h.mean_instructions(name, null), float(h.row_instructions(col)[rec].max()))
        return out

    def lines(self) -> list[str]:
        L: list[str] = []
        rec = slice(0, self.n_recorded)
        L.append(f"{FLOAT32.source} sha256 {self.source_hash[:16]}, M4F flags: {' '.join(self.flags)}")
        L.append("== sizes (bytes; arm-none-eabi-size) ==")
        for name, s in self.sizes.items():
            L.append(f"  {name:34s} {s}")
        L.append(f"  controller-only image (init + {FLOAT32.symbol('ctl_step')}, --gc-sections), by origin:")
        for name, s in self.ctl_only_parts.items():
            L.append(f"    {name:32s} {s}")
        L.append("    largest text symbols: " + ", ".join(f"{n} {b}" for n, b in self.ctl_only_symbols[:12]))
        t = self.controller_text
        L.append(
            f"  controller text held against the {TARGET_TEXT} B target: {t} B "
            f"(the two controller objects' contribution to the gc image, libm excluded) -> "
            + ("met" if t <= TARGET_TEXT else f"MISSED by {t - TARGET_TEXT} B")
        )
        L.append(f"  double-precision routines in the controller-only image: {self.doubles_in_ctl_only or 'none'}")
        L.append("== instructions per call on the Cortex-M4F (QEMU -icount shift=0, SysTick = instructions/40) ==")
        h = self.harness[FLOAT32]
        L.append(f"  calibration: {h.instructions_per_tick:.3f} instructions per SysTick tick")
        for prec in (FLOAT32, DOUBLE):
            for name, (mean, worst) in self.instructions(prec).items():
                tag = ""
                if prec == FLOAT32 and name in ("ctl_step", "step"):
                    tag = "  target <= 800: " + (
                        "met" if mean <= TARGET_INSTRUCTIONS else f"MISSED by {mean - TARGET_INSTRUCTIONS:.0f}"
                    )
                L.append(f"  {prec.name:7s} {name:12s} mean {mean:9.1f}  longest {worst:8.0f} (+-40){tag}")
            hh = self.harness[prec]
            libm = {n: hh.mean_instructions(n, "null_math") for n in ("sin", "cos", "sqrt", "fmax", "fmin")}
            L.append(f"  {prec.name} libm per call: " + ", ".join(f"{n} {v:.0f}" for n, v in libm.items()))
        f = self.instructions(FLOAT32)
        trig = h.mean_instructions("sin", "null_math") + h.mean_instructions("cos", "null_math")
        trig_part = "sin/cos by the fused helper in line" if self.fused_sincos else f"sinf + cosf {trig:.0f}"
        L.append(
            f"  float32 ctl_step = step_status {f['step_status'][0]:.0f} ({trig_part}, the rest the generated body) "
            f"+ API wrapper {f['ctl_step'][0] - f['step_status'][0]:.0f} "
            "(input/output finiteness checks, copies, flags)"
        )
        edge_ctl = h.row_instructions(0)[self.n_recorded :]
        worst = int(np.argmax(edge_ctl))
        L.append(f"  float32 ctl_step on edge rows: longest {edge_ctl[worst]:.0f} ({self.edge_labels[worst]})")
        L.append("== stack of ctl_step (painted in QEMU) ==")
        for prec in (FLOAT32, DOUBLE):
            st = self.harness[prec].stack
            L.append(
                f"  {prec.prefix}: measured {st['ctl_step']} B (recorded rows {st['ctl_step_recorded']} B), "
                f"stated {prec.PREFIX}_STACK_BYTES = {self.stack_stated[prec]} B"
            )
        L.append(
            "== float32 on the M4F vs double on the host "
            f"({self.n_recorded} recorded + {len(self.edge_labels)} edge rows) =="
        )
        L.append(
            f"  bound: |y32 - y64| <= {MARGIN:g} u (sum|dy/dx| |x| + |y|), u = 2^-24, "
            "+ 2 ks dt on tau rows with S inside its band"
        )
        r, ri, ra = self.f32.ratio[rec], self.f32_input_only.ratio[rec], self.f32_arith_only.ratio[rec]
        sw = self.f32.switching[rec]
        cont = self.f32.off_band()[rec]
        L.append(
            "  error in units of u (sum|J x| + |y|), recorded rows off the switching band "
            "(max; input rounding alone; arithmetic alone):"
        )
        for k, n in enumerate(self.f32.names):
            c = cont[:, k]
            L.append(f"    {n:7s} {r[c, k].max():6.3f}  {ri[c, k].max():6.3f}  {ra[c, k].max():6.3f}")
        colerr = self.f32.column_scale_error(self.host_ctrl, np.arange(len(self.f32.mask)) < self.n_recorded)
        L.append(
            "  relative to |y| + column RMS (tests/tolerance.py metric), recorded rows off the band: "
            + ", ".join(f"{n} {e:.1e}" for n, e in zip(self.f32.names, colerr))
        )
        fl = self.f32.flipped[rec]
        L.append(
            f"  rows with S1/S2 inside the switching band: {int(sw[:, 0].sum())}/{int(sw[:, 1].sum())}; "
            f"sign taken differently (error = the 2 ks dt jump): {int(fl[:, 0].sum())}/{int(fl[:, 1].sum())}"
        )
        L.append(
            "  status bits equal on all compared rows: "
            f"{not np.any(self.f32.mask & (self.f32.status_target != self.f32.status_host))}"
        )
        r64 = self.f64.ratio[self.f64.mask]
        L.append(
            f"  double on the M4F vs host double: max {np.max(r64):.2f} u64 (sum|J x| + |y|), bit-identical "
            f"{np.mean(self.f64.err[self.f64.mask] == 0):.1%} of values"
        )
        L.append("== timing of this run (s) ==")
        L.append("  " + ", ".join(f"{k} {v:.2f}" for k, v in self.seconds.items()))
        L.append("== checks ==")
        L.extend(f"  FAIL {p}" for p in self.problems) if self.problems else L.append("  all passed")
        return L


def _group(origin: str) -> str:
    name = Path(origin.split("(")[0]).name
    if Path(origin).name in CONTROLLER_OBJECTS:
        return "controller"
    if name == "libm.a":
        return "libm (sinf, cosf, ...)"
    if name in ("libc.a", "libgcc.a"):
        return "libc/libgcc"
    return "startup + main"


def _ctl_only_parts(img: Images) -> dict[str, Sizes]:
    acc: dict[str, list[int]] = {}
    for origin, s in map_contributions(img.ctl_only_map).items():
        a = acc.setdefault(_group(origin), [0, 0, 0])
        a[0] += s.text
        a[1] += s.data
        a[2] += s.bss
    order = ("controller", "libm (sinf, cosf, ...)", "libc/libgcc", "startup + main")
    return {k: Sizes(*acc[k]) for k in order if k in acc}


def _symbols(tc: Toolchain, elf: Path) -> list[tuple[str, int]]:
    out = subprocess.run(
        [tc.nm, "--size-sort", "-S", "--reverse-sort", str(elf)], capture_output=True, text=True, check=True
    )
    syms = []
    for line in out.stdout.splitlines():
        p = line.split()
        if len(p) == 4 and p[2] in "tTrR":
            syms.append((p[3], int(p[1], 16)))
    return syms


def run_pil(build_dir: Path, generated: Path = GENERATED, cfg: Config | None = None) -> PilReport:
    """Build, run and check everything; ToolchainMissing or M4fError if it cannot.

    ``generated`` is the folder of C sources (default: the committed
    generated/; any export of ``cfg``, the default configuration by default,
    e.g. one written by ``python -m codegen.export --out DIR`` to try a
    generator change).
    """
    generated = Path(generated)
    cfg = cfg or Config()
    nc = len(controller_state(cfg))
    build_dir = Path(build_dir)
    secs: dict[str, float] = {}
    t0 = time.perf_counter()
    tc = find_toolchain()
    rec = recorded_inputs(cfg, build_dir / "closed_loop")
    edge, kinds = edge_inputs(cfg)
    rows = np.vstack([rec.rows(), edge.rows()])
    n, nrec = len(rows), len(rec)
    kind = np.array([COMPARE] * nrec + list(kinds))
    secs["record inputs"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    img = build_images(tc, rows, nrec, build_dir, generated, len(status_flag_names(cfg.options)))
    secs["cross-compile"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    harness = {p: run_harness(tc, elf, p, n, n_ctrl=nc) for p, elf in img.harness.items()}
    secs["QEMU"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    lib = compile_api(source_dir=generated, build_dir=build_dir / "host")
    api64 = CompiledApi(lib, DOUBLE, cfg)
    host = host_api(api64, rows)
    rows32 = rows.astype(np.float32).astype(np.float64)
    host_r = host_api(api64, rows32)
    raw64 = compile_generated(source_dir=generated, build_dir=build_dir / "host", cfg=cfg)
    raw = np.array(
        [
            raw64.step(*(r[0:3], r[3:6], r[6 : 6 + nc], r[6 + nc : 12 + nc], r[12 + nc :]))[0]
            if m
            else np.full(nc, np.nan)
            for r, m in zip(rows, kind == COMPARE)
        ]
    )
    sens = sensitivity(cfg, rows)
    cmp_mask = kind == COMPARE
    err_mask = kind == ERROR
    o32, o64 = harness[FLOAT32], harness[DOUBLE]
    f32 = compare(o32.api_ctrl, o32.api_status, host, sens, rows, cmp_mask, U32, cfg)
    # The raw step has no status: its comparison is on values alone.
    f32_raw = compare(o32.raw_ctrl, host.status, HostRun(host.status, host.tau, raw), sens, rows, cmp_mask, U32, cfg)
    f64 = compare(o64.api_ctrl, o64.api_status, host, sens, rows, cmp_mask, U64, cfg)
    f32_in = compare(host_r.ctrl, host_r.status, host, sens, rows, cmp_mask, U32, cfg)
    f32_ar = compare(o32.api_ctrl, o32.api_status, host_r, sens, rows, cmp_mask, U32, cfg)
    secs["host reference + error model"] = time.perf_counter() - t0

    sizes: dict[str, Sizes] = {}
    for src, obj in img.objects.items():
        sizes[obj.name] = section_sizes(tc, obj)
    sizes["ctl_only.elf (float32 init + ctl_step)"] = section_sizes(tc, img.ctl_only)
    for p, elf in img.harness.items():
        sizes[f"{elf.name} (harness, printf)"] = section_sizes(tc, elf)

    report = PilReport(
        nrec,
        edge.labels,
        sizes,
        _ctl_only_parts(img),
        _symbols(tc, img.ctl_only),
        double_routines(tc, img.ctl_only),
        double_routines(tc, img.harness[DOUBLE]),
        harness,
        {p: stated_stack_bytes(p, generated) for p in (FLOAT32, DOUBLE)},
        f32,
        f32_raw,
        f64,
        f32_in,
        f32_ar,
        host.ctrl,
        img.flags,
        hashlib.sha256((generated / FLOAT32.source).read_bytes()).hexdigest(),
        fused_sincos=f"{FLOAT32.symbol('sincos')}(" in (generated / FLOAT32.source).read_text(),
        seconds=secs,
    )
    p = report.problems
    p += f32.problems("float32 API on the M4F vs host double")
    p += f32_raw.problems("float32 raw step on the M4F vs host double")
    p += f64.problems("double API on the M4F vs host double")
    for prec, o, dtype in ((FLOAT32, o32, np.float32), (DOUBLE, o64, np.float64)):
        p += error_row_problems(
            f"{prec.name} refused rows on the M4F", o.api_status, o.api_tau, o.api_ctrl, rows, err_mask, dtype, cfg
        )
        if o.stack["ctl_step"] > report.stack_stated[prec]:
            p.append(
                f"{prec.name}: measured stack {o.stack['ctl_step']} B exceeds the stated {report.stack_stated[prec]} B"
            )
        if abs(o.instructions_per_tick - 40.0) > 0.01:
            p.append(
                f"{prec.name}: SysTick calibration {o.instructions_per_tick:.3f} instructions per tick, "
                "expected 40 (-icount shift=0)"
            )
    if report.doubles_in_ctl_only:
        p.append(f"double-precision routines in the float32 controller-only image: {report.doubles_in_ctl_only}")
    return report


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.pil", __doc__.splitlines()[0])
    ap.add_argument(
        "--build", type=Path, default=None, help="build folder (default: a temporary one, removed unless --keep)"
    )
    ap.add_argument("--keep", action="store_true", help="keep the temporary build folder and print its path")
    cli.add_generated_argument(ap, GENERATED, "the C sources to measure")
    cli.add_config_arguments(
        ap, help="configuration to export and measure instead of --generated (default: the paper's)"
    )
    args = ap.parse_args(argv)
    cfg = cli.configuration(args)
    if cfg == Config():
        cli.generated_folder(args.generated, REQUIRED_SOURCES, ap)
    elif args.generated != GENERATED:
        ap.error(f"--config and --generated {args.generated}: give one (--config exports its own C)")
    if args.build is not None:
        try:
            args.build.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            ap.error(f"--build {args.build}: cannot create the build folder ({exc.strerror or exc})")
    t0 = time.perf_counter()
    build = args.build if args.build is not None else Path(tempfile.mkdtemp(prefix="uuv_dsmc_pil_"))
    try:
        generated = source_folder(cfg, args.generated, GENERATED, build / "generated")
        report = run_pil(build, generated, cfg)
    except ToolchainMissing as exc:
        raise cli.UsageError(str(exc)) from None
    except M4fError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return cli.Exit.FAILED
    finally:
        if args.build is None and not args.keep:
            shutil.rmtree(build, ignore_errors=True)
    report.seconds["total"] = time.perf_counter() - t0
    print("\n".join(report.lines()))
    if args.keep or args.build is not None:
        print(f"build folder: {build}")
    return cli.Exit.FAILED if report.problems else cli.Exit.OK
