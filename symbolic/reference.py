"""Reference kinematics (2) and the error coordinates (3) in the body frame."""

from __future__ import annotations

from typing import Any

from .backend import Backend

__all__ = ["psi_d", "vp", "heading_error_sincos", "psi_e", "tracking_errors"]


def psi_d(m: Backend, xd_dot: Any, yd_dot: Any) -> Any:
    """psi_d = atan2(yd_dot, xd_dot), eq. (2): the reference course."""
    return m.atan2(yd_dot, xd_dot)


def vp(m: Backend, xd_dot: Any, yd_dot: Any) -> Any:
    """vp = sqrt(xd_dot^2 + yd_dot^2), eq. (2): the reference speed."""
    return m.sqrt(xd_dot**2 + yd_dot**2)


def heading_error_sincos(m: Backend, psi: Any, xd_dot: Any, yd_dot: Any, vp_: Any) -> tuple[Any, Any]:
    """(sin psi_e, cos psi_e) with psi_e = psi - psi_d, eq. (3), without forming any angle.

    cos(psi_d) = xd_dot/vp and sin(psi_d) = yd_dot/vp, so the law needs no
    atan2 and no wrapping: both are exact for every psi and are what the
    generated step evaluates.
    """
    s, c = m.sin(psi), m.cos(psi)
    return ((s * xd_dot - c * yd_dot) / vp_, (c * xd_dot + s * yd_dot) / vp_)


def psi_e(m: Backend, sin_e: Any, cos_e: Any) -> Any:
    """psi_e wrapped to (-pi, pi], eq. (3); used for reporting only, never inside the law."""
    return m.atan2(sin_e, cos_e)


def tracking_errors(m: Backend, x: Any, y: Any, psi: Any, xd: Any, yd: Any) -> tuple[Any, Any]:
    """(xe, ye): the position error rotated into the body frame, eq. (3)."""
    c, s = m.cos(psi), m.sin(psi)
    return (c * (x - xd) + s * (y - yd), -s * (x - xd) + c * (y - yd))
