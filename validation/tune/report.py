"""What the tuner writes into --out: tuned.toml, tune.md, the convergence plot and the paper-vs-tuned circle panels.

Plots are files only (Agg canvas, no window).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from symbolic import cli
from symbolic.config import Config, load_config
from validation.sim.plants.ref import applied_draws

from .holdout import Summary, Target
from .search import Generation
from .settings import TuneSettings
from .variables import Variable

__all__ = [
    "TUNED_TOML",
    "TUNE_MD",
    "CONVERGENCE_PNG",
    "CIRCLE_PNG",
    "config_toml",
    "write_tuned",
    "plot_convergence",
    "RunArrays",
    "plot_circle",
    "Report",
    "write_report",
]

TUNED_TOML = "tuned.toml"
TUNE_MD = "tune.md"
CONVERGENCE_PNG = "convergence.png"
CIRCLE_PNG = "circle_paper_vs_tuned.png"


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, int):  # an integer field (options.delay_steps): a TOML integer, as a user writes it
        return str(v)
    return repr(float(v))  # validated finite: repr is a valid TOML float and round-trips exactly


def config_toml(cfg: Config, header: str) -> str:
    """``cfg`` as a complete TOML configuration (every field of [vehicle], [gains], [options], and [forward]
    where the supervisor is on or its parameters are not the defaults)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    forward = cfg.options.forward or cfg.forward != Config().forward
    for section in ("vehicle", "gains", "options") + (("forward",) if forward else ()):
        part = getattr(cfg, section)
        lines += ["", f"[{section}]"]
        for f in dataclasses.fields(part):
            if getattr(part, f.name) is None:  # left out (options.tau_u_min): TOML has no None, say what it stands for
                lines.append(f"# {f.name} left out: {f.metadata['unset']}")
                continue
            unit = f.metadata.get("unit")
            note = f"  # [{unit}] {f.metadata.get('doc', '')}" if unit else f"  # {f.metadata.get('doc', '')}"
            lines.append(f"{f.name} = {_toml_value(getattr(part, f.name))}{note.rstrip()}")
    return "\n".join(lines) + "\n"


def write_tuned(cfg: Config, path: Path, header: str) -> Path:
    """tuned.toml, checked to load back into exactly ``cfg``."""
    path = cli.write_text(path, config_toml(cfg, header))
    back = load_config(path)
    if back != cfg:  # the writer must not round or drop anything
        raise RuntimeError(f"{path} does not load back into the tuned configuration")
    return path


def _figure(size: tuple[float, float]) -> Figure:
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def plot_convergence(history: Sequence[Generation], path: Path, title: str) -> Path:
    """Objective per generation: best so far, generation best and median, against evaluations; the start as a line."""
    fig = _figure((8, 4.5))
    ax = fig.subplots()
    ev = [g.evaluations for g in history]
    ax.axhline(history[0].best, color="red", ls=":", lw=1.3, label=f"start gains J = {history[0].best:.4g}")
    ax.plot(ev, [g.best_so_far for g in history], "-", color="tab:blue", lw=1.5, label="best so far")
    ax.plot(ev[1:], [g.best for g in history[1:]], ".", color="tab:blue", ms=5, label="generation best")
    ax.plot(ev[1:], [g.median for g in history[1:]], "x", color="tab:gray", ms=4, label="generation median")
    ax.set_yscale("log")
    ax.set_ylim(bottom=0.8 * min(g.best_so_far for g in history))  # medians of wild candidates may reach the penalties
    ax.set_xlabel("candidate evaluations")
    ax.set_ylabel("objective J [m]")
    ax.grid(True, which="both", lw=0.3, alpha=0.6)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    with cli.replacing(path) as tmp:
        fig.savefig(tmp, dpi=100)
    return Path(path)


