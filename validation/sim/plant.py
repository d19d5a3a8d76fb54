"""The simulated vehicle: model (1) with the paper's 10 % heavier parameters and disturbances (45), RK4; a current.

The model's lines are :func:`symbolic.model.kinematics` and
:func:`symbolic.model.dynamics`, used here over a backend: :data:`MATH`
(scalar ``math``, for the Python-loop engine, an order of magnitude faster
than NumPy on scalars), NumPy (vectorised post-processing) or CasADi (the
plant step emitted as C for the closed loop in C, :func:`plant_step_function`).
Nothing of the model is retyped.

Integration: classical RK4 with the input held over the control period
(zero-order hold, as a sampled controller applies it), optionally split into
``substeps``; the disturbance's noise is held over the period, its slow
sin(0.01 t) part is evaluated at every RK4 stage time.

Ocean current (``PlantSpec.current``, a constant, irrotational earth-frame
velocity V_c): model (1) then acts on the velocity relative to the water,
nu_r = nu - R(psi)^T V_c (damping and Coriolis of the relative motion, the
formulation Fossen (2011, sec. 10.3) shows exact for such a current), and
eta_dot = R(psi) nu_r + V_c. The plant's state stays (x, y, psi, u, v, r)
with (u, v) the body velocity over the *ground*, what a bottom-locked DVL
measures and the controller reads: each period converts it to nu_r, runs RK4
on (eta, nu_r) and converts back. With V_c = 0 every conversion adds an
exact zero, so the results are those of the plant without current bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Sequence

import casadi as ca

from symbolic.backend import CASADI, Backend
from symbolic.config import VehicleParams
from symbolic.model import dynamics, kinematics

from .disturbances import bias, tau_w

__all__ = [
    "MATH",
    "PLANT_FACTOR",
    "STATE",
    "PlantSpec",
    "state_derivative",
    "rk4_step",
    "plant_step",
    "plant_step_function",
    "PLANT_PARAMS",
    "plant_parameters",
    "lagged_plant_step",
    "param_plant_step_function",
    "lagged_plant_step_function",
    "current_velocity",
    "relative_velocity",
    "ground_velocity",
]

#: Section 4: "the system parameters will simultaneously increase 10 %".
PLANT_FACTOR = 1.1

#: Plant state, in this order everywhere: eta then nu.
STATE = ("x", "y", "psi", "u", "v", "r")


class _Math:
    """Scalar ``math`` namespace with the Backend protocol's numeric functions (no derivatives)."""

    name = "math"
    sin, cos, tanh, atan2, sqrt = (staticmethod(f) for f in (math.sin, math.cos, math.tanh, math.atan2, math.sqrt))
    abs = staticmethod(abs)
    fmin, fmax = staticmethod(min), staticmethod(max)

    @staticmethod
    def sign(x: float) -> float:
        return 0.0 if x == 0 else math.copysign(1.0, x)

    def time_derivative(self, expr: Any, rates: Any) -> Any:
        raise TypeError("the math backend evaluates numbers; derivatives need the sympy or casadi backend")


MATH: Backend = _Math()


@dataclass(frozen=True)
class PlantSpec:
    """What the simulated vehicle is: its parameters, the disturbance bias of (45), the ocean current.

    ``current`` = (V_cx, V_cy) [m/s], the water's earth-frame velocity (constant
    and uniform); (0, 0), the default, is the paper's still water.
    """

    params: VehicleParams
    disturbance_bias: tuple[float, float, float]
    current: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def paper(cls, nominal: VehicleParams, factor: float = PLANT_FACTOR) -> "PlantSpec":
        """Section 4: every mass and damping coefficient ``factor`` x nominal; (45) with nominal m_ii."""
        return cls(nominal.scaled(factor), bias(nominal))


def current_velocity(m: Backend, speed: Any, direction: Any) -> tuple[Any, Any]:
    """(V_cx, V_cy) [m/s] of a current of ``speed`` [m/s] flowing toward ``direction`` [rad]
    (from +x toward +y, as psi)."""
    return (speed * m.cos(direction), speed * m.sin(direction))


def relative_velocity(m: Backend, psi: Any, u: Any, v: Any, current: Sequence[Any]) -> tuple[Any, Any]:
    """(u_r, v_r) = (u, v) - R(psi)^T V_c: the body velocity relative to the water from the one over ground."""
    return (
        u - (m.cos(psi) * current[0] + m.sin(psi) * current[1]),
        v - (-m.sin(psi) * current[0] + m.cos(psi) * current[1]),
    )


def ground_velocity(m: Backend, psi: Any, u_r: Any, v_r: Any, current: Sequence[Any]) -> tuple[Any, Any]:
    """(u, v) = (u_r, v_r) + R(psi)^T V_c: the inverse of :func:`relative_velocity`."""
    return (
        u_r + (m.cos(psi) * current[0] + m.sin(psi) * current[1]),
        v_r + (-m.sin(psi) * current[0] + m.cos(psi) * current[1]),
    )


