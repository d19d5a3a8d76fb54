"""Paired comparison of controllers on the very same runs: per-metric differences with 95 % confidence intervals.

Two controllers run on the same RunSpec draws (common random numbers: same
plant, start, noise, disturbance; only the controller differs), so each run
is a pair and the comparison is paired: the runs' own difficulty cancels and
the intervals are far narrower than those of two independent campaigns.

Public interface (the campaign command uses it; the tuner and later reports may):

* ``compare(a: DataFrame, b: DataFrame, seed: int = PAIRED_SEED, resamples: int = RESAMPLES) -> list[PairedFigure]``:
  ``a`` (the baseline) and ``b`` are the two controllers' tables (one row per run,
  the campaign table's columns: ``run_id``, the metrics, ``along``, ``heading``),
  paired by ``run_id``; one figure per metric of :data:`PAIRED_METRICS` for all
  runs and for each start class (:data:`~validation.campaign.starts.START_CLASSES`).
* ``comparison_markdown(figures, a_name, b_name) -> str``: the tables of campaign.md.
* ``comparison_plot(comparisons, a_name, path, title) -> Path``: the one PNG (every challenger against the baseline).

Fractions (converged, reversed) are compared by their difference B - A with
Newcombe's paired interval (:func:`~validation.campaign.stats.paired_difference`);
medians (e RMS over the last quarter, the total variation of tau_r: chattering)
by their ratio B / A with the percentile interval of the paired bootstrap
(:func:`~validation.campaign.stats.paired_bootstrap_ratio`, seeded, so a report
is reproducible). A run that blew up counts as infinite e RMS and chattering
(the worst, whatever it reached before). The intervals are per figure (95 %
each), not simultaneous over the table's figures.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from .starts import START_CLASS_DEFINITION, start_masks, starts_vary
from .stats import paired_bootstrap_ratio, paired_difference

__all__ = [
    "PAIRED_SEED",
    "RESAMPLES",
    "PairedMetric",
    "PAIRED_METRICS",
    "PairedFigure",
    "pair_runs",
    "compare",
    "comparison_markdown",
    "comparison_headline",
    "comparison_plot",
]

#: Seed of the paired bootstrap (each figure draws from (seed, its group and metric), so figures are independent
#: of the order they are computed in).
PAIRED_SEED = 2015
#: Bootstrap resamples: the percentile interval's 2.5 % / 97.5 % points then rest on 50 resamples each,
#: which moves them by ~1 % of their width between seeds.
RESAMPLES = 2000
ALL_RUNS = "all runs"


@dataclass(frozen=True)
class PairedMetric:
    """A figure the comparison reports: a fraction of runs (``kind`` 'fraction') or a median ('ratio')."""

    name: str
    title: str
    column: str
    kind: str  # "fraction": B - A in percentage points; "ratio": median(B) / median(A)
    better: str  # "higher" or "lower": which direction is an improvement
    unit: str = ""


PAIRED_METRICS = (
    PairedMetric("converged", "converged", "converged", "fraction", "higher"),
    PairedMetric("reversed", "reversed", "reversed", "fraction", "lower"),
    PairedMetric("e_rms", "median e RMS, last quarter", "e_rms_last_quarter", "ratio", "lower", "m"),
    PairedMetric("chattering", "median TV of tau_r (chattering)", "tv_tau_r", "ratio", "lower", "N m"),
)


@dataclass(frozen=True)
class PairedFigure:
    """One metric over one group of pairs: A's and B's value, B's change against A with its 95 % interval.

    Fractions: ``a``, ``b`` in [0, 1], ``estimate`` = b - a; ``a_only``/``b_only`` count the discordant
    runs (the property under A only, under B only). Ratios: ``a``, ``b`` the medians, ``estimate`` = b / a.
    """

    group: str
    metric: PairedMetric
    runs: int
    a: float
    b: float
    estimate: float
    lower: float
    upper: float
    a_only: int | None = None
    b_only: int | None = None


def pair_runs(a: pd.DataFrame, b: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``a`` and ``b`` in the same run order; ValueError unless they hold the same run ids, each once."""
    for name, df in (("a", a), ("b", b)):
        if df["run_id"].duplicated().any():
            raise ValueError(f"paired comparison: table {name} holds run ids more than once")
    ids_a, ids_b = set(a["run_id"]), set(b["run_id"])
    if ids_a != ids_b:
        raise ValueError(
            f"paired comparison needs the same runs: {len(ids_a - ids_b)} run(s) only in a, "
            f"{len(ids_b - ids_a)} only in b"
        )
    return (
        a.sort_values("run_id", kind="stable").reset_index(drop=True),
        b.sort_values("run_id", kind="stable").reset_index(drop=True),
    )


