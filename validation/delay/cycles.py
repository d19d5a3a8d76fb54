"""What the predictor costs on the Cortex-M4F: the float32 step with and without it, traced in QEMU, priced by the TRM.

    python -m validation.delay.cycles [--rows N] [--n N ...] [--build DIR]

Both functions go through the shipped pipeline's stages (CasADi CSE, then
:func:`codegen.reciprocals.reciprocal_divisions`, then
:func:`codegen.emit.emit_c` in float32: inline fmin/fmax, selects, fused
sin/cos) and are compiled with ``M4F_FLAGS`` of ``generated/Makefile``:

* ``dly_step0``: ``codegen.functions.step_status_function`` (the law and its Euler step, what ctl_step inlines);
* ``dly_stepN``: the same outputs from :func:`symbolic.law.controller_step` with delay_steps N, plus the history.

Each is called once per row of the PIL's recorded closed-loop inputs (the
history filled with the row's (tau_u, tau_r, dt)), from one call site, and
the executed instructions are priced with :mod:`validation.target.cycles`.
The C API's own work around the step (input checks, state copy, about 290
cycles of the 940) is the same for every N, so ctl_step(N) is estimated as
ctl_step(0) + (stepN - step0).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from codegen.emit import CodegenOptions, emit_c
from codegen.functions import step_status_function
from codegen.reciprocals import reciprocal_divisions
from symbolic import cli
from symbolic.backend import CASADI
from symbolic.config import Config
from symbolic.law import controller_step
from symbolic.predictor import history_size
from symbolic.signals import CTRL
from symbolic.signals import Signals
from validation.host.sil import GENERATED
from validation.target.cycles import P_NOMINAL, CallCycles
from validation.target.m4f import M4fError, Toolchain, ToolchainMissing, find_toolchain, makefile_flags
from validation.target.pil_inputs import recorded_inputs
from validation.target.pil_harness import CSRC_PIL, LINK_FLAGS
from validation.target.trace import TraceImage, trace_calls, trace_image_of

from .loop import BOX

__all__ = ["step_status_with_history", "StepCycles", "step_cycles", "CTL_STEP_N0", "main"]

#: The float32 ctl_step at N = 0 on this model, mean over the PIL's recorded rows (docs/benchmarks-symforce-cycles.md,
#: `python -m validation.target.trace`): the base the estimate ctl_step(N) = CTL_STEP_N0 + (stepN - step0) adds to.
CTL_STEP_N0 = 940

#: Words per input row: eta[3] nu[3] ctrl[5] ref[6] dt.
_WORDS = 18


def step_status_with_history(cfg: Config, name: str) -> ca.Function:
    """``name(eta, nu, ctrl, hist[3N], ref, dt) -> (ctrl_next[5], tau[2], flags[4], hist_next[3N])``,
    as codegen builds a step."""
    s, vecs = Signals.casadi()
    hv, dt = ca.SX.sym("hist", history_size(cfg)), ca.SX.sym("dt")
    step = controller_step(CASADI, cfg, s, [hv[i] for i in range(history_size(cfg))], dt, box=BOX)
    nxt, k = step.ctrl_next, len(CTRL)
    inputs = [vecs["eta"], vecs["nu"], vecs["ctrl"], hv, vecs["ref"], dt]
    outs = ca.cse([ca.vertcat(*nxt[:k]), ca.vertcat(nxt[0], nxt[1]), ca.vertcat(*step.flags), ca.vertcat(*nxt[k:])])
    outs = reciprocal_divisions(inputs, outs)
    return ca.Function(
        name, inputs, outs, ["eta", "nu", "ctrl", "hist", "ref", "dt"], ["ctrl_next", "tau", "flags", "hist_next"]
    )


def _harness(entry: str, n_hist: int, n_rows: int, rows: np.ndarray) -> str:
    bits = np.asarray(rows, dtype=np.float32).view(np.uint32)
    data = ",\n".join("  {" + ", ".join(f"0x{b:08x}u" for b in row) + "}" for row in bits)
    hist = (
        f"float h[{n_hist}]; for (k = 0; k < {n_hist}; k += 3) {{ h[k] = v[6]; h[k + 1] = v[7]; h[k + 2] = v[17]; }}"
        if n_hist
        else ""
    )
    args = "v, v + 3, v + 6, h, v + 11, v + 17" if n_hist else "v, v + 3, v + 6, v + 11, v + 17"
    return f"""/* Written by validation/delay/cycles.py: {entry} once per row from one call site (QEMU trace). */
