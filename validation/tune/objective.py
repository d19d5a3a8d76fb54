"""The objective J of a candidate: tracking over the training runs, plus effort and chattering, plus penalties.

Per run (weights of :class:`validation.tune.settings.Weights`, figures of
:data:`validation.tune.figures.FIGURES`, limits of the candidate's options)::

    j = e_rms_last_half
        + effort     (mean|tau_u| / tau_u_max + mean|tau_r| / tau_r_max)
        + chattering_u TV tau_u per s / tau_u_max + chattering_r TV tau_r per s / tau_r_max
        + reversal [reversed] + nonconvergence [not converged]
        + saturation max(0, frac_saturated - saturation_allowed)

and a run stopped by a non-finite value costs ``nonfinite + nonconvergence``
(its other figures are of a cut run and mean nothing). J is the mean of j.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from .settings import Weights

__all__ = ["run_cost", "objective"]


def run_cost(fig: Mapping[str, float | bool], w: Weights, tau_u_max: float, tau_r_max: float) -> float:
    """j of one run (see the module docstring) [m]."""
    if bool(fig["nonfinite"]) or not math.isfinite(float(fig["e_rms_last_half"])):
        return w.nonfinite + w.nonconvergence
    effort = fig["mean_abs_tau_u"] / tau_u_max + fig["mean_abs_tau_r"] / tau_r_max
    chatter = w.chattering_u * fig["tv_tau_u_per_s"] / tau_u_max + w.chattering_r * fig["tv_tau_r_per_s"] / tau_r_max
    return float(
        fig["e_rms_last_half"]
        + w.effort * effort
        + chatter
        + w.reversal * bool(fig["reversed"])
        + w.nonconvergence * (not bool(fig["converged"]))
        + w.saturation * max(0.0, float(fig["frac_saturated"]) - w.saturation_allowed)
    )


def objective(rows: list[Mapping[str, float | bool]], w: Weights, tau_u_max: float, tau_r_max: float) -> float:
    """J: the mean of :func:`run_cost` over ``rows`` (one candidate's training runs)."""
    if not rows:
        raise ValueError("objective over an empty training set")
    return float(np.mean([run_cost(r, w, tau_u_max, tau_r_max) for r in rows]))
