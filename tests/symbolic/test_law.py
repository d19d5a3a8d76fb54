"""The law written once: its SymPy and CasADi forms agree, and derivatives come only from known rates."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from symbolic.backend import CASADI, SYMPY, UnavailableRate
from symbolic.law import law_quantities
from symbolic.signals import CTRL, CTRL_DOT, DIAG, ETA, NU, REF, Signals, measured_rates
from tests.tolerance import assert_close_columns
from validation.host.sampling import random_inputs

pytestmark = pytest.mark.symbolic


def _sympy_function(cfg):
    s = Signals.sympy()
    q = law_quantities(SYMPY, cfg, s).as_dict()
    args = [getattr(s, n) for n in ETA + NU + CTRL + REF]
    return sp.lambdify(args, [q[n] for n in CTRL_DOT + DIAG], "numpy")


def _casadi_matrix(cfg, x):
    s, vecs = Signals.casadi()
    q = law_quantities(CASADI, cfg, s).as_dict()
    f = ca.Function(
        "f", [vecs[k] for k in ("eta", "nu", "ctrl", "ref")], [ca.vertcat(*[q[n] for n in CTRL_DOT + DIAG])]
    )
    return np.asarray(f.map(len(x))(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T)).T


@pytest.mark.parametrize("variant", ["paper", "corrected"])
def test_sympy_and_casadi_forms_agree(cfg, rng, variant):
    # 1e-12: both forms are the same expression tree up to operation order and
    # CasADi's own simplifications; ~300 double operations round at 1.1e-16
    # each, so disagreements of a few 1e-14 (relative to the output's size)
    # are expected and 1e-12 leaves two orders of margin while still catching
    # any difference in a term (which shows at 1e-3 or above).
    # The SymPy form is the proof's: guards off (their Piecewise branches make
    # SymPy's printer explode). The guarded CasADi form is tied to it below.
    cfg = cfg.with_options(variant=variant, guards=False)
    x = random_inputs(1000, rng)
    cols = np.hstack([x.eta, x.nu, x.ctrl, x.ref])
    sym = np.column_stack([np.broadcast_to(c, len(x)) for c in _sympy_function(cfg)(*cols.T)])
    assert_close_columns(_casadi_matrix(cfg, x), sym, 1e-12, CTRL_DOT + DIAG)


def test_guards_are_inactive_inside_the_domain(cfg, rng):
    # Exactly equal: inside the floors and limits every guard takes the
    # paper's branch, and the guarded vp = sqrt(max(v^2, vp_min^2)) rounds alike.
    x = random_inputs(1000, rng)
    assert np.array_equal(_casadi_matrix(cfg, x), _casadi_matrix(cfg.with_options(guards=False), x))


def test_variants_differ_only_in_F2_hat_dot(cfg, rng):
    x = random_inputs(50, rng)
    outs = {v: _casadi_matrix(cfg.with_options(variant=v), x) for v in ("paper", "corrected")}
    differs = np.any(outs["paper"] != outs["corrected"], axis=0)
    assert [n for n, d in zip(CTRL_DOT + DIAG, differs) if d] == ["F2_hat_dot"]


def test_time_derivative_refuses_unavailable_rates():
    s = Signals.sympy()
    rates = measured_rates(SYMPY, s)
    with pytest.raises(UnavailableRate, match="u"):
        SYMPY.time_derivative(s.u * s.x, rates)
    with pytest.raises(UnavailableRate, match="xd_ddot"):
        SYMPY.time_derivative(s.xd_ddot, rates)
    sc, _ = Signals.casadi()
    with pytest.raises(UnavailableRate):
        CASADI.time_derivative(sc.tau_r + sc.x, measured_rates(CASADI, sc))


def test_exact_rates_of_the_reference(cfg):
    # vp_dot and psi_d_dot by differentiation equal the spec's closed forms exactly.
    s = Signals.sympy()
    q = law_quantities(SYMPY, cfg.with_options(guards=False), s)
    vp_dot = (s.xd_dot * s.xd_ddot + s.yd_dot * s.yd_ddot) / sp.sqrt(s.xd_dot**2 + s.yd_dot**2)
    psi_d_dot = (s.xd_dot * s.yd_ddot - s.yd_dot * s.xd_ddot) / (s.xd_dot**2 + s.yd_dot**2)
    assert sp.simplify(q.vp_dot - vp_dot) == 0
    assert sp.simplify(q.psi_d_dot - psi_d_dot) == 0


def test_certainty_equivalence_is_the_only_use_of_F2_hat_in_Q2_dot(cfg):
    # Q2_dot with the true sway acceleration (a free symbol a_v) differs from
    # the implemented one by exactly dQ2/dv (a_v - F2_hat/m22).
    s = Signals.sympy()
    a_v = sp.Symbol("a_v", real=True)
    cfg = cfg.with_options(guards=False)
    ce = law_quantities(SYMPY, cfg, s)
    true = law_quantities(SYMPY, cfg, s, v_dot=a_v)
    dQ2_dv = sp.diff(ce.Q2, s.v)
    assert sp.simplify(true.Q2_dot - ce.Q2_dot - dQ2_dv * (a_v - s.F2_hat / cfg.vehicle.m22)) == 0
    assert not ce.Q2_dot.has(a_v)
