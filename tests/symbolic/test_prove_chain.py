"""The exact part of symbolic.prove: error dynamics, Lyapunov chain, residuals, anchors, broken laws."""

from __future__ import annotations

import dataclasses
import math

import pytest
import sympy as sp

from symbolic import law as L
from symbolic.config import Config
from symbolic.proof.anchors import anchor_checks
from symbolic.proof.assumptions import CONFIGURATIONS, LYAPUNOV_STEPS, Configuration
from symbolic.proof.checks import apply_sign_rule, reduce_raw
from symbolic.proof.coords import Coords
from symbolic.proof.runner import run_symbolic
from symbolic.proof.setting import SymbolicGains, law_build, proof_config, sgn
from symbolic.signals import Signals

pytestmark = pytest.mark.symbolic

c = Coords()
s = Signals.sympy()
Ft = [F - Fh for F, Fh in zip(c.F, (s.F1_hat, s.F2_hat, s.F3_hat))]
CE = c.S2 * c.vp * c.cos_e * Ft[1]  # the certainty-equivalence term of V6_dot
GAMMA = SymbolicGains().gamma1, SymbolicGains().gamma2, SymbolicGains().gamma3
MOVING = sum(Fd * f / g for Fd, f, g in zip(c.F_dot, Ft, GAMMA))  # sum (F_i - F_i_hat) F_i_dot / gamma_i


def expected_44(conf: Configuration):
    """V6_dot - RHS(44), derived by hand from the paper's steps (see the report's verdict)."""
    r = 0 if conf.lumped_constant else MOVING
    if conf.variant == "paper" and not conf.q2_true_f2:
        r += CE  # T2 uses F2_hat in Q2_dot, nothing cancels it
    if conf.variant == "corrected" and conf.q2_true_f2:
        r -= CE  # the extra vp cos S2 in F2_hat_dot has nothing to cancel
    return r


def test_every_step_the_issue_names_is_checked(proof_run):
    rates = {ch.eq for ch in proof_run.rates.checks}
    chain = {ch.eq for ch in proof_run.chains[CONFIGURATIONS[0]].checks}
    assert {"(4)", "(11)", "(13)", "(16)", "(18)", "(28)", "(33)", "(36)", "(38)"} <= rates
    assert {"(12)", "(17)", "(24)", "(32)", "(37)", "(40)", "(42)", "(44)"} <= chain
    assert len(proof_run.chains) == 8


def test_error_dynamics_hold_on_the_raw_closed_loop(proof_run):
    bad = [(ch.eq, ch.title) for ch in proof_run.rates.checks if not ch.holds]
    assert not bad


def test_paper_setting_reproduces_every_printed_step(proof_run):
    conf = Configuration("paper", lumped_constant=True, q2_true_f2=True)
    res = proof_run.chains[conf].residuals
    assert set(res) == set(LYAPUNOV_STEPS)
    assert all(v == 0 for v in res.values()), res
    assert all(ch.must_hold for ch in proof_run.chains[conf].checks)
    assert proof_run.failures() == []


@pytest.mark.parametrize("conf", CONFIGURATIONS, ids=lambda k: k.short)
def test_residual_of_44_is_pinned(proof_run, conf):
    got = proof_run.chains[conf].residuals["(44)"]
    assert sp.simplify(got - expected_44(conf)) == 0, got


def test_corrected_law_intermediate_steps_carry_minus_the_ce_term(proof_run):
    # (32)-(40) print the paper's (31); the corrected F2 law leaves -S2 vp cos (F2 - F2_hat) there,
    # which the certainty-equivalent Q2_dot cancels at (42).
    res = proof_run.chains[Configuration("corrected", True, False)].residuals
    for step in ("(32)", "(37)", "(40)"):
        assert sp.simplify(res[step] + CE) == 0, (step, res[step])
    for step in ("(12)", "(17)", "(22)", "(24)", "(30)", "(42)", "(44)"):
        assert res[step] == 0, step