def state_derivative(
    m: Backend,
    p: VehicleParams,
    X: Sequence[Any],
    tau: Sequence[Any],
    tw: Sequence[Any],
    current: Sequence[Any] | None = None,
) -> tuple:
    """d/dt (x, y, psi, u, v, r) of model (1) at state ``X`` under ``tau`` = (tau_u, tau_r) and ``tw``.

    With ``current`` (V_cx, V_cy), ``X``'s velocities are relative to the water (u_r, v_r, r) and the
    kinematics add the current: eta_dot = R(psi) nu_r + V_c.
    """
    _, _, psi, u, v, r = X
    eta_dot = kinematics(m, psi, u, v, r)
    if current is not None:
        eta_dot = (eta_dot[0] + current[0], eta_dot[1] + current[1], eta_dot[2])
    return eta_dot + dynamics(m, p, u, v, r, tau[0], tau[1], tuple(tw))


def _has_current(plant: "PlantSpec") -> bool:
    """Whether the plant's current enters its lines: symbols always, numbers unless both are zero."""
    return not all(isinstance(c, (int, float)) and c == 0 for c in plant.current)


def _to_water(m: Backend, plant: "PlantSpec", X: Sequence[Any]) -> tuple:
    if not _has_current(plant):
        return tuple(X)
    return (X[0], X[1], X[2], *relative_velocity(m, X[2], X[3], X[4], plant.current), *X[5:])


def _to_ground(m: Backend, plant: "PlantSpec", X: Sequence[Any]) -> tuple:
    if not _has_current(plant):
        return tuple(X)
    return (X[0], X[1], X[2], *ground_velocity(m, X[2], X[3], X[4], plant.current), *X[5:])


def rk4_step(
    m: Backend, plant: PlantSpec, X: Sequence[Any], tau: Sequence[Any], lam: Sequence[Any], t: Any, h: Any
) -> tuple:
    """One classical RK4 step of length ``h`` from time ``t``; ``tau`` and ``lam`` held over it.

    With a current, ``X``'s velocities are relative to the water (:func:`plant_step` converts).
    """
    p, b = plant.params, plant.disturbance_bias
    current = plant.current if _has_current(plant) else None

    def f(ts: Any, Xs: Sequence[Any]) -> tuple:
        return state_derivative(m, p, Xs, tau, tau_w(m, b, lam, ts), current)

    return _rk4(f, X, t, h)


def _rk4(f: Any, X: Sequence[Any], t: Any, h: Any) -> tuple:
    """Classical RK4 of ``dX/dt = f(t, X)`` over [t, t + h]."""
    k1 = f(t, X)
    k2 = f(t + h / 2, [x + h / 2 * k for x, k in zip(X, k1)])
    k3 = f(t + h / 2, [x + h / 2 * k for x, k in zip(X, k2)])
    k4 = f(t + h, [x + h * k for x, k in zip(X, k3)])
    return tuple(x + h / 6 * (a + 2 * b_ + 2 * c + d) for x, a, b_, c, d in zip(X, k1, k2, k3, k4))


def plant_step(
    m: Backend,
    plant: PlantSpec,
    X: Sequence[Any],
    tau: Sequence[Any],
    lam: Sequence[Any],
    t: Any,
    dt: Any,
    substeps: int = 1,
) -> tuple:
    """The plant over one control period ``dt``: ``substeps`` RK4 steps with the input held.

    ``X`` and the result are (x, y, psi, u, v, r) with ground velocities; with a current the
    RK4 steps run on the velocities relative to the water (the module docstring).
    """
    h = dt / substeps
    X = _to_water(m, plant, X)
    for i in range(substeps):
        X = rk4_step(m, plant, X, tau, lam, t + i * h, h)
    return _to_ground(m, plant, X)


def plant_step_function(plant: PlantSpec, substeps: int = 1, name: str = "uuv_plant_step") -> ca.Function:
    """``name(x[6], tau[2], lam[3], t, dt) -> x_next[6]``: :func:`plant_step` over CasADi, for C emission."""
    x, tau, lam = ca.SX.sym("x", 6), ca.SX.sym("tau", 2), ca.SX.sym("lam", 3)
    t, dt = ca.SX.sym("t"), ca.SX.sym("dt")
    X = plant_step(
        CASADI, plant, [x[i] for i in range(6)], [tau[0], tau[1]], [lam[i] for i in range(3)], t, dt, substeps
    )
    return ca.Function(name, [x, tau, lam, t, dt], [ca.vertcat(*X)], ["x", "tau", "lam", "t", "dt"], ["x_next"])


# --- the plant with run-time parameters (robustness campaigns) ------------------------------------

#: Layout of the run-time parameter vector ``p`` of the parameterised plant steps:
#: the model's eleven coefficients (:class:`symbolic.config.VehicleParams` order),
#: then the constant parts (b1, b2, b3) of disturbance (45), then the current (V_cx, V_cy) [m/s].
PLANT_PARAMS = tuple(f.name for f in fields(VehicleParams)) + ("bias1", "bias2", "bias3", "current_x", "current_y")


