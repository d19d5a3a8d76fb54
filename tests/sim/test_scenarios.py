"""The paper's three scenarios in closed loop: convergence, C = CasADi, insensitivity to the control period."""

from __future__ import annotations

import numpy as np
import pytest

from validation.sim.metrics import ENGINE_AGREEMENT, compute_metrics, engine_difference, heading_error
from validation.sim.references import REFERENCES, get_reference
from validation.sim.reproduce import start_label
from validation.sim.simulate import InitialOffset, Setup, casadi_step, run_c, run_python

pytestmark = pytest.mark.closedloop

# e RMS over the last quarter [m]. Measured (dt = 0.01 s, seed 2015, default
# start): circle 0.090, Dubins 0.090, sinusoid 0.162 (the speed varies, so the
# surge lag -k1 xe/E of (8) varies with it). Bounds are 2x the measured values,
# rounded up, still well inside the 1 m band the issue uses for settling.
E_RMS_BOUND = {"circle": 0.2, "dubins": 0.2, "sinusoid": 0.35}
# Settling (e < 1 m for good): measured 36.8 s, 35.9 s, 60.7 s; bound 2x.
SETTLE_BOUND = {"circle": 75.0, "dubins": 75.0, "sinusoid": 125.0}

# C loop vs Python loop: the bound and its reasoning live with the metric.
AGREE = ENGINE_AGREEMENT


@pytest.mark.parametrize("name", list(REFERENCES))
def test_scenario_converges(paper_runs, name):
    m = paper_runs[name].metrics
    assert m.completed, f"stopped at {m.t_stop} s"
    assert m.e_rms_last_quarter < E_RMS_BOUND[name], m
    assert m.e_max_last_quarter < 1.0, m
    assert m.settle_time < SETTLE_BOUND[name], m
    # the default start never goes near the singular cos(psi_e) = 0 nor reverses (measured >= 0.89)
    assert not m.reverse and m.min_abs_cos_psi_e > 0.5, m


@pytest.mark.parametrize("name", list(REFERENCES))
def test_c_loop_and_casadi_loop_agree(paper_runs, name):
    run = paper_runs[name]
    assert run.casadi.completed == run.c.completed == run.setup.n_steps
    assert run.difference.within(**AGREE), run.difference


def test_engines_agree_until_the_singular_approach(cfg, casadi_functions, loop):
    # Start turned away from the path (+0.3 rad) on the sinusoid: this drives
    # psi_e through pi/2, where rd (26) divides by vp cos(psi_e) ~ 0 (floored by
    # the guard) and differences are amplified (measured: a 1e-9 m change of the
    # start ends 3e-7 m apart, x300, against x1 on the default start); the vehicle
    # then tracks in reverse. Before |cos psi_e| first drops below 0.1 the engines
    # must agree as on the default starts; if a run never gets there, over the whole run.
    s = Setup.paper(get_reference("sinusoid"), cfg, offset=InitialOffset(heading=0.3), duration=150.0)
    a, b = run_c(s, loop), run_python(s, casadi_step(casadi_functions["step"]))
    near = np.nonzero(np.abs(np.cos(heading_error(a))) < 0.1)[0]
    until = a.t[near[0]] if near.size else None
    d = engine_difference(a, b, until=until)
    assert d.within(**AGREE), (until, d)


# Halving the control period (0.01 s -> 0.005 s), full horizons, C loop, default
# start. Relative changes measured over the three scenarios (worst):
#   e RMS last 1/4 3e-4, e max last 1/4 9e-3, settle time 2e-4, peak |tau_u| 5e-4,
#   peak |tau_r| 7e-3, int |tau_u| 6e-5, int |tau_r| 5e-3, max |psi_e| 1e-3,
#   TV tau_u 2e-2, TV tau_r 0.23 (it falls: 263 -> 203 N m on the sinusoid).
# Bounds ~3-10x those. Total variation of tau_r is the chattering measure: the
# switching term ks2 sgn(S2) integrated over a period makes a sawtooth whose
# amplitude shrinks with dt, so it must not grow when dt halves, and the change is
# bounded loosely (0.4); the other metrics are properties of the continuous loop.
HALVING_BOUND = {
    "e_rms_last_quarter": 0.01,
    "e_max_last_quarter": 0.05,
    "settle_time": 0.01,
    "peak_tau_u": 0.01,
    "peak_tau_r": 0.05,
    "int_abs_tau_u": 0.001,
    "int_abs_tau_r": 0.03,
    "max_abs_psi_e": 0.01,
    "tv_tau_u": 0.1,
    "tv_tau_r": 0.4,
}


@pytest.mark.parametrize("name", list(REFERENCES))
def test_halving_the_control_period_changes_little(cfg, loop, name):
    s = Setup.paper(get_reference(name), cfg)
    label = start_label(s.offset)
    m1 = compute_metrics(run_c(s, loop), name, label)
    m2 = compute_metrics(run_c(s.with_(dt=s.dt / 2), loop), name, label)
    assert m1.completed and m2.completed
    changes = {k: abs(getattr(m2, k) - getattr(m1, k)) / abs(getattr(m1, k)) for k in HALVING_BOUND}
    bad = {k: f"{v:.2e}" for k, v in changes.items() if not v < HALVING_BOUND[k]}
    assert not bad, bad
    assert m2.tv_tau_r <= 1.05 * m1.tv_tau_r, "chattering of tau_r must not grow when the period halves"
