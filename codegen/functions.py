"""Stage 1 of the export: the controller as CasADi Functions with fixed names and signatures.

With ctrl the whole controller state (``symbolic.signals.controller_state(cfg)``,
5 entries for the paper's law; options.forward and options.delay_steps append
theirs, docs/embedded.md):

uuv_dsmc_rhs(eta[3], nu[3], ctrl[n], ref[6]) -> (ctrl_dot[k], diag[15] [, mode[1]] [, pred[6]])
uuv_dsmc_step(eta[3], nu[3], ctrl[n], ref[6], dt[1]) -> (ctrl_next[n], tau[2])
uuv_dsmc_step_status(eta[3], nu[3], ctrl[n], ref[6], dt[1]) -> (ctrl_next[n], tau[2], flags[f])
    (the step and its status flags in one body, for the C API: one pass, shared subexpressions)

ctrl_dot: the rate of each continuous state entry (``continuous_state(cfg)``:
the five of the paper's law, plus the approach's integrals with
options.forward); mode (options.forward): the supervisor's mode the step
would store, 1 track / 0 approach (a discrete state has no rate); pred
(options.delay_steps > 0): the predicted (eta, nu) the law runs on; diag: the
law's diagnostics there. flags: ``symbolic.guards.status_flag_names(options)``.

Everything comes from the one step :func:`symbolic.law.controller_step`
(prediction, supervisor, law, Euler step, history shift); parameters and
gains are numbers baked into the expressions, from the configuration.
Outputs go through CasADi's common-subexpression elimination, since SX
graphs built term by term repeat sin/cos and products, and then through
:func:`codegen.reciprocals.reciprocal_divisions` (divisions by constants and
shared divisors become multiplications: 22 divisions of the step become 3
reciprocals), so the Functions and the C emitted from them are one graph.
"""

from __future__ import annotations

import casadi as ca

from symbolic.backend import CASADI
from symbolic.config import Config
from symbolic.law import ControllerStep, controller_step
from symbolic.predictor import PredictionBox
from symbolic.signals import CTRL, DIAG, ETA, FLAGS, INPUTS, NU, Signals, controller_state
from symbolic.signals import CTRL_DOT  # noqa: F401 (the law's vocabulary, named here for this module's callers)

from .domain import DOMAIN
from .reciprocals import reciprocal_divisions

# CTRL_DOT, DIAG and FLAGS are the law's vocabulary (symbolic.signals), named here too for this module's callers.
__all__ = [
    "CTRL_DOT",
    "DIAG",
    "FLAGS",
    "PREDICTION_BOX",
    "rhs_outputs",
    "rhs_function",
    "step_function",
    "step_status_function",
    "controller_functions",
]

IN_NAMES = list(INPUTS)
#: Where the delay compensation's prediction stays: the C API's input domain (codegen/domain.py).
PREDICTION_BOX = PredictionBox(DOMAIN.vel.limit, DOMAIN.yaw_rate.limit)


def _step(cfg: Config) -> tuple[list[ca.SX], ca.SX, ControllerStep]:
    """The inputs [eta, nu, ctrl, ref], dt and the step of ``cfg`` over CasADi symbols."""
    s, vecs = Signals.casadi()
    n = len(controller_state(cfg))
    ctrl = vecs["ctrl"] if n == len(CTRL) else ca.SX.sym("ctrl", n)
    if ctrl is not vecs["ctrl"]:
        s = Signals.from_vectors(vecs["eta"], vecs["nu"], ctrl, vecs["ref"])
    dt = ca.SX.sym("dt")
    step = controller_step(CASADI, cfg, s, [ctrl[i] for i in range(len(CTRL), n)], dt, box=PREDICTION_BOX)
    return [vecs["eta"], vecs["nu"], ctrl, vecs["ref"]], dt, step


def _function(name: str, inputs: list, outputs: list, in_names: list[str], out_names: list[str]) -> ca.Function:
    outs = ca.cse([ca.vertcat(*o) if isinstance(o, (list, tuple)) else o for o in outputs])
    # After the CSE: CasADi's cse simplifies on the fly and would turn x * (1/d) back into x / d.
    outs = reciprocal_divisions(inputs, outs)
    return ca.Function(name, inputs, outs, in_names, out_names)


def rhs_outputs(cfg: Config) -> tuple[str, ...]:
    """The rhs's output names for ``cfg``: ctrl_dot, diag, then mode (options.forward), pred (options.delay_steps)."""
    return (
        ("ctrl_dot", "diag")
        + (("mode",) if cfg.options.forward else ())
        + (("pred",) if cfg.options.delay_steps else ())
    )


def rhs_function(cfg: Config, name: str = "uuv_dsmc_rhs") -> ca.Function:
    """The rates of the continuous controller state and the law's 15 diagnostics (and mode, pred: module docstring)."""
    inputs, _, st = _step(cfg)
    q = st.law.as_dict()
    outs: list = [list(st.state_rates), [q[n] for n in DIAG]]
    if cfg.options.forward:
        outs.append([st.mode])
    if cfg.options.delay_steps:
        outs.append([getattr(st.signals, n) for n in ETA + NU])
    return _function(name, inputs, outs, IN_NAMES, list(rhs_outputs(cfg)))


def step_function(cfg: Config, name: str = "uuv_dsmc_step") -> ca.Function:
    """One explicit-Euler step of the controller state, inputs clamped to their limits; tau = ctrl_next[0:2]."""
    inputs, dt, st = _step(cfg)
    nxt = ca.vertcat(*st.ctrl_next)
    return _function(name, inputs + [dt], [nxt, nxt[0:2]], IN_NAMES + ["dt"], ["ctrl_next", "tau"])


def step_status_function(cfg: Config, name: str = "uuv_dsmc_step_status") -> ca.Function:
    """The step and its status flags (1/0, in the order of status_flag_names(options)) from one expression graph."""
    inputs, dt, st = _step(cfg)
    nxt = ca.vertcat(*st.ctrl_next)
    return _function(
        name, inputs + [dt], [nxt, nxt[0:2], list(st.flags)], IN_NAMES + ["dt"], ["ctrl_next", "tau", "flags"]
    )


def controller_functions(cfg: Config, prefix: str = "uuv_dsmc") -> list[ca.Function]:
    """[rhs, step, step_status] named ``{prefix}_rhs``, ``{prefix}_step``, ``{prefix}_step_status``."""
    return [
        rhs_function(cfg, f"{prefix}_rhs"),
        step_function(cfg, f"{prefix}_step"),
        step_status_function(cfg, f"{prefix}_step_status"),
    ]
