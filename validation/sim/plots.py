"""One PNG per run with the panels of the paper's Figs. 4-6 (files only: Agg canvas, no window, no pyplot).

Panels as in the paper: (a) path with reference, (b) e and psi_e, (c) u, v,
r, (d) S1, S2, (e) F_i - F_i_hat, (f) tau_u, tau_r. Colours follow the
paper's legend: red dotted = desired/reference, blue solid = actual. In (c)
the desired surge ud (8) and yaw rate rd (26) are drawn as references too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from symbolic import cli

from .analysis import RunSignals

__all__ = ["plot_run"]

ACTUAL = dict(color="tab:blue", lw=0.9)
DESIRED = dict(color="red", ls=":", lw=1.3)


def _stack(subfig, n: int):
    axes = subfig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel("t (s)", fontsize=8)
    return axes


def _ylabel(ax, text: str) -> None:
    ax.set_ylabel(text, fontsize=8)


def plot_run(sig: RunSignals, path: Path, title: str, dpi: int = 100) -> Path:
    """Write the six-panel figure of ``sig`` to ``path`` (PNG) and return the path."""
    traj = sig.trajectory
    t = sig.t
    fig = Figure(figsize=(15, 9.2), layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle(title, fontsize=10)
    sub = fig.subfigures(2, 3, wspace=0.02, hspace=0.02)

    # (a) path: the whole recorded trajectory, reference over the same times
    ax = sub[0, 0].subplots()
    ax.plot(traj.ref[:, 0], traj.ref[:, 1], label="desired", **DESIRED)
    ax.plot(traj.X[:, 0], traj.X[:, 1], label="actual", **ACTUAL)
    ax.plot(traj.X[0, 0], traj.X[0, 1], "o", color="tab:blue", ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)", fontsize=8)
    _ylabel(ax, "y (m)")
    ax.tick_params(labelsize=7)
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(fontsize=7, loc="best")
    sub[0, 0].suptitle("(a) trajectory", fontsize=9)

    # (b) position and heading errors
    a = _stack(sub[0, 1], 2)
    a[0].plot(t, sig.e, **ACTUAL)
    _ylabel(a[0], "e (m)")
    a[1].plot(t, sig.psi_e, **ACTUAL)
    _ylabel(a[1], "psi_e (rad)")
    sub[0, 1].suptitle("(b) tracking errors of position and yaw", fontsize=9)

    # (c) velocities, with the desired surge ud and yaw rate rd
    a = _stack(sub[0, 2], 3)
    a[0].plot(t, sig["ud"], label="ud", **DESIRED)
    a[0].plot(t, sig.X[:, 3], label="u", **ACTUAL)
    a[0].legend(fontsize=6, loc="best")
    _ylabel(a[0], "u (m/s)")
    a[1].plot(t, sig.X[:, 4], **ACTUAL)
    _ylabel(a[1], "v (m/s)")
    rd = sig["rd"]
    a[2].plot(t, rd, label="rd", **DESIRED)
    a[2].plot(t, sig.X[:, 5], label="r", **ACTUAL)
    # rd is unbounded near cos(psi_e) = 0: clip the view to what r does, with margin
    lim = 1.5 * max(np.max(np.abs(sig.X[:, 5])), 1e-3)
    if np.max(np.abs(rd)) > lim:
        a[2].set_ylim(-lim, lim)
    a[2].legend(fontsize=6, loc="best")
    _ylabel(a[2], "r (rad/s)")
    sub[0, 2].suptitle("(c) velocity tracking", fontsize=9)

    # (d) sliding surfaces (15), (35)
    a = _stack(sub[1, 0], 2)
    a[0].plot(t, sig["S1"], **ACTUAL)
    _ylabel(a[0], "S1")
    a[1].plot(t, sig["S2"], **ACTUAL)
    _ylabel(a[1], "S2")
    sub[1, 0].suptitle("(d) sliding surfaces", fontsize=9)

    # (e) estimation errors of the lumped terms
    a = _stack(sub[1, 1], 3)
    for i, unit in enumerate(("N", "N", "N m")):
        a[i].plot(t, sig.F_error[:, i], **ACTUAL)
        _ylabel(a[i], f"F{i + 1} - F{i + 1}_hat ({unit})")
    sub[1, 1].suptitle("(e) adaptive approximation errors", fontsize=9)

    # (f) control inputs
    a = _stack(sub[1, 2], 2)
    a[0].plot(t, sig.tau[:, 0], **ACTUAL)
    _ylabel(a[0], "tau_u (N)")
    a[1].plot(t, sig.tau[:, 1], **ACTUAL)
    _ylabel(a[1], "tau_r (N m)")
    sub[1, 2].suptitle("(f) control inputs", fontsize=9)

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with cli.replacing(path) as tmp:  # whole or absent, even under Ctrl-C
        fig.savefig(tmp, dpi=dpi)
    return path
