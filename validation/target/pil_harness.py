"""Build the PIL images for the Cortex-M4F, run them in QEMU, parse what they print.

Images (all in one build folder, never in generated/):

* ``pil_float32.elf`` / ``pil_double.elf``: ``csrc/pil/harness.c`` over the float32
  or double controller and API, with the input rows as a C array; prints
  results as bit patterns, SysTick counts and the stack high-water mark
  (see the harness's header for the record format).
* ``ctl_only.elf``: ``csrc/pil/ctl_only.c``, init + the float32 ``ctl_step``
  only, ``--gc-sections``, no C library start-up: what the controller costs
  in flash and RAM, and the image checked for double-precision routines.

The controller objects are compiled with ``M4F_FLAGS`` of
``generated/Makefile``; the harness files with the same flags.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codegen.precision import DOUBLE, FLOAT32, Precision

from .m4f import M4fError, QemuRun, Toolchain, makefile_flags
from .pil_inputs import write_inputs_c
from validation.host.sil import GENERATED

__all__ = ["CSRC_PIL", "PRECISIONS", "Images", "HarnessOutput", "build_images", "run_harness", "parse_output"]

CSRC_PIL = Path(__file__).resolve().parent / "csrc" / "pil"

#: precision -> the harness's define for it (csrc/pil/harness.c), in the order the images are built
PRECISIONS = {FLOAT32: ("-DPIL_F32",), DOUBLE: ()}

LINK_FLAGS = ("-nostartfiles", "-Wl,--gc-sections")
# The harness times a batch over the recorded rows with the 24-bit SysTick
# (2^24 ticks = 671 M instructions, no wrap detection): at ~32,000
# instructions per double call, 20,000 rows stay below it.
MAX_RECORDED = 20_000


@dataclass
class Images:
    build_dir: Path
    flags: tuple[str, ...]
    objects: dict[str, Path] = field(default_factory=dict)  # controller objects by source name
    harness: dict[Precision, Path] = field(default_factory=dict)  # precision -> elf
    ctl_only: Path | None = None
    ctl_only_map: Path | None = None


def build_images(
    tc: Toolchain, rows: np.ndarray, n_recorded: int, build_dir: Path, generated: Path = GENERATED, n_flags: int = 4
) -> Images:
    """Cross-compile the controller objects, both harness images and the controller-only image."""
    if n_recorded > MAX_RECORDED:
        raise ValueError(f"{n_recorded} recorded rows: at most {MAX_RECORDED} (24-bit SysTick batch totals)")
    build_dir = Path(build_dir)
    flags = makefile_flags(Path(generated) / "Makefile")
    img = Images(build_dir, flags)
    inc = (f"-I{generated}", f"-I{CSRC_PIL}")
    startup = tc.compile(CSRC_PIL / "startup.c", build_dir / "startup.o", flags + inc)
    ld = (*flags, *LINK_FLAGS, f"-T{CSRC_PIL / 'm4f.ld'}")
    for prec, defs in PRECISIONS.items():
        objs = []
        for src in prec.sources:
            obj = tc.compile(Path(generated) / src, build_dir / "controller" / src.replace(".c", ".o"), flags + inc)
            img.objects[src] = obj
            objs.append(obj)
        pdir = build_dir / prec.name
        c_inputs, _ = write_inputs_c(rows, n_recorded, pdir, prec.real, n_flags)
        hflags = flags + defs + inc + (f"-I{pdir}",)
        own = [tc.compile(CSRC_PIL / n, pdir / n.replace(".c", ".o"), hflags) for n in ("harness.c", "null_step.c")]
        own.append(tc.compile(c_inputs, pdir / "pil_inputs.o", hflags))
        elf = pdir / f"pil_{prec.name}.elf"
        img.harness[prec] = tc.link(
            [*own, startup, *objs], elf, (*ld, "--specs=rdimon.specs", f"-Wl,-Map={elf.with_suffix('.map')}"), ("-lm",)
        )
    co = tc.compile(CSRC_PIL / "ctl_only.c", build_dir / "ctl_only" / "ctl_only.o", flags + inc)
    img.ctl_only_map = build_dir / "ctl_only" / "ctl_only.map"
    img.ctl_only = tc.link(
        [co, startup, *(img.objects[src] for src in FLOAT32.sources)],
        build_dir / "ctl_only" / "ctl_only.elf",
        (*ld, "-nostdlib", f"-Wl,-Map={img.ctl_only_map}"),
        ("-lm", "-lc", "-lgcc"),
    )
    return img


@dataclass
class HarnessOutput:
    """One harness run, decoded. Arrays are in the controller's own precision."""

    precision: Precision
    api_status: np.ndarray  # (n,) ctl_step return value
    api_tau: np.ndarray  # (n, 2) output struct
    api_ctrl: np.ndarray  # (n, n_ctrl) state.ctrl after the call
    raw_ret: np.ndarray  # (n,) NAME_step return value
    raw_ctrl: np.ndarray  # (n, n_ctrl)
    raw_tau: np.ndarray  # (n, 2)
    ticks: dict[str, tuple[int, int, int]]  # name -> (calls, total ticks, max ticks of one call)
    row_ticks: np.ndarray  # (n, 3) ticks of one call of ctl_step, step, step_status per row
    calibration: tuple[int, int]  # (iterations of a 2-instruction loop, ticks)
    stack: dict[str, int]  # name -> deepest stack use in bytes
    qemu_seconds: float

    @property
    def instructions_per_tick(self) -> float:
        iters, ticks = self.calibration
        return 2.0 * iters / ticks

    def mean_instructions(self, name: str, null: str) -> float:
        """Instructions of one call of ``name``, averaged over the rows, the null stand-in's subtracted."""
        calls, total, _ = self.ticks[name]
        _, total0, _ = self.ticks[null]
        return (total - total0) * self.instructions_per_tick / calls

    def row_instructions(self, column: int) -> np.ndarray:
        """Per row, one call of ctl_step (0), step (1) or step_status (2), in whole ticks as instructions."""
        return self.row_ticks[:, column] * self.instructions_per_tick


