"""The shipped test vehicle: a twin-thruster AUV in the horizontal plane that is *not* model (1).

What the controller's model (1) lacks, and this vehicle has:

* a full 3x3 mass matrix with sway-yaw coupling, m23 = m32 = m x_g - Y_rdot != 0
  (rigid body with its centre of gravity ahead of the body origin, plus added
  mass), and the Coriolis-centripetal forces C(nu) nu of that matrix (the
  velocity-independent parametrisation of Fossen (2011), eq. 6.43 for 3 DOF);
* linear and quadratic damping with the sway-yaw cross terms (Y_r, N_v,
  Y_|v|r, Y_|r|v, N_|v|r, N_|r|v);
* thrust through a two-thruster allocation: the port and starboard thrusters,
  each saturated asymmetrically (more thrust ahead than astern, as a fixed-pitch
  propeller gives), yaw first (the differential thrust is kept, the common
  thrust cut to what is left, so the vehicle can always steer), behind a
  first-order thruster time constant; the surge force and yaw moment the
  vehicle gets are what the saturated thrusters deliver;
* an ocean current: constant and irrotational in the earth frame; the
  dynamics act on the velocity relative to the water (exact for such a
  current, Fossen (2011) sec. 10.3), the state and outputs are over ground.

    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = (T_p + T_s, 0, l (T_p - T_s))
    eta_dot = R(psi) nu_r + V_c,           nu_r = nu - R(psi)^T V_c
    T_i_dot = (T_i,cmd - T_i) / T_thr,   (T_p,cmd, T_s,cmd) = allocation(tau_u, tau_r)

Written once over a :class:`symbolic.backend.Backend`, like model (1): the
CasADi functions of :func:`model_functions` are both what the Python plant
(:mod:`.twin_plant`) evaluates and what the plant FMU (:mod:`.build`, through
:mod:`codegen.fmu_plant`) compiles, so the two agree to rounding.

The constants (:class:`TwinParams`) are chosen, not measured (no vehicle was
identified for them): a vehicle of the paper's size (its 185 kg model (1)
after Pettersen & Egeland), different in every number, with cross terms at
10-20 % of the diagonal ones (an assumed, plausible order for a slender hull)
and the thrust limits of the issue's twin-propeller example (+239 N ahead,
-133 N astern). Each field's metadata gives its unit and why it has its value
(docs/plants.md lists them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Sequence

import casadi as ca

from symbolic.backend import CASADI, Backend

__all__ = [
    "TwinParams",
    "PARAMETERS",
    "STARTS",
    "STATE",
    "H_MAX",
    "mass_matrix",
    "coriolis",
    "damping",
    "allocation",
    "delivered",
    "accelerations",
    "rk4_step",
    "model_functions",
    "parameter_vector",
]


def _c(default: float, unit: str, why: str) -> Any:
    return field(default=default, metadata={"unit": unit, "why": why})


@dataclass(frozen=True)
class TwinParams:
    """Every constant of the test vehicle, with its unit and why it has this value (field metadata)."""

    # rigid body (names shared with model (1): the campaign's coefficient factors scale them)
    m: float = _c(180.0, "kg", "rigid-body mass; the paper's vehicle has 185 kg")
    Iz: float = _c(60.0, "kg m^2", "yaw inertia about the body origin; paper 50 kg m^2")
    x_g: float = _c(
        0.05, "m", "centre of gravity 5 cm ahead of the body origin (the thrusters' plane): gives m x_g to m23"
    )
    # added mass (Fossen's hydrodynamic derivatives, nonpositive on the diagonal)
    X_udot: float = _c(-25.0, "kg", "surge added mass, 14 % of m (a slender hull: 5-15 %)")
    Y_vdot: float = _c(-90.0, "kg", "sway added mass, half of m (a slender hull: about the displaced mass or less)")
    Y_rdot: float = _c(
        -10.0, "kg m", "sway-yaw added mass, = N_vdot (symmetric added-mass matrix); with m x_g, m23 = 19 kg m"
    )
    N_rdot: float = _c(-35.0, "kg m^2", "yaw added inertia, 58 % of Iz")
    # damping (nonpositive, as VehicleParams'); cross terms at 10-20 % of the diagonal ones
    X_u: float = _c(-35.0, "kg/s", "linear surge damping; paper 70 kg/s: a cleaner hull")
    X_uu: float = _c(
        -45.0,
        "kg/m",
        "quadratic surge damping X_u|u|: 1.4 m/s (the sinusoid's top speed) takes 138 N, "
        "the 240 N ahead give 2.0 m/s, the 130 N astern 1.36 m/s",
    )
    Y_v: float = _c(-110.0, "kg/s", "linear sway damping; paper 100 kg/s")
    Y_r: float = _c(-15.0, "kg m/s", "sway force from yaw rate, 14 % of Y_v")
    N_v: float = _c(-12.0, "kg m/s", "yaw moment from sway, 11 % of Y_v: D is not symmetric (Y_r != N_v)")
    N_r: float = _c(-55.0, "kg m^2/s", "linear yaw damping; paper 50 kg m^2/s")
    Y_vv: float = _c(-220.0, "kg/m", "quadratic sway damping Y_v|v| (crossflow drag); paper 200 kg/m")
    Y_vr: float = _c(-20.0, "kg", "cross quadratic sway damping Y_|v|r")
    Y_rv: float = _c(-15.0, "kg", "cross quadratic sway damping Y_|r|v")
    N_vr: float = _c(-10.0, "kg m", "cross quadratic yaw damping N_|v|r")
    N_rv: float = _c(-8.0, "kg m", "cross quadratic yaw damping N_|r|v")
    N_rr: float = _c(-90.0, "kg m^2", "quadratic yaw damping N_r|r|; paper 100 kg m^2")
    # thrusters
    thrust_ahead: float = _c(
        120.0, "N", "largest thrust of one thruster ahead: the pair gives +240 N (the issue's +239 N)"
    )
    thrust_astern: float = _c(
        65.0, "N", "largest thrust of one thruster astern: the pair gives -130 N (the issue's -133 N)"
    )
    arm: float = _c(
        0.28, "m", "each thruster's distance from the centreline: at most 0.28 (120 + 65) = 51.8 N m of yaw"
    )
    thruster_time: float = _c(
        0.1,
        "s",
        "thruster first-order time constant, a small brushless thruster's spin-up "
        "(with 0.3 s the paper gains limit-cycled at 0.4-0.7 m from the paper's start)",
    )
    # environment (names the campaign sets to its drawn current)
    current_speed: float = _c(0.2, "m/s", "the vehicle's own current, used where no campaign draw sets it (reproduce)")
    current_direction: float = _c(math.pi / 2, "rad", "where the current flows toward, from +x toward +y (as psi): +y")


#: The run-time parameter vector: every TwinParams field, then the start (x0, y0, psi0, u0, v0, r0).
STARTS = ("x0", "y0", "psi0", "u0", "v0", "r0")
PARAMETERS = tuple(f.name for f in fields(TwinParams)) + STARTS
#: The state: pose, body velocity over ground, the port and starboard thrust [N].
STATE = ("x", "y", "psi", "u", "v", "r", "T_p", "T_s")
#: Longest internal RK4 step [s]: a period dt is ceil(dt / H_MAX) steps. The fastest rigid-body time constant is
#: (Iz - N_rdot) / -N_r = 1.7 s, so one RK4 step of 0.05 s is far inside RK4's stability; the thrusters' 0.1 s is
#: integrated in closed form at every stage.
H_MAX = 0.05


def parameter_vector(p: TwinParams, start: Sequence[float] = (0.0,) * 6) -> list[float]:
    """``p`` and the start as the run-time vector, in :data:`PARAMETERS` order."""
    return [float(getattr(p, f.name)) for f in fields(TwinParams)] + [float(x) for x in start]


class _Symbols:
    """TwinParams' fields as entries of a symbolic parameter vector."""

    def __init__(self, values: Sequence[Any]):
        for name, v in zip(PARAMETERS, values):
            setattr(self, name, v)


