"""A recorded run -> the signals of the paper's Figs. 4-6: errors, velocities, sliding surfaces, F_i - F_i_hat, inputs.

Everything is evaluated at the controller's samples t_k, k = 0..n-1, from the
recorded plant state, controller state and reference, through the controller's
*public* function ``uuv_dsmc_rhs`` (its ``diag`` output, in the order of
:data:`symbolic.signals.DIAG`): nothing here depends on how the law computes
them, so guards added to the law later keep this working.

The lumped terms F_i (what the estimates F_i_hat should track) are
reconstructed from the true plant, exactly, by the very equations the paper
uses to define them as "what the controller does not know", with the
*nominal* m_ii of the controller's model:

    F1 = m11 ue_dot - tau_u               (13)   ue_dot = u_dot - ud_dot
    F2 = m22 v_dot                        (25)   (alpha_ve_dot = ... + F2/m22 + Q1)
    F3 = m33 re_dot - tau_r               (33)   re_dot = r_dot - rd_dot

u_dot, v_dot, r_dot are the true plant's accelerations at t_k+ (model (1)
with the 10 % heavier parameters, the applied tau_k and the disturbance);
ud_dot and rd_dot are total derivatives of the diag outputs ud and rd along
the true rates (kinematics, true accelerations, the controller state's rate,
the reference's analytic derivatives up to the third), by CasADi's forward
AD, so no finite differences. With the plant's masses 10 % off, these F_i are
not the paper's printed formulas with nominal numbers (e.g. F1 = m22 v r -
d11 u + tau_w1 - m11 ud_dot): (13) only holds with the effective F_i, which
therefore also contain (m11/m11_plant - 1)(tau_u + ...) terms; the printed
formulas evaluated with nominal numbers would not be what F_i_hat can converge to.
At a Dubins joint the third reference derivative has a Dirac that is not
represented, so rd_dot and F3 are one-sided there.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from symbolic.backend import NUMPY
from symbolic.config import Config
from symbolic.model import dynamics, kinematics
from symbolic.signals import DIAG

from .disturbances import tau_w
from .simulate import Trajectory

__all__ = ["RunSignals", "diag_rates_function", "analyse"]

_UD, _RD = DIAG.index("ud"), DIAG.index("rd")


@dataclass(frozen=True)
class RunSignals:
    """Per-sample signals of one run (length n = completed steps), as the paper's figures show them."""

    trajectory: Trajectory
    t: np.ndarray
    X: np.ndarray  # (n, 6) plant state at t_k
    ctrl: np.ndarray  # (n, 5) controller state at t_k
    tau: np.ndarray  # (n, 2) input held over [t_k, t_k+1]
    ref: np.ndarray  # (n, 6)
    diag: np.ndarray  # (n, 15) in the order of DIAG
    ctrl_dot: np.ndarray  # (n, 5)
    nu_dot: np.ndarray  # (n, 3) true accelerations at t_k+
    ud_dot: np.ndarray  # (n,) total derivative of ud (8) along the true motion
    rd_dot: np.ndarray  # (n,) total derivative of rd (26) along the true motion
    F: np.ndarray  # (n, 3) lumped terms reconstructed from the plant
    F_hat: np.ndarray  # (n, 3)

    def __getitem__(self, name: str) -> np.ndarray:
        """A diag column by its name (xe, ye, psi_e, S1, ...)."""
        return self.diag[:, DIAG.index(name)]

    @property
    def e(self) -> np.ndarray:
        """Total position error e = sqrt(xe^2 + ye^2), section 4."""
        return np.hypot(self["xe"], self["ye"])

    @property
    def psi_e(self) -> np.ndarray:
        """Heading error in [-pi, pi]."""
        return self["psi_e"]

    @property
    def F_error(self) -> np.ndarray:
        """F_i - F_i_hat, (n, 3): the paper's 'adaptive approximate errors'."""
        return self.F - self.F_hat


@lru_cache(maxsize=8)
def diag_rates_function(rhs: ca.Function) -> ca.Function:
    """(eta, nu, ctrl, ref, eta_dot, nu_dot, ctrl_dot, ref_dot) -> (ud_dot, rd_dot): forward AD through ``rhs``."""
    names = ("eta", "nu", "ctrl", "ref")
    xs = [ca.SX.sym(n, rhs.nnz_in(i)) for i, n in enumerate(names)]
    dxs = [ca.SX.sym(n + "_dot", rhs.nnz_in(i)) for i, n in enumerate(names)]
    diag = rhs(*xs)[1]
    picked = ca.vertcat(diag[_UD], diag[_RD])
    rates = ca.jtimes(picked, ca.vertcat(*xs), ca.vertcat(*dxs))
    return ca.Function("uuv_dsmc_diag_rates", xs + dxs, [rates])


def analyse(traj: Trajectory, rhs: ca.Function, cfg: Config) -> RunSignals:
    """Signals of ``traj`` at its controller samples; ``rhs`` is the controller's uuv_dsmc_rhs,
    ``cfg`` its nominal model."""
    n = traj.completed
    if n == 0:
        raise ValueError("the run stopped at its first step: nothing to analyse")
    t, X, ctrl, tau, ref, lam = traj.t[:n], traj.X[:n], traj.ctrl[:n], traj.tau[:n], traj.ref[:n], traj.lam[:n]
    mapped = rhs.map(n)
    ctrl_dot, diag = (np.asarray(a).T for a in mapped(X[:, :3].T, X[:, 3:].T, ctrl.T, ref.T))

    plant = traj.setup.plant
    _, _, psi, u, v, r = X.T
    tw = tau_w(NUMPY, plant.disturbance_bias, lam.T, t)
    eta_dot = np.column_stack(kinematics(NUMPY, psi, u, v, r))
    nu_dot = np.column_stack(dynamics(NUMPY, plant.params, u, v, r, tau[:, 0], tau[:, 1], tw))
    jerk = traj.setup.reference.jerk(t)
    ref_dot = np.column_stack([ref[:, 2:6], jerk])
    rates = diag_rates_function(rhs).map(n)
    ud_dot, rd_dot = np.asarray(
        rates(X[:, :3].T, X[:, 3:].T, ctrl.T, ref.T, eta_dot.T, nu_dot.T, ctrl_dot.T, ref_dot.T)
    )

    p = cfg.vehicle
    F = np.column_stack(
        [
            p.m11 * (nu_dot[:, 0] - ud_dot) - tau[:, 0],  # (13)
            p.m22 * nu_dot[:, 1],  # (25)
            p.m33 * (nu_dot[:, 2] - rd_dot) - tau[:, 1],  # (33)
        ]
    )
    return RunSignals(traj, t, X, ctrl, tau, ref, diag, ctrl_dot, nu_dot, ud_dot, rd_dot, F, ctrl[:, 2:5].copy())