@dataclass(frozen=True)
class RunArrays:
    """What the panels draw of one run: sample times, true plant state, reference, input held per period."""

    t: np.ndarray  # (k + 1,)
    X: np.ndarray  # (k + 1, 6)
    ref: np.ndarray  # (k + 1, 6)
    tau: np.ndarray  # (k, 2)
    horizon: float

    @classmethod
    def of(cls, sim: Any) -> "RunArrays":
        """From a :class:`validation.campaign.engine.Simulated` run."""
        k = sim.result.completed
        return cls(sim.t[: k + 1], sim.result.X, sim.ref[: k + 1], sim.result.tau, sim.setup.horizon)

    @property
    def e(self) -> np.ndarray:
        """e = |(x, y) - (xd, yd)| [m]."""
        return np.hypot(self.X[:, 0] - self.ref[:, 0], self.X[:, 1] - self.ref[:, 1])

    @property
    def psi_e(self) -> np.ndarray:
        """psi - psi_d wrapped to [-pi, pi] [rad]."""
        d = self.X[:, 2] - np.arctan2(self.ref[:, 3], self.ref[:, 2])
        return np.arctan2(np.sin(d), np.cos(d))


def plot_circle(start: RunArrays, tuned: RunArrays, path: Path, title: str) -> Path:
    """The circle run with start (paper) gains and tuned gains: path, e, psi_e, tau_u, tau_r, e of the last half."""
    fig = _figure((15, 8.5))
    fig.suptitle(title, fontsize=10)
    ax = fig.subplots(2, 3)
    styles = {"paper gains": dict(color="tab:orange", lw=0.9), "tuned gains": dict(color="tab:blue", lw=0.9)}
    a = ax[0, 0]
    a.plot(start.ref[:, 0], start.ref[:, 1], color="red", ls=":", lw=1.3, label="reference")
    for (label, st), tr in zip(styles.items(), (start, tuned)):
        a.plot(tr.X[:, 0], tr.X[:, 1], label=label, **st)
        e = tr.e
        ax[0, 1].semilogy(tr.t, np.maximum(e, 1e-6), label=label, **st)
        ax[0, 2].plot(tr.t, tr.psi_e, label=label, **st)
        ax[1, 0].plot(tr.t[:-1], tr.tau[:, 0], label=label, **st)
        ax[1, 1].plot(tr.t[:-1], tr.tau[:, 1], label=label, **st)
        half = tr.t >= 0.5 * tr.horizon
        ax[1, 2].plot(tr.t[half], e[half], label=label, **st)
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x (m)")
    a.set_ylabel("y (m)")
    a.set_title("(a) trajectory", fontsize=9)
    for axis, ylabel, name in (
        (ax[0, 1], "e (m), log scale", "(b) position error"),
        (ax[0, 2], "psi_e (rad)", "(c) heading error"),
        (ax[1, 0], "tau_u (N)", "(d) surge force"),
        (ax[1, 1], "tau_r (N m)", "(e) yaw torque"),
        (ax[1, 2], "e (m)", "(f) position error, last half (the objective's window)"),
    ):
        axis.set_xlabel("t (s)")
        axis.set_ylabel(ylabel)
        axis.set_title(name, fontsize=9)
    for axis in ax.flat:
        axis.grid(True, lw=0.3, alpha=0.6)
        axis.legend(fontsize=7, loc="best")
    with cli.replacing(path) as tmp:
        fig.savefig(tmp, dpi=100)
    return Path(path)


@dataclass
class Report:
    """Everything tune.md states."""

    command: str
    config_path: str
    spec_path: str
    seed: int
    settings: TuneSettings
    variables: tuple[Variable, ...]
    start: Config
    tuned: Config
    start_value: float
    tuned_value: float
    history: Sequence[Generation]
    tune_seconds: float
    holdout_seconds: float
    workers: str
    validation_start: Summary
    validation_tuned: Summary
    validation_paired: Mapping[str, float]
    targets: Sequence[Target]
    scenarios_start: Sequence[Mapping[str, Any]]
    scenarios_tuned: Sequence[Mapping[str, Any]]
    by_delay: Sequence[Mapping[str, float]] = ()  # validation.tune.limits.by_period_and_delay of the held-out runs
    floor_above_target: int | None = None  # held-out runs whose latency floor exceeds the target's level
    plant: Any = None  # the simulated plant (a validation.sim.plants.ref.PlantRef; None: the built-in one)
    median_fraction: float = 1 / 3  # the median target's fraction of the start's (issue 25's 0.6 on an external plant)


def _g(x: float, spec: str = ".4g") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(r) + " |" for r in rows]


