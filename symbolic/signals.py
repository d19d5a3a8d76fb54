"""The signals the controller reads and holds, the rates it knows of them, and the names of what it puts out.

``Signals`` names every input of the law: measured pose and velocities, the
reference with two derivatives, and the controller's own state. ``measured_rates``
says how each signal moves in time *as far as the controller can know*: the
kinematics and the reference are known exactly; accelerations, input rates and
the third reference derivative are not (rate ``None``), so any law quantity
whose derivative would need them is refused by ``Backend.time_derivative``.

The law's vocabulary, shared by every layer: the input vectors (``INPUTS``:
``ETA``, ``NU``, ``CTRL``, ``REF``), the state rate (``CTRL_DOT``), the 15
diagnostics (``DIAG``) and the status flags (``FLAGS``), each a tuple of
:func:`symbolic.law.law_quantities` field names in the order of the generated
C's vectors.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import casadi as ca
import sympy as sp

from .backend import Backend
from .config import Config
from .guards import STATUS_FLAGS
from .model import kinematics

__all__ = [
    "Signals", "measured_rates", "ETA", "NU", "CTRL", "REF", "INPUTS", "CTRL_DOT", "DIAG", "FLAGS",
    "FORWARD_STATE", "FORWARD_INTEGRALS", "EXTRA_STATE_DOC", "extra_state", "controller_state",
]  # fmt: skip

ETA = ("x", "y", "psi")
NU = ("u", "v", "r")
CTRL = ("tau_u", "tau_r", "F1_hat", "F2_hat", "F3_hat")
REF = ("xd", "yd", "xd_dot", "yd_dot", "xd_ddot", "yd_ddot")
#: The law's input vectors, in the order of its functions' arguments.
INPUTS = ("eta", "nu", "ctrl", "ref")

#: The controller state's rate: (T1, T2) of (21), (41) and the adaptive laws (23), (31), (43).
CTRL_DOT = ("T1", "T2", "F1_hat_dot", "F2_hat_dot", "F3_hat_dot")
#: The diagnostics the rhs reports: errors (3), surfaces, virtual controls and (41)'s terms.
DIAG = (
    "xe", "ye", "psi_e", "ue", "alpha_ve", "re", "S1", "S2",
    "ud", "alpha_vd", "rd", "E", "Q1", "Q2", "Q2_dot",
)  # fmt: skip
#: The status flags of a step, 1 or 0 (:data:`symbolic.guards.STATUS_FLAGS`, where they are computed).
FLAGS = STATUS_FLAGS
#: Controller state options.forward adds: the supervisor's mode (symbolic.forward).
FORWARD_STATE = ("tracking",)
#: ... and, unless forward.warm_start, the approach's integral action (symbolic.forward.approach_rates).
FORWARD_INTEGRALS = ("F1_approach", "F3_approach")
#: Extra controller state -> (unit, meaning, value at ctl_init), for headers and docs.
EXTRA_STATE_DOC = {
    "tracking": ("1", "forward supervisor's mode: 1 the paper's law tracks, 0 approach (line of sight); "
                 "a real, exactly 0 or 1 after every step; >= 0.5 reads as 1", 0.0),
    "F1_approach": ("N", "approach's integral action, estimate of the lumped surge term F1 of (13); "
                    "|.| <= F1_hat_max with projection; held while tracking", 0.0),
    "F3_approach": ("N m", "approach's integral action, estimate of the lumped yaw term F3 of (33); "
                    "|.| <= F3_hat_max with projection; held while tracking", 0.0),
}  # fmt: skip


def extra_state(cfg: Config) -> tuple[str, ...]:
    """Controller state the configuration adds after CTRL, in a fixed order: options.forward's first.

    options.forward: FORWARD_STATE, then FORWARD_INTEGRALS unless
    forward.warm_start. An option that needs more state (a delay
    compensation's ring of past inputs, say) appends its names here, after
    those of the options before it.
    """
    if not cfg.options.forward:
        return ()
    return FORWARD_STATE + (() if cfg.forward.warm_start else FORWARD_INTEGRALS)


def controller_state(cfg: Config) -> tuple[str, ...]:
    """The whole controller state of ``cfg``: CTRL, then :func:`extra_state`."""
    return CTRL + extra_state(cfg)


@dataclass(frozen=True)
class Signals:
    """eta = (x, y, psi), nu = (u, v, r), ctrl = (tau_u, tau_r, F_i_hat), ref = (xd, yd, and derivatives)."""

    x: Any
    y: Any
    psi: Any
    u: Any
    v: Any
    r: Any
    tau_u: Any
    tau_r: Any
    F1_hat: Any
    F2_hat: Any
    F3_hat: Any
    xd: Any
    yd: Any
    xd_dot: Any
    yd_dot: Any
    xd_ddot: Any
    yd_ddot: Any

    @classmethod
    def from_vectors(cls, eta: Any, nu: Any, ctrl: Any, ref: Any) -> "Signals":
        """From indexable eta[3], nu[3], ctrl[5], ref[6] (CasADi SX, NumPy arrays, lists)."""
        vals = {}
        for names, vec in ((ETA, eta), (NU, nu), (CTRL, ctrl), (REF, ref)):
            vals.update({n: vec[i] for i, n in enumerate(names)})
        return cls(**vals)

    @classmethod
    def sympy(cls) -> "Signals":
        """Real SymPy symbols named as the fields."""
        return cls(**{f.name: sp.Symbol(f.name, real=True) for f in dataclasses.fields(cls)})

    @classmethod
    def casadi(cls) -> tuple["Signals", dict[str, ca.SX]]:
        """CasADi SX symbols, with the four input vectors they are elements of."""
        vecs = {
            "eta": ca.SX.sym("eta", len(ETA)),
            "nu": ca.SX.sym("nu", len(NU)),
            "ctrl": ca.SX.sym("ctrl", len(CTRL)),
            "ref": ca.SX.sym("ref", len(REF)),
        }
        return cls.from_vectors(vecs["eta"], vecs["nu"], vecs["ctrl"], vecs["ref"]), vecs


def measured_rates(m: Backend, s: Signals) -> dict[Any, Any]:
    """Signal -> its time derivative as known to the controller (None: not available).

    Pose rates follow from model (1)'s kinematics and measured velocities;
    reference rates from the next derivative supplied. Body accelerations
    contain the unknown lumped terms and the inputs, and the controller state
    rates are what the law computes, so they are unavailable here.
    """
    x_dot, y_dot, psi_dot = kinematics(m, s.psi, s.u, s.v, s.r)
    return {
        s.x: x_dot,
        s.y: y_dot,
        s.psi: psi_dot,
        s.xd: s.xd_dot,
        s.yd: s.yd_dot,
        s.xd_dot: s.xd_ddot,
        s.yd_dot: s.yd_ddot,
        s.xd_ddot: None,
        s.yd_ddot: None,
        s.u: None,
        s.v: None,
        s.r: None,
        s.tau_u: None,
        s.tau_r: None,
        s.F1_hat: None,
        s.F2_hat: None,
        s.F3_hat: None,
    }