def test_dropping_lumped_constant_adds_F_tilde_F_dot_from_where_each_enters(proof_run):
    res = proof_run.chains[Configuration("paper", False, True)].residuals
    assert res["(12)"] == 0
    assert sp.simplify(res["(17)"] - Ft[0] * c.F1_dot / GAMMA[0]) == 0
    assert sp.simplify(res["(30)"] - Ft[0] * c.F1_dot / GAMMA[0] - Ft[1] * c.F2_dot / GAMMA[1]) == 0
    assert sp.simplify(res["(37)"] - MOVING) == 0


def test_anchors_tie_the_chain_to_law_quantities(proof_run):
    assert proof_run.anchors and all(a.holds for a in proof_run.anchors)


def test_an_anchor_catches_a_law_quantity_the_chain_does_not_reproduce():
    pcfg = proof_config(Config(), "paper")
    q = law_build(pcfg, s)
    changed = dataclasses.replace(q, T1=q.T1 + s.xd_ddot)  # as if law_quantities wired T1 differently
    failed = [a.statement for a in anchor_checks(pcfg, c, s, changed, q, "test") if not a.holds]
    assert failed == ["T1 (21)"]


def test_sign_rule_rewrites_only_S_times_sgn_S():
    S, T = sp.symbols("S T", real=True)
    assert apply_sign_rule(3 * S**2 * sgn(S)) == 3 * S * sp.Abs(S)
    assert apply_sign_rule(S * sgn(T)) == S * sgn(T)
    assert apply_sign_rule(sgn(S)) == sgn(S)


def test_raw_reduction_uses_pythagoras_and_does_not_hide_terms():
    psi = s.psi
    assert reduce_raw(sp.sin(psi) ** 2 + sp.cos(psi) ** 2 - 1) == 0
    assert reduce_raw(s.u * sp.cos(psi) ** 3 + s.u * sp.cos(psi) * sp.sin(psi) ** 2 - s.u * sp.cos(psi)) == 0
    assert reduce_raw(sp.sin(psi) ** 2 - 1) != 0


def _broken(monkeypatch, name, fn):
    monkeypatch.setattr(L, name, fn)
    return run_symbolic(Config())


def test_a_sign_flip_in_T1_is_named_at_22(monkeypatch):
    orig = L.T1

    def T1_flipped(m, g, opts, m11, F1_hat, tau_u, F1_hat_dot_, xe_dot, ue, S1_):
        return orig(m, g, opts, m11, F1_hat, tau_u, F1_hat_dot_, -xe_dot, ue, S1_)  # + xe_dot instead of - xe_dot

    run = _broken(monkeypatch, "T1", T1_flipped)
    assert run.failing_lemmas()[0] == "(22)"
    assert "(24)" in run.failing_lemmas() and "(44)" in run.failing_lemmas()
    assert all(ch.holds for ch in run.rates.checks)  # the error dynamics do not involve T1
    res = run.chains[Configuration("paper", True, True)].residuals["(22)"]
    assert res != 0 and res.has(c.S1)


def test_a_missing_term_in_rd_is_named_at_28(monkeypatch):
    orig = L.rd

    def rd_without_ye(g, m22, psi_d_dot, vp_dot, sin_e, den, F2_hat, Q1, alpha_ve, ye):
        return orig(g, m22, psi_d_dot, vp_dot, sin_e, den, F2_hat, Q1, alpha_ve, 0)  # drops - ye/m22

    run = _broken(monkeypatch, "rd", rd_without_ye)
    assert run.failing_lemmas()[0] == "(28)"
    assert run.failures()


def test_a_sign_flip_in_T2_is_named_at_42(monkeypatch):
    orig = L.T2

    def T2_flipped(m, g, opts, m33, F3_hat, tau_r, F3_hat_dot_, re, Q2_dot, S2_):
        return orig(m, g, opts, m33, F3_hat, tau_r, F3_hat_dot_, -re, Q2_dot, S2_)  # + m33 re instead of - m33 re

    run = _broken(monkeypatch, "T2", T2_flipped)
    assert run.failing_lemmas()[0] == "(42)"
    assert "(44)" in run.failing_lemmas()
    assert all(ch.holds for ch in run.rates.checks)  # the error dynamics do not involve T2
    res = run.chains[Configuration("paper", True, True)].residuals["(42)"]
    assert res != 0 and res.has(c.S2)


