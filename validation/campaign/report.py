"""campaign.md from a campaign's table: fractions with 95 % Wilson intervals, worst runs, the REVERSE confusion table.

Also writes ``false_alarms.md`` (every run where the REVERSE bit was raised
without a true reversal, each with its cause read off the run's metrics) and
the PNG plots of :mod:`.plots`, per controller; with several controllers, the
paired comparison of each against the first (:mod:`.paired`) and its PNG.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd

from validation.sim.plants.ref import PlantRef, applied_draws

from .controllers import Controller, config_differences
from .paired import compare, comparison_headline, comparison_markdown, comparison_plot
from .plots import write_plots
from .spec import CampaignSpec
from .starts import START_CLASS_DEFINITION, start_masks, starts_vary
from .stats import wilson

__all__ = [
    "GROUPS",
    "COMPARISON_PNG",
    "Timing",
    "fraction_row",
    "summary_rows",
    "confusion",
    "false_alarm_cause",
    "replay_command",
    "start_rows",
    "forward_rows",
    "compensation_rows",
    "write_report",
]

#: Factors the summary breaks the fractions down by (discrete draws): (column, label). The law is the one that
#: ran (``controller_variant``: the drawn variant, or the one the controller pins).
GROUPS = (
    ("scenario", "scenario"),
    ("controller_variant", "variant"),
    ("dt", "dt"),
    ("precision", "precision"),
    ("noise_scale", "noise_scale"),
    ("delay", "delay"),
    ("controller_delay_steps", "compensation"),
)
#: The paired comparison's PNG.
COMPARISON_PNG = "comparison.png"


@dataclass(frozen=True)
class Timing:
    """What this invocation did: rows computed and reused, and the wall time of each step [s]."""

    computed: int
    reused: int
    compute_s: float  # cluster start, the workers' C builds and the runs; 0 when nothing was computed
    merge_s: float  # reading the parts and writing runs.parquet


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
    for g, label in GROUPS:
        levels = sorted(df[g].unique())
        if len(levels) > 1:
            rows += [
                fraction_row(f"{label} = {v:g}" if isinstance(v, float) else f"{label} = {v}", df[df[g] == v])
                for v in levels
            ]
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
        return (
            "started reversed",
            f"started with |psi_e(0)| = {abs(row['heading']):.2f} rad > pi/2 (the bit is right), turned around; {last}",
        )
    if row["reverse_bit_last_quarter"] > 0:
        return (
            "partly reversed at the end",
            f"true |psi_e| > pi/2 for {row['true_reverse_time']:.1f} s, {100 * row['reverse_bit_last_quarter']:.0f} % "
            f"of the last quarter flagged, but not all of it (still turning at the end); {last}",
        )
    if row["true_reverse_time"] > 0:
        return (
            "transient turn",
            f"turned through |psi_e| > pi/2 for {row['true_reverse_time']:.1f} s during the approach (the bit is "
            f"right) and recovered; {last}",
        )
    return (
        "measurement only",
        f"true |psi_e| never exceeded pi/2: measurement noise (psi std {row['noise_psi']:.3f} rad) and "
        f"{row['delay']} period(s) of delay put the measured heading past it; {last}",
    )


def replay_command(spec: CampaignSpec, spec_arg: Path | None, run_id: int, controller_args: Sequence[str] = ()) -> str:
    s = f" --spec {spec_arg}" if spec_arg is not None else ""
    c = "".join(f" {a}" for a in controller_args)
    return f"python -m validation.campaign{s}{c} --runs {spec.runs} --seed {spec.seed} --replay {run_id}"


def _worst(df: pd.DataFrame, replay: Callable[[int], str], k: int = 10) -> list[dict[str, Any]]:
    order = df.assign(_bad=~df["finite"], _e=df["e_rms_last_quarter"].fillna(np.inf))
    order = order.sort_values(["_bad", "_e"], ascending=[False, False]).head(k)
    return [
        {
            "run": int(r.run_id),
            "scenario": r.scenario,
            "variant": r.controller_variant,
            "precision": r.precision,
            "dt [s]": f"{r.dt:g}",
            "start (along, cross, heading)": f"{r.along:+.1f} m, {r.cross:+.1f} m, {r.heading:+.2f} rad",
            "e RMS [m]": f"{r.e_rms_last_quarter:.3g}",
            "finite": bool(r.finite),
            "reversed": bool(r.reversed),
            "replay": f"`{replay(int(r.run_id))}`",
        }
        for r in order.itertuples()
    ]


def start_rows(df: pd.DataFrame) -> list[dict[str, Any]]:
    """Reversed and converged fraction per law (the one that ran) by start class."""
    rows = []
    for v in sorted(df["controller_variant"].unique()):
        d_law = df[df["controller_variant"] == v]
        for label, mask in start_masks(d_law):
            d = d_law[mask]
            rows.append(
                {
                    "law": v,
                    "start": label,
                    "runs": len(d),
                    "reversed": _ci(int(d["reversed"].sum()), len(d)),
                    "converged": _ci(int(d["converged"].sum()), len(d)),
                }
            )
    return rows


def _law_headline(df: pd.DataFrame) -> str:
    lines = []
    for v in sorted(df["controller_variant"].unique()):
        d = df[df["controller_variant"] == v]
        ahead = d[d["along"] > 0]
        lines.append(
            f"- **{v} law**: converged {_ci(int(d['converged'].sum()), len(d))}, "
            f"reversed {_ci(int(d['reversed'].sum()), len(d))}"
            + (
                f"; from starts ahead of the reference {_ci(int(ahead['reversed'].sum()), len(ahead))} reverse"
                if len(ahead)
                else ""
            )
        )
    return "\n".join(lines) + "\n"


def _timing_text(t: Timing, rows: int) -> str:
    if t.computed == 0:
        done = f"This invocation computed no run: all {rows:,} rows were on disk from earlier invocations of it"
    else:
        reused = f" ({t.reused:,} reused from earlier invocations of this campaign)" if t.reused else ""
        done = (
            f"This invocation computed {t.computed:,} of the {rows:,} rows{reused} in {t.compute_s:.1f} s of wall "
            f"time ({t.computed / t.compute_s:,.0f} runs/s), cluster start and the workers' C builds included"
        )
    return f"{done}; merging the table took {t.merge_s:.1f} s (the report's own time is printed by the command)."


def _controllers_table(controllers: Sequence[Controller]) -> str:
    def differs(c: Controller) -> str:
        n = len(config_differences(c.config))
        return f"{n} field(s), below" if n else "nothing"

    rows = [
        {
            "controller": f"`{c.label}`",
            "config": f"`{c.source}`",
            "config_hash": f"`{c.key}`",
            "variant": c.variant_rule,
            "delay_steps": c.compensation_rule,
            "differs from the default": differs(c),
        }
        for c in controllers
    ]
    out = _md_table(rows)
    for c in controllers:
        diffs = config_differences(c.config)
        if diffs:
            out += f"\n`{c.label}` against the default configuration:\n\n" + _md_table(
                [
                    {
                        "field": n,
                        "value": f"{v:.6g}" if isinstance(v, float) else str(v),
                        "default": f"{d:.6g}" if isinstance(d, float) else str(d),
                        "unit": u,
                    }
                    for n, v, d, u in diffs
                ]
            )
    return out


def _quantiles(v: pd.Series, digits: int = 1) -> str:
    """'median / p99 / max' of ``v`` (NaN left out), or '-' without a value."""
    v = v.dropna()
    if v.empty:
        return "-"
    return " / ".join(f"{x:.{digits}f}" for x in (v.median(), v.quantile(0.99), v.max()))


def forward_rows(df: pd.DataFrame) -> list[dict[str, Any]]:
    """The forward supervisor's figures (options.forward): mode switches, handover, time in approach, per law."""
    rows = []
    for label, d in [("all runs", df)] + [
        (f"variant = {v}", df[df["controller_variant"] == v]) for v in sorted(df["controller_variant"].unique())
    ]:
        rows.append(
            {
                "group": label,
                "runs": len(d),
                "switches median / p99 / max": _quantiles(d["mode_switches"], 0),
                "never handed over": int(d["t_handover"].isna().sum()),
                "handover t [s] median / p99 / max": _quantiles(d["t_handover"]),
                "time in approach [s] median / p99 / max": _quantiles(d["n_approach"] * d["dt"]),
                "t_reach [s] median": f"{d['t_reach'].median():.1f}" if d["t_reach"].notna().any() else "-",
            }
        )
    return rows


