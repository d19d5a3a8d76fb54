"""The side-by-side basin of docs/forward.md: reversed and converged by start, the paper law against a candidate."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["basin_pair"]


def _wrapped(heading: np.ndarray) -> np.ndarray:
    return np.mod(heading + math.pi, 2 * math.pi) - math.pi


def basin_pair(df: pd.DataFrame, left: str, right: str, path: Path, bins: int = 10) -> Path:
    """Reversed (top) and converged (bottom) fraction over start along x heading, candidates ``left`` and ``right``.

    Pooled over every other factor of the draws (cross offset included): each
    cell is the fraction of the runs that started there. Both candidates ran
    the very same draws.
    """
    fig = Figure(figsize=(9.0, 7.0))
    axes = fig.subplots(2, 2, sharex=True, sharey=True, squeeze=False)
    edges_a = np.linspace(df["along"].min(), df["along"].max() + 1e-9, bins + 1)
    edges_h = np.linspace(-math.pi, math.pi, bins + 1)
    for col, name in enumerate((left, right)):
        d = df[df["candidate"] == name]
        h = _wrapped(d["heading"].to_numpy())
        tot, _, _ = np.histogram2d(d["along"], h, [edges_a, edges_h])
        for row, (metric, cmap) in enumerate((("reversed", "Reds"), ("converged", "Greens"))):
            hit, _, _ = np.histogram2d(d["along"], h, [edges_a, edges_h], weights=d[metric].astype(float))
            with np.errstate(invalid="ignore", divide="ignore"):
                frac = hit / tot
            ax = axes[row, col]
            im = ax.pcolormesh(edges_a, edges_h, frac.T, cmap=cmap, vmin=0, vmax=1)
            ax.set_title(f"{name}: {metric} {100 * d[metric].mean():.1f} % of {len(d)} runs", fontsize=9)
            ax.axvline(0, color="k", lw=0.5)
            for y in (-math.pi / 2, math.pi / 2):
                ax.axhline(y, color="k", lw=0.5, ls=":")
            if row == 1:
                ax.set_xlabel("start along the reference's tangent [m] (+ ahead)", fontsize=8)
            if col == 0:
                ax.set_ylabel("start heading psi(0) - psi_d(0) [rad]", fontsize=8)
            fig.colorbar(im, ax=ax, fraction=0.046)
    fig.suptitle(
        "Same draws of the default campaign: paper law vs forward supervisor (dotted: |psi_e(0)| = pi/2)", fontsize=9
    )
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=90)
    return path
