"""`python -m codegen.export`: write the controller's C into generated/ (stages: validate, build, emit, write).

    python -m codegen.export [--out DIR] [--config FILE] [--variant paper|corrected]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from symbolic.config import VARIANTS, Config, ConfigError, load_config

from .emit import CodegenOptions, emit_c
from .functions import controller_functions

__all__ = ["DEFAULT_OUT", "export", "main"]

DEFAULT_OUT = Path(__file__).resolve().parent.parent / "generated"

_DOC = """
Signals (SI units, angles in rad):
  eta  = (x, y, psi)               earth-frame position [m] and yaw
  nu   = (u, v, r)                 body surge, sway [m/s] and yaw rate [rad/s]
  ctrl = (tau_u, tau_r, F1_hat, F2_hat, F3_hat)
                                   controller state: surge force [N], yaw torque [N m],
                                   lumped-term estimates [N], [N], [N m]
  ref  = (xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot)
                                   reference position and its two derivatives
  dt                               controller step [s]
  ctrl_dot = (T1, T2, F1_hat_dot, F2_hat_dot, F3_hat_dot)
  diag = (xe, ye, psi_e, ue, alpha_ve, re, S1, S2, ud, alpha_vd, rd, E, Q1, Q2, Q2_dot)
  step: ctrl_next = ctrl + dt ctrl_dot (explicit Euler), tau_u and tau_r
        clamped to their limits; tau = ctrl_next[0:2].
  flags = (singular_guard, yaw_gain_low, reverse, saturated), 1.0 or 0.0.
The paper's law is singular where vp = 0 or cos(psi_e) = 0 (rd divides by
vp cos(psi_e)); with guards on, vp >= vp_min and |vp cos(psi_e)| >= rd_den_min
(sign kept) in the divisions, and the status flags report when they act.
Anti-windup: while an input is at its limit and its rate points outward, that
rate and the rate of F1_hat (surge) or F3_hat (yaw) are zero.
Memory: no allocation; call NAME_work() for the sizes of the caller-owned
arg/res/iw/w arrays (NAME_SZ_* in the header).
"""


def export(cfg: Config, out: Path, name: str = "uuv_dsmc") -> list[tuple[Path, dict[str, int]]]:
    """Write NAME.c / NAME.h into ``out``; returns the files with each function's instruction count."""
    functions = controller_functions(cfg, name)
    files = emit_c(functions, cfg, CodegenOptions(name=name), _DOC)
    out.mkdir(parents=True, exist_ok=True)
    counts = {f.name(): f.n_instructions() for f in functions}
    written = []
    for fname, text in files.items():
        path = out / fname
        # newline="\n" so the committed bytes are the same on every platform.
        path.write_text(text, newline="\n")
        written.append((path, counts))
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m codegen.export", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default: generated/)")
    ap.add_argument("--config", type=Path, default=None, help="TOML configuration (default: the paper's values)")
    ap.add_argument("--variant", choices=VARIANTS, default=None, help="F2 adaptive law (overrides the config)")
    args = ap.parse_args(argv)
    try:
        cfg = load_config(args.config)
        if args.variant is not None:
            cfg = cfg.with_options(variant=args.variant)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    written = export(cfg, args.out)
    for path, _ in written:
        print(f"wrote {path}")
    for fname, n in written[0][1].items():
        print(f"  {fname}: {n} CasADi instructions")
    return 0


if __name__ == "__main__":
    sys.exit(main())