def plant_parameters(plant: PlantSpec) -> list[float]:
    """``plant`` as the run-time parameter vector, in :data:`PLANT_PARAMS` order."""
    return (
        [float(getattr(plant.params, f.name)) for f in fields(VehicleParams)]
        + [float(b) for b in plant.disturbance_bias]
        + [float(c) for c in plant.current]
    )


class _SymbolicParams:
    """VehicleParams' fields as CasADi symbols; m11, m22, m33 by VehicleParams' own properties."""

    m11 = VehicleParams.m11
    m22 = VehicleParams.m22
    m33 = VehicleParams.m33

    def __init__(self, values: Sequence[Any]):
        for f, v in zip(fields(VehicleParams), values):
            setattr(self, f.name, v)


def _symbolic_plant(p: Any) -> PlantSpec:
    n = len(fields(VehicleParams))
    return PlantSpec(
        _SymbolicParams([p[i] for i in range(n)]),
        (p[n], p[n + 1], p[n + 2]),  # type: ignore[arg-type]
        (p[n + 3], p[n + 4]),
    )


def lagged_plant_step(
    m: Backend,
    plant: PlantSpec,
    X: Sequence[Any],
    tau_cmd: Sequence[Any],
    lam: Sequence[Any],
    t: Any,
    dt: Any,
    inv_lag: Any,
    substeps: int = 1,
) -> tuple:
    """The plant behind a first-order actuator lag T dtau_a/dt = tau_cmd - tau_a, over one period ``dt``.

    ``X`` = (x, y, psi, u, v, r, tau_a_u, tau_a_r); ``inv_lag`` = 1/T > 0. With
    tau_cmd held over the period the lag has the closed form tau_a(s) =
    tau_cmd + (tau_a(t) - tau_cmd) exp(-(s - t)/T), evaluated at every RK4
    stage: exact for any T, so no stiffness when T is much shorter than dt.
    Velocities over ground in and out, as :func:`plant_step`.
    """
    p, b = plant.params, plant.disturbance_bias
    current = plant.current if _has_current(plant) else None
    a0 = (X[6], X[7])

    def applied(s: Any) -> tuple:
        decay = ca.exp(-(s - t) * inv_lag)  # the Backend protocol has no exp; CasADi's takes floats too
        return tuple(c + (a - c) * decay for a, c in zip(a0, tau_cmd))

    def f(ts: Any, Xs: Sequence[Any]) -> tuple:
        return state_derivative(m, p, Xs, applied(ts), tau_w(m, b, lam, ts), current)

    h = dt / substeps
    Y = _to_water(m, plant, X[:6])
    for i in range(substeps):
        Y = _rk4(f, Y, t + i * h, h)
    return _to_ground(m, plant, Y) + applied(t + dt)


def param_plant_step_function(substeps: int = 1, name: str = "uuv_plant_p_step") -> ca.Function:
    """``name(x[6], tau[2], lam[3], t, dt, p[16]) -> x_next[6]``: :func:`plant_step` with the plant as input ``p``.

    The same lines as :func:`plant_step_function` with the coefficients as
    symbols instead of numbers: with ``p = plant_parameters(plant)`` the C
    performs the very roundings of the baked-in plant (tests check bit equality).
    """
    x, tau, lam = ca.SX.sym("x", 6), ca.SX.sym("tau", 2), ca.SX.sym("lam", 3)
    t, dt, p = ca.SX.sym("t"), ca.SX.sym("dt"), ca.SX.sym("p", len(PLANT_PARAMS))
    X = plant_step(
        CASADI,
        _symbolic_plant(p),
        [x[i] for i in range(6)],
        [tau[0], tau[1]],
        [lam[i] for i in range(3)],
        t,
        dt,
        substeps,
    )
    return ca.Function(name, [x, tau, lam, t, dt, p], [ca.vertcat(*X)], ["x", "tau", "lam", "t", "dt", "p"], ["x_next"])


def lagged_plant_step_function(substeps: int = 1, name: str = "uuv_plant_lag_step") -> ca.Function:
    """``name(x[8], tau_cmd[2], lam[3], t, dt, p[16], inv_lag) -> x_next[8]``: :func:`lagged_plant_step` for C."""
    x, tau, lam = ca.SX.sym("x", 8), ca.SX.sym("tau", 2), ca.SX.sym("lam", 3)
    t, dt, p, a = ca.SX.sym("t"), ca.SX.sym("dt"), ca.SX.sym("p", len(PLANT_PARAMS)), ca.SX.sym("inv_lag")
    X = lagged_plant_step(
        CASADI,
        _symbolic_plant(p),
        [x[i] for i in range(8)],
        [tau[0], tau[1]],
        [lam[i] for i in range(3)],
        t,
        dt,
        a,
        substeps,
    )
    return ca.Function(
        name, [x, tau, lam, t, dt, p, a], [ca.vertcat(*X)], ["x", "tau", "lam", "t", "dt", "p", "inv_lag"], ["x_next"]
    )
