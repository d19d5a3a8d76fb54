"""symbolic.prove beyond the identities: well-posedness, SMT, counterexamples, numeric cross-check, report, CLI."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from symbolic import wellposed as W
from symbolic.backend import CASADI
from symbolic.config import Config
from symbolic.law import law_quantities
from symbolic.proof import sign as SG
from symbolic.proof.assumptions import Configuration
from symbolic.proof.coords import Coords
from symbolic.proof.report import markdown
from symbolic.proof.setting import proof_options
from symbolic.signals import Signals
from validation.host.sampling import random_inputs

pytestmark = pytest.mark.symbolic

c = Coords()


def _wp(run, eq, config, word):
    return next(ch for ch in run.wellposed.checks if ch.eq == eq and ch.config == config and word in ch.title)


@pytest.mark.parametrize("variant", ["paper", "corrected"])
def test_controller_reads_only_measured_signals_and_F3_alone_is_not_input_free(proof_run, variant):
    assert _wp(proof_run, "W1", variant, "only measured").holds
    assert _wp(proof_run, "W1", variant, "needs the unknown F2").holds
    assert _wp(proof_run, "W2", variant, "F1 ").holds and _wp(proof_run, "W2", variant, "F2 ").holds
    f3 = _wp(proof_run, "W2", variant, "F3 ")
    assert not f3.holds and not f3.must_hold
    dep = proof_run.wellposed.findings[variant]["dependence"]["F3"]
    assert dep["tau_u"] != 0 and dep["tau_r"] != 0
    assert all(ch.holds for ch in proof_run.wellposed.checks if ch.eq in ("W3", "W5") and ch.config == variant)


def _cfg(variant):
    cfg = Config().with_options(variant=variant)
    return dataclasses.replace(cfg, options=proof_options(cfg.options, variant))


@pytest.mark.parametrize("variant", ["paper", "corrected"])
def test_yaw_input_gain_in_casadi_matches_the_closed_form(variant, rng):
    # The backend function, built in CasADi as a status bit would be, against
    # 1 - k2 xe/(E vp cos psi_e) (+ gamma2/m22) evaluated from the law's own xe, ye, vp, cos.
    # 1e-12: the same real number by two operation orders (~100 operations).
    cfg = _cfg(variant)
    s, vecs = Signals.casadi()
    q = law_quantities(CASADI, cfg, s)
    fn = ca.Function(
        "g",
        [vecs[k] for k in ("eta", "nu", "ctrl", "ref")],
        [W.yaw_input_gain_ratio(CASADI, cfg, s), q.xe, q.ye, q.vp, q.cos_e, q.yaw_gain],
    )
    x = random_inputs(2000, rng)
    g, xe, ye, vp, ce, law_gain = (np.asarray(o).ravel() for o in fn.map(2000)(x.eta.T, x.nu.T, x.ctrl.T, x.ref.T))
    extra = cfg.gains.gamma2 / cfg.vehicle.m22 if variant == "corrected" else 0.0
    closed = 1 - cfg.gains.k2 * xe / (np.sqrt(1 + xe**2 + ye**2) * vp * ce) + extra
    assert np.max(np.abs(g - closed) / (1 + np.abs(closed))) < 1e-12
    # The law's status-bit yaw_gain (its cheap partial-derivative form) is the same gain.
    assert np.max(np.abs(law_gain - g) / (1 + np.abs(g))) < 1e-12


def test_yaw_gain_vanishes_and_changes_sign_on_the_papers_circle(proof_run):
    pts = [g for g in proof_run.gain_points if g["variant"] == "paper"]
    assert pts
    for g in pts:
        # |ratio| ~ 1e-16 at the point: rounding of O(1) terms; 5 cm further it is clearly negative.
        assert abs(g["ratio at the point"]) < 1e-12 and g["ratio at xe + 0.05 m"] < -1e-4
        assert 1.0 < g["xe"] < 5.0  # metres: well inside what the paper's scenarios visit


def test_sign_of_44_is_proved_and_the_exponential_claim_refuted(proof_run):
    by = {r.claim: r for r in proof_run.smt}
    assert by["(44) RHS <= 0 for all positive gains and masses"].proved
    assert next(r for k, r in by.items() if k.startswith("(44) RHS = 0 only")).proved
    expo = next(r for k, r in by.items() if k.startswith("Theorem 1's"))
    assert expo.status == "counterexample"
    m = expo.model
    # The refuting state: every tracking error zero, some estimation error not.
    assert all(m.get(k, 0.0) == 0 for k in ("xe", "ye", "ue", "alpha_ve", "re", "S1", "S2"))
    assert any(m.get(f"F{i}", 0.0) != m.get(f"F{i}_hat", 0.0) for i in (1, 2, 3))
    assert all(r.proved for r in proof_run.smt if r.claim.startswith("yaw gain ratio > 0"))


def test_smt_translation_is_not_vacuous(proof_run):
    rhs = proof_run.chains[Configuration("paper", True, True)].rhs44
    ks1 = sp.Symbol("ks1", positive=True)
    S1 = c.S1
    # One flipped sign makes the claim false, and z3 must say so.
    assert SG.prove_nonpositive(rhs + 2 * ks1 * sp.Abs(S1), "flipped").status == "counterexample"
    assert SG.prove_nonpositive(-(c.xe**2) / sp.sqrt(1 + c.xe**2), "sqrt aux").proved
    assert SG.prove_nonpositive(c.xe / sp.sqrt(1 + c.xe**2) - 1, "|xe| < E").status == "proved"


def test_counterexamples_are_concrete_and_verified(proof_run):
    cx = proof_run.counterexamples
    configs = {x.config for x in cx}
    assert any(k.startswith("paper, Fdot=0, Q2dot(F2_hat)") for k in configs)
    assert sum("F moving" in k for k in configs) == 2
    for x in cx:
        assert x.verified, x.config
        v = next(val for k, val in x.values.items() if k.startswith("V6_dot (AD"))
        assert v > 0
        assert set(x.state) >= {"eta", "nu", "ctrl", "ref", "tau_w"}
    ce = next(x for x in cx if x.config.startswith("paper, Fdot=0, Q2dot(F2_hat)"))
    # Realised state reproduces the SMT model's coordinates (solved affinely: exact up to rounding).
    for k in ("xe", "ye", "ue", "alpha_ve", "re", "S1", "S2"):
        assert abs(ce.values[k] - ce.coords[k]) < 1e-9


def test_numeric_cross_check_covers_1e5_states_and_discriminates(proof_run):
    cross = {x.label: x for x in proof_run.cross}
    assert len(cross) == 4
    for x in cross.values():
        assert x.n >= 100_000 and x.passed, (x.label, x.worst)
    # Where the printed (44) is exact, it matches V6_dot to rounding; where a residual
    # exists it misses by a sizeable fraction of the terms: the check can tell.
    assert cross["paper, true F2 in Q2_dot"].printed_gap < 1e-12
    assert cross["corrected, F2_hat in Q2_dot"].printed_gap < 1e-12
    assert cross["paper, F2_hat in Q2_dot"].printed_gap > 1e-2
    assert all(a.passed and a.n_compared > 0.9 * a.n for a in proof_run.rhs_anchor)


def test_report_names_every_lemma_assumption_and_finding(proof_run):
    md = markdown(proof_run, 1.0)
    for eq in (
        "(4)",
        "(11)",
        "(12)",
        "(13)",
        "(16)",
        "(17)",
        "(18)",
        "(24)",
        "(28)",
        "(32)",
        "(36)",
        "(37)",
        "(40)",
        "(42)",
        "(44)",
    ):
        assert f"| {eq} |" in md, eq
    for word in (
        "lumped_constant",
        "q2_true_f2",
        "known_inertia",
        "\\tilde F_2 S_2",
        "Counterexamples",
        "Well-posedness",
        "Timings",
        "m_{33}\\,\\frac{\\partial \\dot r_e}{\\partial \\tau_r}",
    ):
        assert word in md, word
    assert "FAILS" not in md


def test_cli_exits_0_and_writes_the_report(tmp_path):
    # Its time is a benchmark figure (python -m validation.bench), not asserted here.
    out = tmp_path / "proof.md"
    p = subprocess.run(
        [sys.executable, "-m", "symbolic.prove", "--report", str(out)], capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert "every statement that should hold holds" in p.stdout
    assert out.read_text().startswith("# Proof check of Theorem 1")


def test_cli_exits_1_and_names_the_lemma_for_a_broken_law(monkeypatch, capsys):
    from symbolic import law as L
    from symbolic import prove

    orig = L.T1
    monkeypatch.setattr(
        L, "T1", lambda m, g, o, m11, F1h, tu, F1hd, xed, ue, S1: orig(m, g, o, m11, F1h, tu, F1hd, -xed, ue, S1)
    )
    assert prove.main(["--samples", "2000"]) == 1
    assert "first failing lemma (22)" in capsys.readouterr().out


def test_cli_names_the_lemma_when_the_cross_check_cannot_evaluate(monkeypatch, capsys):
    # T2 without its - m33 Q2_dot term: the chain keeps a Q2_dot the coordinates
    # cannot express, so the numeric cross-check cannot evaluate the prediction.
    # It used to raise KeyError (Q2_dot_true); now the build fails by name.
    from symbolic import law as L
    from symbolic import prove

    orig = L.T2
    monkeypatch.setattr(
        L, "T2", lambda m, g, o, m33, F3h, tr, F3hd, re, q2d, S2: orig(m, g, o, m33, F3h, tr, F3hd, re, 0 * q2d, S2)
    )
    assert prove.main(["--samples", "2000"]) == 1
    out = capsys.readouterr().out
    assert "first failing lemma (42)" in out
    assert "cannot evaluate the chain's prediction: no numeric value for [Q2_dot_true]" in out


@pytest.mark.parametrize("switching", ["sat", "tanh"])
def test_boundary_layer_switching_terms_are_nonnegative_by_smt(switching):
    from symbolic import law as L
    from symbolic.proof.setting import PROOF, proof_config

    S = sp.Symbol("S", real=True)
    pc = proof_config(Config().with_options(switching=switching), "paper")
    term = S * L.switch(PROOF, pc.options, S)
    assert SG.prove_nonpositive(-term, "S sw(S) >= 0").proved
    assert SG.prove_zero_only_at(term, [S], "S sw(S) = 0 only at 0").proved
    # and not vacuously: the opposite sign is refuted
    assert SG.prove_nonpositive(term, "S sw(S) <= 0").status == "counterexample"
    r = SG.prove_nonpositive(-term, "axioms recorded")
    assert bool(r.axioms) == (switching == "tanh")


def test_law_divides_only_by_vp_cos_and_E(proof_run):
    assert all(ch.holds for ch in proof_run.wellposed.checks if ch.eq == "W6")
    assert proof_run.wellposed.findings["divisors"]["paper"] == sorted(
        ["E (>= 1)", "cos(psi_e)", "vp", "m11", "m22", "m33"]
    )