def mass_matrix(p: Any) -> tuple[Any, Any, Any, Any]:
    """(m11, m22, m23, m33) of M = M_RB + M_A, with m32 = m23 [kg, kg, kg m, kg m^2]."""
    return (p.m - p.X_udot, p.m - p.Y_vdot, p.m * p.x_g - p.Y_rdot, p.Iz - p.N_rdot)


def coriolis(p: Any, u: Any, v: Any, r: Any) -> tuple[Any, Any, Any]:
    """C(nu) nu of M, for C(nu) = [[0, 0, -(m22 v + m23 r)], [0, 0, m11 u], [m22 v + m23 r, -m11 u, 0]]."""
    m11, m22, m23, _ = mass_matrix(p)
    a = m22 * v + m23 * r
    return (-a * r, m11 * u * r, a * u - m11 * u * v)


def damping(m: Backend, p: Any, u: Any, v: Any, r: Any) -> tuple[Any, Any, Any]:
    """D(nu) nu, the hydrodynamic damping forces with their sign flipped (they oppose the motion) [N, N, N m]."""
    au, av, ar = m.abs(u), m.abs(v), m.abs(r)
    return (
        -(p.X_u * u + p.X_uu * au * u),
        -(p.Y_v * v + p.Y_r * r + p.Y_vv * av * v + p.Y_vr * av * r + p.Y_rv * ar * v),
        -(p.N_v * v + p.N_r * r + p.N_rr * ar * r + p.N_vr * av * r + p.N_rv * ar * v),
    )


