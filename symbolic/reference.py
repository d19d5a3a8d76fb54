"""Reference kinematics (2) and the error coordinates (3) in the body frame."""

from __future__ import annotations

import math
from typing import Any

from .backend import Backend

__all__ = [
    "psi_d",
    "vp_squared",
    "vp",
    "course_sincos",
    "psi_d_dot",
    "heading_error_sincos",
    "psi_e",
    "tracking_errors",
]


def psi_d(m: Backend, xd_dot: Any, yd_dot: Any) -> Any:
    """psi_d = atan2(yd_dot, xd_dot), eq. (2): the reference course (reported, not used by the law)."""
    return m.atan2(yd_dot, xd_dot)


def vp_squared(xd_dot: Any, yd_dot: Any) -> Any:
    """vp^2 = xd_dot^2 + yd_dot^2, eq. (2): what the vp floor and the status flag compare."""
    return xd_dot**2 + yd_dot**2


def vp(m: Backend, xd_dot: Any, yd_dot: Any, floor: float | None = None) -> Any:
    """vp = sqrt(xd_dot^2 + yd_dot^2), eq. (2); with ``floor``, vp = max(that, floor) (guard).

    The floor is if_else(sq >= floor^2, sq, floor^2), not fmax: the same value,
    but its derivative (vp_dot) is one conditional, where CasADi's derivative
    of fmax splits a tie by the ratio 1/((a >= b) + (a <= b)), a division an
    analyser cannot prove nonzero. At an exact tie vp_dot takes the upper branch.
    """
    sq = vp_squared(xd_dot, yd_dot)
    return m.sqrt(sq if floor is None else m.if_else(sq >= floor**2, sq, floor**2))


def course_sincos(xd_dot: Any, yd_dot: Any, vp_: Any) -> tuple[Any, Any]:
    """(cos psi_d, sin psi_d) = (xd_dot, yd_dot)/vp: the reference direction as a unit vector."""
    return (xd_dot / vp_, yd_dot / vp_)


def psi_d_dot(m: Backend, cos_d: Any, sin_d: Any, rates: Any) -> Any:
    """psi_d_dot, below eq. (2): the rate of the angle of the unit vector (cos psi_d, sin psi_d).

    cos_d d(sin_d)/dt - sin_d d(cos_d)/dt is exactly d(psi_d)/dt wherever
    vp > 0, and stays finite where the vp guard is active, which the
    derivative of atan2 (dividing by xd_dot^2 + yd_dot^2) would not.
    """
    return cos_d * m.time_derivative(sin_d, rates) - sin_d * m.time_derivative(cos_d, rates)


def heading_error_sincos(m: Backend, psi: Any, cos_d: Any, sin_d: Any) -> tuple[Any, Any]:
    """(sin psi_e, cos psi_e) with psi_e = psi - psi_d, eq. (3), without forming any angle.

    The law needs psi_e only through these two, so it uses no atan2 and no
    wrapping: both are exact for every psi.
    """
    s, c = m.sin(psi), m.cos(psi)
    return (s * cos_d - c * sin_d, c * cos_d + s * sin_d)


def psi_e(m: Backend, sin_e: Any, cos_e: Any) -> Any:
    """psi_e wrapped to (-pi, pi], eq. (3); for reporting only, never inside the law.

    atan2 gives -pi for a sine of -0.0 with a negative cosine; that one value
    is moved to +pi.
    """
    a = m.atan2(sin_e, cos_e)
    return m.if_else(a <= -math.pi, a + 2 * math.pi, a)


def tracking_errors(m: Backend, x: Any, y: Any, psi: Any, xd: Any, yd: Any) -> tuple[Any, Any]:
    """(xe, ye): the position error rotated into the body frame, eq. (3)."""
    c, s = m.cos(psi), m.sin(psi)
    return (c * (x - xd) + s * (y - yd), -s * (x - xd) + c * (y - yd))
