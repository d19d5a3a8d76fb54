"""The real input gains of the yaw error dynamics, over any symbolic backend.

Eq. (33) writes re_dot = (F3 + tau_r)/m33 as if F3 did not depend on the
inputs. It does: F3 contains -m33 rd_dot, rd (26) depends on r (through Q1)
and on u, and r_dot, u_dot contain tau_r, tau_u; with the 'corrected' F2 law,
rd also depends on F2_hat, whose rate contains S2 and so tau_r. The real
coefficients of the inputs in re_dot are computed here as

    d(re_dot)/d(tau) = sum_z d(re)/d(z) * d(z_dot)/d(tau)

over every signal z that re depends on, with z_dot the closed-loop rates
(model (1), the law's controller-state rates, the reference). Written over a
backend, so the same lines build a SymPy expression (the proof) or a CasADi
one (a status bit in the generated C). For the paper's law:

    yaw_input_gain_ratio = 1 - k2 xe / (E vp cos(psi_e))       ('paper')
                         = 1 - k2 xe / (E vp cos(psi_e)) + gamma2/m22  ('corrected')

which vanishes where E vp cos(psi_e) (1 [+ gamma2/m22]) = k2 xe.
"""

from __future__ import annotations

from typing import Any

from .backend import Backend
from .config import Config
from .law import law_quantities
from .model import dynamics, kinematics
from .signals import Signals

__all__ = ["input_sensitivities", "yaw_input_gain", "yaw_input_gain_ratio", "yaw_cross_gain"]


def _closed_loop_rates(m: Backend, cfg: Config, s: Signals, q: Any) -> dict[Any, Any]:
    kin = kinematics(m, s.psi, s.u, s.v, s.r)
    dyn = dynamics(m, cfg.vehicle, s.u, s.v, s.r, s.tau_u, s.tau_r)
    return {
        s.x: kin[0],
        s.y: kin[1],
        s.psi: kin[2],
        s.u: dyn[0],
        s.v: dyn[1],
        s.r: dyn[2],
        s.tau_u: q.T1,
        s.tau_r: q.T2,
        s.F1_hat: q.F1_hat_dot,
        s.F2_hat: q.F2_hat_dot,
        s.F3_hat: q.F3_hat_dot,
    }


def input_sensitivities(m: Backend, cfg: Config, s: Signals, tau: Any) -> dict[Any, Any]:
    """z -> d(z_dot)/d(tau) for the closed-loop rates of the plant and controller states.

    The reference's rates do not depend on the inputs; disturbances enter
    additively and do not change these partial derivatives.
    """
    q = law_quantities(m, cfg, s)
    return {z: m.time_derivative(rate, {tau: 1}) for z, rate in _closed_loop_rates(m, cfg, s, q).items()}


def yaw_input_gain(m: Backend, cfg: Config, s: Signals) -> Any:
    """d(re_dot)/d(tau_r) [1/(kg m^2)]: the real coefficient of tau_r in the yaw error dynamics."""
    q = law_quantities(m, cfg, s)
    return m.time_derivative(q.re, input_sensitivities(m, cfg, s, s.tau_r))


def yaw_input_gain_ratio(m: Backend, cfg: Config, s: Signals) -> Any:
    """m33 d(re_dot)/d(tau_r): 1 where (33) holds as the paper reads it, 0 where tau_r loses authority."""
    return cfg.vehicle.m33 * yaw_input_gain(m, cfg, s)


def yaw_cross_gain(m: Backend, cfg: Config, s: Signals) -> Any:
    """d(re_dot)/d(tau_u) [1/kg]: the surge force's coefficient in the yaw error dynamics (0 in (33))."""
    q = law_quantities(m, cfg, s)
    return m.time_derivative(q.re, input_sensitivities(m, cfg, s, s.tau_u))