def _summary_rows(a: Summary, b: Summary) -> list[list[str]]:
    fields = [
        ("median e RMS last 1/4 [m]", "e_median", ".4f"),
        ("p95 e RMS last 1/4 [m]", "e_p95", ".4f"),
        ("converged (e RMS last 1/4 < converged_e_rms)", "converged", ".3f"),
        ("reversed (cos psi_e < 0 over the last 1/4)", "reversed", ".3f"),
        ("non-finite", "nonfinite", ".3f"),
        ("peak abs(tau_u) [N]", "peak_tau_u", ".1f"),
        ("peak abs(tau_r) [N m]", "peak_tau_r", ".1f"),
        ("median TV tau_u per s [N/s]", "tv_tau_u_per_s", ".3f"),
        ("median TV tau_r per s [N m/s]", "tv_tau_r_per_s", ".3f"),
        ("mean time saturated [fraction]", "saturated", ".4f"),
    ]
    return [[label, _g(getattr(a, key), spec), _g(getattr(b, key), spec)] for label, key, spec in fields]


def _plant(plant: Any) -> str:
    if plant is None or plant.builtin:
        return "the built-in model (1)"
    return (
        f"`{plant.label}` ({'plant FMU' if plant.kind == 'fmu' else 'Python plant'}, draws applied: "
        f"{applied_draws(plant)})"
    )


