"""Random controller inputs in the law's non-singular domain, for the proof, SIL, PIL and benchmarks.

In the symbolic layer, since the proof's numeric cross-check samples them and
:mod:`symbolic` depends on nothing of :mod:`validation`; :mod:`validation.host.sampling`
re-exports them.

Ranges cover what the paper's scenarios visit with margin: tens of metres of
error, surge up to 2.5 m/s, reference speed 0.5-3 m/s, forces of hundreds of N
(inside the default actuator limits). ``min_cos`` keeps |cos(psi_e)| away from
0, where rd (26) is singular; with the default 0.2, |vp cos(psi_e)| >= 0.1 stays
above the guard floor rd_den_min = 0.05, so the guards are inactive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ControllerInputs", "random_inputs"]


@dataclass(frozen=True)
class ControllerInputs:
    """Row i of each array is one call: eta (n,3), nu (n,3), ctrl (n,5), ref (n,6), dt (n,1)."""

    eta: np.ndarray
    nu: np.ndarray
    ctrl: np.ndarray
    ref: np.ndarray
    dt: np.ndarray

    def __len__(self) -> int:
        return self.eta.shape[0]

    def row(self, i: int) -> tuple[np.ndarray, ...]:
        return (self.eta[i], self.nu[i], self.ctrl[i], self.ref[i], self.dt[i])


def random_inputs(n: int, rng: np.random.Generator, min_cos: float = 0.2) -> ControllerInputs:
    """``n`` input vectors with vp in [0.5, 3] m/s and |cos(psi_e)| >= ``min_cos``."""
    if not 0 <= min_cos < 1:
        raise ValueError(f"min_cos = {min_cos!r}: must be in [0, 1)")
    U = rng.uniform
    course = U(-np.pi, np.pi, n)
    speed = U(0.5, 3.0, n)
    # Heading error drawn where |cos| >= min_cos, then psi = psi_d + psi_e.
    lim = np.arccos(min_cos)
    psi_e = U(-lim, lim, n) + np.where(rng.random(n) < 0.15, np.pi, 0.0)
    psi = np.angle(np.exp(1j * (course + psi_e)))
    eta = np.column_stack([U(-50, 50, n), U(-50, 50, n), psi])
    nu = np.column_stack([U(-0.5, 2.5, n), U(-1, 1, n), U(-0.5, 0.5, n)])
    ctrl = np.column_stack([U(-500, 500, n), U(-100, 100, n), U(-300, 300, n), U(-300, 300, n), U(-100, 100, n)])
    ref = np.column_stack(
        [U(-50, 50, n), U(-50, 50, n), speed * np.cos(course), speed * np.sin(course), U(-0.1, 0.1, n), U(-0.1, 0.1, n)]
    )
    dt = U(0.001, 0.05, (n, 1))
    return ControllerInputs(eta, nu, ctrl, ref, dt)
