"""Candidates on the same draws of a campaign spec: rows, and the table docs/forward.md shows.

Every candidate runs the very same runs (``spec.draw(run_id, seed)``: plant,
disturbance, noise keys, delay, lag, dt, start, scenario, variant,
precision), so the figures are paired. The metrics are the campaign's own
(:mod:`validation.campaign.metrics`: reversed, converged, e RMS over the last
quarter, t_reach = first time e < 1 m), plus the supervisor's mode switches.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
import pandas as pd

from validation.campaign.spec import CampaignSpec
from validation.campaign.stats import wilson

from .candidates import Candidate
from .harness import run_row

__all__ = ["START_CLASSES", "start_class", "stratified_ids", "evaluate", "summary_tables", "summary_markdown"]

#: The four start classes of docs/campaign.md's table, in its order.
START_CLASSES = ("along & ahead", "along & behind", "away & ahead", "away & behind")


def start_class(heading: float, along: float) -> str:
    """Facing along (|psi_e(0)| <= pi/2) or away, ahead (along > 0) or behind: docs/campaign.md's classes."""
    face = "along" if abs(math.remainder(heading, 2 * math.pi)) <= math.pi / 2 else "away"
    return f"{face} & {'ahead' if along > 0 else 'behind'}"


def stratified_ids(spec: CampaignSpec, per_class: int, seed: int) -> list[int]:
    """The first ``per_class`` run ids of each start class, scanning run ids 0, 1, 2, ... (sorted)."""
    need = {c: per_class for c in START_CLASSES}
    ids, i = [], 0
    while any(need.values()):
        run = spec.draw(i, seed)
        c = start_class(run.heading, run.along)
        if need[c] > 0:
            need[c] -= 1
            ids.append(i)
        i += 1
    return ids


def _rows(args: tuple[Candidate, CampaignSpec, Sequence[int], int, str, float | None]) -> list[dict[str, Any]]:
    cand, spec, ids, seed, cache, duration = args
    out = []
    for i in ids:
        run = spec.draw(i, seed)
        if duration is not None:
            run = dataclasses.replace(run, duration=duration)
        row, _ = run_row(cand, run, Path(cache))
        out.append(
            {
                "run_id": i,
                "scenario": run.scenario,
                "variant": run.variant,
                "precision": run.precision,
                "dt": run.dt,
                "delay": run.delay,
                "lag": run.lag,
                "along": run.along,
                "cross": run.cross,
                "heading": run.heading,
                "start_class": start_class(run.heading, run.along),
                **row,
            }
        )
    return out


def evaluate(
    candidates: Sequence[Candidate],
    spec: CampaignSpec,
    ids: Sequence[int],
    seed: int,
    cache: Path,
    workers: int = 1,
    progress: bool = True,
    chunk: int = 25,
    duration: float | None = None,
) -> tuple[pd.DataFrame, bool]:
    """Rows of every candidate on runs ``ids``; (frame, complete). Ctrl-C stops, keeping the finished chunks.

    ``duration`` [s] replaces every run's (None: each scenario's own).
    """
    tasks = [
        (c, spec, ids[k : k + chunk], seed, str(cache), duration) for c in candidates for k in range(0, len(ids), chunk)
    ]
    total, done, rows = len(candidates) * len(ids), 0, []
    t0 = time.perf_counter()
    complete = True

    def report(n: int) -> None:
        nonlocal done
        done += n
        if progress:
            rate = done / max(time.perf_counter() - t0, 1e-9)
            eta = (total - done) / rate if rate > 0 else math.inf
            print(f"\r{done}/{total} runs, {rate:.1f} runs/s, ETA {eta:.0f} s   ", end="", file=sys.stderr, flush=True)

    try:
        if workers <= 1:
            for t in tasks:
                part = _rows(t)
                rows += part
                report(len(part))
        else:
            with ProcessPoolExecutor(workers) as ex:
                futs = [ex.submit(_rows, t) for t in tasks]
                try:
                    for f in futs:
                        part = f.result()
                        rows += part
                        report(len(part))
                except KeyboardInterrupt:
                    for f in futs:
                        f.cancel()
                    raise
    except KeyboardInterrupt:
        complete = False
    if progress:
        print(file=sys.stderr)
    return pd.DataFrame(rows), complete


def _pct(k: int, n: int) -> str:
    p, lo, hi = wilson(k, n)
    return "n/a" if n == 0 else f"{100 * p:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def _group_row(label: str, d: pd.DataFrame, base: pd.DataFrame | None) -> dict[str, str]:
    n = len(d)
    row = {
        "group": label,
        "runs": str(n),
        "reversed": _pct(int(d["reversed"].sum()), n),
        "converged": _pct(int(d["converged"].sum()), n),
        "blew up": str(int((~d["finite"]).sum())),
        "median e RMS [m]": f"{d['e_rms_last_quarter'].median():.3f}",
    }
    if base is not None:
        b = base.set_index("run_id").loc[d["run_id"]]
        row["e RMS ratio (medians)"] = f"{d['e_rms_last_quarter'].median() / b['e_rms_last_quarter'].median():.3f}"
        row["paper median t_reach [s]"] = f"{b['t_reach'].median():.1f}"
    row["median t_reach [s]"] = f"{d['t_reach'].median():.1f}"
    sw = d["switches"]
    row["switches median / p99 / max"] = f"{sw.median():g} / {np.percentile(sw, 99):g} / {sw.max():g}"
    return row


def summary_tables(df: pd.DataFrame, baseline: str | None = "paper") -> dict[str, list[dict[str, str]]]:
    """Per candidate: overall, per variant, precision and start class (rows of strings), paired with ``baseline``."""
    out: dict[str, list[dict[str, str]]] = {}
    base = df[df["candidate"] == baseline] if baseline is not None and baseline in set(df["candidate"]) else None
    for cand, d in df.groupby("candidate", sort=False):
        rows = [_group_row("all runs", d, base)]
        for col in ("variant", "precision"):
            for v, dv in d.groupby(col):
                rows.append(_group_row(f"{col} = {v}", dv, base))
        for c in START_CLASSES:
            rows.append(_group_row(c, d[d["start_class"] == c], base))
        out[str(cand)] = rows
    return out


def _md(rows: Iterable[dict[str, str]]) -> str:
    rows = list(rows)
    head = list(rows[0])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r[h] for h in head) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def summary_markdown(df: pd.DataFrame, baseline: str | None = "paper") -> str:
    """One Markdown table per candidate (:func:`summary_tables`)."""
    parts = []
    for cand, rows in summary_tables(df, baseline).items():
        parts.append(f"### {cand}\n\n{_md(rows)}")
    return "\n".join(parts)
