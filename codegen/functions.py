"""Stage 1 of the export: the controller as CasADi Functions with fixed names and signatures.

uuv_dsmc_rhs(eta[3], nu[3], ctrl[5], ref[6]) -> (ctrl_dot[5], diag[15])
uuv_dsmc_step(eta[3], nu[3], ctrl[5], ref[6], dt[1]) -> (ctrl_next[5], tau[2])

Parameters and gains are numbers baked into the expressions, taken from the
configuration; the law itself comes from :func:`symbolic.law.law_quantities`.
"""

from __future__ import annotations

import casadi as ca

from symbolic.backend import CASADI
from symbolic.config import Config
from symbolic.law import law_quantities
from symbolic.signals import Signals

__all__ = ["CTRL_DOT", "DIAG", "rhs_function", "step_function", "controller_functions"]

CTRL_DOT = ("T1", "T2", "F1_hat_dot", "F2_hat_dot", "F3_hat_dot")
DIAG = (
    "xe", "ye", "psi_e", "ue", "alpha_ve", "re", "S1", "S2",
    "ud", "alpha_vd", "rd", "E", "Q1", "Q2", "Q2_dot",
)  # fmt: skip

IN_NAMES = ["eta", "nu", "ctrl", "ref"]


def _law(cfg: Config):
    s, vecs = Signals.casadi()
    q = law_quantities(CASADI, cfg, s).as_dict()
    inputs = [vecs[n] for n in IN_NAMES]
    return q, inputs


def rhs_function(cfg: Config, name: str = "uuv_dsmc_rhs") -> ca.Function:
    """Controller state rate (T1, T2, F1_hat_dot, F2_hat_dot, F3_hat_dot) and 15 diagnostics."""
    q, inputs = _law(cfg)
    ctrl_dot = ca.vertcat(*[q[n] for n in CTRL_DOT])
    diag = ca.vertcat(*[q[n] for n in DIAG])
    return ca.Function(name, inputs, [ctrl_dot, diag], IN_NAMES, ["ctrl_dot", "diag"])


def step_function(cfg: Config, name: str = "uuv_dsmc_step") -> ca.Function:
    """One explicit-Euler step of the controller state; tau = (tau_u, tau_r) of ctrl_next."""
    q, inputs = _law(cfg)
    dt = ca.SX.sym("dt")
    ctrl = inputs[2]
    ctrl_next = ctrl + dt * ca.vertcat(*[q[n] for n in CTRL_DOT])
    return ca.Function(name, inputs + [dt], [ctrl_next, ctrl_next[0:2]], IN_NAMES + ["dt"], ["ctrl_next", "tau"])


def controller_functions(cfg: Config, prefix: str = "uuv_dsmc") -> list[ca.Function]:
    """[rhs, step] named ``{prefix}_rhs`` and ``{prefix}_step``."""
    return [rhs_function(cfg, f"{prefix}_rhs"), step_function(cfg, f"{prefix}_step")]
