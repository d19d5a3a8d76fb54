"""Per-run figures the tuner scores and compares, from the campaign engine's table.

The engine (:mod:`validation.campaign.metrics`) measures every run on the
true plant state; this module renames and rescales the columns the tuner
needs (per-second chattering, the non-finite flag) under one set of names.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["FIGURES", "engine_figures"]

#: name -> meaning [unit]
FIGURES: dict[str, str] = {
    "e_rms_last_half": "RMS of e over t >= duration/2 [m]",
    "e_rms_last_quarter": "RMS of e over t >= 3/4 duration [m]",
    "converged": "e RMS over the last quarter below the spec's converged_e_rms, run finite",
    "reversed": "cos(psi_e) < 0 over the whole last quarter (tracking stern first)",
    "nonfinite": "a non-finite plant state stopped the run",
    "peak_tau_u": "max |tau_u| [N]",
    "peak_tau_r": "max |tau_r| [N m]",
    "mean_abs_tau_u": "mean |tau_u| [N]",
    "mean_abs_tau_r": "mean |tau_r| [N m]",
    "tv_tau_u_per_s": "total variation of tau_u per second of run [N/s]",
    "tv_tau_r_per_s": "total variation of tau_r per second of run [N m/s]",
    "frac_saturated": "fraction of steps with the SATURATED status bit",
}

_SAME = (
    "e_rms_last_half",
    "e_rms_last_quarter",
    "converged",
    "reversed",
    "peak_tau_u",
    "peak_tau_r",
    "mean_abs_tau_u",
    "mean_abs_tau_r",
)


def engine_figures(frame: Any) -> list[dict[str, Any]]:
    """The engine's table (a pandas DataFrame) as one dict of :data:`FIGURES` per run, in row order."""
    need = [*_SAME, "finite", "t_stop", "dt", "tv_tau_u", "tv_tau_r", "saturated_fraction"]
    missing = [c for c in need if c not in frame.columns]
    if missing:
        raise KeyError(f"the campaign engine's table lacks column(s) {', '.join(missing)} the tuner needs")
    # k steps reached sample t_stop = k dt: t_stop seconds of input (at least one period, for a run cut at once)
    span = np.maximum(np.asarray(frame["t_stop"], float), np.asarray(frame["dt"], float))
    cols = {c: frame[c].tolist() for c in _SAME}
    cols["nonfinite"] = [not bool(f) for f in frame["finite"]]
    cols["tv_tau_u_per_s"] = (np.asarray(frame["tv_tau_u"], float) / span).tolist()
    cols["tv_tau_r_per_s"] = (np.asarray(frame["tv_tau_r"], float) / span).tolist()
    cols["frac_saturated"] = frame["saturated_fraction"].tolist()
    return [{k: cols[k][i] for k in FIGURES} for i in range(len(frame))]
