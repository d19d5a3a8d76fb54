"""What a control engineer reads off a run: tracking accuracy, settling, effort, chattering, reversal.

All metrics come from the recorded trajectory alone (plant state, reference,
held input), not from the controller's diagnostics, so they are an
independent view and cheap enough for batches. e = |(x, y) - (xd, yd)| equals
sqrt(xe^2 + ye^2) of section 4 (a rotation keeps lengths); psi_e = psi -
psi_d wrapped to [-pi, pi].
"""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from symbolic import cli

from .simulate import Trajectory

__all__ = [
    "REVERSE_PSI_E",
    "SETTLE_BAND",
    "Metrics",
    "position_error",
    "heading_error",
    "compute_metrics",
    "write_csv",
    "markdown_table",
    "EngineDifference",
    "engine_difference",
]

#: |psi_e| beyond 3 pi / 4 counts as tracking in reverse: the vehicle's bow
#: points more than 135 degrees away from the reference's course, i.e. it
#: follows the path stern first (the law has an equilibrium at psi_e = pi).
REVERSE_PSI_E = 3 * math.pi / 4
#: The issue's settling band for e [m].
SETTLE_BAND = 1.0


def position_error(traj: Trajectory) -> np.ndarray:
    """e(t_k) = |(x, y) - (xd, yd)| [m] at every sample."""
    return np.hypot(traj.X[:, 0] - traj.ref[:, 0], traj.X[:, 1] - traj.ref[:, 1])


def heading_error(traj: Trajectory) -> np.ndarray:
    """psi_e(t_k) = psi - atan2(yd_dot, xd_dot), wrapped to [-pi, pi] [rad]."""
    d = traj.X[:, 2] - np.arctan2(traj.ref[:, 3], traj.ref[:, 2])
    return np.arctan2(np.sin(d), np.cos(d))


@dataclass(frozen=True)
class Metrics:
    """One run's figures of merit; units in the field comments."""

    scenario: str
    start: str  # initial offset, e.g. "15 m behind, 10 m left, -0.30 rad"
    engine: str
    dt: float  # control period [s]
    completed: bool  # False: a non-finite value stopped the run at t_stop
    t_stop: float  # [s] last sample reached
    e_rms_last_quarter: float  # [m] over t >= 3/4 of the horizon
    e_max_last_quarter: float  # [m]
    settle_time: float  # [s] from which e < 1 m for good; nan if e >= 1 m at the end
    peak_tau_u: float  # [N]
    peak_tau_r: float  # [N m]
    int_abs_tau_u: float  # [N s]   integral of |tau_u| dt
    int_abs_tau_r: float  # [N m s]
    tv_tau_u: float  # [N]  total variation sum |tau_u(k+1) - tau_u(k)|, chattering measure
    tv_tau_r: float  # [N m]
    max_abs_psi_e: float  # [rad]
    reverse_time: float  # [s] spent with |psi_e| > 3 pi / 4
    min_abs_cos_psi_e: float  # distance to the singularity of rd (26), 0 = singular
    wall_time: float  # [s] wall clock of the simulation itself

    @property
    def reverse(self) -> bool:
        """Did the vehicle ever track in reverse (|psi_e| near pi)?"""
        return self.reverse_time > 0


def compute_metrics(traj: Trajectory, scenario: str, start: str) -> Metrics:
    """The figures of merit of ``traj`` (see :class:`Metrics`)."""
    dt = traj.setup.dt
    t, e, pe = traj.t, position_error(traj), heading_error(traj)
    last = t >= 0.75 * traj.setup.horizon
    if not np.any(last):  # a run stopped early: its last quarter is empty
        last = t >= 0.75 * t[-1]
    outside = np.nonzero(e >= SETTLE_BAND)[0]
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == len(e) - 1:
        settle = math.nan
    else:
        settle = float(t[outside[-1] + 1])
    tau_seq = traj.ctrl[:, :2]  # tau_k = ctrl_{k+1}[0:2]: the sequence including the initial state
    return Metrics(
        scenario=scenario,
        start=start,
        engine=traj.engine,
        dt=dt,
        completed=traj.finished,
        t_stop=float(t[-1]),
        e_rms_last_quarter=float(np.sqrt(np.mean(e[last] ** 2))),
        e_max_last_quarter=float(np.max(e[last])),
        settle_time=settle,
        peak_tau_u=float(np.max(np.abs(traj.tau[:, 0]))),
        peak_tau_r=float(np.max(np.abs(traj.tau[:, 1]))),
        int_abs_tau_u=float(np.sum(np.abs(traj.tau[:, 0])) * dt),
        int_abs_tau_r=float(np.sum(np.abs(traj.tau[:, 1])) * dt),
        tv_tau_u=float(np.sum(np.abs(np.diff(tau_seq[:, 0])))),
        tv_tau_r=float(np.sum(np.abs(np.diff(tau_seq[:, 1])))),
        max_abs_psi_e=float(np.max(np.abs(pe))),
        reverse_time=float(np.count_nonzero(np.abs(pe) > REVERSE_PSI_E) * dt),
        min_abs_cos_psi_e=float(np.min(np.abs(np.cos(pe)))),
        wall_time=traj.wall_time,
    )


