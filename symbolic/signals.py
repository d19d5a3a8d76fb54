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
    "Signals",
    "measured_rates",
    "ETA",
    "NU",
    "CTRL",
    "REF",
    "INPUTS",
    "CTRL_DOT",
    "DIAG",
    "FLAGS",
    "FORWARD_STATE",
    "FORWARD_INTEGRALS",
    "HISTORY_FIELDS",
    "StateEntry",
    "STATE_ENTRIES",
    "history_state_names",
    "history_entries",
    "forward_state",
    "extra_state",
    "controller_state",
    "state_entries",
    "continuous_state",
    "state_box",
    "kept_in_box",
    "surge_box",
]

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
    "xe",
    "ye",
    "psi_e",
    "ue",
    "alpha_ve",
    "re",
    "S1",
    "S2",
    "ud",
    "alpha_vd",
    "rd",
    "E",
    "Q1",
    "Q2",
    "Q2_dot",
)
#: The status flags of a step, 1 or 0 (:data:`symbolic.guards.STATUS_FLAGS`, where they are computed).
FLAGS = STATUS_FLAGS
#: Controller state options.forward adds: the supervisor's mode (symbolic.forward).
FORWARD_STATE = ("tracking",)
#: ... and, unless forward.warm_start, the approach's integral action (symbolic.forward.approach_rates).
FORWARD_INTEGRALS = ("F1_approach", "F3_approach")
#: What one period of the delay compensation's history holds (options.delay_steps, symbolic.predictor).
HISTORY_FIELDS = ("tau_u", "tau_r", "dt")


@dataclass(frozen=True)
class StateEntry:
    """One real of the controller state: its unit, meaning, value at ctl_init, and its box.

    ``box`` = (lo, hi), each a number or the name of an ``[options]`` field
    (``"-tau_u_max"``: its negative); :func:`state_box` evaluates it for a
    configuration. The tables hold the symmetric surge box; :func:`state_entries`
    gives tau_u's entries the box (``"tau_u_min"``, ``"tau_u_max"``) where
    options.tau_u_min is set. ``kept_by`` says what keeps a step's result inside the box
    for every state inside it: ``None`` the step itself (always), ``"guards"``
    the clamps of options.guards, ``"projection"`` options.projection (with the
    guards). Outside that condition the box is the proof's assumption only.
    ``continuous``: integrated with a rate (the rhs reports it); False for a
    discrete entry (a mode, a stored period).
    """

    name: str
    unit: str
    meaning: str
    init: float
    box: tuple[float | str, float | str]
    kept_by: str | None
    continuous: bool = True


def _entries(*rows: StateEntry) -> dict[str, StateEntry]:
    return {e.name: e for e in rows}


#: Every controller state entry a configuration can have except the history's (:func:`history_entries`).
STATE_ENTRIES = _entries(
    StateEntry(
        "tau_u", "N", "integrated surge force, the output tau_u (21)", 0.0, ("-tau_u_max", "tau_u_max"), "guards"
    ),
    StateEntry(
        "tau_r", "N m", "integrated yaw torque, the output tau_r (41)", 0.0, ("-tau_r_max", "tau_r_max"), "guards"
    ),
    StateEntry(
        "F1_hat",
        "N",
        "estimate of the lumped surge term F1 of (13), adaptive law (23)",
        0.0,
        ("-F1_hat_max", "F1_hat_max"),
        "projection",
    ),
    StateEntry(
        "F2_hat",
        "N",
        "estimate of the lumped sway term F2 of (25), adaptive law (31)",
        0.0,
        ("-F2_hat_max", "F2_hat_max"),
        "projection",
    ),
    StateEntry(
        "F3_hat",
        "N m",
        "estimate of the lumped yaw term F3 of (33), adaptive law (43)",
        0.0,
        ("-F3_hat_max", "F3_hat_max"),
        "projection",
    ),
    StateEntry(
        "tracking",
        "1",
        "forward supervisor's mode: 1 the paper's law tracks, 0 approach (line of sight); "
        "exactly 0 or 1 after every step, >= 0.5 reads as 1",
        0.0,
        (0.0, 1.0),
        None,
        continuous=False,
    ),
    StateEntry(
        "F1_approach",
        "N",
        "approach's integral action, estimate of the lumped surge term F1 of (13); held while tracking",
        0.0,
        ("-F1_hat_max", "F1_hat_max"),
        "projection",
    ),
    StateEntry(
        "F3_approach",
        "N m",
        "approach's integral action, estimate of the lumped yaw term F3 of (33); held while tracking",
        0.0,
        ("-F3_hat_max", "F3_hat_max"),
        "projection",
    ),
)
#: A history period's fields: (unit, what it holds, box, kept_by).
_HISTORY_ENTRY = {
    "tau_u": ("N", "surge force applied", ("-tau_u_max", "tau_u_max"), "guards"),
    "tau_r": ("N m", "yaw torque applied", ("-tau_r_max", "tau_r_max"), "guards"),
    "dt": ("s", "its length (0: not yet applied, after ctl_init)", (0.0, "dt_max"), None),
}


