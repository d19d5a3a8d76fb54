"""An independent plain-NumPy evaluation of the controller, typed from the spec's formulas.

Deliberately shares no code with symbolic/: derivatives are the closed forms
printed in the spec (psi_d_dot, vp_dot, Q1, Q2_dot), psi_e is an angle wrapped
with atan2, and alpha_ve_dot in Q2_dot is (28) with F2 -> F2_hat, whereas the
package differentiates (25)'s ingredients. Agreement therefore checks the
derivation, not just the transcription.
"""

from __future__ import annotations

import numpy as np

# Paper, sec. 4
M11, M22, M33 = 215.0, 265.0, 80.0
K1, K2, K3, C1, C2 = 1.7, 1.0, 0.1, 0.8, 1.3
KS1 = KS2 = 0.5
WS1 = WS2 = 1.0


def controller(eta, nu, ctrl, ref, variant="paper"):
    """(ctrl_dot[5], diag[15]) per spec section 3, vectorised over rows."""
    x, y, psi = eta.T
    u, v, r = nu.T
    tau_u, tau_r, F1h, F2h, F3h = ctrl.T
    xd, yd, xdd, ydd, xddd, yddd = ref.T

    psi_d = np.arctan2(ydd, xdd)
    vp = np.hypot(xdd, ydd)
    vp_dot = (xdd * xddd + ydd * yddd) / vp
    psi_d_dot = (xdd * yddd - ydd * xddd) / vp**2
    psi_e = np.arctan2(np.sin(psi - psi_d), np.cos(psi - psi_d))
    se, ce = np.sin(psi_e), np.cos(psi_e)

    xe = np.cos(psi) * (x - xd) + np.sin(psi) * (y - yd)
    ye = -np.sin(psi) * (x - xd) + np.cos(psi) * (y - yd)
    xe_dot = u - vp * ce + r * ye
    ye_dot = v + vp * se - r * xe

    E = np.sqrt(1 + xe**2 + ye**2)
    ud = vp * ce - K1 * xe / E
    alpha_vd = -v - K2 * ye / E
    ue = u - ud
    alpha_ve = vp * se - alpha_vd

    S1 = C1 * ue + (F1h + tau_u) / M11 + xe / M11
    F1_dot = ue + C1 * S1
    T1 = -C1 * (F1h + tau_u) - F1_dot - xe_dot - M11 * ue - KS1 * np.sign(S1) - WS1 * S1

    Q1 = K2 * (1 / E - ye**2 / E**3) * ye_dot - K2 * xe * ye * xe_dot / E**3
    rd = psi_d_dot + (-vp_dot * se - F2h / M22 - Q1 - K3 * alpha_ve - ye / M22) / (vp * ce)
    re = r - rd

    Q2 = M22 * alpha_ve * vp * ce / M33
    alpha_ve_dot = re * vp * ce - K3 * alpha_ve - ye / M22  # (28), F2 -> F2_hat
    Q2_dot = (M22 / M33) * (alpha_ve_dot * vp * ce + alpha_ve * vp_dot * ce - alpha_ve * vp * se * (r - psi_d_dot))
    S2 = C2 * re + (F3h + tau_r) / M33 + Q2
    F2_dot = alpha_ve if variant == "paper" else alpha_ve + vp * ce * S2
    F3_dot = re + C2 * S2
    T2 = -C2 * (F3h + tau_r) - F3_dot - M33 * re - M33 * Q2_dot - KS2 * np.sign(S2) - WS2 * S2

    ctrl_dot = np.column_stack([T1, T2, F1_dot, F2_dot, F3_dot])
    diag = np.column_stack([xe, ye, psi_e, ue, alpha_ve, re, S1, S2, ud, alpha_vd, rd, E, Q1, Q2, Q2_dot])
    return ctrl_dot, diag