def test_a_wrong_sway_acceleration_in_Q2_dot_is_named_at_41(monkeypatch):
    # Q2_dot with v_dot = -F2_hat/m22 instead of the certainty-equivalent +F2_hat/m22.
    orig = L.certainty_equivalent_rates

    def rates_flipped(m, cfg, s, v_dot=None):
        rates = orig(m, cfg, s, v_dot)
        if v_dot is None:
            rates[s.v] = -rates[s.v]
        return rates

    run = _broken(monkeypatch, "certainty_equivalent_rates", rates_flipped)
    assert run.failing_lemmas() == ["(41)"]
    assert any("certainty equivalence" in f for f in run.failures())


def test_boundary_layer_switching_keeps_the_chain_with_S_sat_S():
    run = run_symbolic(Config().with_options(switching="sat"))
    assert run.failures() == []
    rhs = run.chains[Configuration("paper", True, True)].rhs44
    assert rhs.has(sp.Min) and not rhs.has(sp.Abs)


def test_chain_holds_for_every_gamma_and_is_the_paper_at_one(proof_run):
    gam = [ch for ch in proof_run.adaptation.checks if ch.eq == "gamma"]
    assert len(gam) == 5 and all(ch.holds for ch in gam)
    V6_dot = proof_run.chains[Configuration("paper", True, True)].V6_dot
    assert set(GAMMA) & V6_dot.free_symbols == set(), "V6_dot (= RHS(44)) holds no gamma_i"


def test_projection_adds_a_nonpositive_term_only_under_the_bound_assumption(proof_run):
    ident = [ch for ch in proof_run.adaptation.checks if ch.eq == "proj" and ch.must_hold]
    assert len(ident) == 2 and all(ch.holds for ch in ident)
    smt = {r.claim.split(":")[0]: r.status for r in proof_run.adaptation.smt}
    for i in (1, 2, 3):
        assert smt[f"projection of F{i}_hat"] == "proved"
        assert smt[f"projection of F{i}_hat, estimate_bounds dropped (|F{i}| unbounded)"] == "counterexample"
        assert smt[f"Euler clamp of F{i}_hat"] == "proved"
    # T1, T2 must hold the projected rate: with the raw one the identity gains S1 delta1 + S2 delta3.
    raw_T = next(ch for ch in proof_run.adaptation.checks if ch.eq == "proj" and not ch.must_hold)
    d1, d3 = sp.Symbol("delta1", real=True), sp.Symbol("delta3", real=True)
    assert sp.expand(raw_T.residual - (c.S1 * d1 + c.S2 * d3)) == 0


def test_a_projection_that_also_zeroes_the_inward_rate_is_caught(monkeypatch):
    from symbolic import guards

    def stops_at_the_bound(m, F_hat, rate, bound):  # zeroes the rate at a bound whichever way it points
        return m.if_else(m.logic_or(F_hat >= bound, F_hat <= -bound), 0, rate)

    monkeypatch.setattr(guards, "project_rate", stops_at_the_bound)
    run = run_symbolic(Config())
    caught = [f for f in run.failures() if f.startswith("SMT: projection of F")]
    assert len(caught) == 3 and all(f.endswith("counterexample") for f in caught), run.failures()
    # The chain itself cannot see it (projection is off there): only the projection lemma catches it.
    assert run.chains[Configuration("paper", True, True)].residuals["(44)"] == 0


def test_the_reversed_motion_is_in_the_zero_set_of_V6(proof_run):
    rv = proof_run.adaptation.reversed
    assert all(ch.holds for ch in rv.checks) and len(rv.checks) == 11
    assert rv.coords["cos_e"] == -1 and all(rv.coords[n] == 0 for n in ("xe", "ye", "ue", "alpha_ve", "re", "S1", "S2"))
    assert str(rv.state["u"]) == "-sqrt(xd_dot**2 + yd_dot**2)"
    # The emitted C's law at the state: coordinates zero up to rounding of O(1)..O(100) terms (1e-12 is
    # 10^4 eps of them), psi_e = pi, the estimates at rest.
    num = rv.numeric
    assert all(abs(num[n]) < 1e-12 for n in ("xe", "ye", "ue", "alpha_ve", "re", "S1", "S2")), num
    assert abs(abs(num["psi_e [rad]"]) - math.pi) < 1e-12 and num["max |F_i_hat_dot|"] < 1e-12