def compensation_rows(table: pd.DataFrame) -> list[dict[str, Any]]:
    """Median e RMS over the last quarter (90th percentile) per true delay and per controller and delay_steps
    that ran: the mismatch table (docs/campaign.md, "Delay compensation")."""
    order = {c: i for i, c in enumerate(dict.fromkeys(table["controller"]))}  # the campaign's --config order
    cols = sorted(
        {(c, int(n)) for c, n in zip(table["controller"], table["controller_delay_steps"])},
        key=lambda x: (order[x[0]], x[1]),
    )
    rows = []
    for d in sorted(table["delay"].unique()):
        row: dict[str, Any] = {"true delay": int(d)}
        for c, n in cols:
            e = table[(table["delay"] == d) & (table["controller"] == c) & (table["controller_delay_steps"] == n)]
            e = e["e_rms_last_quarter"].where(e["finite"], np.inf)
            row[f"`{c}`, compensation {n}"] = f"{e.median():.4f} ({e.quantile(0.9):.4f}), {len(e)}" if len(e) else "-"
        rows.append(row)
    return rows


def plant_text(plant: PlantRef) -> str:
    """The campaign.md section on the simulated plant: what it is, its hash, which of the drawn factors act on it."""
    if plant.builtin:
        return (
            "`builtin`: model (1) in the compiled loop (validation/sim/plant.py), every plant draw applied: the "
            "coefficient factors `f_*`, the disturbance (45) and the current (table column `plant_applied`: `all`).\n"
        )
    kind = "plant FMU" if plant.kind == "fmu" else "Python plant"
    hashed = f"SHA-256 `{plant.digest}`" if plant.digest else "no source file to hash"
    applied = applied_draws(plant)
    exposed = ", ".join(f"{n} = {v:g}" for n, v in plant.parameters) or "none"
    return (
        f"`{plant.label}`: {kind} `{plant.name}` ({hashed}), through the compiled loop's plant interface. Noise, "
        "delay, actuator lag and the start act on it as on the built-in plant. Of the plant draws, "
        f"**{applied}** act on it (column `plant_applied`): each sets the exposed parameter of its name; every "
        "other one (and the disturbance (45), a force inside model (1)) is drawn, so the runs stay those of the "
        f"spec, but acts on nothing. Exposed parameters (nominal): {exposed}.\n"
    )


