"""Inputs that put each guard and status flag of the law on both sides of its threshold.

Each family fixes a generic operating point and moves one quantity across one
threshold: to it exactly where that is representable, and to relative
offsets ``d`` either side. The offsets a float32 build is checked at are the
ones its rounding cannot blur (``F32_OFFSETS``: 1e-3 relative, against float
rounding of ~1e-7 in the quantities compared); double is checked at 1e-6 too.
The oracle (:mod:`tests.oracle.spec`) is used to *place* points (solve for a
state that lands T1 at zero, a step that lands on the limit), never for what
the C must return at them: that is the test's comparison.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import spec

__all__ = ["Rows", "F64_OFFSETS", "F32_OFFSETS", "threshold_rows"]

F64_OFFSETS = (-0.5, -1e-3, -1e-6, 1e-6, 1e-3, 0.5)
F32_OFFSETS = (-0.5, -1e-3, 1e-3, 0.5)


@dataclass
class Rows:
    """Input rows with a label each (family and offset), for messages."""

    eta: list = field(default_factory=list)
    nu: list = field(default_factory=list)
    ctrl: list = field(default_factory=list)
    ref: list = field(default_factory=list)
    dt: list = field(default_factory=list)
    label: list = field(default_factory=list)

    def add(self, label, eta, nu, ctrl, ref, dt=0.01):
        for k, v in zip(("eta", "nu", "ctrl", "ref"), (eta, nu, ctrl, ref)):
            getattr(self, k).append(np.array(v, dtype=float))
        self.dt.append(float(dt))
        self.label.append(label)

    def arrays(self):
        return tuple(np.array(getattr(self, k)) for k in ("eta", "nu", "ctrl", "ref")) + (np.array(self.dt),)

    def __len__(self):
        return len(self.label)


NU = [1.0, 0.1, 0.05]
CTRL = [100.0, 10.0, -50.0, 20.0, 5.0]


def _ref(speed: float, course: float = 0.3) -> list[float]:
    return [0.0, 0.0, speed * np.cos(course), speed * np.sin(course), 0.02, -0.01]


def _pose(xe: float, ye: float, psi: float, ref) -> list[float]:
    """eta with body-frame errors (xe, ye) at heading psi: (x - xd, y - yd) = R(psi) (xe, ye), (3)."""
    c, s = np.cos(psi), np.sin(psi)
    return [ref[0] + c * xe - s * ye, ref[1] + s * xe + c * ye, psi]


def _solve_affine(f, target: float, a: float = 0.0, b: float = 1.0) -> float:
    """p with f(p) = target for f affine in p on the branch reached (three secant steps)."""
    for _ in range(3):
        fa, fb = f(a) - target, f(b) - target
        if fb == 0 or fa == fb:
            break
        a, b = b, b - fb * (b - a) / (fb - fa)
    return b


def _T(law, eta, nu, ctrl, ref, k):
    return float(spec.evaluate(law, eta, nu, ctrl, ref).ctrl_dot[0, k])


def vp_floor(law: spec.Law, rows: Rows, offsets) -> None:
    """vp across vp_min, heading error 0.4 rad; exactly at the floor and at vp = 0."""
    for d in (-1.0, *offsets):
        ref = _ref(law.vp_min * (1 + d))
        rows.add(f"vp {d:+g}", _pose(3.0, -2.0, 0.3 + 0.4, ref), NU, CTRL, ref)
    # Exactly vp = vp_min with psi_e = 0: vp cos(psi_e) = vp_min too, so only the
    # vp comparison decides the flag's '<' (the floor is the identity there).
    ref = [0.0, 0.0, law.vp_min, 0.0, 0.02, -0.01]
    rows.add("vp exact", [3.0, -2.0, 0.0], NU, CTRL, ref)


def rd_divisor_floor(law: spec.Law, rows: Rows, offsets) -> None:
    """vp cos(psi_e) across +-rd_den_min at vp = 1, both signs; exactly at +-rd_den_min."""
    for sign in (1.0, -1.0):
        for d in (-1.0, *offsets):
            target = sign * law.rd_den_min * (1 + d)
            ref = _ref(1.0)
            psi = 0.3 + np.arccos(np.clip(target, -1, 1))
            rows.add(f"den {sign:+g}x{d:+g}", _pose(3.0, -2.0, psi, ref), NU, CTRL, ref)
        # psi = 0 and xd_dot = +-rd_den_min: the divisor is exactly the floor.
        ref = [0.0, 0.0, sign * law.rd_den_min, 1.0, 0.02, -0.01]
        rows.add(f"den {sign:+g} exact", [3.0, -2.0, 0.0], NU, CTRL, ref)


def yaw_gain(law: spec.Law, rows: Rows, offsets) -> None:
    """Effective yaw gain 1 - k2 xe/(E vp cos psi_e) across yaw_gain_min, moving xe."""
    ref, psi, ye = _ref(1.0), 0.3 + 0.5, -2.0

    def gain(xe: float) -> float:
        return float(spec.evaluate(law, [_pose(xe, ye, psi, ref)], [NU], [CTRL], [ref]).yaw_gain[0])

    # gain(xe) is monotone in xe here; bisection for the crossing.
    lo, hi = 0.0, 50.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gain(mid) > law.yaw_gain_min else (lo, mid)
    for d in offsets:
        rows.add(f"yaw gain xe {d:+g}", _pose(lo * (1 + d), ye, psi, ref), NU, CTRL, ref)


def reverse(law: spec.Law, rows: Rows, offsets) -> None:
    """cos(psi_e) across 0 with vp = 100 m/s (so vp cos psi_e stays above the rd floor) and psi_e = pi."""
    ref = _ref(100.0)
    for d in offsets:
        c = 1e-3 * np.sign(d) * (1 + abs(d))
        rows.add(f"reverse cos {c:+.3g}", _pose(3.0, -2.0, 0.3 + np.arccos(c), ref), NU, CTRL, ref)
    rows.add("reverse pi", _pose(3.0, -2.0, 0.3 + np.pi, _ref(1.0)), NU, CTRL, _ref(1.0))


def actuator_clamp(law: spec.Law, rows: Rows, offsets) -> None:
    """The Euler step landing across each limit (tau_u_min where set), per axis:
    dt solved so tau + dt T = limit (1 + d)."""
    ref = _ref(1.0)
    eta = _pose(3.0, -2.0, 0.3 + 0.2, ref)
    for axis, sign, limit in _limits(law):
        if limit > 0:  # the offsets are relative: none around tau_u_min = 0 (a vehicle that cannot reverse)
            ctrl = list(CTRL)
            ctrl[axis] = sign * (limit - 10.0)
            # The estimate of the axis pushes its input outward: T of the sign of the limit.
            ctrl[2 + 2 * axis] = -sign * 3 * limit
            rate = _T(law, [eta], [NU], [ctrl], [ref], axis)
            # Outward, and fast enough that the dt crossing the 10 N to the limit lies well inside (0, DT_MAX].
            assert np.sign(rate) == sign and 10.0 / abs(rate) < 0.5 * law.dt_max, rate
            for d in (d for d in offsets if abs(d) < 0.01):  # beyond 1 %, dt would leave (0, DT_MAX]
                dt = (sign * limit * (1 + d) - ctrl[axis]) / rate
                rows.add(f"clamp axis {axis} {sign:+g}x{d:+g}", eta, NU, ctrl, ref, dt)


def _limits(law: spec.Law) -> list[tuple[int, float, float]]:
    """(axis, sign, |limit|) of each end of each input's interval: tau_u's lower end is -tau_u_lo (tau_u_min)."""
    return [(0, 1.0, law.tau_u_max), (0, -1.0, -law.tau_u_lo), (1, 1.0, law.tau_r_max), (1, -1.0, law.tau_r_max)]


def anti_windup(law: spec.Law, rows: Rows, offsets) -> None:
    """Input at, beyond and just inside its limit, with its rate pointing out or in (near 0), per axis."""
    ref = _ref(1.0)
    eta = _pose(3.0, -2.0, 0.3 + 0.2, ref)
    # A small rate, yet one whose step dt T the precision resolves at the limit
    # (float32's spacing at 2000 is 1.2e-4): 1e-3 for double, 1 for float32.
    small = 1e3 * min(abs(d) for d in offsets)
    for axis, sign, limit in _limits(law):
        est = 2 + 2 * axis  # F1_hat for surge, F3_hat for yaw
        if limit > 0:  # relative offsets, as above
            for where, tau in (("at", limit), ("beyond", limit * 1.001), ("inside", limit * (1 - 1e-6))):
                for rate_target in (5.0, small, -small, -5.0):
                    ctrl = list(CTRL)
                    ctrl[axis] = sign * tau

                    def rate_of(f_hat, ctrl=ctrl):
                        c = list(ctrl)
                        c[est] = f_hat
                        return _T(law.with_(guards=False), [eta], [NU], [c], [ref], axis)

                    ctrl[est] = _solve_affine(rate_of, sign * rate_target)
                    rows.add(
                        f"windup axis {axis} {where} {sign:+g} T {sign * rate_target:+g}", eta, NU, ctrl, ref, 0.01
                    )


def switching_layer(law: spec.Law, rows: Rows, offsets) -> None:
    """S1 and S2 across +-phi (the sat boundary) and near 0, moving F1_hat (S1) or F3_hat (S2)."""
    ref = _ref(1.0)
    eta = _pose(3.0, -2.0, 0.3 + 0.2, ref)
    for col, est, mass in ((6, 2, law.m11), (7, 4, law.m33)):
        S0 = float(spec.evaluate(law, [eta], [NU], [CTRL], [ref]).diag[0, col])
        for target in (law.boundary_layer, -law.boundary_layer, 0.0):
            for d in offsets:
                ctrl = list(CTRL)
                t = target * (1 + d) if target else law.boundary_layer * d
                ctrl[est] += (t - S0) * mass  # S1 = ... + F1_hat/m11 (15), S2 = ... + F3_hat/m33 (35)
                rows.add(f"S{col - 5} {t:+.4g}", eta, NU, ctrl, ref)


def projection(law: spec.Law, rows: Rows, offsets) -> None:
    """Each estimate at, beyond and just inside +-F_i_hat_max, its rate pointing out or in (near 0 too),
    and the Euler step landing across the bound.

    The rate is moved by a signal it is affine in: F1_hat_dot = gamma1 (ue + c1 S1)
    by tau_u (S1 (15)), F2_hat_dot = gamma2 alpha_ve by v (alpha_vd (9)), F3_hat_dot =
    gamma3 (re + c2 S2) by tau_r (S2 (35)).
    """
    ref = _ref(1.0)
    eta = _pose(3.0, -2.0, 0.3 + 0.2, ref)
    small = 1e3 * min(abs(d) for d in offsets)
    bounds = (law.F1_hat_max, law.F2_hat_max, law.F3_hat_max)
    movers = (("ctrl", 0), ("nu", 1), ("ctrl", 1))
    for i, (bound, (vec, j)) in enumerate(zip(bounds, movers)):
        for sign in (1.0, -1.0):
            for where, F in (("at", bound), ("beyond", bound * 1.001), ("inside", bound * (1 - 1e-6))):
                for rate_target in (5.0, small, -small, -5.0):
                    ctrl, nu = list(CTRL), list(NU)
                    ctrl[2 + i] = sign * F

                    def rate_of(p, ctrl=ctrl, nu=nu):
                        c, n = list(ctrl), list(nu)
                        (c if vec == "ctrl" else n)[j] = p
                        return float(spec.evaluate(law.with_(guards=False), [eta], [n], [c], [ref]).ctrl_dot[0, 2 + i])

                    p = _solve_affine(rate_of, sign * rate_target)
                    (ctrl if vec == "ctrl" else nu)[j] = p
                    rows.add(f"projection F{i + 1} {where} {sign:+g} rate {sign * rate_target:+g}", eta, nu, ctrl, ref)
            # The step landing across the bound from inside: dt solved from the rate there.
            ctrl, nu = list(CTRL), list(NU)
            ctrl[2 + i] = sign * bound * 0.99  # 1 % inside: dt <= 0.5 s reaches 1e-3 beyond at rate 50

            def rate_at(p, ctrl=ctrl, nu=nu):
                c, n = list(ctrl), list(nu)
                (c if vec == "ctrl" else n)[j] = p
                return float(spec.evaluate(law, [eta], [n], [c], [ref]).ctrl_dot[0, 2 + i])

            p = _solve_affine(rate_at, sign * 50.0)
            (ctrl if vec == "ctrl" else nu)[j] = p
            for d in (d for d in offsets if abs(d) < 0.01):
                dt = (sign * bound * (1 + d) - ctrl[2 + i]) / rate_at(p)
                rows.add(f"projection clamp F{i + 1} {sign:+g}x{d:+g}", eta, nu, ctrl, ref, dt)


FAMILIES = (vp_floor, rd_divisor_floor, yaw_gain, reverse, actuator_clamp, anti_windup, switching_layer, projection)


def threshold_rows(law: spec.Law, offsets=F64_OFFSETS) -> Rows:
    rows = Rows()
    for family in FAMILIES:
        family(law, rows, offsets)
    return rows