def _decode(words: list[str], precision: Precision) -> np.ndarray:
    if precision == FLOAT32:
        return np.array([int(w, 16) for w in words], dtype=np.uint32).view(np.float32)
    return np.array([int(w, 16) for w in words], dtype=np.uint64).view(np.float64)


def parse_output(
    text: str, precision: Precision, n_rows: int, qemu_seconds: float = 0.0, n_ctrl: int = 5
) -> HarnessOutput:
    """Decode the harness's records (``n_ctrl`` state entries a row); M4fError if any record is missing or malformed."""
    api: dict[int, list[str]] = {}
    raw: dict[int, list[str]] = {}
    ticks, stack, calib, ended = {}, {}, None, False
    per_row: dict[int, list[int]] = {}
    for line in text.splitlines():
        p = line.split()
        if not p:
            continue
        tag = p[0]
        if tag == "A" and len(p) == 5 + n_ctrl:
            api[int(p[1])] = p[2:]
        elif tag == "S" and len(p) == 5 + n_ctrl:
            raw[int(p[1])] = p[2:]
        elif tag == "T" and len(p) == 5:
            ticks[p[1]] = (int(p[2]), int(p[3]), int(p[4]))
        elif tag == "C" and len(p) == 5:
            per_row[int(p[1])] = [int(v) for v in p[2:]]
        elif tag == "K" and len(p) == 3:
            calib = (int(p[1]), int(p[2]))
        elif tag == "M" and len(p) == 3:
            stack[p[1]] = int(p[2])
        elif tag == "END":
            ended = True
    complete = all(sorted(d) == list(range(n_rows)) for d in (api, raw, per_row))
    if not ended or calib is None or not complete:
        tail = "\n".join(text.splitlines()[-5:])
        raise M4fError(
            f"harness output incomplete ({len(api)}/{n_rows} rows, END {'seen' if ended else 'missing'}):\n{tail}"
        )
    a = [api[i] for i in range(n_rows)]
    s = [raw[i] for i in range(n_rows)]
    api_vals = np.array([_decode(r[1:], precision) for r in a])
    raw_vals = np.array([_decode(r[1:], precision) for r in s])
    return HarnessOutput(
        precision,
        np.array([int(r[0], 16) for r in a], dtype=np.uint32),
        api_vals[:, 0:2],
        api_vals[:, 2 : 2 + n_ctrl],
        np.array([int(r[0]) for r in s]),
        raw_vals[:, 0:n_ctrl],
        raw_vals[:, n_ctrl : n_ctrl + 2],
        ticks,
        np.array([per_row[i] for i in range(n_rows)]),
        calib,
        stack,
        qemu_seconds,
    )


def run_harness(
    tc: Toolchain, elf: Path, precision: Precision, n_rows: int, timeout: float = 300.0, n_ctrl: int = 5
) -> HarnessOutput:
    """Run one harness image in QEMU and decode it; M4fError on a fault, a non-zero exit or missing records."""
    run = QemuRun.of(tc, elf, timeout)
    if run.returncode != 0:
        raise M4fError(f"{elf.name} exited with status {run.returncode} (70: a fault)\n{run.stdout[-2000:]}")
    return parse_output(run.stdout, precision, n_rows, run.seconds, n_ctrl)
