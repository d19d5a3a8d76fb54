"""The proof's delay section (symbolic/proof/delay.py): V6_dot's coefficients in the controller-state rates,
the predictor's order by Taylor-mode arithmetic, and that each check can fail."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symbolic.backend import NUMPY
from symbolic.config import Config
from symbolic.predictor import AppliedPeriod, PredictionBox, predict_state
from symbolic.proof import delay as D
from symbolic.proof.report import markdown, summary

pytestmark = pytest.mark.symbolic


def test_every_delay_check_holds_and_is_reported(proof_run):
    d = proof_run.delay
    assert d is not None and len([c for c in d.checks if c.eq == "D1"]) == 7
    assert all(c.holds for c in d.checks), [c.title for c in d.checks if not c.holds]
    assert d.order_holds
    md = markdown(proof_run)
    assert "## Measurement delay and prediction error (issue 23)" in md and "What is proven and what is not" in md
    assert "measurement delay: V6_dot's coefficients in the controller-state rates 7/7 hold" in summary(proof_run)


def test_a_wrong_coefficient_is_caught(proof_run, monkeypatch):
    # The coefficient of F2_hat_dot in the proof's coordinates has no rd part (it lives in F3): claiming the
    # expanded form there must fail.
    from symbolic.proof.assumptions import Configuration
    from symbolic.proof.setting import proof_config
    from symbolic.signals import Signals

    run = proof_run
    pc = proof_config(run.cfg, "paper")
    real = D.claimed_coefficients

    def wrong(pcfg, c, s):
        g = list(real(pcfg, c, s))
        g[3] = g[3] + pcfg.vehicle.m33 * c.re / (pcfg.vehicle.m22 * c.vp * c.cos_e)
        return tuple(g)

    monkeypatch.setattr(D, "claimed_coefficients", wrong)
    checks = D.state_rate_coefficients(pc, run.coords, Signals.sympy(), run.rates, Configuration("paper", True, True))
    assert [c.holds for c in checks[:5]] == [True, True, True, False, True]


def test_series_arithmetic_is_taylor_arithmetic():
    # exp(h) = 1/(1 - h + h^2/2 - ...)^-1 style identities with known coefficients
    h = D.Series([0.0, 1.0])
    one_over = (1 - h).reciprocal()  # 1 + h + h^2 + ...
    assert np.allclose(one_over.c, np.ones(D.ORDER + 1))
    s, c = D.TAYLOR.sin(0.3 + h), D.TAYLOR.cos(0.3 + h)
    assert np.allclose((s * s + c * c).c, [1.0] + [0.0] * D.ORDER, atol=1e-15)
    assert np.allclose(s.c, [math.sin(0.3 + k * math.pi / 2) / math.factorial(k) for k in range(D.ORDER + 1)])


def test_the_order_check_sees_a_lower_order_scheme(monkeypatch):
    # Drop the corrected trapezoid's h^2/12 term (plain trapezoid, order 2 in the position): D2 must fail,
    # at the h^3 coefficient.
    import symbolic.predictor as P

    def trapezoid(h, nu, nu_dot, sign):
        return (h / 2 * nu[0], h / 2 * nu[1])

    monkeypatch.setattr(P, "_body_increment", trapezoid)
    o = D.predictor_order(Config().vehicle, n=5)
    assert o.rel_diff[3] > 1e-6 and max(o.rel_diff[:3]) < 1e-10


def test_the_series_prediction_is_the_numeric_prediction_at_a_small_h():
    # The Taylor-mode run evaluates predict_state itself: summed at h = 1e-3, its series is the NumPy
    # prediction to the truncation h^6 (1e-18) plus rounding (1e-15 on values of order 1).
    p = Config().vehicle
    x0, tau, hh = [0.0, 0.0, 0.4, 1.2, -0.3, 0.2], (300.0, -50.0), 1e-3
    h = D.Series([0.0, 1.0])
    box = PredictionBox(1e6, 1e6)
    e, v = predict_state(
        D.TAYLOR,
        p,
        box,
        [D.Series([x]) for x in x0[:3]],
        [D.Series([x]) for x in x0[3:]],
        [AppliedPeriod(tau[0], tau[1], h)],
    )
    series_at = [float(np.polyval(D.Series.of(a).c[::-1], hh)) for a in (*e, *v)]
    en, vn = predict_state(NUMPY, p, box, np.array(x0[:3]), np.array(x0[3:]), [AppliedPeriod(tau[0], tau[1], hh)])
    assert np.allclose(series_at, [*en, *vn], rtol=0, atol=1e-14)
