"""`python -m validation.delay`: issue 23's phase-1 measurements, the tables of docs/delay.md.

    python -m validation.delay [--runs N] [--seed S] [--config FILE.toml] [--out DIR]
    python -m validation.delay --limits [--runs N] [--seed S] [--config FILE.toml]

Runs ``--runs`` draws of the default campaign spec (seed ``--seed``, the
spec's 2015 by default) in every cell of :data:`validation.delay.study.CELLS`
(true delay 0/1/2 x compensation 0/1/2, and the matched cells with the F_hat
disturbance model) with the controller of ``--config`` (default: the paper's
gains), and issue 23's circle with the stiff gains. Prints and, with
``--out``, writes delay.md, cells.csv (one row per run and cell) and
mismatch.png. Progress (runs done, rate, ETA) on stderr; Ctrl-C stops after
the run in progress and reports the finished runs (exit 130). ``--limits``
instead prints what limits matched compensation: the paired medians with one
factor of the spec set nominal at a time, and delay = compensation N = 1, 2, 5,
10 at dt 0.1 s (use 40 runs or so: 6 and 9 runs of each draw).
"""

from __future__ import annotations

import csv
import dataclasses
import sys
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from symbolic import cli
from symbolic.config import ConfigError, load_config

__all__ = ["main", "report_lines", "plot_mismatch"]

MAX_RUNS = 10_000
TARGET_RATIO = 1.2  # issue 23: matched compensation, delay-2 class median <= 1.2 x the delay-0 class's


def _median(rows: Sequence, pick) -> float:
    vals = [pick(r) for r in rows]
    return float(np.median(vals)) if vals else float("nan")


def _cell(results, d: int, c: int, dist: str = "none"):
    return [r for r in results if (r.delay, r.comp, r.disturbance) == (d, c, dist)]


def report_lines(results, drawn_delay: dict[int, int], stiff: dict[str, dict[str, float]], label: str) -> list[str]:
    """The Markdown of the study: circle case, mismatch table, the target preview, the F_hat comparison."""
    n = len({r.run_id for r in results})
    L = [f"# Delay compensation, phase 1: {label}", ""]
    if stiff:
        L += [
            "## Issue 23's circle (dt 0.1 s, stiff gains k1 4, k2 2, c1 2, ws1 20), e RMS last quarter [m]",
            "",
            "| predictor | " + " | ".join(stiff["none"]) + " |",
            "|---|" + "---|" * len(stiff["none"]),
        ]
        for model, row in stiff.items():
            L.append(f"| {model} | " + " | ".join(f"{v:.4f}" for v in row.values()) + " |")
        L.append("")
    L += [
        f"## Mismatch: true delay x compensation, {n} draws of the default spec (paired)",
        "",
        "Median e RMS over the last quarter [m] (90th percentile); non-finite runs counted in the cell.",
        "",
        "| true delay \\ compensation | 0 | 1 | 2 |",
        "|---|---|---|---|",
    ]
    for d in (0, 1, 2):
        cells = []
        for c in (0, 1, 2):
            rows = _cell(results, d, c)
            e = [r.e_rms for r in rows]
            bad = sum(not r.finite for r in rows)
            cells.append(f"{np.median(e):.4f} ({np.percentile(e, 90):.4f})" + (f", {bad} non-finite" if bad else ""))
        L.append(f"| {d} | " + " | ".join(cells) + " |")
    m00 = _median(_cell(results, 0, 0), lambda r: r.e_rms)
    m22 = _median(_cell(results, 2, 2), lambda r: r.e_rms)
    m20 = _median(_cell(results, 2, 0), lambda r: r.e_rms)
    cls = {d: [r for r in _cell(results, d, d) if drawn_delay[r.run_id] == d] for d in (0, 2)}
    c0, c2 = (_median(cls[d], lambda r: r.e_rms) for d in (0, 2))
    ok = lambda x: "met" if x <= TARGET_RATIO else "MISSED"  # noqa: E731
    L += [
        "",
        "## Target preview (issue 23): matched compensation, delay-2 median <= 1.2 x delay-0 median",
        "",
        "| comparison | delay 0 [m] | delay 2 [m] | ratio | target |",
        "|---|---|---|---|---|",
        f"| paired: every draw at delay 0 (comp 0) and at delay 2 (comp 2) | {m00:.4f} | {m22:.4f} "
        f"| {m22 / m00:.3f} | {ok(m22 / m00)} |",
        f"| classes: draws whose drawn delay is 0 / 2 ({len(cls[0])} / {len(cls[2])} runs), matched "
        f"| {c0:.4f} | {c2:.4f} | {c2 / c0:.3f} | {ok(c2 / c0)} |",
        f"| paired, uncompensated: delay 2 with comp 0 | {m00:.4f} | {m20:.4f} | {m20 / m00:.3f} | {ok(m20 / m00)} |",
        "",
    ]
    L += [
        "## The predictor's disturbance model: nominal (1) alone or with the tau_w implied by F_hat (matched cells)",
        "",
        "| delay = comp | model | median e RMS [m] | runs where F_hat is better "
        "| median RMS of the predicted position's error [m] |",
        "|---|---|---|---|---|",
    ]
    for d in (1, 2):
        nom = {r.run_id: r for r in _cell(results, d, d)}
        fh = {r.run_id: r for r in _cell(results, d, d, "F_hat")}
        if not fh:
            continue
        better = sum(fh[i].e_rms < nom[i].e_rms for i in fh)
        for model, rows in (("nominal", nom), ("F_hat", fh)):
            L.append(
                f"| {d} | {model} | {_median(list(rows.values()), lambda r: r.e_rms):.4f} | "
                + (f"{better} of {len(fh)}" if model == "F_hat" else "")
                + " | "
                + f"{_median(list(rows.values()), lambda r: r.pred_pos_rms):.2e} |"
            )
    return L + [""]


