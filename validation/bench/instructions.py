"""Instructions per call: callgrind on the host (incl. libm) and the PIL run on the Cortex-M4F."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

from codegen.precision import DOUBLE, FLOAT32, PRECISIONS

from .impls import Impl
from .report import Row, optional_ratio
from .sizes import Sizes
from .toolchain import run_checked


def callgrind(im: Impl, inputs: Path, sz: Sizes, build: Path) -> tuple[float | None, dict[str, float]]:
    """Instructions per call of the step (inclusive of libm), and the per-function share, or (None, {})."""
    if shutil.which("valgrind") is None or not im.available:
        return None, {}
    out = build / f"callgrind_{im.key}.out"
    cmd = [
        "valgrind",
        "--tool=callgrind",
        f"--toggle-collect={im.entry}",
        f"--callgrind-out-file={out}",
        str(im.exe),
        "count",
        str(inputs),
        str(sz.n_rows),
        str(sz.grind_calls),
    ]
    proc = run_checked(cmd)
    m = re.search(r"Collected\s*:\s*(\d+)", proc.stderr)
    if not m:
        return None, {}
    per_call = int(m.group(1)) / sz.grind_calls
    shares: dict[str, float] = {}
    if shutil.which("callgrind_annotate"):
        ann = subprocess.run(["callgrind_annotate", "--inclusive=no", str(out)], capture_output=True, text=True).stdout
        for ln in ann.splitlines():
            mm = re.match(r"\s*([\d,]+)\s+\(\s*[\d.]+%\)\s+(.+?)(?:\s+\[[^]]*\])?$", ln)
            if mm:
                # 'file:function [object]'; C++ names are demangled ('void sym::F<double>(...)'): keep 'sym::F<double>'.
                fn = re.sub(r"\(.*", "", mm.group(2).split(":", 1)[-1]).split()[-1]
                shares[fn] = shares.get(fn, 0.0) + int(mm.group(1).replace(",", "")) / sz.grind_calls
    return per_call, shares


def _grind_note(shares: dict[str, float], entry: str) -> str:
    """'step body N, __sincos_fma M, ...': callgrind's exclusive instructions per call by function."""
    parts = sorted(((v, k) for k, v in shares.items() if k not in ("PROGRAM", "TOTALS") and v >= 1.0), reverse=True)
    return ", ".join(f"{'step body' if k == entry else k} {v:.0f}" for v, k in parts)


def m4f_instructions(build: Path) -> dict[str, tuple[float | None, str]]:
    """Instructions per step on the Cortex-M4F from the PIL run (validation.pil), float32 and double.

    {'float32': (mean, note), 'double': (mean, note)}: the mean over the PIL's
    recorded closed-loop inputs of ``uuv_dsmc*_step`` (SysTick under QEMU
    -icount, null-call baseline subtracted, as validation.pil measures it).
    """
    na = lambda why: {p.name: (None, why) for p in PRECISIONS}  # noqa: E731
    if importlib.util.find_spec("validation.pil") is None:
        return na("n/a (PIL not available)")
    try:
        import validation.target.pil as pil

        rep = pil.run_pil(build / "pil")
        out = {}
        for prec in PRECISIONS:
            mean, longest = rep.instructions(prec)["step"]
            out[prec.name] = (
                float(mean),
                f"validation.target.pil.run_pil: mean over {rep.n_recorded} recorded inputs, longest {longest:.0f}",
            )
        return out
    except Exception as exc:  # another module's harness (or a missing QEMU): report it, do not fail the bench
        return na(f"n/a (validation.pil: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})")


def host_instruction_rows(
    impls: list[Impl], grind: dict[str, float | None], shares: dict[str, dict[str, float]]
) -> list[Row]:
    """'instructions per call' on the host, one row per compared implementation (callgrind's per-call counts)."""
    g_ref = grind["c_double"]
    return [
        Row(
            f"ir_{im.key}",
            "instructions per call",
            f"{im.label}, host (callgrind, incl. libm)",
            grind[im.key],
            "instr",
            ratio=optional_ratio(grind[im.key], g_ref),
            note=_grind_note(shares[im.key], im.entry)
            if grind[im.key]
            else f"n/a ({im.unavailable or 'valgrind not available'})",
        )
        for im in impls
    ]