def history_state_names(cfg: Config) -> tuple[str, ...]:
    """``hist{j}_{tau_u,tau_r,dt}``, j = 0 (oldest) .. N-1 (newest): the history in the C state's order;
    () for N = 0."""
    return tuple(f"hist{j}_{f}" for j in range(cfg.options.delay_steps) for f in HISTORY_FIELDS)


def history_entries(cfg: Config) -> tuple[StateEntry, ...]:
    """The delay compensation's history (options.delay_steps periods, oldest first) as state entries."""
    out = []
    for j in range(cfg.options.delay_steps):
        for f in HISTORY_FIELDS:
            unit, what, box, kept = _HISTORY_ENTRY[f]
            age = "oldest" if j == 0 else ("newest" if j == cfg.options.delay_steps - 1 else f"{j + 1}th oldest")
            out.append(
                StateEntry(
                    f"hist{j}_{f}",
                    unit,
                    f"delay compensation, period {j} of the history ({age}): {what}",
                    0.0,
                    box,
                    kept,
                    continuous=False,
                )
            )
    return tuple(out)


def forward_state(cfg: Config) -> tuple[str, ...]:
    """The supervisor's state options.forward adds: FORWARD_STATE, then FORWARD_INTEGRALS unless forward.warm_start."""
    if not cfg.options.forward:
        return ()
    return FORWARD_STATE + (() if cfg.forward.warm_start else FORWARD_INTEGRALS)


def extra_state(cfg: Config) -> tuple[str, ...]:
    """Controller state the configuration adds after CTRL, in a fixed order: options.forward's, then the history.

    options.forward: :func:`forward_state`; options.delay_steps = N: the N
    periods of :func:`history_state_names`. The history goes last, so the
    supervisor's entries keep their indices whatever N is.
    """
    return forward_state(cfg) + history_state_names(cfg)


def controller_state(cfg: Config) -> tuple[str, ...]:
    """The whole controller state of ``cfg``: CTRL, then :func:`extra_state`."""
    return CTRL + extra_state(cfg)


def state_entries(cfg: Config) -> tuple[StateEntry, ...]:
    """The :class:`StateEntry` of every element of :func:`controller_state`, in its order
    (surge box: :func:`surge_box`)."""
    hist = {e.name: e for e in history_entries(cfg)}
    entries = (hist[n] if n in hist else STATE_ENTRIES[n] for n in controller_state(cfg))
    return tuple(_with_surge_box(cfg, e) for e in entries)


def surge_box(cfg: Config) -> tuple[str, str]:
    """The box of tau_u as option names: (-tau_u_max, tau_u_max), or (tau_u_min, tau_u_max) where tau_u_min is set."""
    return ("-tau_u_max" if cfg.options.tau_u_symmetric else "tau_u_min", "tau_u_max")


def _with_surge_box(cfg: Config, e: StateEntry) -> StateEntry:
    return dataclasses.replace(e, box=surge_box(cfg)) if e.box == ("-tau_u_max", "tau_u_max") else e


def continuous_state(cfg: Config) -> tuple[str, ...]:
    """The entries of :func:`controller_state` integrated with a rate, in its order (the rhs's ctrl_dot)."""
    return tuple(e.name for e in state_entries(cfg) if e.continuous)


def _bound(cfg: Config, b: float | str) -> float:
    if isinstance(b, str):
        neg = b.startswith("-")
        v = float(getattr(cfg.options, b.lstrip("-")))
        return -v if neg else v
    return float(b)


def state_box(cfg: Config) -> tuple[tuple[float, float], ...]:
    """(lo, hi) of every entry of :func:`controller_state`, the configuration's numbers."""
    return tuple((_bound(cfg, e.box[0]), _bound(cfg, e.box[1])) for e in state_entries(cfg))


def kept_in_box(cfg: Config, e: StateEntry) -> bool:
    """Whether a step of ``cfg`` from a state in the box keeps entry ``e`` in its box (StateEntry.kept_by)."""
    o = cfg.options
    return e.kept_by is None or (o.guards and (e.kept_by == "guards" or o.projection))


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