def allocation(m: Backend, p: Any, tau_u: Any, tau_r: Any) -> tuple[Any, Any]:
    """(T_p, T_s) commanded for (tau_u, tau_r): T = c +- d with the differential d = tau_r / (2 l) and the common
    c = tau_u / 2, saturated yaw first: d to +-(ahead + astern) / 2 (what one thruster ahead and one astern give),
    then c to [-astern + |d|, ahead - |d|], so both thrusters stay in [-astern, ahead] and the yaw moment asked for
    is kept while it can be (a thruster pair clamped one by one would lose all yaw when surge saturates both)."""
    clamp = lambda x, lo, hi: m.fmin(m.fmax(x, lo), hi)  # noqa: E731
    span = (p.thrust_ahead + p.thrust_astern) / 2
    d = clamp(tau_r / (2 * p.arm), -span, span)
    c = clamp(tau_u / 2, m.abs(d) - p.thrust_astern, p.thrust_ahead - m.abs(d))
    return (c + d, c - d)


def delivered(p: Any, T_p: Any, T_s: Any) -> tuple[Any, Any]:
    """(surge force [N], yaw moment [N m]) of the two thrusters' forces."""
    return (T_p + T_s, p.arm * (T_p - T_s))


def accelerations(m: Backend, p: Any, u: Any, v: Any, r: Any, X: Any, N: Any) -> tuple[Any, Any, Any]:
    """nu_dot = M^-1 (tau - C(nu) nu - D(nu) nu), velocities relative to the water, tau = (X, 0, N)."""
    m11, m22, m23, m33 = mass_matrix(p)
    c, d = coriolis(p, u, v, r), damping(m, p, u, v, r)
    f = (X - c[0] - d[0], -c[1] - d[1], N - c[2] - d[2])
    det = m22 * m33 - m23 * m23
    return (f[0] / m11, (m33 * f[1] - m23 * f[2]) / det, (m22 * f[2] - m23 * f[1]) / det)


