"""Per-run metrics of a campaign, from the C loop's accumulators: tracking, reversal, effort, status bits, blow-ups.

The loop (``validation/sim/csrc/campaign_loop.c``) accumulates sums, counts,
maxima and first/last times as it runs (:data:`ACCUMULATORS`); this module
names the windows it accumulates over and turns the accumulators into the
table's row. ``tests/campaign/oracle.py`` computes the same row from the
loop's traces with NumPy, the test oracle of the accumulators.

All tracking figures use the *true* plant state (not the noisy, delayed
measurement the controller saw); e = |(x, y) - (xd, yd)| = sqrt(xe^2 + ye^2),
psi_e = psi - psi_d wrapped to [-pi, pi]. The last quarter is t >= 3/4 of the
run's duration. A run that produced a non-finite plant state is a result:
``finite`` False, its figures over the samples it reached, never converged.
"""

from __future__ import annotations

import math
from typing import Any

from validation.host.api import STATUS
from validation.sim.campaign_loop import ACCUMULATORS, Windows

__all__ = [
    "REACH_BAND",
    "STATUS_COUNTS",
    "FORWARD_METRICS",
    "METRICS",
    "ACCUMULATORS",
    "windows_of",
    "fallback_windows",
    "row_metrics",
]

#: e below this counts as having reached the path [m] (the issue's "time to e < 1 m").
REACH_BAND = 1.0
#: Status bit -> column counting the steps it was raised in.
STATUS_COUNTS = {
    name: f"n_{name.lower()}"
    for name in ("REVERSE", "YAW_GAIN_LOW", "SINGULAR_GUARD", "SATURATED", "ERR_INPUT", "ERR_NUMERIC")
}
#: The forward supervisor's metrics (options.forward; 0 switches, 0 steps in approach, t_handover nan without it).
FORWARD_METRICS = ("n_approach", "mode_switches", "t_handover")

#: Metric columns, with their unit and meaning (docs/campaign.md lists them).
METRICS = {
    "finite": "plant state stayed finite over the whole run (False: the run blew up)",
    "t_stop": "s, last sample reached",
    "e_rms_last_quarter": "m, RMS of e over the last quarter",
    "e_rms_last_half": "m, RMS of e over the last half (the tuner's objective, validation.tune)",
    "e_max_after_approach": "m, max e after e first fell below 1 m (nan: never)",
    "t_reach": "s, first time e < 1 m (nan: never)",
    "converged": "e RMS last quarter < converged_e_rms and finite",
    "reversed": "cos(psi_e) < 0 over the whole last quarter (tracking stern first) and finite",
    "psi_e_abs_final": "rad, |psi_e| at the last sample",
    "true_reverse_time": "s, time with true |psi_e| > pi/2",
    "peak_tau_u": "N, max |tau_u| commanded",
    "peak_tau_r": "N m, max |tau_r| commanded",
    "tv_tau_u": "N, total variation of tau_u (chattering)",
    "tv_tau_r": "N m, total variation of tau_r",
    "mean_abs_tau_u": "N, mean |tau_u| over the steps (control effort)",
    "mean_abs_tau_r": "N m, mean |tau_r| over the steps",
    "saturated_fraction": "fraction of steps with the SATURATED bit",
    **{col: f"steps with the {bit} status bit" for bit, col in STATUS_COUNTS.items()},
    "reverse_first_t": "s, first step with the REVERSE bit (nan: never)",
    "reverse_last_t": "s, last step with the REVERSE bit (nan: never)",
    "reverse_bit_last_quarter": "fraction of last-quarter steps with the REVERSE bit",
    "n_approach": "steps with the APPROACH status bit: the forward supervisor in approach (0 without options.forward)",
    "mode_switches": "forward supervisor's mode changes over the run, from ctl_init's approach (error steps skipped)",
    "t_handover": "s, first step in track: the supervisor's first handover to the paper's law (nan: never, or no "
    "options.forward)",
}


#: Status bit -> its index in the loop's ``bit0``..``bit5`` accumulators.
_BIT_INDEX = {name: value.bit_length() - 1 for name, value in STATUS.items()}


def windows_of(duration: float) -> Windows:
    """The metric windows of a run of ``duration`` [s]: last quarter, last half, the reach band."""
    return Windows(last=0.75 * duration, half=0.5 * duration, reach2=REACH_BAND * REACH_BAND)


def fallback_windows(acc: dict[str, float], windows: Windows, t_stop: float) -> Windows | None:
    """Windows over what a run that stopped early reached (None: the given ones hold samples).

    A run that blew up before the last quarter (or half) has no sample there;
    its figures are then those of the last quarter (half) of what it reached,
    which needs a second pass: the loop is deterministic, so the engine runs it again.
    """
    last = windows.last if acc["n_last"] > 0 else 0.75 * t_stop
    half = windows.half if acc["n_half"] > 0 else 0.5 * t_stop
    if last == windows.last and half == windows.half:
        return None
    return Windows(last, half, windows.reach2)


def row_metrics(acc: dict[str, float], dt: float, n_steps: int, converged_e_rms: float) -> dict[str, Any]:
    """The :data:`METRICS` of one run from the C loop's accumulators (:data:`ACCUMULATORS`)."""
    k = int(acc["completed"])
    finite = k == n_steps
    e_rms = math.sqrt(acc["sum_e2_last"] / acc["n_last"])
    out: dict[str, Any] = {
        "finite": bool(finite),
        "t_stop": float(k * dt),
        "e_rms_last_quarter": e_rms,
        "e_rms_last_half": math.sqrt(acc["sum_e2_half"] / acc["n_half"]),
        "e_max_after_approach": math.sqrt(acc["max_e2_after"]),  # NaN (never reached) stays NaN
        "t_reach": acc["t_reach"],
        "converged": bool(finite and e_rms < converged_e_rms),
        "reversed": bool(finite and acc["ahead_last"] == 0),
        "psi_e_abs_final": acc["psi_e_abs_final"],
        "true_reverse_time": float(acc["n_behind"] * dt),
    }
    if k > 0:
        out.update(
            peak_tau_u=acc["peak_tau_u"],
            peak_tau_r=acc["peak_tau_r"],
            tv_tau_u=acc["tv_tau_u"],
            tv_tau_r=acc["tv_tau_r"],
            mean_abs_tau_u=acc["sum_abs_tau_u"] / k,
            mean_abs_tau_r=acc["sum_abs_tau_r"] / k,
        )
    else:
        out.update(
            peak_tau_u=math.nan,
            peak_tau_r=math.nan,
            tv_tau_u=math.nan,
            tv_tau_r=math.nan,
            mean_abs_tau_u=math.nan,
            mean_abs_tau_r=math.nan,
        )
    count = {bit: int(acc[f"bit{i}"]) for bit, i in _BIT_INDEX.items()}
    out["saturated_fraction"] = float(count["SATURATED"] / max(k, 1))
    for bit, col in STATUS_COUNTS.items():
        out[col] = count[bit]
    out["reverse_first_t"] = acc["reverse_first_t"]
    out["reverse_last_t"] = acc["reverse_last_t"]
    steps = acc["n_last_steps"]
    out["reverse_bit_last_quarter"] = float(acc["reverse_last_steps"] / steps) if steps else 0.0
    out["n_approach"] = int(acc["bit6"])
    out["mode_switches"] = int(acc["mode_switches"])
    out["t_handover"] = acc["first_track_t"]
    return out
