"""The objective J of a candidate: tracking over the training runs, plus effort and chattering, plus penalties.

Per run (weights of :class:`validation.tune.settings.Weights`, figures of
:data:`validation.tune.figures.FIGURES`, limits of the candidate's options)::

    j = tracking e_rms_last_half + log_tracking ln(1 + e_rms_last_half / tracking_floor)
        + effort     (mean|tau_u| / tau_u_max + mean|tau_r| / tau_r_max)
        + chattering_u TV tau_u per s / tau_u_max + chattering_r TV tau_r per s / tau_r_max
        + reversal [reversed] + nonconvergence [not converged]
        + saturation max(0, frac_saturated - saturation_allowed)

and a run stopped by a non-finite value costs ``nonfinite + nonconvergence``
(its other figures are of a cut run and mean nothing). J is the mean of j.

The logarithmic term makes J rank candidates by the geometric mean of e RMS
over the runs: halving e on any run lowers J by the same amount, whether the
run tracks to 2 cm or 20 cm, so J follows the held-out median rather than the
few worst runs the linear mean is dominated by (those stay in the linear term
and the penalties). Below ``tracking_floor`` it flattens into a linear term:
a run already tracking to the floor gains nothing more from J.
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
    e = float(fig["e_rms_last_half"])
    return float(
        w.tracking * e
        + w.log_tracking * math.log1p(e / w.tracking_floor)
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