def rk4_step(m: Backend, p: Any, X: Sequence[Any], tau: Sequence[Any], h: Any) -> tuple:
    """One RK4 step of ``h`` of the vehicle from state ``X`` (:data:`STATE`, velocities over ground) with the
    commanded (tau_u, tau_r) held; the thrusters' lag in closed form at every stage."""
    x, y, psi, u, v, r, Tp0, Ts0 = X
    cx, cy = p.current_speed * m.cos(p.current_direction), p.current_speed * m.sin(p.current_direction)
    Tpc, Tsc = allocation(m, p, tau[0], tau[1])

    def thrust(s: Any) -> tuple[Any, Any]:
        decay = ca.exp(-s / p.thruster_time)  # the Backend protocol has no exp; CasADi's takes floats too
        return (Tpc + (Tp0 - Tpc) * decay, Tsc + (Ts0 - Tsc) * decay)

    def f(s: Any, Y: Sequence[Any]) -> tuple:
        _, _, ps, ur, vr, rr = Y
        Xf, Nf = delivered(p, *thrust(s))
        return (
            m.cos(ps) * ur - m.sin(ps) * vr + cx,
            m.sin(ps) * ur + m.cos(ps) * vr + cy,
            rr,
            *accelerations(m, p, ur, vr, rr, Xf, Nf),
        )

    def to_water(ps: Any, ug: Any, vg: Any) -> tuple[Any, Any]:
        return (ug - (m.cos(ps) * cx + m.sin(ps) * cy), vg - (-m.sin(ps) * cx + m.cos(ps) * cy))

    Y0 = (x, y, psi, *to_water(psi, u, v), r)
    k1 = f(0, Y0)
    k2 = f(h / 2, [a + h / 2 * b for a, b in zip(Y0, k1)])
    k3 = f(h / 2, [a + h / 2 * b for a, b in zip(Y0, k2)])
    k4 = f(h, [a + h * b for a, b in zip(Y0, k3)])
    Y = [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(Y0, k1, k2, k3, k4)]
    ug = Y[3] + (m.cos(Y[2]) * cx + m.sin(Y[2]) * cy)
    vg = Y[4] + (-m.sin(Y[2]) * cx + m.cos(Y[2]) * cy)
    return (Y[0], Y[1], Y[2], ug, vg, Y[5], *thrust(h))


def model_functions(prefix: str = "twin") -> tuple[ca.Function, ca.Function, ca.Function]:
    """The vehicle as three CasADi functions over the parameter vector ``p`` (:data:`PARAMETERS`):

    ``<prefix>_init(p) -> x[8]`` (the start, thrusters at rest), ``<prefix>_step(x[8], tau[2], p, h) -> x_next[8]``
    (one :func:`rk4_step`), ``<prefix>_output(x[8], p) -> y[8]`` (x, y, psi, u, v, r, thrust_u, thrust_r).
    """
    n = len(PARAMETERS)
    p, x, tau, h = ca.SX.sym("p", n), ca.SX.sym("x", len(STATE)), ca.SX.sym("tau", 2), ca.SX.sym("h")
    sym = _Symbols([p[i] for i in range(n)])
    starts = [p[n - 6 + i] for i in range(6)]
    init = ca.Function(f"{prefix}_init", [p], [ca.vertcat(*starts, 0, 0)], ["p"], ["x"])
    nxt = rk4_step(CASADI, sym, [x[i] for i in range(len(STATE))], [tau[0], tau[1]], h)
    step = ca.Function(f"{prefix}_step", [x, tau, p, h], [ca.cse(ca.vertcat(*nxt))], ["x", "tau", "p", "h"], ["x_next"])
    out = [x[i] for i in range(6)] + list(delivered(sym, x[6], x[7]))
    output = ca.Function(f"{prefix}_output", [x, p], [ca.vertcat(*out)], ["x", "p"], ["y"])
    return init, step, output
