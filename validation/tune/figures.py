"""Per-run figures the tuner scores and compares, under one set of names whatever produced the run.

Rows come from the campaign engine (training and held-out sets) or from a
trajectory of validation.sim (the paper's three scenarios from the paper's
start); both are brought to the columns of :data:`FIGURES`.
"""

from __future__ import annotations

import math

import numpy as np

from symbolic.config import Config
from validation.sim.metrics import REVERSE_PSI_E, SETTLE_BAND, heading_error, position_error
from validation.sim.simulate import Trajectory

__all__ = ["FIGURES", "SATURATED", "figures_from_trajectory"]

#: name -> meaning [unit]
FIGURES: dict[str, str] = {
    "e_rms_last_half": "RMS of e over t >= horizon/2 [m]",
    "e_rms_last_quarter": "RMS of e over t >= 3/4 horizon [m]",
    "converged": "e < 1 m over the whole last quarter",
    "reversed": "|psi_e| > 3 pi/4 at some sample (tracking stern first)",
    "nonfinite": "a non-finite value stopped the run",
    "peak_tau_u": "max |tau_u| [N]",
    "peak_tau_r": "max |tau_r| [N m]",
    "mean_abs_tau_u": "mean |tau_u| [N]",
    "mean_abs_tau_r": "mean |tau_r| [N m]",
    "tv_tau_u_per_s": "total variation of tau_u per second [N/s]",
    "tv_tau_r_per_s": "total variation of tau_r per second [N m/s]",
    "frac_saturated": "fraction of periods with tau_u or tau_r at its limit",
}

#: |tau| >= (1 - SATURATED) tau_max counts as at the limit: the clamp in the C step writes the limit
#: itself, so only rounding of the limit (relative 1e-16) separates the two; 1e-9 is far above it
#: and far below any unsaturated approach to the limit that matters.
SATURATED = 1e-9


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if x.size else math.nan


def figures_from_trajectory(traj: Trajectory, cfg: Config) -> dict[str, float | bool]:
    """The :data:`FIGURES` of one validation.sim run of controller ``cfg``."""
    t, e, pe = traj.t, position_error(traj), heading_error(traj)
    horizon, dt = traj.setup.horizon, traj.setup.dt
    half, quarter = e[t >= 0.5 * horizon], e[t >= 0.75 * horizon]
    tau = traj.tau
    seq = traj.ctrl[:, :2]  # the input sequence including the initial state, as metrics.tv_tau_*
    span = max(traj.completed * dt, dt)
    lim = np.array([cfg.options.tau_u_max, cfg.options.tau_r_max])
    sat = np.any(np.abs(tau) >= (1 - SATURATED) * lim, axis=1) if len(tau) else np.zeros(0, bool)
    return {
        "e_rms_last_half": _rms(half),
        "e_rms_last_quarter": _rms(quarter),
        "converged": bool(traj.finished and quarter.size and np.max(quarter) < SETTLE_BAND),
        "reversed": bool(np.any(np.abs(pe) > REVERSE_PSI_E)),
        "nonfinite": not traj.finished,
        "peak_tau_u": float(np.max(np.abs(tau[:, 0]))) if len(tau) else 0.0,
        "peak_tau_r": float(np.max(np.abs(tau[:, 1]))) if len(tau) else 0.0,
        "mean_abs_tau_u": float(np.mean(np.abs(tau[:, 0]))) if len(tau) else 0.0,
        "mean_abs_tau_r": float(np.mean(np.abs(tau[:, 1]))) if len(tau) else 0.0,
        "tv_tau_u_per_s": float(np.sum(np.abs(np.diff(seq[:, 0])))) / span,
        "tv_tau_r_per_s": float(np.sum(np.abs(np.diff(seq[:, 1])))) / span,
        "frac_saturated": float(np.mean(sat)) if sat.size else 0.0,
    }