def _controller_sections(
    df: pd.DataFrame,
    out: Path,
    prefix: str,
    level: str,
    replay: Callable[[int], str],
    title: str,
    forward: bool = False,
) -> tuple[list[str], list[Path]]:
    """The sections of one controller's runs (headings at ``level``) and the files they refer to."""
    conf = confusion(df)
    fa = df[(df["n_reverse"] > 0) & ~df["reversed"]]
    causes = [false_alarm_cause(r) for _, r in fa.iterrows()]
    by_cause: dict[str, int] = {}
    for c, _ in causes:
        by_cause[c] = by_cause.get(c, 0) + 1
    n_rev = conf["detected"] + conf["missed"]
    flagged_pct = f"{100 * conf['detected'] / n_rev:.1f} %" if n_rev else "n/a (no reversed run)"
    plots = write_plots(df, out, prefix)
    fa_path = out / f"{prefix}false_alarms.md"
    fa_rows = [{"run": int(r.run_id), "cause": c, "explanation": s} for r, (c, s) in zip(fa.itertuples(), causes)]
    fa_path.write_text(f"# REVERSE false alarms{title}: {len(fa_rows)}\n\n" + _md_table(fa_rows))
    md = [
        f"{level} Headline{title}\n",
        _law_headline(df),
        f"\n{level} Reversal by start{title}\n",
        (f"Start classes: {START_CLASS_DEFINITION}.\n\n" + _md_table(start_rows(df)))
        if starts_vary(df)
        else "(starts not varied)\n",
        f"\n{level} Fractions{title}\n",
        _md_table(summary_rows(df)),
        f"\n{level} REVERSE status bit against true reversal{title}\n",
        "The C API's REVERSE bit (|psi_e| > pi/2 on the measured state, any step) against the truth (reversed over "
        f"the last quarter). Reversed runs flagged: **{flagged_pct}**.\n",
        _md_table(
            [
                {"": "REVERSE raised", "reversed": conf["detected"], "not reversed": conf["false alarms"]},
                {"": "never raised", "reversed": conf["missed"], "not reversed": conf["quiet, not reversed"]},
            ]
        ),
        f"\nEvery false alarm has a cause (all listed in `{fa_path.name}`):\n",
        _md_table([{"cause": c, "runs": n} for c, n in sorted(by_cause.items(), key=lambda x: -x[1])]),
        *(
            [
                f"\n{level} Forward supervisor{title}\n",
                "Mode switches per run (from ctl_init's approach), the first handover to the paper's law, the time in "
                "approach (steps with the APPROACH bit), the time to e < 1 m (t_reach):\n",
                _md_table(forward_rows(df)),
            ]
            if forward
            else []
        ),
        f"\n{level} Worst runs{title}\n",
        _md_table(_worst(df, replay)),
        f"\n{level} Plots{title}\n",
        "".join(f"- ![{p.stem}]({p.name})\n" for p in plots),
    ]
    return md, [fa_path, *plots]