def m4f_instruction_rows(m4: dict[str, tuple[float | None, str]], g_ref: float | None) -> list[Row]:
    """'instructions per call' on the Cortex-M4F (m4f_instructions), as ratios to our C double on the host."""
    rows = []
    for prec, key, what in (
        (FLOAT32.name, "ir_m4f", "our C float32 on the Cortex-M4F (PIL, QEMU)"),
        (DOUBLE.name, "ir_m4f_double", "our C double on the Cortex-M4F (PIL; soft-float double)"),
    ):
        v, note = m4[prec]
        rows.append(Row(key, "instructions per call", what, v, "instr", ratio=optional_ratio(v, g_ref), note=note))
    return rows


def m4f_cycle_rows(build: Path, sz: Sizes) -> tuple[list[Row], dict]:
    """'cycles on the Cortex-M4F': the TRM cycle model over the QEMU trace of ctl_step (validation.target.trace).

    Returns the two rows (mean and longest call over the recorded rows) and the details for bench.json.
    """
    group, unit = "cycles on the Cortex-M4F (estimate)", "cycles"
    what_mean = "our C float32 ctl_step, mean over recorded closed-loop rows (TRM timings over the QEMU trace)"
    what_long = "our C float32 ctl_step, longest call over the recorded rows"
    try:
        from validation.target.trace import CLOCK_HZ, cycle_report

        rep = cycle_report(build / "trace", sz.cycle_rows)
    except Exception as exc:  # a missing cross toolchain or QEMU: report it, do not fail the bench
        why = f"n/a ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})"
        return [
            Row("cycles_m4f_ctl_step", group, what_mean, None, unit, note=why),
            Row("cycles_m4f_ctl_step_longest", group, what_long, None, unit, note=why),
        ], {}
    us = 1e6 / CLOCK_HZ
    c = rep.cycles()
    lo, hi = rep.cycles(p=1), rep.cycles(p=3)
    kinds = rep.by_kind()
    e = rep.cycles("edge")
    w = int(np.argmax(e))
    rows = [
        Row(
            "cycles_m4f_ctl_step",
            group,
            what_mean,
            rep.mean,
            unit,
            float(c.min()),
            float(c.max()),
            note=f"{rep.mean * us:.2f} us at {CLOCK_HZ / 1e6:.0f} MHz; {len(c)} rows, {rep.instructions_mean:.0f} "
            f"instructions a call; branch refill P = 1..3: {lo.mean():.0f}..{hi.mean():.0f}; "
            f"+{rep.literal_loads_mean:.0f} if every literal-pool load contends with the fetch; VDIV/VSQRT "
            f"{kinds.get('fp div/sqrt', 0):.0f}, VLDR/VSTR/VLDM {kinds.get('fp load/store', 0):.0f}, other FPU "
            f"{kinds.get('fp 1-cycle ops and vmov', 0) + kinds.get('fp multiply-accumulate', 0):.0f} cycles; "
            "zero wait states",
        ),
        Row(
            "cycles_m4f_ctl_step_longest",
            group,
            what_long,
            rep.longest,
            unit,
            note=f"{rep.longest * us:.2f} us at {CLOCK_HZ / 1e6:.0f} MHz; edge rows: longest {e[w]:.0f} cycles "
            f"({e[w] * us:.1f} us, {rep.edge_labels[w]}: sinf/cosf range reduction)",
        ),
    ]
    details = {
        "mean": rep.mean,
        "longest": rep.longest,
        "edge_longest": float(e[w]),
        "edge_longest_row": rep.edge_labels[w],
        "mean_p1": float(lo.mean()),
        "mean_p3": float(hi.mean()),
        "mean_if_fp_loads_pipeline": rep.mean_fp_pipelined,
        "literal_loads_per_call": rep.literal_loads_mean,
        "by_kind": kinds,
        "assumptions": list(rep.assumptions),
        "clock_hz": CLOCK_HZ,
        "per_call": [float(x) for x in c],
    }
    return rows, details
