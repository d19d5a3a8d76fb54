"""The campaign's PNGs (Agg canvas, files only): basin heatmaps, convergence against each factor,
e RMS distributions."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .spec import FACTORS, PLANT_FACTORS
from .stats import wilson

__all__ = ["HEADING_SLICES", "basin_heatmap", "factor_plot", "e_rms_plot", "write_plots"]

#: Heading slices of the basin maps: psi(0) - psi_d(0) in 8 bins of pi/4 centred on -pi, ..., 3 pi/4.
HEADING_SLICES = 8
_NUMERIC = [k for k, f in FACTORS.items() if f.options is None] + [f"f_{n}" for n in PLANT_FACTORS]


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=90)
    return path


def _edges(values: np.ndarray, nbins: int) -> np.ndarray:
    u = np.unique(values)
    if len(u) <= nbins:  # a grid: one cell per grid value
        mid = (u[1:] + u[:-1]) / 2 if len(u) > 1 else np.array([])
        step = (u[1] - u[0]) if len(u) > 1 else 1.0
        return np.concatenate([[u[0] - step / 2], mid, [u[-1] + step / 2]])
    return np.linspace(values.min(), values.max() + 1e-9, nbins + 1)


def basin_heatmap(df: pd.DataFrame, path: Path, title: str) -> Path:
    """Converged (top) and reversed (bottom) fraction over along x cross, one column per heading slice."""
    width = 2 * math.pi / HEADING_SLICES
    slice_of = (
        np.floor((np.mod(df["heading"].to_numpy() + math.pi + width / 2, 2 * math.pi)) / width).astype(int)
        % HEADING_SLICES
    )
    ex, ey = _edges(df["along"].to_numpy(), 12), _edges(df["cross"].to_numpy(), 12)
    fig = Figure(figsize=(2.3 * HEADING_SLICES, 5.2))
    fig.suptitle(title, fontsize=9)
    axes = fig.subplots(2, HEADING_SLICES, sharex=True, sharey=True, squeeze=False)
    for row, (col, cmap) in enumerate((("converged", "Greens"), ("reversed", "Reds"))):
        for s in range(HEADING_SLICES):
            d = df[slice_of == s]
            ax = axes[row, s]
            hit, _, _ = np.histogram2d(d["along"], d["cross"], [ex, ey], weights=d[col].astype(float))
            tot, _, _ = np.histogram2d(d["along"], d["cross"], [ex, ey])
            with np.errstate(invalid="ignore", divide="ignore"):
                frac = hit / tot
            im = ax.pcolormesh(ex, ey, frac.T, cmap=cmap, vmin=0, vmax=1)
            centre = -math.pi + s * width
            ax.set_title(f"{col}, heading {centre:+.2f}", fontsize=7)
            ax.tick_params(labelsize=6)
            if row == 1:
                ax.set_xlabel("along (m, + ahead)", fontsize=7)
            if s == 0:
                ax.set_ylabel("cross (m, + left)", fontsize=7)
        fig.colorbar(im, ax=list(axes[row]), fraction=0.01, pad=0.01)
    return _save(fig, path)


def factor_plot(df: pd.DataFrame, path: Path) -> Path | None:
    """Converged and reversed fraction (95 % Wilson bars) against each factor that varies."""
    factors = [
        f for f in ("scenario", "controller_variant", "precision", "dt", "noise_scale", "delay") if df[f].nunique() > 1
    ]
    factors += [f for f in _NUMERIC if f in df and df[f].nunique() > 8 and f not in factors]
    if not factors:
        return None
    ncol = 4
    nrow = math.ceil(len(factors) / ncol)
    fig = Figure(figsize=(4 * ncol, 2.6 * nrow))
    axes = fig.subplots(nrow, ncol, squeeze=False).ravel()
    for ax, f in zip(axes, factors):
        col = df[f]
        if col.nunique() <= 8:
            levels = sorted(col.unique())
            groups = [df[col == v] for v in levels]
            x = np.arange(len(levels))
            ax.set_xticks(x, [f"{v:g}" if isinstance(v, float) else str(v) for v in levels], fontsize=7)
        else:
            edges = np.quantile(col, np.linspace(0, 1, 9))
            idx = np.clip(np.searchsorted(edges, col, side="right") - 1, 0, 7)
            groups = [df[idx == i] for i in range(8)]
            x = (edges[1:] + edges[:-1]) / 2
        for metric, colour in (("converged", "tab:green"), ("reversed", "tab:red")):
            ci = np.array([wilson(int(g[metric].sum()), len(g)) for g in groups])
            ax.errorbar(
                x,
                ci[:, 0],
                yerr=np.clip([ci[:, 0] - ci[:, 1], ci[:, 2] - ci[:, 0]], 0, 1),
                fmt="o-",
                ms=3,
                lw=1,
                color=colour,
                label=metric,
                capsize=2,
            )
        ax.set_ylim(-0.03, 1.03)
        ax.set_title("variant (that ran)" if f == "controller_variant" else f, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, lw=0.3)
    axes[0].legend(fontsize=7)
    for ax in axes[len(factors) :]:
        ax.set_visible(False)
    fig.tight_layout()
    return _save(fig, path)


def e_rms_plot(df: pd.DataFrame, path: Path) -> Path:
    """Histograms (log x) of e RMS over the last quarter, per scenario and law; blow-ups counted apart."""
    fig = Figure(figsize=(10, 3.4))
    axes = fig.subplots(1, 2, squeeze=False)[0]
    e = df["e_rms_last_quarter"].where(df["finite"])
    pos = e[e > 0].dropna()
    bins = np.logspace(np.log10(max(pos.min(), 1e-4)), np.log10(max(pos.max(), 1e-3)), 50) if len(pos) else 10
    for ax, by in zip(axes, ("scenario", "controller_variant")):
        for v in sorted(df[by].unique()):
            sel = e[(df[by] == v)].dropna()
            ax.hist(sel, bins=bins, histtype="step", label=f"{v} ({len(sel)})")
        ax.set_xscale("log")
        ax.set_xlabel("e RMS over the last quarter (m)", fontsize=8)
        ax.set_ylabel("runs", fontsize=8)
        name = "law" if by == "controller_variant" else by
        ax.legend(fontsize=7, title=f"by {name}; {int((~df['finite']).sum())} blew up", title_fontsize=7)
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    return _save(fig, path)


def write_plots(df: pd.DataFrame, out: Path, prefix: str = "") -> list[Path]:
    """Every plot of one controller's runs into ``out``, file names starting with ``prefix``; returns the paths.
    The law of a run is the one that ran (``controller_variant``)."""
    out = Path(out)
    paths = []
    law = df["controller_variant"]
    if df["along"].nunique() > 1 and df["cross"].nunique() > 1:
        for v in sorted(law.unique()):
            paths.append(
                basin_heatmap(
                    df[law == v],
                    out / f"{prefix}basin_{v}.png",
                    f"{prefix.rstrip('_') + ': ' if prefix else ''}{v} law: fraction of runs "
                    f"converged / reversed by start, per heading slice ({(law == v).sum()} runs)",
                )
            )
    p = factor_plot(df, out / f"{prefix}factors.png")
    if p is not None:
        paths.append(p)
    paths.append(e_rms_plot(df, out / f"{prefix}e_rms.png"))
    return paths
