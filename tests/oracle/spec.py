"""The whole guarded law as an independent NumPy oracle, typed from the spec and the README's guard section.

Written from ``../shared/spec/controller.md`` (model (1), law (2)-(43)),
docs/embedded.md "Guards", the README's "Choices where the paper is open" (now
docs/validation.md, docs/proof.md) and issue 10 (adaptation gains gamma_i,
projection of the estimates); it imports nothing of
``symbolic/`` or ``codegen/`` and its numbers are typed here from those pages,
so that a wrong constant or comparison in the package cannot be copied into it.
Vectorised over rows.

Derivatives are closed forms derived by hand, not by differentiating code:

- the reference velocity in the body frame, ``P = vp cos(psi_e) = cos(psi) xd_dot
  + sin(psi) yd_dot`` and ``A = vp sin(psi_e) = sin(psi) xd_dot - cos(psi) yd_dot``
  (from (2), (3)), carry every product of vp with a function of psi_e; their rates
  along (1) are ``P_dot = -r A + cos(psi) xd_ddot + sin(psi) yd_ddot`` and
  ``A_dot = r P + sin(psi) xd_ddot - cos(psi) yd_ddot``, so they hold whether or
  not the vp floor is active;
- ``alpha_ve_dot`` is (25) with the certainty-equivalent sway acceleration
  ``v_dot = F2_hat/m22`` (README, "Q2_dot"): ``A_dot + F2_hat/m22 + Q1``;
- ``Q2_dot = (m22/m33) (alpha_ve_dot P + alpha_ve P_dot)`` (product rule on Q2).

Guards (docs/embedded.md): ``vp -> max(vp, vp_min)`` in every division by the reference
speed (the reference direction, psi_d_dot, vp_dot); below the floor the floored
vp is a constant, so its rate vp_dot is 0. rd's divisor ``vp cos(psi_e)`` is
floored to ``|.| >= rd_den_min`` with its sign (0 counts as positive).
Anti-windup: with an input at or beyond its limit and its rate pointing out,
that rate and the rate of F1_hat (surge) or F3_hat (yaw) are 0; the Euler step
is clamped to the limits. Status flags are evaluated at the clamped next inputs.

Adaptation gains and projection (issue 10): ``F_i_hat_dot = gamma_i (the paper's
expression)``; with projection (and guards) an estimate at or beyond
``+-F_i_hat_max`` whose rate points outward gets rate 0, and the Euler step
clamps it into ``[-F_i_hat_max, F_i_hat_max]``. T1 (21) and T2 (41) contain the
estimate's actual (projected) rate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

__all__ = ["Law", "LAW", "Result", "evaluate", "step", "in_domain"]


@dataclass(frozen=True)
class Law:
    """Parameters, gains and options, typed from the spec (sec. 1, 3) and the README's defaults."""

    # Spec sec. 1: m11 = m - X_udot = 185 + 30, m22 = 185 + 80, m33 = Iz - N_rdot = 50 + 30.
    m11: float = 215.0
    m22: float = 265.0
    m33: float = 80.0
    # Spec sec. 3, "Gains (section 4)".
    k1: float = 1.7
    k2: float = 1.0
    k3: float = 0.1
    c1: float = 0.8
    c2: float = 1.3
    ks1: float = 0.5
    ks2: float = 0.5
    ws1: float = 1.0
    ws2: float = 1.0
    # Issue 10: adaptation gains, 1 = the paper's (23), (31), (43).
    gamma1: float = 1.0
    gamma2: float = 1.0
    gamma3: float = 1.0
    # README "Configuration" (options), docs/embedded.md "Guards", docs/testing.md "Contract values".
    variant: str = "paper"
    switching: str = "sign"
    boundary_layer: float = 0.1
    guards: bool = True
    vp_min: float = 0.05  # m/s
    rd_den_min: float = 0.05  # m/s
    tau_u_max: float = 2000.0  # N
    tau_u_min: float | None = None  # N; issue 25: astern limit, None = -tau_u_max (docs/configuration.md)
    tau_r_max: float = 1000.0  # N m
    yaw_gain_min: float = 0.1
    projection: bool = True  # issue 10: default on
    F1_hat_max: float = 2000.0  # N
    F2_hat_max: float = 1000.0  # N
    F3_hat_max: float = 1000.0  # N m
    dt_max: float = 1.0  # s, README/status header: dt in (0, DT_MAX]
    # The API's input domain (issue 12; the "Input domain" comment of uuv_dsmc_api.h).
    pos_max: float = 1e7  # m, |x|, |y|, |xd|, |yd|
    pos_err_max: float = 1e5  # m, |x - xd|, |y - yd|
    psi_max: float = 1e4  # rad
    vel_max: float = 100.0  # m/s, |u|, |v|, |xd_dot|, |yd_dot|
    yaw_rate_max: float = 10.0  # rad/s, |r|
    acc_max: float = 100.0  # m/s^2, |xd_ddot|, |yd_ddot|

    def with_(self, **kw) -> "Law":
        return replace(self, **kw)

    @property
    def tau_u_lo(self) -> float:
        """The surge input's lower limit: tau_u_min, or -tau_u_max where it is not set."""
        return -self.tau_u_max if self.tau_u_min is None else self.tau_u_min


