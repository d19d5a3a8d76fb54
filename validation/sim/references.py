"""Reference trajectories (xd(t), yd(t)) with exact derivatives, and the registry of scenarios.

The controller reads ``ref = (xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot)``
(spec section 2, eq. (2)); the post-processing also needs the third
derivative, to differentiate rd (26) exactly when it reconstructs F3 (33).
Every reference here is analytic and vectorised: ``derivatives(t)`` returns
all four orders at an array of times, no finite differences anywhere.

The three scenarios of the paper's section 4 are registered under ``circle``,
``dubins`` and ``sinusoid``; :func:`register` adds another.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = [
    "Reference",
    "Line",
    "Arc",
    "SegmentPath",
    "REFERENCES",
    "register",
    "get_reference",
    "circle",
    "dubins",
    "sinusoid",
]

# (t) -> array (4, 2, n): derivative order 0..3, coordinate (x, y), time.
DerivativeFn = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Reference:
    """A planar reference with analytic derivatives up to the third, and its run length.

    ``joints`` lists the times where a derivative of order <= 2 is
    discontinuous (none for a smooth reference); at a joint every function
    returns the value of the piece that *starts* there (right-continuous).
    """

    name: str
    duration: float
    derivatives: DerivativeFn
    description: str
    joints: tuple[float, ...] = ()

    def ref(self, t: np.ndarray | float) -> np.ndarray:
        """The controller's ref input at times ``t``: shape (n, 6),
        columns (xd, yd, xd_dot, yd_dot, xd_ddot, yd_ddot)."""
        d = self.derivatives(np.atleast_1d(np.asarray(t, dtype=float)))
        return np.column_stack([d[0, 0], d[0, 1], d[1, 0], d[1, 1], d[2, 0], d[2, 1]])

    def jerk(self, t: np.ndarray | float) -> np.ndarray:
        """Third derivative (xd_dddot, yd_dddot) at ``t``: shape (n, 2)."""
        d = self.derivatives(np.atleast_1d(np.asarray(t, dtype=float)))
        return d[3].T.copy()

    def course(self, t: np.ndarray | float) -> np.ndarray:
        """psi_d = atan2(yd_dot, xd_dot), eq. (2)."""
        d = self.derivatives(np.atleast_1d(np.asarray(t, dtype=float)))
        return np.arctan2(d[1, 1], d[1, 0])

    def speed(self, t: np.ndarray | float) -> np.ndarray:
        """vp = |(xd_dot, yd_dot)|, eq. (2); Assumption 1 wants it bounded away from 0."""
        d = self.derivatives(np.atleast_1d(np.asarray(t, dtype=float)))
        return np.hypot(d[1, 0], d[1, 1])


# --- smooth analytic references ---------------------------------------------------------------


def _circle_derivatives(t: np.ndarray, radius: float = 100.0, w: float = 0.01) -> np.ndarray:
    # xd = R sin(w t), yd = R cos(w t): clockwise, speed R w = 1 m/s.
    s, c = np.sin(w * t), np.cos(w * t)
    out = np.empty((4, 2) + t.shape)
    out[:, 0] = [radius * s, radius * w * c, -radius * w**2 * s, -radius * w**3 * c]
    out[:, 1] = [radius * c, -radius * w * s, -radius * w**2 * c, radius * w**3 * s]
    return out


def _sinusoid_derivatives(t: np.ndarray, amp: float = 100.0, w: float = 0.01) -> np.ndarray:
    # xd = t, yd = A sin(w t): speed sqrt(1 + cos^2(w t)), between 1 and sqrt(2) m/s.
    s, c = np.sin(w * t), np.cos(w * t)
    out = np.zeros((4, 2) + t.shape)
    out[0, 0], out[1, 0] = t, 1.0
    out[:, 1] = [amp * s, amp * w * c, -amp * w**2 * s, -amp * w**3 * c]
    return out


# --- paths of lines and arcs flown at constant speed ------------------------------------------


@dataclass(frozen=True)
class Line:
    """A straight segment of ``length`` [m]."""

    length: float


@dataclass(frozen=True)
class Arc:
    """A circular arc of ``radius`` [m] turning ``angle`` [rad] (> 0 left/counter-clockwise, < 0 right)."""

    radius: float
    angle: float

    @property
    def length(self) -> float:
        return self.radius * abs(self.angle)


@dataclass(frozen=True)
class SegmentPath:
    """Lines and arcs joined tangentially, flown at constant ``speed`` from ``start`` with ``heading``.

    Inside a segment the reference is analytic; at a joint position and
    velocity are continuous (tangential joints), the acceleration jumps by
    the change of curvature (0 <-> speed^2/radius, normal to the path), and
    the third derivative has a Dirac there which is not represented: it only
    enters the post-processing's rd_dot, which is then one-sided at the joint.
    """

    start: tuple[float, float]
    heading: float
    segments: tuple[Line | Arc, ...]
    speed: float = 1.0
    _starts: tuple[tuple[float, float, float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # Pose (x, y, heading) and time at the start of every segment.
        x, y = self.start
        h, t0 = self.heading, 0.0
        starts = []
        for seg in self.segments:
            starts.append((t0, x, y, h))
            if isinstance(seg, Line):
                x, y = x + seg.length * math.cos(h), y + seg.length * math.sin(h)
            else:
                sgn = math.copysign(1.0, seg.angle)
                # centre is radius to the left (sgn > 0) or right of the heading
                cx, cy = x - sgn * seg.radius * math.sin(h), y + sgn * seg.radius * math.cos(h)
                h = h + seg.angle
                x, y = cx + sgn * seg.radius * math.sin(h), cy - sgn * seg.radius * math.cos(h)
            t0 += seg.length / self.speed
        object.__setattr__(self, "_starts", tuple(starts))

    @property
    def joints(self) -> tuple[float, ...]:
        """Times where one segment ends and the next begins."""
        return tuple(s[0] for s in self._starts[1:])

    @property
    def duration(self) -> float:
        return sum(s.length for s in self.segments) / self.speed

    def derivatives(self, t: np.ndarray) -> np.ndarray:
        """(4, 2, n) derivatives at ``t``; beyond the last joint the last segment continues."""
        t = np.asarray(t, dtype=float)
        out = np.zeros((4, 2) + t.shape)
        # Right-continuous: the segment whose start time is the last one <= t.
        idx = np.searchsorted([s[0] for s in self._starts], t, side="right") - 1
        idx = np.clip(idx, 0, len(self.segments) - 1)
        V = self.speed
        for k, (seg, (t0, x0, y0, h0)) in enumerate(zip(self.segments, self._starts)):
            sel = idx == k
            if not np.any(sel):
                continue
            tau = t[sel] - t0
            if isinstance(seg, Line):
                c, s = math.cos(h0), math.sin(h0)
                out[0, 0, sel], out[0, 1, sel] = x0 + V * tau * c, y0 + V * tau * s
                out[1, 0, sel], out[1, 1, sel] = V * c, V * s
                # orders 2, 3 are zero on a line
            else:
                R, sgn = seg.radius, math.copysign(1.0, seg.angle)
                w = sgn * V / R  # signed turn rate [rad/s]
                cx, cy = x0 - sgn * R * math.sin(h0), y0 + sgn * R * math.cos(h0)
                h = h0 + w * tau
                sh, ch = np.sin(h), np.cos(h)
                out[0, 0, sel], out[0, 1, sel] = cx + sgn * R * sh, cy - sgn * R * ch
                out[1, 0, sel], out[1, 1, sel] = V * ch, V * sh
                out[2, 0, sel], out[2, 1, sel] = -V * w * sh, V * w * ch
                out[3, 0, sel], out[3, 1, sel] = -V * w**2 * ch, -V * w**2 * sh
        return out


# --- the paper's three scenarios (section 4) --------------------------------------------------

#: Dubins path of scenario 2: from (0, 100) heading east (psi = 0) at 1 m/s,
#: a straight line, a 90 degree right turn of radius 100 m, a straight line
#: south. The first line's length is chosen so the arc-to-line switch falls at
#: t = 400 s as in the paper's Fig. 5 (400 - 50 pi = 242.92 m), the second
#: line runs 200 m to the end of the run at 600 s.
DUBINS_PATH = SegmentPath(
    start=(0.0, 100.0),
    heading=0.0,
    segments=(Line(400.0 - 50.0 * math.pi), Arc(100.0, -math.pi / 2), Line(200.0)),
    speed=1.0,
)


def circle() -> Reference:
    """Scenario 1: xd = 100 sin(0.01 t), yd = 100 cos(0.01 t), 600 s (constant speed 1 m/s, clockwise)."""
    return Reference(
        "circle",
        600.0,
        _circle_derivatives,
        "circle xd = 100 sin(0.01 t), yd = 100 cos(0.01 t), 1 m/s clockwise, 600 s",
    )


def dubins() -> Reference:
    """Scenario 2: line - 90 degree arc (R = 100 m) - line at 1 m/s, arc-to-line switch at 400 s, 600 s."""
    p = DUBINS_PATH
    return Reference(
        "dubins",
        600.0,
        p.derivatives,
        "Dubins path from (0, 100) heading east at 1 m/s: line 242.9 m, right turn 90 deg R = 100 m "
        f"(t = {p.joints[0]:.1f}-{p.joints[1]:.0f} s), line 200 m south, 600 s",
        joints=p.joints,
    )


def sinusoid() -> Reference:
    """Scenario 3: xd = t, yd = 100 sin(0.01 t), 800 s (speed between 1 and sqrt(2) m/s)."""
    return Reference(
        "sinusoid",
        800.0,
        _sinusoid_derivatives,
        "sinusoid xd = t, yd = 100 sin(0.01 t), speed 1-1.41 m/s, 800 s",
    )


#: name -> factory; the paper's scenarios in the paper's order.
REFERENCES: dict[str, Callable[[], Reference]] = {"circle": circle, "dubins": dubins, "sinusoid": sinusoid}


def register(name: str, factory: Callable[[], Reference]) -> None:
    """Add a reference under ``name`` (refuses to overwrite an existing one)."""
    if name in REFERENCES:
        raise ValueError(f"reference {name!r} is already registered")
    REFERENCES[name] = factory


def get_reference(name: str) -> Reference:
    """The registered reference ``name``, or ValueError listing the known ones."""
    try:
        return REFERENCES[name]()
    except KeyError:
        raise ValueError(f"unknown reference {name!r}; known: {', '.join(REFERENCES)}") from None
