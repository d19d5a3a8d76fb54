"""`python -m validation`: the main job. Export the C, compile it, check it in the loop, summarise.

Steps: (1) export generated/ from the law and the configuration; (2) compile
generated/uuv_dsmc.c with the host compiler; (3) compare the compiled rhs and
step with the CasADi functions at random non-singular inputs (SIL); (4) run
the paper's three scenarios with the compiled C in the closed loop and the
CasADi controller as cross-check; (5) where the Cortex-M4F toolchain and QEMU
are installed, run the float32 controller on the emulated target (PIL) and
check it against the host double build; (6) print a short summary. Exit
status 1 if any comparison is off or a run fails, 2 on a configuration or
build error or an --out it cannot write, 130 on Ctrl-C. Figures: `python -m validation.reproduce`; full PIL printout:
`python -m validation.pil`.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from codegen.export import DEFAULT_OUT, OutputError, export
from codegen.functions import controller_functions
from codegen.precision import FLOAT32
from symbolic import cli
from symbolic.config import Config

from validation.host.build import HOST_FLAGS, BuildError
from validation.sim.closed_loop import build_closed_loop
from validation.host.compare import column_scaled_error
from validation.target.m4f import ToolchainMissing
from validation.sim.metrics import ENGINE_AGREEMENT
from validation.target.pil import run_pil
from validation.sim.references import REFERENCES, get_reference
from validation.sim.reproduce import run_scenario
from validation.host.sampling import random_inputs
from validation.host.sil import compile_generated
from validation.sim.simulate import Setup

# Same bound and reasoning as tests/generated_c/test_sil.py: C and CasADi run one instruction list.
SIL_RTOL = 1e-12


def _max_rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(column_scaled_error(a, b).max())


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation", __doc__.splitlines()[0])
    cli.add_config_arguments(ap)
    ap.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_OUT,
        help=f"where to export the C (default: {DEFAULT_OUT}; see codegen/paths.py)",
    )
    ap.add_argument("--samples", type=int, default=10_000, help="random inputs for the SIL check (>= 1)")
    args = ap.parse_args(argv)
    if args.samples < 1:
        ap.error(f"--samples = {args.samples}: must be >= 1")
    cfg = cli.configuration(args)
    # every build (SIL library, closed loop, PIL) in one temporary folder, removed at the end or on Ctrl-C
    with tempfile.TemporaryDirectory(prefix="uuv_dsmc_validation_") as build:
        return _run(cfg, args, Path(build))


def _run(cfg: Config, args: argparse.Namespace, build: Path) -> int:
    try:
        t0 = time.perf_counter()
        written = export(cfg, args.out)
        t_export = time.perf_counter() - t0
        t0 = time.perf_counter()
        ctl = compile_generated(args.out, build / "sil")
        t_build = time.perf_counter() - t0
    except OutputError as exc:
        raise cli.UsageError(f"--out {args.out}: cannot write ({exc.reason})") from None
    except BuildError as exc:
        raise cli.UsageError(str(exc)) from None

    cli.stop_if_interrupted()  # between stages: a Ctrl-C swallowed inside one still stops the job
    fns = {f.name(): f for f in controller_functions(cfg)}
    rhs, step = fns["uuv_dsmc_rhs"], fns["uuv_dsmc_step"]
    x = random_inputs(args.samples, np.random.default_rng(0))
    rows = [ctl.rhs(*x.row(i)[:4]) for i in range(len(x))]
    c_dot = np.array([r[0] for r in rows])
    c_diag = np.array([r[1] for r in rows])
    c_next = np.array([ctl.step(*x.row(i))[0] for i in range(len(x))])
    ref_rhs = rhs.map(len(x))(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T)
    ref_next = step.map(len(x))(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T, x.dt.T)[0]
    errs = {
        "ctrl_dot": _max_rel(c_dot, np.asarray(ref_rhs[0]).T),
        "diag": _max_rel(c_diag, np.asarray(ref_rhs[1]).T),
        "ctrl_next": _max_rel(c_next, np.asarray(ref_next).T),
    }
    ok = all(e <= SIL_RTOL for e in errs.values())

    print(f"export   {t_export:.2f} s: {len(written.files)} files into {args.out}")
    for name, n in written.instructions.items():
        print(f"         {name}: {n} CasADi instructions")
    print(f"compile  {t_build:.2f} s: cc {' '.join(HOST_FLAGS)}")
    print(f"SIL      {len(x)} random inputs, compiled C vs CasADi (max scaled rel. error, bound {SIL_RTOL:g}):")
    for name, e in errs.items():
        print(f"         {name:9s} {e:.2e}  {'ok' if e <= SIL_RTOL else 'FAIL'}")

    cli.stop_if_interrupted()
    t0 = time.perf_counter()
    # The loop and the PIL run the C just exported into --out, not the committed copy.
    loop = build_closed_loop(
        cfg, Setup.paper(get_reference("circle"), cfg).plant, build_dir=build / "loop", controller_dir=args.out
    )
    print(
        "closed loop, paper's setup (sec. 4), compiled C vs CasADi in the loop "
        f"(bound {ENGINE_AGREEMENT['position']:g} m):"
    )
    for name in REFERENCES:
        run = run_scenario(name, cfg, loop, rhs, step)
        agree = run.difference is not None and run.difference.within(**ENGINE_AGREEMENT)
        good = run.c.finished and agree
        ok &= good
        print(
            f"         {name:9s} e RMS last quarter {run.metrics.e_rms_last_quarter:.3f} m, "
            f"C - CasADi {run.difference.position:.1e} m  {'ok' if good else 'FAIL'}"
        )
    print(f"         ({time.perf_counter() - t0:.1f} s; figures and the full table: python -m validation.reproduce)")

    cli.stop_if_interrupted()
    t0 = time.perf_counter()
    if cfg != Config():
        print("PIL      skipped: its edge cases and error model are those of the default configuration")
    else:
        try:
            pil = run_pil(build / "pil", generated=args.out)
        except ToolchainMissing as exc:
            print(f"PIL      skipped: {exc}")
        else:
            ctl = pil.instructions(FLOAT32)["ctl_step"]
            ok &= not pil.problems
            print(
                f"PIL      Cortex-M4F (QEMU), float32 vs host double on {pil.n_recorded} recorded inputs: "
                f"{'ok' if not pil.problems else 'FAIL: ' + '; '.join(pil.problems)}\n"
                f"         ctl_step {ctl[0]:.0f} instructions (mean), controller text {pil.controller_text} B "
                f"({time.perf_counter() - t0:.1f} s; full printout: python -m validation.pil)"
            )
    print("result   " + ("all checks passed" if ok else "FAILED"))
    return cli.Exit.OK if ok else cli.Exit.FAILED


if __name__ == "__main__":
    sys.exit(main())
