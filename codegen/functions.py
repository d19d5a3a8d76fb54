"""Stage 1 of the export: the controller as CasADi Functions with fixed names and signatures.

uuv_dsmc_rhs(eta[3], nu[3], ctrl[5], ref[6]) -> (ctrl_dot[5], diag[15])
uuv_dsmc_step(eta[3], nu[3], ctrl[5], ref[6], dt[1]) -> (ctrl_next[5], tau[2])
uuv_dsmc_step_status(eta[3], nu[3], ctrl[5], ref[6], dt[1]) -> (ctrl_next[5], tau[2], flags[4])
    (the step and its status flags in one body, for the C API: one pass, shared subexpressions)

Parameters and gains are numbers baked into the expressions, taken from the
configuration; the law itself comes from :func:`symbolic.law.law_quantities`.
Outputs go through CasADi's common-subexpression elimination, since SX
graphs built term by term repeat sin/cos and products, and then through
:func:`codegen.reciprocals.reciprocal_divisions` (divisions by constants and
shared divisors become multiplications: 22 divisions of the step become 3
reciprocals), so the Functions and the C emitted from them are one graph.
"""

from __future__ import annotations

import casadi as ca

from symbolic import guards
from symbolic.backend import CASADI
from symbolic.config import Config
from symbolic.law import law_quantities
from symbolic.signals import CTRL_DOT, DIAG, FLAGS, INPUTS, Signals

from .reciprocals import reciprocal_divisions

# CTRL_DOT, DIAG and FLAGS are the law's vocabulary (symbolic.signals), named here too for this module's callers.
__all__ = ["CTRL_DOT", "DIAG", "FLAGS", "rhs_function", "step_function", "step_status_function", "controller_functions"]

IN_NAMES = list(INPUTS)


def _law(cfg: Config):
    s, vecs = Signals.casadi()
    q = law_quantities(CASADI, cfg, s).as_dict()
    return q, [vecs[n] for n in IN_NAMES]


def _function(name: str, inputs: list, outputs: list, in_names: list[str], out_names: list[str]) -> ca.Function:
    outs = ca.cse([ca.vertcat(*o) if isinstance(o, (list, tuple)) else o for o in outputs])
    # After the CSE: CasADi's cse simplifies on the fly and would turn x * (1/d) back into x / d.
    outs = reciprocal_divisions(inputs, outs)
    return ca.Function(name, inputs, outs, in_names, out_names)


def rhs_function(cfg: Config, name: str = "uuv_dsmc_rhs") -> ca.Function:
    """Controller state rate (T1, T2, F1_hat_dot, F2_hat_dot, F3_hat_dot) and 15 diagnostics."""
    q, inputs = _law(cfg)
    return _function(name, inputs, [[q[n] for n in CTRL_DOT], [q[n] for n in DIAG]], IN_NAMES, ["ctrl_dot", "diag"])


def _euler_step(cfg: Config):
    """ctrl_next = ctrl + dt ctrl_dot with the inputs clamped, and the status flags at ctrl_next."""
    q, inputs = _law(cfg)
    dt = ca.SX.sym("dt")
    ctrl = inputs[2]
    nxt = guards.euler_step(CASADI, cfg.options, [ctrl[i] for i in range(ctrl.numel())], [q[n] for n in CTRL_DOT], dt)
    tau_u, tau_r = nxt[0], nxt[1]
    ctrl_next = ca.vertcat(*nxt)
    # Saturation is reported for the inputs about to be applied; the other
    # flags do not depend on ctrl.
    flags = guards.status_flags(CASADI, cfg.options, q["vp_sq"], q["rd_den_raw"], q["yaw_gain"], q["cos_e"], tau_u, tau_r)
    return inputs + [dt], ctrl_next, list(flags)


def step_function(cfg: Config, name: str = "uuv_dsmc_step") -> ca.Function:
    """One explicit-Euler step of the controller state, inputs clamped to their limits; tau = ctrl_next[0:2]."""
    inputs, ctrl_next, _ = _euler_step(cfg)
    return _function(name, inputs, [ctrl_next, ctrl_next[0:2]], IN_NAMES + ["dt"], ["ctrl_next", "tau"])


def step_status_function(cfg: Config, name: str = "uuv_dsmc_step_status") -> ca.Function:
    """The step and its status flags (1/0, in the order of FLAGS) from one expression graph."""
    inputs, ctrl_next, flags = _euler_step(cfg)
    return _function(name, inputs, [ctrl_next, ctrl_next[0:2], flags], IN_NAMES + ["dt"], ["ctrl_next", "tau", "flags"])


def controller_functions(cfg: Config, prefix: str = "uuv_dsmc") -> list[ca.Function]:
    """[rhs, step, step_status] named ``{prefix}_rhs``, ``{prefix}_step``, ``{prefix}_step_status``."""
    return [
        rhs_function(cfg, f"{prefix}_rhs"),
        step_function(cfg, f"{prefix}_step"),
        step_status_function(cfg, f"{prefix}_step_status"),
    ]