def _values(df: pd.DataFrame, m: PairedMetric) -> np.ndarray:
    v = df[m.column].to_numpy(dtype=float)
    return np.where(df["finite"].to_numpy(dtype=bool) & ~np.isnan(v), v, np.inf)


def _figure(group: str, m: PairedMetric, a: pd.DataFrame, b: pd.DataFrame, seed: int, resamples: int) -> PairedFigure:
    n = len(a)
    if m.kind == "fraction":
        ya, yb = a[m.column].to_numpy(dtype=bool), b[m.column].to_numpy(dtype=bool)
        both, b_only, a_only = int((ya & yb).sum()), int((yb & ~ya).sum()), int((ya & ~yb).sum())
        d, lo, hi = paired_difference(both, b_only, a_only, n - both - b_only - a_only)
        pa, pb = (ya.mean(), yb.mean()) if n else (math.nan, math.nan)
        return PairedFigure(group, m, n, float(pa), float(pb), d, lo, hi, a_only, b_only)
    va, vb = _values(a, m), _values(b, m)
    stream = [seed, zlib.crc32(f"{group}/{m.name}".encode())]
    r, lo, hi = paired_bootstrap_ratio(va, vb, seed=stream, resamples=resamples)  # type: ignore[arg-type]
    return PairedFigure(
        group, m, n, float(np.median(va)) if n else math.nan, float(np.median(vb)) if n else math.nan, r, lo, hi
    )


def compare(
    a: pd.DataFrame, b: pd.DataFrame, seed: int = PAIRED_SEED, resamples: int = RESAMPLES
) -> list[PairedFigure]:
    """B against A (the baseline) on their common runs: every :data:`PAIRED_METRICS` figure, for all runs
    and, where the starts vary, per start class; in that order (metric-major)."""
    a, b = pair_runs(a, b)
    groups = [(ALL_RUNS, pd.Series(True, index=a.index))]
    if starts_vary(a):
        groups += start_masks(a)  # the pairs share their draws, so A's starts are B's
    return [_figure(g, m, a[mask], b[mask], seed, resamples) for m in PAIRED_METRICS for g, mask in groups]


def _pp(x: float) -> str:
    return f"{100 * x:+.1f}"


def _estimate(f: PairedFigure) -> str:
    if math.isnan(f.estimate):
        return "-"
    if f.metric.kind == "fraction":
        return f"{_pp(f.estimate)} pp [{_pp(f.lower)}, {_pp(f.upper)}]"
    return f"x {f.estimate:.3f} [{f.lower:.3f}, {f.upper:.3f}]"


def _value(f: PairedFigure, v: float) -> str:
    if math.isnan(v):
        return "-"
    return f"{100 * v:.1f} %" if f.metric.kind == "fraction" else f"{v:.4g}"


def comparison_headline(figures: list[PairedFigure], b_name: str) -> str:
    """One line: B's change against A over all runs, every metric."""
    parts = [f"{f.metric.title} {_estimate(f)}" for f in figures if f.group == ALL_RUNS]
    return f"`{b_name}`: " + "; ".join(parts)


