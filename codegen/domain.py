"""The C API's stated input domain: one place for the bounds the header prints and ctl_step enforces.

Outside the domain ``ctl_step`` returns ERR_INPUT before any arithmetic;
inside it (and for a controller state in the state box) Frama-C/Eva proves
that no value in the step overflows or is NaN (``python -m validation.formal``),
so ERR_NUMERIC cannot occur. The bounds are generous on purpose: they are
there to make that proof possible, not to describe a particular vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["Bound", "DOMAIN", "domain_bounds", "float32_ulp", "estimate_box"]


@dataclass(frozen=True)
class Bound:
    """|value| <= limit for the inputs named, with the unit and the reason for the number."""

    name: str  # C macro suffix: PREFIX_<name>
    limit: float
    unit: str
    applies_to: str
    why: str


@dataclass(frozen=True)
class InputDomain:
    pos: Bound
    pos_err: Bound
    psi: Bound
    vel: Bound
    yaw_rate: Bound
    acc: Bound


DOMAIN = InputDomain(
    pos=Bound(
        "POS_MAX",
        1.0e7,
        "m",
        "x, y, xd, yd",
        "10 000 km from the origin: a quarter of the earth's circumference, beyond which a flat "
        "earth frame means nothing; every mission fits with margin",
    ),
    pos_err=Bound(
        "POS_ERR_MAX",
        1.0e5,
        "m",
        "x - xd, y - yd",
        "100 km between vehicle and reference: far beyond any tracking error (a reference that "
        "far away is a planning error); keeps xe^2 + ye^2 well inside float32",
    ),
    psi=Bound(
        "PSI_MAX",
        1.0e4,
        "rad",
        "psi",
        "1600 turns of unwrapped yaw (days of circling at 0.1 rad/s); the law uses only sin/cos of "
        "psi, so wrapping it (any branch) costs nothing and keeps float32 resolution",
    ),
    vel=Bound(
        "VEL_MAX", 100.0, "m/s", "u, v, xd_dot, yd_dot", "194 knots: twice the fastest torpedo; UUVs move at 0.5-5 m/s"
    ),
    yaw_rate=Bound("YAW_RATE_MAX", 10.0, "rad/s", "r", "573 deg/s, ten times the yaw rate of an agile AUV"),
    acc=Bound(
        "ACC_MAX",
        100.0,
        "m/s^2",
        "xd_ddot, yd_ddot",
        "10 g of reference acceleration; a smooth reference for a UUV asks below 1 m/s^2",
    ),
)


def domain_bounds() -> list[Bound]:
    """The bounds in header order."""
    return [getattr(DOMAIN, f.name) for f in fields(DOMAIN)]


def float32_ulp(x: float) -> float:
    """Spacing of float32 values at |x| (2^(e - 23) for 2^e <= |x| < 2^(e+1))."""
    e = math.floor(math.log2(abs(x)))
    return 2.0 ** (e - 23)


#: Bounds of (F1_hat, F2_hat, F3_hat) [N, N, N m] for the proof while the configuration has no
#: projection (options.F<i>_hat_max, issue 10): the same numbers as its defaults.
_PROVISIONAL_ESTIMATE_BOX = (2000.0, 1000.0, 1000.0)


def estimate_box(options: object) -> tuple[tuple[float, float, float], bool]:
    """((F1_hat_max, F2_hat_max, F3_hat_max), projected): the estimates' box, and whether the law projects onto it."""
    names = ("F1_hat_max", "F2_hat_max", "F3_hat_max")
    if all(hasattr(options, n) for n in names):
        projected = bool(getattr(options, "projection", False)) and bool(getattr(options, "guards", False))
        return tuple(float(getattr(options, n)) for n in names), projected  # type: ignore[return-value]
    return _PROVISIONAL_ESTIMATE_BOX, False
