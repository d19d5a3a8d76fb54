"""Planar model (1) of the underactuated UUV: kinematics and body-frame dynamics.

Written once over a backend (:mod:`symbolic.backend`), so the proof, the
generated controller and the numeric plant all use these very lines.
"""

from __future__ import annotations

from typing import Any

from .backend import Backend
from .config import VehicleParams

__all__ = ["d11", "d22", "d33", "kinematics", "dynamics"]


def d11(m: Backend, p: VehicleParams, u: Any) -> Any:
    """d11 = -X_u - X_u|u| |u| [kg/s], sec. 4."""
    return -p.X_u - p.X_uu * m.abs(u)


def d22(m: Backend, p: VehicleParams, v: Any) -> Any:
    """d22 = -Y_v - Y_v|v| |v| [kg/s], sec. 4."""
    return -p.Y_v - p.Y_vv * m.abs(v)


def d33(m: Backend, p: VehicleParams, r: Any) -> Any:
    """d33 = -N_r - N_r|r| |r| [kg m^2/s], sec. 4."""
    return -p.N_r - p.N_rr * m.abs(r)


def kinematics(m: Backend, psi: Any, u: Any, v: Any, r: Any) -> tuple[Any, Any, Any]:
    """(x_dot, y_dot, psi_dot) of model (1): body velocities rotated to the earth frame."""
    return (m.cos(psi) * u - m.sin(psi) * v, m.sin(psi) * u + m.cos(psi) * v, r)


def dynamics(
    m: Backend,
    p: VehicleParams,
    u: Any,
    v: Any,
    r: Any,
    tau_u: Any,
    tau_r: Any,
    tau_w: tuple[Any, Any, Any] = (0, 0, 0),
) -> tuple[Any, Any, Any]:
    """(u_dot, v_dot, r_dot) of model (1) under inputs (tau_u, tau_r) and disturbances tau_w."""
    m11, m22, m33 = p.m11, p.m22, p.m33
    u_dot = (m22 * v * r - d11(m, p, u) * u + tau_u + tau_w[0]) / m11
    v_dot = (-m11 * u * r - d22(m, p, v) * v + tau_w[1]) / m22
    r_dot = ((m11 - m22) * u * v - d33(m, p, r) * r + tau_r + tau_w[2]) / m33
    return (u_dot, v_dot, r_dot)