def write_report(
    table: pd.DataFrame,
    spec: CampaignSpec,
    out: Path,
    controllers: Sequence[Controller],
    timing: Timing,
    spec_arg: Path | None,
    extra_args: Sequence[str] = (),
) -> list[Path]:
    """campaign.md, the false alarms and the plots of every controller into ``out``; with several controllers the
    paired comparison of each against the first and its PNG. ``extra_args`` (e.g. --variant) go into the replay
    commands. Returns the paths written."""
    out = Path(out)
    multi = len(controllers) > 1
    n_runs = int(table["run_id"].nunique())
    who = f"{len(controllers)} controllers" if multi else f"controller `{controllers[0].label}`"
    md = [
        f"# Campaign: {n_runs:,} runs of `{spec.source}`, seed {spec.seed}, {who}\n",
        _timing_text(timing, len(table)),
        f"\nConverged: e RMS over the last quarter < {spec.converged_e_rms:g} m; reversed: cos(psi_e) < 0 over the "
        "whole last quarter. Fractions with 95 % Wilson intervals. Table: `runs.parquet` (one row per run and "
        "controller; `controller`, `config_hash`, `config_diff` name the controller, `controller_variant` the law "
        "that ran, `variant` the drawn one).\n",
        "## Controllers\n",
        _controllers_table(controllers),
        "\n## Plant\n",
        plant_text(spec.plant),
    ]
    paths: list[Path] = []
    if multi:
        base = controllers[0]
        a = table[table["controller"] == base.label]
        results = {c.label: compare(a, table[table["controller"] == c.label]) for c in controllers[1:]}
        png = comparison_plot(
            results,
            base.label,
            out / COMPARISON_PNG,
            f"paired comparison against `{base.label}` on the same {n_runs:,} runs "
            f"({spec.source}, seed {spec.seed}): change and 95 % interval",
        )
        paths.append(png)
        md += [
            "\n## Paired comparison\n",
            f"Every controller against `{base.label}` (the first --config) on the very same draws.\n",
            "".join(f"- {comparison_headline(f, name)}\n" for name, f in results.items()),
            f"\n![paired comparison]({png.name})\n",
        ]
        md += [comparison_markdown(f, base.label, name) for name, f in results.items()]
    if table["controller_delay_steps"].max() > 0:
        md += [
            "\n## Delay compensation\n",
            "Median e RMS over the last quarter [m] (90th percentile), runs: per true (drawn) delay, per "
            "controller and the delay_steps it ran with (the spec's compensation, or its own). Columns of different "
            "controllers hold the same draws (paired); a blown-up run counts as infinite.\n",
            _md_table(compensation_rows(table)),
        ]
    for c in controllers:
        df = table[table["controller"] == c.label]

        def replay(run_id: int, c: Controller = c) -> str:
            return replay_command(spec, spec_arg, run_id, [*c.args(), *extra_args])

        prefix, level, title = (f"{c.label}_", "###", f" (`{c.label}`)") if multi else ("", "##", "")
        sections, files = _controller_sections(df, out, prefix, level, replay, title, c.config.options.forward)
        if multi:
            md.append(f"\n## Controller `{c.label}`\n")
        md += sections
        paths += files
    path = out / "campaign.md"
    path.write_text("\n".join(md))
    return [path, *paths]