def comparison_markdown(figures: list[PairedFigure], a_name: str, b_name: str) -> str:
    """The comparison of B against A as markdown: what the figures are, then one table row per figure."""
    n = next((f.runs for f in figures if f.group == ALL_RUNS), 0)
    head = (
        f"### `{b_name}` against `{a_name}` on the same {n:,} runs\n\n"
        f"Paired: run i of `{b_name}` has run i's draws of `{a_name}` (plant, start, noise, disturbance), only "
        "the controller differs. Fractions: the difference B - A in percentage points (pp) with Newcombe's paired "
        "95 % interval, and the discordant runs (the property under A only / under B only); medians: the ratio "
        f"B / A with the 95 % percentile interval of the paired bootstrap ({RESAMPLES:,} resamples, seed "
        f"{PAIRED_SEED}; a run that blew up counts as infinite). Start classes: "
        f"{START_CLASS_DEFINITION}.\n"
    )
    lines = [
        f"| figure | runs | {a_name} | {b_name} | {b_name} vs {a_name} [95 % CI] | {a_name} only / {b_name} only |",
        "|---|---|---|---|---|---|",
    ]
    last = None
    for f in figures:
        title = f"**{f.metric.title}**" + (f" [{f.metric.unit}]" if f.metric.unit else "")
        label = f"{title}, {f.group}" if f.metric.name != last else f.group
        last = f.metric.name
        disc = f"{f.a_only} / {f.b_only}" if f.a_only is not None else ""
        lines.append(f"| {label} | {f.runs:,} | {_value(f, f.a)} | {_value(f, f.b)} | {_estimate(f)} | {disc} |")
    return head + "\n" + "\n".join(lines) + "\n"


def comparison_plot(comparisons: dict[str, list[PairedFigure]], a_name: str, path: Path, title: str) -> Path:
    """One PNG: per metric a panel of each challenger's change against ``a_name`` with its 95 % interval, one
    row per group (all runs, then the start classes); the line of no change drawn."""
    first = next(iter(comparisons.values()))
    groups = list(dict.fromkeys(f.group for f in first))
    fig = Figure(figsize=(4.2 * len(PAIRED_METRICS), 1.2 + 0.55 * len(groups) * max(1, len(comparisons)) ** 0.5))
    fig.suptitle(title, fontsize=9)
    axes = fig.subplots(1, len(PAIRED_METRICS), sharey=True, squeeze=False)[0]
    y = np.arange(len(groups))[::-1].astype(float)
    k = len(comparisons)
    for ax, m in zip(axes, PAIRED_METRICS):
        for j, (name, figures) in enumerate(comparisons.items()):
            fs = {f.group: f for f in figures if f.metric.name == m.name}
            scale = 100.0 if m.kind == "fraction" else 1.0
            est = np.array([fs[g].estimate for g in groups]) * scale
            lo = np.array([fs[g].lower for g in groups]) * scale
            hi = np.array([fs[g].upper for g in groups]) * scale
            dy = ((k - 1) / 2 - j) * 0.5 / max(k, 1)  # the first challenger on top, as in the legend
            ax.errorbar(
                est, y + dy, xerr=np.clip([est - lo, hi - est], 0, None), fmt="o", ms=4, capsize=3, lw=1.2, label=name
            )
        if m.kind == "fraction":
            ax.axvline(0.0, color="0.4", lw=0.8)
            ax.set_xlabel(f"{m.title}: B - A (percentage points)", fontsize=8)
        else:
            ax.axvline(1.0, color="0.4", lw=0.8)
            ax.set_xscale("log")
            lo_all, hi_all = ax.get_xlim()
            # ticks at 1, 2, 5 x 10^k over a wide span; at every digit over less than a decade
            subs = (1.0, 2.0, 5.0) if hi_all / lo_all > 10 else tuple(float(d) for d in range(1, 10))
            ax.xaxis.set_major_locator(LogLocator(base=10, subs=subs))
            ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.set_xlabel(f"{m.title}: B / A", fontsize=8)
        ax.set_title(f"{m.title} ({m.better} is better)", fontsize=8)
        ax.grid(True, lw=0.3)
        ax.tick_params(labelsize=7)
    axes[0].set_yticks(y, groups, fontsize=7)
    axes[0].legend(fontsize=7, title=f"B, against A = {a_name}", title_fontsize=7, loc="best")
    fig.tight_layout()
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=90)
    return Path(path)