def write_csv(rows: list[Metrics], path: Path, extra: list[dict] | None = None) -> Path:
    """All fields (plus ``extra`` columns per row, e.g. engine agreement) as CSV."""
    extra = extra or [{} for _ in rows]
    names = [f.name for f in fields(Metrics)] + ["reverse"] + list(extra[0].keys() if extra else [])
    with cli.replacing(path) as tmp, tmp.open("w", newline="") as fh:  # whole or absent, even under Ctrl-C
        w = csv.DictWriter(fh, fieldnames=names)
        w.writeheader()
        for m, x in zip(rows, extra):
            w.writerow({**asdict(m), "reverse": m.reverse, **x})
    return Path(path)


def _fmt(x: float, spec: str) -> str:
    return "never" if isinstance(x, float) and math.isnan(x) else format(x, spec)


def markdown_table(rows: list[Metrics], extra: list[dict] | None = None) -> str:
    """The metrics as a Markdown table, one row per run; ``extra`` adds preformatted columns."""
    extra = extra or [{} for _ in rows]
    head = [
        "scenario",
        "start",
        "e RMS last 1/4 [m]",
        "e < 1 m from [s]",
        "peak abs(tau_u) [N]",
        "peak abs(tau_r) [N m]",
        "int abs(tau_u) [N s]",
        "int abs(tau_r) [N m s]",
        "TV tau_u [N]",
        "TV tau_r [N m]",
        "max abs(psi_e) [rad]",
        "reverse",
        "min abs(cos psi_e)",
    ] + list(extra[0].keys() if extra else [])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m, x in zip(rows, extra):
        status = "" if m.completed else f" (stopped at {m.t_stop:.2f} s)"
        cells = [
            m.scenario + status,
            m.start,
            _fmt(m.e_rms_last_quarter, ".3f"),
            _fmt(m.settle_time, ".1f"),
            _fmt(m.peak_tau_u, ".1f"),
            _fmt(m.peak_tau_r, ".1f"),
            _fmt(m.int_abs_tau_u, ".3g"),
            _fmt(m.int_abs_tau_r, ".3g"),
            _fmt(m.tv_tau_u, ".1f"),
            _fmt(m.tv_tau_r, ".1f"),
            _fmt(m.max_abs_psi_e, ".2f"),
            f"yes ({m.reverse_time:.0f} s)" if m.reverse else "no",
            _fmt(m.min_abs_cos_psi_e, ".3f"),
        ] + [str(v) for v in x.values()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# C loop (compiled controller + emitted plant) vs Python loop (CasADi
# controller + math plant). Both evaluate the same instruction list and the
# same plant lines, so they can differ by rounding only. Measured: bit-identical
# (0.0) when generated/ is fresh; up to 2e-13 m, 1.4e-13 m/s, 1e-13 relative tau
# while symbolic/ held a law with extra (inactive) guard operations not yet
# re-exported. The default starts keep |cos psi_e| > 0.89, where the loop is
# contracting (a 1e-9 m change of the start stays 1e-9 m), so rounding does not
# grow. The bound 1e-9 leaves four orders over the rounding case and is six
# below what a real fault does (holding the previous tau for one period: 1e-2 m;
# a 0.1 % error in dt: 2e-3 m).
ENGINE_AGREEMENT = dict(position=1e-9, heading=1e-9, velocity=1e-9, tau_rel=1e-9)


@dataclass(frozen=True)
class EngineDifference:
    """Largest differences between two runs of one setup, over the samples both reached."""

    position: float  # [m]  max |(x, y)_a - (x, y)_b|
    heading: float  # [rad]
    velocity: float  # [m/s, rad/s] max over u, v, r
    tau_rel: float  # max |tau_a - tau_b| / peak |tau_b|, per channel, worst channel
    samples: int

    def within(self, position: float, heading: float, velocity: float, tau_rel: float) -> bool:
        return (
            self.position <= position
            and self.heading <= heading
            and self.velocity <= velocity
            and self.tau_rel <= tau_rel
        )


def engine_difference(a: Trajectory, b: Trajectory, until: float | None = None) -> EngineDifference:
    """How far runs ``a`` and ``b`` of the same setup drift apart (optionally only up to time ``until``)."""
    n = min(a.completed, b.completed)
    if until is not None:
        n = min(n, int(np.searchsorted(a.t, until, side="right")) - 1)
    Xa, Xb = a.X[: n + 1], b.X[: n + 1]
    peak = np.maximum(np.max(np.abs(b.tau[:n]), axis=0), 1e-300)
    return EngineDifference(
        position=float(np.max(np.hypot(Xa[:, 0] - Xb[:, 0], Xa[:, 1] - Xb[:, 1]))),
        heading=float(np.max(np.abs(Xa[:, 2] - Xb[:, 2]))),
        velocity=float(np.max(np.abs(Xa[:, 3:] - Xb[:, 3:]))),
        tau_rel=float(np.max(np.max(np.abs(a.tau[:n] - b.tau[:n]), axis=0) / peak)),
        samples=n,
    )