def write_report(r: Report, out: Path) -> Path:
    """tune.md in ``out``."""
    lines = [
        "# Gain tuning report",
        "",
        f"Command: `{r.command}`",
        "",
        f"Vehicle configuration: {r.config_path}; simulated plant: {_plant(r.plant)}; campaign spec: {r.spec_path}; "
        f"seed {r.seed}; "
        f"{r.settings.training_runs} training runs per candidate, {r.validation_start.runs} held-out runs "
        f"(seed {r.seed + r.settings.validation_seed_offset}); CMA-ES population {r.settings.popsize}, "
        f"sigma0 {r.settings.sigma0:g}, {r.history[-1].evaluations} evaluations in {len(r.history) - 1} generations; "
        f"workers: {r.workers}.",
        "",
        f"Time: tuning {r.tune_seconds:.0f} s, held-out check {r.holdout_seconds:.0f} s.",
        "",
        f"Objective J on the training set: start gains {r.start_value:.4g}, tuned {r.tuned_value:.4g} "
        f"({r.tuned_value / r.start_value:.3f} of the start).",
        "",
        "## Gains",
        "",
    ]
    rows = []
    for v in r.variables:
        a, b = getattr(getattr(r.start, v.section), v.name), getattr(getattr(r.tuned, v.section), v.name)
        rows.append([v.name, _g(a), _g(b), _g(b / a, ".3g"), f"[{v.low:g}, {v.high:g}]"])
    lines += _table(["gain", "start (paper)", "tuned", "tuned / start", "search range (log)"], rows)
    lines += [
        "",
        f"The tuned configuration is `{TUNED_TOML}`; `python -m codegen.export --config {TUNED_TOML} --out DIR` "
        "turns it into C.",
        "",
        "## Held-out check",
        "",
        f"{r.validation_start.runs} runs of the campaign spec at another seed (other parameter errors, "
        "disturbances, noise and starts), both gain sets on the very same runs:",
        "",
    ]
    lines += _table(
        ["figure", "start (paper) gains", "tuned gains"], _summary_rows(r.validation_start, r.validation_tuned)
    )
    lines += [
        "",
        f"Run for run: tuned has the lower e RMS in {100 * r.validation_paired['tuned_better']:.1f} % of the runs; "
        f"median ratio tuned / start {r.validation_paired['median_ratio']:.3f}.",
        "",
        "Targets:",
        "",
    ]
    lines += _table(
        ["target", "start", "tuned", "goal", "met"],
        [[t.name, _g(t.start), _g(t.tuned), t.goal, "yes" if t.met else "**no**"] for t in r.targets],
    )
    if r.by_delay:
        third = r.validation_start.e_median * r.median_fraction
        level = "1/3 of" if abs(r.median_fraction - 1 / 3) < 1e-12 else f"{r.median_fraction:g} x"
        lines += [
            "",
            "### What limits the median: measurement delay",
            "",
            "The controller sees the vehicle delay x dt seconds late and compares it with the reference now; a law "
            "that drives its measured error to zero leaves the true vehicle ahead by the distance the reference "
            "covers meanwhile (the latency floor: RMS over the last quarter of |p_d(t) - p_d(t - delay dt)|, "
            "`validation.tune.floor`). No gain set removes it for every delay at once.",
            "",
        ]
        if r.floor_above_target is not None:
            lines += [
                f"{r.floor_above_target} of the {r.validation_start.runs} held-out runs have a latency floor above "
                f"{level} the start gains' median ({third:.4f} m, the target): the median can reach that only if at "
                "least half of all runs are below it, i.e. almost all of the others.",
                "",
            ]
        lines += _table(
            [
                "dt [s]",
                "delay [periods]",
                "runs",
                "latency floor [m] (median)",
                "start e RMS last 1/4 [m] (median)",
                "tuned e RMS last 1/4 [m] (median)",
            ],
            [
                [
                    f"{g['dt']:g}",
                    str(g["delay"]),
                    str(g["runs"]),
                    _g(g["floor"], ".4f"),
                    _g(g["start"], ".4f"),
                    _g(g["tuned"], ".4f"),
                ]
                for g in r.by_delay
            ],
        )
    external = r.plant is not None and not r.plant.builtin
    what = (
        "the external plant, its exposed coefficients of model (1) x 1.1 as the built-in plant's, still water, no "
        "disturbance (45) (a force inside model (1))"
        if external
        else "plant 10 % heavier than the configuration's vehicle; disturbances (45), seed 2015"
    )
    lines += [
        "",
        "## The paper's three scenarios from the paper's start",
        "",
        f"15 m behind, 10 m left, -0.3 rad; {what}.",
        "",
    ]
    srows = []
    for a, b in zip(r.scenarios_start, r.scenarios_tuned):
        for label, x in (("paper", a), ("tuned", b)):
            srows.append(
                [
                    a["scenario"],
                    label,
                    _g(x["e_rms_last_quarter"], ".4f"),
                    "yes" if x["converged"] else "no",
                    "yes" if x["reversed"] else "no",
                    _g(x["peak_tau_u"], ".1f"),
                    _g(x["peak_tau_r"], ".1f"),
                    _g(x["tv_tau_u_per_s"], ".3f"),
                    _g(x["tv_tau_r_per_s"], ".3f"),
                    _g(x["frac_saturated"], ".4f"),
                ]
            )
    lines += _table(
        [
            "scenario",
            "gains",
            "e RMS last 1/4 [m]",
            "converged",
            "reversed",
            "peak abs(tau_u) [N]",
            "peak abs(tau_r) [N m]",
            "TV tau_u per s [N/s]",
            "TV tau_r per s [N m/s]",
            "time saturated",
        ],
        srows,
    )
    lines += [
        "",
        f"![circle, paper vs tuned]({CIRCLE_PNG})",
        "",
        "## Objective history",
        "",
        f"![convergence]({CONVERGENCE_PNG})",
        "",
    ]
    lines += _table(
        ["generation", "evaluations", "best", "median", "sigma", "best so far", "wall [s]"],
        [
            [
                str(g.index),
                str(g.evaluations),
                _g(g.best),
                _g(g.median),
                _g(g.sigma, ".3f"),
                _g(g.best_so_far),
                f"{g.wall_time:.1f}",
            ]
            for g in r.history
        ],
    )
    w = r.settings.weights
    lines += [
        "",
        "## Objective and search ranges",
        "",
        f"J = mean over the training runs of {w.tracking:g} e RMS over the last half [m] "
        f"+ {w.log_tracking:g} ln(1 + e RMS over the last half / {w.tracking_floor:g} m) "
        f"+ {w.effort:g} (mean abs(tau_u)/tau_u_max + mean abs(tau_r)/tau_r_max) "
        f"+ {w.chattering_u:g} TV tau_u per s / tau_u_max + {w.chattering_r:g} TV tau_r per s / tau_r_max "
        f"+ {w.reversal:g} [reversed] + {w.nonconvergence:g} [not converged] "
        f"+ {w.saturation:g} max(0, time saturated - {w.saturation_allowed:g}); a non-finite run costs "
        f"{w.nonfinite + w.nonconvergence:g}.",
        "",
    ]
    lines += _table(["gain", "low", "high", "why"], [[v.name, f"{v.low:g}", f"{v.high:g}", v.why] for v in r.variables])
    return cli.write_text(Path(out) / TUNE_MD, "\n".join(lines) + "\n")