def plot_mismatch(path: Path, results, title: str) -> Path:
    """PNG: e RMS per (true delay, compensation) cell as box plots, the medians written on them."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    data, labels = [], []
    for d in (0, 1, 2):
        for c in (0, 1, 2):
            data.append([max(r.e_rms, 1e-4) for r in _cell(results, d, c)])
            labels.append(f"delay {d}\ncomp {c}")
    ax.boxplot(data, showfliers=False)
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("e RMS, last quarter [m]")
    for i, vals in enumerate(data, 1):
        ax.annotate(
            f"{np.median(vals):.3f}",
            (i, np.median(vals)),
            xytext=(0, 4),
            textcoords="offset points",
            ha="center",
            fontsize=7,
        )
    ax.set_title(title, fontsize=9)
    fig.savefig(path, dpi=120)
    return path


def _write_csv(path: Path, results, drawn_delay: dict[int, int]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        names = [f.name for f in dataclasses.fields(results[0])] if results else []
        w.writerow([*names, "drawn_delay"])
        for r in results:
            w.writerow([*(getattr(r, k) for k in names), drawn_delay[r.run_id]])


def _limits(runs, controller, label: str) -> int:
    from .study import breakdown, horizon_growth

    try:
        print(f"## What limits matched compensation: {len(runs)} draws, {label}\n")
        print("| factor set nominal | delay 0, comp 0 [m] | delay 2, comp 2 [m] | ratio | delay 2, comp 0 [m] |")
        print("|---|---|---|---|---|")
        for name, a, b, c in breakdown(runs, controller):
            print(f"| {name} | {a:.4f} | {b:.4f} | {b / a:.3f} | {c:.4f} |", flush=True)
        print(f"\n## Horizon: delay = compensation N at dt 0.1 s, {len(runs)} draws, {label}\n")
        print("| N (latency) | undelayed [m] | compensated [m] | uncompensated [m] | predicted position's error [m] |")
        print("|---|---|---|---|---|")
        for n, a, b, c, d in horizon_growth(runs, controller):
            print(f"| {n} ({0.1 * n:.1f} s) | {a:.4f} | {b:.4f} | {c:.4f} | {d:.4f} |", flush=True)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return 0


@cli.command
def main(argv: list[str] | None = None) -> int:
    ap = cli.parser("python -m validation.delay", __doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=300, help=f"draws of the default spec, 1 to {MAX_RUNS} (default 300)")
    ap.add_argument("--seed", type=int, default=None, help="campaign seed, >= 0 (default: the spec's, 2015)")
    ap.add_argument("--config", type=Path, default=None, help="controller configuration TOML (default: the paper's)")
    ap.add_argument("--out", type=Path, default=None, help="folder for delay.md, cells.csv, mismatch.png")
    ap.add_argument(
        "--limits", action="store_true", help="what limits matched compensation (factor by factor, horizon)"
    )
    args = ap.parse_args(argv)
    if not 1 <= args.runs <= MAX_RUNS:
        ap.error(f"--runs {args.runs}: must be 1 to {MAX_RUNS}")
    if args.seed is not None and args.seed < 0:
        ap.error(f"--seed {args.seed}: must be >= 0")
    if args.out is not None and not args.out.is_dir():
        ap.error(f"--out {args.out}: not a folder (create it first)")
    notes: list[str] = []
    try:
        controller = load_config(args.config, notes=notes)
    except ConfigError as exc:
        print(f"error: --config {args.config}: {exc}", file=sys.stderr)
        return 2
    for note in notes:  # what model (1) neglects of [vehicle] M, D (symbolic.cli prints the same)
        print(f"warning: --config {note}", file=sys.stderr)
    if controller.options.delay_steps != 0:
        print(
            f"error: --config {args.config}: options.delay_steps = {controller.options.delay_steps}; the study sets "
            "the compensation per cell, leave it 0",
            file=sys.stderr,
        )
        return 2

    from validation.campaign.spec import load_spec

    from .study import CELLS, circle_stiff, mismatch, progress_line

    spec = load_spec(None)
    seed = spec.seed if args.seed is None else args.seed
    runs = [spec.draw(i, seed) for i in range(args.runs)]
    runs = [dataclasses.replace(r, controller=controller.with_options(variant=r.variant)) for r in runs]
    drawn = {r.run_id: r.delay for r in runs}
    label = f"{'paper gains' if args.config is None else args.config}, seed {seed}"
    if args.limits:
        return _limits(runs, controller, label)
    results: list = []
    t0, last = time.perf_counter(), [0.0]

    def on_run(i: int, res: list) -> None:
        results.extend(res)
        now = time.perf_counter()
        if now - last[0] > 5 or i + 1 == len(runs):
            last[0] = now
            print(progress_line(i + 1, len(runs), t0), file=sys.stderr, flush=True)

    interrupted, stiff = False, {}
    try:
        stiff = {m: circle_stiff(disturbance=m) for m in ("none", "F_hat")}
        mismatch(runs, controller, CELLS, on_run)
    except KeyboardInterrupt:
        interrupted = True
        print(f"interrupted: reporting the {len({r.run_id for r in results})} finished runs", file=sys.stderr)
    if not results:
        return 130 if interrupted else 1
    lines = report_lines(results, drawn, stiff, label)
    print("\n".join(lines))
    if args.out is not None:
        (args.out / "delay.md").write_text("\n".join(lines))
        _write_csv(args.out / "cells.csv", results, drawn)
        plot_mismatch(args.out / "mismatch.png", results, f"true delay x compensation, {label}")
        print(f"wrote {args.out / 'delay.md'}, cells.csv, mismatch.png", file=sys.stderr)
    return 130 if interrupted else 0