LAW = Law()

CTRL_DOT = ("T1", "T2", "F1_hat_dot", "F2_hat_dot", "F3_hat_dot")
DIAG = ("xe", "ye", "psi_e", "ue", "alpha_ve", "re", "S1", "S2", "ud", "alpha_vd", "rd", "E", "Q1", "Q2", "Q2_dot")
FLAGS = ("singular_guard", "yaw_gain_low", "reverse", "saturated")


@dataclass(frozen=True)
class Result:
    ctrl_dot: np.ndarray  # (n, 5) applied rates (after anti-windup)
    diag: np.ndarray  # (n, 15)
    yaw_gain: np.ndarray  # (n,)
    vp_raw: np.ndarray
    den_raw: np.ndarray
    cos_e: np.ndarray


def _switch(law: Law, S: np.ndarray) -> np.ndarray:
    """sgn(S) in (21), (41), or the boundary layer sat(S/phi) / tanh(S/phi) (README, switching)."""
    if law.switching == "sign":
        return np.sign(S)
    if law.switching == "sat":
        return np.clip(S / law.boundary_layer, -1.0, 1.0)
    if law.switching == "tanh":
        return np.tanh(S / law.boundary_layer)
    raise ValueError(law.switching)


def _held(law: Law, F_hat: np.ndarray, rate: np.ndarray, bound: float) -> np.ndarray:
    """Where the projection (issue 10) stops the estimate: at or beyond +-bound with its rate pointing outward."""
    if not (law.guards and law.projection):
        return np.zeros(np.shape(rate), dtype=bool)
    return ((F_hat >= bound) & (rate > 0)) | ((F_hat <= -bound) & (rate < 0))


def _project(law: Law, F_hat: np.ndarray, rate: np.ndarray, bound: float) -> np.ndarray:
    """Proj(rate): the rate, 0 where :func:`_held`."""
    return np.where(_held(law, F_hat, rate, bound), 0.0, rate)


