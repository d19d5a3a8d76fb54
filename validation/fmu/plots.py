"""The closed-loop comparison figure: the FMU loop's path over the C loop's, and their difference (Agg, file only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from symbolic import cli

from .checks import LoopComparison

__all__ = ["plot_comparison"]


def plot_comparison(cmp: LoopComparison, path: Path, dpi: int = 100) -> Path:
    """Three panels: (a) path, reference, C loop and FMU loop; (b) tau_u, tau_r of both;
    (c) |FMU - C| of every state, input and controller-state entry per sample."""
    c, f = cmp.c, cmp.fmu
    n = min(c.completed, f.completed)
    fig = Figure(figsize=(14, 4.6), layout="constrained")
    FigureCanvasAgg(fig)
    verdict = "bit-identical" if cmp.identical else f"{sum(cmp.differing.values())} entries differ"
    fig.suptitle(
        f"FMU (fmpy FMU2Slave) vs compiled C loop, {c.setup.reference.name}, dt = {c.setup.dt} s, {n} steps: {verdict}",
        fontsize=10,
    )
    ax = fig.add_subplot(1, 3, 1)
    ax.plot(c.ref[:, 0], c.ref[:, 1], color="red", ls=":", lw=1.3, label="reference")
    ax.plot(c.X[:, 0], c.X[:, 1], color="tab:blue", lw=2.5, alpha=0.5, label="C loop")
    ax.plot(f.X[:, 0], f.X[:, 1], color="black", lw=0.8, ls="--", label="FMU loop")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)"), ax.legend(fontsize=8)
    ax.set_title("(a) path", fontsize=9)

    ax = fig.add_subplot(1, 3, 2)
    for j, (name, col) in enumerate((("tau_u (N)", "tab:blue"), ("tau_r (N m)", "tab:orange"))):
        ax.plot(c.t[:n], c.tau[:n, j], color=col, lw=2.5, alpha=0.5, label=f"{name}, C loop")
        ax.plot(f.t[:n], f.tau[:n, j], color="black", lw=0.6, ls="--", label=f"{name}, FMU" if j == 0 else None)
    ax.set_xlabel("t (s)"), ax.legend(fontsize=7), ax.set_title("(b) inputs", fontsize=9)

    ax = fig.add_subplot(1, 3, 3)
    dX = np.max(np.abs(f.X[: n + 1] - c.X[: n + 1]), axis=1)
    dctrl = np.max(np.abs(f.ctrl[: n + 1] - c.ctrl[: n + 1]), axis=1)
    ax.plot(c.t[: n + 1], dX, label="max |X_fmu - X_c| (pose, velocities)")
    ax.plot(c.t[: n + 1], dctrl, ls="--", label="max |ctrl_fmu - ctrl_c| (tau, estimates)")
    top = max(float(dX.max(initial=0.0)), float(dctrl.max(initial=0.0)))
    ax.set_ylim(-1.0, 1.0) if top == 0.0 else ax.set_yscale("symlog", linthresh=1e-15)
    ax.set_xlabel("t (s)"), ax.legend(fontsize=7)
    ax.set_title(f"(c) difference: max = {top:g}", fontsize=9)
    for a in fig.axes:
        a.grid(True, lw=0.3, alpha=0.6)
        a.tick_params(labelsize=7)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with cli.replacing(path) as tmp:  # whole or absent, even under Ctrl-C
        fig.savefig(tmp, dpi=dpi)
    return path
