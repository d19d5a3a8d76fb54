"""The test oracle of the C loop's metric accumulators: the per-run metrics computed with NumPy from the run's traces.

This is the implementation the campaign used before the metrics moved into
the C loop (validation/sim/csrc/campaign_loop.c); it is kept here, and only
here, to check the accumulators (tests/campaign/test_metrics.py). It reads
the traces of :func:`validation.campaign.engine.simulate` (traces on).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from validation.campaign.metrics import REACH_BAND, STATUS_COUNTS
from validation.host.api import STATUS


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def oracle_metrics(sim: Any) -> dict[str, Any]:
    """The METRICS of one :class:`validation.campaign.engine.Simulated` run with traces, from its arrays."""
    res, run = sim.result, sim.run
    k = res.completed
    t, X, ref = sim.t[: k + 1], res.X, sim.ref[: k + 1]
    dx, dy = X[:, 0] - ref[:, 0], X[:, 1] - ref[:, 1]
    e2 = dx * dx + dy * dy  # e^2: the metrics need e only in a mean, a max and a threshold
    # sign of cos(psi_e) = sign of (cos psi, sin psi) . (xd_dot, yd_dot): no angle wrapping over the whole run
    ahead = np.cos(X[:, 2]) * ref[:, 2] + np.sin(X[:, 2]) * ref[:, 3] >= 0
    psi_e_final = float(_wrap(X[-1, 2] - np.arctan2(ref[-1, 3], ref[-1, 2])))
    finite = k == sim.setup.n_steps
    last = t >= 0.75 * run.duration
    if not np.any(last):  # stopped before the last quarter: judge what it reached
        last = t >= 0.75 * t[-1]
    e_rms = float(np.sqrt(np.mean(e2[last])))
    half = t >= 0.5 * run.duration
    if not np.any(half):
        half = t >= 0.5 * t[-1]
    inside = np.flatnonzero(e2 < REACH_BAND * REACH_BAND)
    t_reach = float(t[inside[0]]) if inside.size else math.nan
    e_after = float(np.sqrt(np.max(e2[inside[0] :]))) if inside.size else math.nan
    reversed_ = bool(finite and not np.any(ahead[last]))
    status = res.status
    out: dict[str, Any] = {
        "finite": bool(finite),
        "t_stop": float(t[-1]),
        "e_rms_last_quarter": e_rms,
        "e_rms_last_half": float(np.sqrt(np.mean(e2[half]))),
        "e_max_after_approach": e_after,
        "t_reach": t_reach,
        "converged": bool(finite and e_rms < run.converged_e_rms),
        "reversed": reversed_,
        "psi_e_abs_final": abs(psi_e_final),
        "true_reverse_time": float(np.count_nonzero(~ahead) * run.dt),
    }
    tau = res.tau
    if len(tau):
        tau_seq = np.vstack([np.zeros((1, 2)), tau])  # from the initial (zero) controller output
        out.update(
            peak_tau_u=float(np.max(np.abs(tau[:, 0]))),
            peak_tau_r=float(np.max(np.abs(tau[:, 1]))),
            tv_tau_u=float(np.sum(np.abs(np.diff(tau_seq[:, 0])))),
            tv_tau_r=float(np.sum(np.abs(np.diff(tau_seq[:, 1])))),
            mean_abs_tau_u=float(np.mean(np.abs(tau[:, 0]))),
            mean_abs_tau_r=float(np.mean(np.abs(tau[:, 1]))),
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
    n = max(len(status), 1)
    out["saturated_fraction"] = float(np.count_nonzero(status & STATUS["SATURATED"]) / n)
    for bit, col in STATUS_COUNTS.items():
        out[col] = int(np.count_nonzero(status & STATUS[bit]))
    rev = np.nonzero(status & STATUS["REVERSE"])[0]
    out["reverse_first_t"] = float(t[rev[0]]) if rev.size else math.nan
    out["reverse_last_t"] = float(t[rev[-1]]) if rev.size else math.nan
    last_steps = last[: len(status)]
    out["reverse_bit_last_quarter"] = (
        float(np.count_nonzero(status[last_steps] & STATUS["REVERSE"]) / np.count_nonzero(last_steps))
        if np.any(last_steps)
        else 0.0
    )
    # the forward supervisor's mode, step by step from ctl_init's approach; an error step has no mode of its own
    out.update(n_approach=0, mode_switches=0, t_handover=math.nan)  # without options.forward: no mode
    if run.controller.options.forward:
        ok = (status & (STATUS["ERR_INPUT"] | STATUS["ERR_NUMERIC"])) == 0
        approach = (status[ok] & STATUS["APPROACH"]) != 0
        track = np.flatnonzero(~approach)
        out.update(
            n_approach=int(np.count_nonzero(approach)),
            mode_switches=int(np.count_nonzero(np.diff(np.concatenate([[True], approach])))),
            t_handover=float(t[: len(status)][ok][track[0]]) if track.size else math.nan,
        )
    return out
