"""`python -m codegen.export`: write the controller's C into generated/ (stages: validate, build, emit, write).

    python -m codegen.export [--out DIR] [--config FILE] [--variant paper|corrected]

Writes, for the double and the float32 precision, the CasADi functions
(uuv_dsmc.c/.h, uuv_dsmc_f32.c/.h) and the friendly API over them
(uuv_dsmc_api.c/.h, uuv_dsmc_f32_api.c/.h), plus uuv_dsmc_status.h, a
Makefile for host and Cortex-M4F static libraries (``make shared``: a host
shared library per precision) and an example main: the firmware, every
``*.c`` of the folder compiling on its own. The Frama-C/Eva
drivers of the APIs go into its subfolder ``analysis/`` (uuv_dsmc_eva.c,
uuv_dsmc_f32_eva.c, read by ``python -m validation.formal``, never compiled
into the controller: they include Frama-C's own headers).
Without --out it writes into the checkout's generated/, or into ./generated
when uuv-dsmc is installed (the rule is codegen/paths.py's).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

from symbolic import cli
from symbolic.config import Config
from symbolic.guards import status_flag_names
from symbolic.signals import CTRL, continuous_state, state_entries

from .api import render_api, render_eva_driver, render_support_files
from .emit import CodegenOptions, emit_c
from .functions import controller_functions
from .paths import DEFAULT_OUT
from .precision import PRECISIONS

__all__ = ["DEFAULT_OUT", "ExportResult", "OutputError", "export_doc", "export", "source_folder", "main"]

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
  step_status: the step plus flags = (singular_guard, yaw_gain_low, reverse,
        saturated), each 1 or 0, at ctrl_next (what the C API calls).
  The friendly API (state struct, init, step with status code) is in
  NAME_api.h.
The paper's law is singular where vp = 0 or cos(psi_e) = 0 (rd divides by
vp cos(psi_e)); with guards on, vp >= vp_min and |vp cos(psi_e)| >= rd_den_min
(sign kept) in the divisions, and the status flags report when they act.
Anti-windup: while an input is at its limit and its rate points outward, that
rate and the rate of F1_hat (surge) or F3_hat (yaw) are zero.
Memory: no allocation; call NAME_work() for the sizes of the caller-owned
arg/res/iw/w arrays (NAME_SZ_* in the header). Every input pointer arg[i]
must be valid (unlike CasADi's default, a null input is not read as zeros);
a null output res[i] is skipped.
"""


def export_doc(cfg: Config) -> str:
    """The files' description of the signals: _DOC, then what the configuration adds to the state (none by default)."""
    entries = state_entries(cfg)[len(CTRL) :]
    if not entries:
        return _DOC
    names = [e.name for e in entries]
    if cfg.options.delay_steps:
        names = [n for n in names if not n.startswith("hist")] + [f"hist0_* .. hist{cfg.options.delay_steps - 1}_*"]
    lines = [
        "",
        f"This configuration's controller state ctrl[{len(CTRL) + len(entries)}]: the five above, then",
        "  " + ", ".join(names) + " (NAME_api.h lists each with its unit, meaning and box).",
        f"  ctrl_dot: the rates of {', '.join(continuous_state(cfg))};",
        f"  flags = ({', '.join(status_flag_names(cfg.options))}).",
    ]
    if cfg.options.forward:
        lines.append("  rhs's mode: the forward supervisor's mode the step stores (1 track, 0 approach).")
    if cfg.options.delay_steps:
        lines.append(
            f"  rhs's pred: eta, nu predicted over the {cfg.options.delay_steps} stored periods (the law's input)."
        )
    return _DOC + "\n".join(lines) + "\n"


@dataclass(frozen=True)
class ExportResult:
    files: list[Path]
    instructions: dict[str, int]  # CasADi instruction count per emitted function


class OutputError(OSError):
    """The output folder could not be created or a file in it written (an OSError, with the folder)."""

    def __init__(self, out: Path, cause: OSError):
        super().__init__(cause.errno, cause.strerror, cause.filename)
        self.out = Path(out)
        self.cause = cause

    @property
    def reason(self) -> str:
        why = self.cause.strerror or str(self.cause)
        name = self.cause.filename
        return f"{why}: {name}" if name is not None and Path(name) != self.out else why


def export(cfg: Config, out: Path) -> ExportResult:
    """Write every generated file into ``out`` (created if needed); OutputError (an OSError) if it cannot."""
    files: dict[str, str] = {}
    counts: dict[str, int] = {}
    for p in PRECISIONS:
        functions = controller_functions(cfg, p.prefix)
        c_files = emit_c(functions, cfg, CodegenOptions(name=p.prefix, casadi_real=p.real), export_doc(cfg))
        files.update(c_files)
        files.update(render_api(p, cfg, functions, c_files[p.source], c_files[p.header]))
        files.update(render_eva_driver(p, cfg))
        counts.update({f.name(): f.n_instructions() for f in functions})
    files.update(render_support_files(cfg))
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "analysis").mkdir(exist_ok=True)
        # All files or none (an interrupted export never mixes old and new C); newline="\n" so the committed
        # bytes are the same on every platform.
        written = cli.write_files(out, dict(sorted(files.items())), newline="\n")
        for old in _moved_away(out):
            old.unlink()
    except OSError as exc:
        raise OutputError(out, exc) from exc
    return ExportResult(written, counts)


def source_folder(cfg: Config, generated: Path, default: Path, into: Path) -> Path:
    """The folder of C a command reads: ``generated`` (its --generated), or for a --config other than the default
    configuration a fresh export of it into ``into``; UsageError when both name a non-default source."""
    if cfg == Config():
        return Path(generated)
    if Path(generated) != Path(default):
        raise cli.UsageError(f"--config and {cli.GENERATED_FLAG} {generated}: give one (--config exports its own C)")
    try:
        export(cfg, Path(into))
    except OutputError as exc:
        raise cli.UsageError(f"cannot export the configuration into {into} ({exc.reason})") from None
    return Path(into)


def _moved_away(out: Path) -> list[Path]:
    """Eva drivers an earlier export wrote beside the firmware (now in analysis/), recognised by their first line:
    left there, they would break a ``cc -c *.c`` of the folder."""
    found = []
    for p in PRECISIONS:
        old = out / f"{p.prefix}_eva.c"
        try:
            with old.open() as fh:
                first = fh.readline()
        except OSError:
            continue
        if first.startswith(f"/* {old.name}: GENERATED by `python -m codegen.export`."):
            found.append(old)
    return found


def _check_out(out: Path) -> str | None:
    """Why ``out`` cannot receive the files, found before the emission (None if it can, as far as one can tell)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return OutputError(out, exc).reason
    if not os.access(out, os.W_OK | os.X_OK):
        return "Permission denied"
    return None


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m codegen.export", __doc__.splitlines()[0])
    ap.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT}; see codegen/paths.py)"
    )
    cli.add_config_arguments(ap)
    args = ap.parse_args(argv)
    cfg = cli.configuration(args)
    # The folder is checked before the emission, and the writing itself is guarded too.
    why = _check_out(args.out)
    if why is None:
        try:
            result = export(cfg, args.out)
        except OutputError as exc:
            why = exc.reason
    if why is not None:
        raise cli.UsageError(f"--out {args.out}: cannot write ({why})")
    for path in result.files:
        print(f"wrote {path}")
    for fname, n in result.instructions.items():
        print(f"  {fname}: {n} CasADi instructions")
    return cli.Exit.OK


if __name__ == "__main__":
    sys.exit(main())
