"""Environmental disturbances (45) of the paper's section 4, after Ghommam et al. (2010).

    tau_wi(t) = 0.1 m_ii + lambda_i(t) (sin(0.01 t) - 1),   i = 1, 2, 3  [N, N, N m]

``lambda_i`` is zero-mean Gaussian noise of unit variance, one independent
sequence per axis, drawn from one seeded :class:`numpy.random.Generator` once
per control period and held over it (the period is the noise's correlation
time). Both simulation engines get the very same array, so their runs are
comparable sample by sample.

Which m_ii: the paper writes (45) with the model's m_ii; we use the *nominal*
ones (the controller's model: 215, 265, 80), so the bias is 21.5 N, 26.5 N,
8.0 N m; the 10 % heavier plant does not make its environment 10 % stronger.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from symbolic.backend import Backend
from symbolic.config import VehicleParams

__all__ = ["BIAS_FRACTION", "OMEGA", "bias", "tau_w", "draw_lambda"]

#: 0.1 m_ii: the constant part of (45).
BIAS_FRACTION = 0.1
#: rad/s of the slow modulation sin(0.01 t) - 1 in (45).
OMEGA = 0.01


def bias(p: VehicleParams) -> tuple[float, float, float]:
    """The constant parts 0.1 (m11, m22, m33) of (45) for vehicle ``p``."""
    return (BIAS_FRACTION * p.m11, BIAS_FRACTION * p.m22, BIAS_FRACTION * p.m33)


def tau_w(m: Backend, b: tuple[float, float, float], lam: Any, t: Any) -> tuple[Any, Any, Any]:
    """(tau_w1, tau_w2, tau_w3) of (45) at time ``t`` for held noise ``lam[0..2]`` and bias ``b``.

    Written over a backend so the NumPy post-processing, the Python plant and
    the CasADi-emitted C plant evaluate the same lines.
    """
    mod = m.sin(OMEGA * t) - 1
    return (b[0] + lam[0] * mod, b[1] + lam[1] * mod, b[2] + lam[2] * mod)


def draw_lambda(n_periods: int, seed: int) -> np.ndarray:
    """(n_periods, 3) unit-variance Gaussian draws, one row per control period, from ``seed``."""
    return np.random.default_rng(seed).standard_normal((n_periods, 3))