def evaluate(law: Law, eta, nu, ctrl, ref) -> Result:
    """Rates and diagnostics of the law at each row (the generated uuv_dsmc_rhs's outputs)."""
    eta, nu, ctrl, ref = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (eta, nu, ctrl, ref))
    x, y, psi = eta.T
    u, v, r = nu.T
    tau_u, tau_r, F1h, F2h, F3h = ctrl.T
    xd, yd, xd1, yd1, xd2, yd2 = ref.T
    cp, sp_ = np.cos(psi), np.sin(psi)

    # (2) with the vp floor.
    vp_raw = np.hypot(xd1, yd1)
    floored = law.guards & (vp_raw < law.vp_min)
    vp = np.maximum(vp_raw, law.vp_min) if law.guards else vp_raw
    vp_dot = np.where(floored, 0.0, (xd1 * xd2 + yd1 * yd2) / vp)
    psi_d_dot = (xd1 * yd2 - yd1 * xd2) / vp**2
    # Body-frame reference velocity: P = vp cos(psi_e), A = vp sin(psi_e), and their rates.
    P = cp * xd1 + sp_ * yd1
    A = sp_ * xd1 - cp * yd1
    P_dot = -r * A + cp * xd2 + sp_ * yd2
    A_dot = r * P + sp_ * xd2 - cp * yd2
    sin_e, cos_e = A / vp, P / vp  # direction divided by the (floored) reference speed
    psi_e = np.arctan2(A, P)
    psi_e = np.where(psi_e <= -np.pi, psi_e + 2 * np.pi, psi_e)  # (-pi, pi]

    # (3), (4)
    xe = cp * (x - xd) + sp_ * (y - yd)
    ye = -sp_ * (x - xd) + cp * (y - yd)
    xe_dot = u - P + r * ye
    ye_dot = v + A - r * xe

    # Step 1 (7)-(10)
    E = np.sqrt(1 + xe**2 + ye**2)
    ud = P - law.k1 * xe / E
    alpha_vd = -v - law.k2 * ye / E
    ue = u - ud
    alpha_ve = A - alpha_vd

    # Step 2 (15), (21), (23)
    S1 = law.c1 * ue + (F1h + tau_u) / law.m11 + xe / law.m11
    F1_dot = _project(law, F1h, law.gamma1 * (ue + law.c1 * S1), law.F1_hat_max)
    T1 = -law.c1 * (F1h + tau_u) - F1_dot - xe_dot - law.m11 * ue - law.ks1 * _switch(law, S1) - law.ws1 * S1

    # Step 3 (25)-(27), rd's divisor floored with its sign.
    Q1 = law.k2 * (1 / E - ye**2 / E**3) * ye_dot - law.k2 * xe * ye * xe_dot / E**3
    den_raw = P
    den = (
        np.where(den_raw >= 0, np.maximum(den_raw, law.rd_den_min), np.minimum(den_raw, -law.rd_den_min))
        if law.guards
        else den_raw
    )
    rd = psi_d_dot + (-vp_dot * sin_e - F2h / law.m22 - Q1 - law.k3 * alpha_ve - ye / law.m22) / den
    re = r - rd

    # Step 4 (35)-(43)
    Q2 = law.m22 * alpha_ve * P / law.m33
    alpha_ve_dot = A_dot + F2h / law.m22 + Q1
    Q2_dot = law.m22 / law.m33 * (alpha_ve_dot * P + alpha_ve * P_dot)
    S2 = law.c2 * re + (F3h + tau_r) / law.m33 + Q2
    F2_raw = law.gamma2 * (alpha_ve if law.variant == "paper" else alpha_ve + P * S2)
    F2_dot = _project(law, F2h, F2_raw, law.F2_hat_max)
    F3_dot = _project(law, F3h, law.gamma3 * (re + law.c2 * S2), law.F3_hat_max)
    T2 = -law.c2 * (F3h + tau_r) - F3_dot - law.m33 * re - law.m33 * Q2_dot - law.ks2 * _switch(law, S2) - law.ws2 * S2

    # Anti-windup (README, Guards): the axis' input rate and its estimate's rate stop.
    if law.guards:
        hold_u = ((tau_u >= law.tau_u_max) & (T1 > 0)) | ((tau_u <= law.tau_u_lo) & (T1 < 0))
        hold_r = ((tau_r >= law.tau_r_max) & (T2 > 0)) | ((tau_r <= -law.tau_r_max) & (T2 < 0))
        T1, F1_dot = np.where(hold_u, 0.0, T1), np.where(hold_u, 0.0, F1_dot)
        T2, F3_dot = np.where(hold_r, 0.0, T2), np.where(hold_r, 0.0, F3_dot)

    # Yaw input gain: tau_r enters re_dot through r_dot (rd depends on r via Q1:
    # dQ1/dr = -k2 xe/E, so d rd/dr = k2 xe/(E den)) and, for 'corrected', through
    # F2_hat_dot (gamma2 P S2, dS2/dtau_r = 1/m33; d rd/dF2_hat = -1/(m22 den)),
    # unless the projection holds F2_hat (its rate is then 0 whatever tau_r).
    yaw_gain = 1 - law.k2 * xe / (E * den)
    if law.variant == "corrected":
        yaw_gain = yaw_gain + np.where(_held(law, F2h, F2_raw, law.F2_hat_max), 0.0, law.gamma2 * P / (law.m22 * den))

    ctrl_dot = np.column_stack([T1, T2, F1_dot, F2_dot, F3_dot])
    diag = np.column_stack([xe, ye, psi_e, ue, alpha_ve, re, S1, S2, ud, alpha_vd, rd, E, Q1, Q2, Q2_dot])
    return Result(ctrl_dot, diag, yaw_gain, vp_raw, den_raw, cos_e)