#include <stdint.h>
#include <string.h>
#include "dly_f32.h"
static const uint32_t rows[{n_rows}][{_WORDS}] = {{
{data}
}};
volatile float sink;
int main(void) {{
    int i, k;
    for (i = 0; i < {n_rows}; ++i) {{
        float v[{_WORDS}], out[5 + 2 + 4 + {max(n_hist, 1)}];
        const float *arg[{entry}_SZ_ARG];
        float *res[{entry}_SZ_RES];
        int iw[{entry}_SZ_IW + 1];
        float w[{entry}_SZ_W + 1];
        memcpy(v, rows[i], sizeof v);
        {hist}
        {{ const float *a[] = {{{args}}}; for (k = 0; k < {entry}_SZ_ARG; ++k) arg[k] = a[k]; }}
        res[0] = out; res[1] = out + 5; res[2] = out + 7;
        if ({entry}_SZ_RES > 3) res[{entry}_SZ_RES > 3 ? 3 : 0] = out + 11;
        {entry}(arg, res, iw, w, 0);
        sink = out[0] + out[1];
    }}
    return 0;
}}
"""


def _image(tc: Toolchain, build: Path, entry: str, n_hist: int, rows: np.ndarray, flags: tuple[str, ...]) -> TraceImage:
    src = build / f"trace_{entry}.c"
    src.write_text(_harness(entry, n_hist, len(rows), rows))
    inc = (f"-I{build}", f"-I{CSRC_PIL}")
    objs = [
        tc.compile(src, build / f"trace_{entry}.o", flags + inc),
        tc.compile(CSRC_PIL / "startup.c", build / "startup.o", flags + inc),
        tc.compile(build / "dly_f32.c", build / "dly_f32.o", flags + inc),
    ]
    elf = tc.link(
        objs,
        build / f"trace_{entry}.elf",
        (*flags, *LINK_FLAGS, f"-T{CSRC_PIL / 'm4f.ld'}", "-nostdlib"),
        ("-lm", "-lc", "-lgcc"),
    )
    return trace_image_of(elf, entry)


@dataclass
class StepCycles:
    """Estimated cycles per call (P = 2) of the float32 step without (0) and with the predictor (N)."""

    n: int
    step0: list[CallCycles]
    stepN: list[CallCycles]
    code_bytes: dict[str, int]

    def mean(self, which: str) -> float:
        return float(np.mean([c.at(P_NOMINAL) for c in getattr(self, which)]))


def step_cycles(n: int, rows: np.ndarray, build: Path, cfg: Config | None = None) -> StepCycles:
    """Trace dly_step0 and dly_stepN over ``rows`` ((k, 18): eta nu ctrl ref dt) in QEMU."""
    cfg = cfg or Config()
    build = Path(build)
    build.mkdir(parents=True, exist_ok=True)
    tc = find_toolchain()
    flags = makefile_flags(GENERATED / "Makefile")
    fns = [
        step_status_function(cfg, "dly_step0"),
        step_status_with_history(cfg.with_options(delay_steps=n), "dly_stepN"),
    ]
    for fname, text in emit_c(
        fns, cfg, CodegenOptions(name="dly_f32", casadi_real="float"), "delay cost estimate"
    ).items():
        (build / fname).write_text(text)
    out = {}
    for entry, nh in (("dly_step0", 0), ("dly_stepN", 3 * n)):
        img = _image(tc, build, entry, nh, rows, flags)
        out[entry] = trace_calls(tc, img, len(rows))
    sizes = {}
    nm = subprocess.run(
        [tc.nm, "-S", "--size-sort", str(build / "dly_f32.o")], capture_output=True, text=True, check=True
    ).stdout
    for line in nm.splitlines():
        parts = line.split()
        if len(parts) == 4:
            sizes[parts[3]] = int(parts[1], 16)
    return StepCycles(n, out["dly_step0"], out["dly_stepN"], sizes)


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.delay.cycles", __doc__.splitlines()[0])
    ap.add_argument(
        "--rows", type=int, default=100, help="recorded closed-loop rows to trace, evenly spread (default 100)"
    )
    ap.add_argument("--n", type=int, nargs="+", default=[1, 2, 10], help="delay_steps values (default 1 2 10)")
    ap.add_argument("--build", type=Path, default=None, help="build folder (default: a temporary one)")
    args = ap.parse_args(argv)
    from symbolic.config import DELAY_STEPS_MAX

    if not 1 <= args.rows <= 1500:
        ap.error(f"--rows {args.rows}: must be 1 to 1500 (the PIL's recorded rows)")
    bad = [n for n in args.n if not 1 <= n <= DELAY_STEPS_MAX]
    if bad:
        ap.error(f"--n {bad[0]}: must be 1 to {DELAY_STEPS_MAX} (options.delay_steps)")
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="uuv_delay_cycles_") as tmp:
            build = args.build or Path(tmp)
            rows = recorded_inputs(None, build / "closed_loop").rows()
            rows = rows[np.linspace(0, len(rows) - 1, args.rows).astype(int)]
            print(
                f"float32 step on the Cortex-M4F, {args.rows} recorded rows, P = {P_NOMINAL} "
                "(TRM timings over the QEMU trace)"
            )
            print(
                "| delay_steps | step0 [cycles] | stepN [cycles] | added | ctl_step(N) estimate | x ctl_step(0) | "
                "stepN code [bytes] |"
            )
            print("|---|---|---|---|---|---|---|")
            for n in args.n:
                r = step_cycles(n, rows, build / f"n{n}")
                add = r.mean("stepN") - r.mean("step0")
                est = CTL_STEP_N0 + add
                print(
                    f"| {n} | {r.mean('step0'):.0f} | {r.mean('stepN'):.0f} | {add:.0f} | {est:.0f} | "
                    f"{est / CTL_STEP_N0:.2f} | {r.code_bytes.get('dly_stepN', 0)} |",
                    flush=True,
                )
    except ToolchainMissing as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (M4fError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
