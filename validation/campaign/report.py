"""campaign.md from a campaign's table: fractions with 95 % Wilson intervals, worst runs, the REVERSE confusion table.

Also writes ``false_alarms.md`` (every run where the REVERSE bit was raised
without a true reversal, each with its cause read off the run's metrics) and
the PNG plots of :mod:`.plots`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .plots import write_plots
from .spec import CampaignSpec
from .stats import wilson

__all__ = ["GROUPS", "fraction_row", "summary_rows", "confusion", "false_alarm_cause", "replay_command", "write_report"]

#: Factors the summary breaks the fractions down by (discrete draws).
GROUPS = ("scenario", "variant", "dt", "precision", "noise_scale", "delay")


def _ci(k: int, n: int) -> str:
    p, lo, hi = wilson(k, n)
    return "-" if n == 0 else f"{100 * p:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def fraction_row(label: str, df: pd.DataFrame) -> dict[str, Any]:
    n = len(df)
    return {
        "group": label,
        "runs": n,
        "converged": _ci(int(df["converged"].sum()), n),
        "reversed": _ci(int(df["reversed"].sum()), n),
        "blew up": _ci(int((~df["finite"]).sum()), n),
        "median e RMS [m]": f"{df['e_rms_last_quarter'].median():.3f}" if n else "-",
    }


def summary_rows(df: pd.DataFrame) -> list[dict[str, Any]]:
    """Overall, then per level of each factor in :data:`GROUPS` that varies, then ahead/behind the reference."""
    rows = [fraction_row("all runs", df)]
    for g in GROUPS:
        levels = sorted(df[g].unique())
        if len(levels) > 1:
            rows += [fraction_row(f"{g} = {v:g}" if isinstance(v, float) else f"{g} = {v}", df[df[g] == v]) for v in levels]
    if df["along"].nunique() > 1:
        rows.append(fraction_row("start ahead (along > 0)", df[df["along"] > 0]))
        rows.append(fraction_row("start behind (along <= 0)", df[df["along"] <= 0]))
    return rows


def _md_table(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return "(none)\n"
    cols = list(rows[0])
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    # a cell's own | (e.g. |psi_e|) would end the cell: escaped
    lines += ["| " + " | ".join(str(r[c]).replace("|", "\\|") for c in cols) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def confusion(df: pd.DataFrame) -> dict[str, int]:
    """REVERSE bit (raised at any step) against true reversal (cos psi_e < 0 over the last quarter)."""
    flagged = df["n_reverse"] > 0
    rev = df["reversed"]
    return {
        "detected": int((flagged & rev).sum()),
        "missed": int((~flagged & rev).sum()),
        "false alarms": int((flagged & ~rev).sum()),
        "quiet, not reversed": int((~flagged & ~rev).sum()),
    }


def false_alarm_cause(row: pd.Series) -> tuple[str, str]:
    """(category, sentence): why the REVERSE bit was raised in a run that did not end reversed."""
    last = f"last flag at t = {row['reverse_last_t']:.2f} s"
    if not row["finite"]:
        return ("blew up", f"the run blew up at t = {row['t_stop']:.2f} s; {last}")
    if abs(row["heading"]) > math.pi / 2:
        return ("started reversed",
                f"started with |psi_e(0)| = {abs(row['heading']):.2f} rad > pi/2 (the bit is right), turned around; {last}")  # fmt: skip
    if row["reverse_bit_last_quarter"] > 0:
        return ("partly reversed at the end",
                f"true |psi_e| > pi/2 for {row['true_reverse_time']:.1f} s, {100 * row['reverse_bit_last_quarter']:.0f} % "
                f"of the last quarter flagged, but not all of it (still turning at the end); {last}")  # fmt: skip
    if row["true_reverse_time"] > 0:
        return ("transient turn",
                f"turned through |psi_e| > pi/2 for {row['true_reverse_time']:.1f} s during the approach (the bit is "
                f"right) and recovered; {last}")  # fmt: skip
    return ("measurement only",
            f"true |psi_e| never exceeded pi/2: measurement noise (psi std {row['noise_psi']:.3f} rad) and "
            f"{row['delay']} period(s) of delay put the measured heading past it; {last}")  # fmt: skip


def replay_command(spec: CampaignSpec, spec_arg: Path | None, run_id: int) -> str:
    s = f" --spec {spec_arg}" if spec_arg is not None else ""
    return f"python -m validation.campaign{s} --runs {spec.runs} --seed {spec.seed} --replay {run_id}"


def _worst(df: pd.DataFrame, spec: CampaignSpec, spec_arg: Path | None, k: int = 10) -> list[dict[str, Any]]:
    order = df.assign(_bad=~df["finite"], _e=df["e_rms_last_quarter"].fillna(np.inf))
    order = order.sort_values(["_bad", "_e"], ascending=[False, False]).head(k)
    return [
        {
            "run": int(r.run_id), "scenario": r.scenario, "variant": r.variant, "precision": r.precision,
            "dt [s]": f"{r.dt:g}", "start (along, cross, heading)": f"{r.along:+.1f} m, {r.cross:+.1f} m, {r.heading:+.2f} rad",
            "e RMS [m]": f"{r.e_rms_last_quarter:.3g}", "finite": bool(r.finite), "reversed": bool(r.reversed),
            "replay": f"`{replay_command(spec, spec_arg, int(r.run_id))}`",
        }
        for r in order.itertuples()
    ]  # fmt: skip


def start_rows(df: pd.DataFrame) -> list[dict[str, Any]]:
    """Reversed fraction per law by start class: facing along the path or away (|psi_e(0)| vs pi/2), ahead or behind."""
    rows = []
    facing = df["heading"].abs() <= math.pi / 2
    for v in sorted(df["variant"].unique()):
        for face_label, f in (("facing along (|psi_e(0)| <= pi/2)", facing), ("facing away (|psi_e(0)| > pi/2)", ~facing)):
            for pos_label, a in (("ahead (along > 0)", df["along"] > 0), ("behind (along <= 0)", df["along"] <= 0)):
                d = df[(df["variant"] == v) & f & a]
                rows.append({"law": v, "start heading": face_label, "start position": pos_label, "runs": len(d),
                             "reversed": _ci(int(d["reversed"].sum()), len(d)),
                             "converged": _ci(int(d["converged"].sum()), len(d))})  # fmt: skip
    return rows


def _law_headline(df: pd.DataFrame) -> str:
    lines = []
    for v in sorted(df["variant"].unique()):
        d = df[df["variant"] == v]
        ahead = d[d["along"] > 0]
        lines.append(
            f"- **{v} law**: converged {_ci(int(d['converged'].sum()), len(d))}, reversed {_ci(int(d['reversed'].sum()), len(d))}"
            + (f"; from starts ahead of the reference {_ci(int(ahead['reversed'].sum()), len(ahead))} reverse" if len(ahead) else "")
        )  # fmt: skip
    return "\n".join(lines) + "\n"


def write_report(df: pd.DataFrame, spec: CampaignSpec, out: Path, wall: float, spec_arg: Path | None) -> list[Path]:
    """campaign.md, false_alarms.md and the plots into ``out``; returns the paths written."""
    out = Path(out)
    conf = confusion(df)
    fa = df[(df["n_reverse"] > 0) & ~df["reversed"]]
    causes = [false_alarm_cause(r) for _, r in fa.iterrows()]
    by_cause: dict[str, int] = {}
    for c, _ in causes:
        by_cause[c] = by_cause.get(c, 0) + 1
    n_rev = conf["detected"] + conf["missed"]
    flagged_pct = f"{100 * conf['detected'] / n_rev:.1f} %" if n_rev else "n/a (no reversed run)"
    plots = write_plots(df, out)
    md = [
        f"# Campaign: {len(df):,} runs of `{spec.source}`, seed {spec.seed}\n",
        f"Wall time {wall:.1f} s ({len(df) / wall:,.0f} runs/s) end to end. Converged: e RMS over the last quarter < "
        f"{spec.converged_e_rms:g} m; reversed: cos(psi_e) < 0 over the whole last quarter. Fractions with 95 % Wilson "
        "intervals. Table: `runs.parquet`.\n",
        "## Headline\n",
        _law_headline(df),
        "\n## Reversal by start\n",
        _md_table(start_rows(df)) if df["along"].nunique() > 1 and df["heading"].nunique() > 1 else "(starts not varied)\n",
        "\n## Fractions\n",
        _md_table(summary_rows(df)),
        "\n## REVERSE status bit against true reversal\n",
        "The C API's REVERSE bit (|psi_e| > pi/2 on the measured state, any step) against the truth (reversed over "
        f"the last quarter). Reversed runs flagged: **{flagged_pct}**.\n",
        _md_table([{"": "REVERSE raised", "reversed": conf["detected"], "not reversed": conf["false alarms"]},
                   {"": "never raised", "reversed": conf["missed"], "not reversed": conf["quiet, not reversed"]}]),
        "\nEvery false alarm has a cause (all listed in `false_alarms.md`):\n",
        _md_table([{"cause": c, "runs": n} for c, n in sorted(by_cause.items(), key=lambda x: -x[1])]),
        "\n## Worst runs\n",
        _md_table(_worst(df, spec, spec_arg)),
        "\n## Plots\n",
        "".join(f"- ![{p.stem}]({p.name})\n" for p in plots),
    ]  # fmt: skip
    path = out / "campaign.md"
    path.write_text("\n".join(md))
    fa_path = out / "false_alarms.md"
    fa_rows = [{"run": int(r.run_id), "cause": c, "explanation": s} for r, (c, s) in zip(fa.itertuples(), causes)]
    fa_path.write_text(f"# REVERSE false alarms: {len(fa_rows)}\n\n" + _md_table(fa_rows))
    return [path, fa_path, *plots]