def flags(law: Law, res: Result, tau_next: np.ndarray) -> np.ndarray:
    """(n, 4) 1/0 status flags in the order singular_guard, yaw_gain_low, reverse, saturated."""
    singular = (res.vp_raw < law.vp_min) | (np.abs(res.den_raw) < law.rd_den_min)
    sat_u = (tau_next[:, 0] >= law.tau_u_max) | (tau_next[:, 0] <= law.tau_u_lo)
    sat = sat_u | (np.abs(tau_next[:, 1]) >= law.tau_r_max)
    return np.column_stack([singular, res.yaw_gain < law.yaw_gain_min, res.cos_e < 0, sat]).astype(float)


def step(law: Law, eta, nu, ctrl, ref, dt) -> tuple[np.ndarray, np.ndarray, Result]:
    """(ctrl_next (n, 5), flags (n, 4), rates): one explicit-Euler step, inputs clamped (uuv_dsmc_step_status)."""
    res = evaluate(law, eta, nu, ctrl, ref)
    nxt = np.atleast_2d(np.asarray(ctrl, dtype=float)) + np.reshape(np.asarray(dt, dtype=float), (-1, 1)) * res.ctrl_dot
    if law.guards:
        nxt[:, 0] = np.clip(nxt[:, 0], law.tau_u_lo, law.tau_u_max)
        nxt[:, 1] = np.clip(nxt[:, 1], -law.tau_r_max, law.tau_r_max)
    if law.guards and law.projection:
        for k, bound in ((2, law.F1_hat_max), (3, law.F2_hat_max), (4, law.F3_hat_max)):
            nxt[:, k] = np.clip(nxt[:, k], -bound, bound)
    return nxt, flags(law, res, nxt[:, :2]), res


def in_domain(law: Law, eta, nu, ref, dt) -> np.ndarray:
    """Rows the C API accepts (issue 12): every input within its bound (NaN fails), dt in (0, dt_max]."""
    eta, nu, ref = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (eta, nu, ref))
    dt = np.reshape(np.asarray(dt, dtype=float), -1)
    with np.errstate(invalid="ignore"):
        ok = np.all(np.abs(np.column_stack([eta[:, :2], ref[:, :2]])) <= law.pos_max, axis=1)
        ok &= np.all(np.abs(eta[:, :2] - ref[:, :2]) <= law.pos_err_max, axis=1)
        ok &= np.abs(eta[:, 2]) <= law.psi_max
        ok &= np.all(np.abs(np.column_stack([nu[:, :2], ref[:, 2:4]])) <= law.vel_max, axis=1)
        ok &= np.abs(nu[:, 2]) <= law.yaw_rate_max
        ok &= np.all(np.abs(ref[:, 4:6]) <= law.acc_max, axis=1)
        ok &= (dt > 0) & (dt <= law.dt_max)
    return ok
