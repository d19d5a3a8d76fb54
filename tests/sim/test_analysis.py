"""The figure signals: e, psi_e and the lumped terms F_i reconstructed from the plant."""

from __future__ import annotations

import numpy as np
import pytest

from symbolic.backend import NUMPY
from symbolic.model import d11, d22, d33
from validation.sim.analysis import analyse
from validation.sim.disturbances import bias
from validation.sim.metrics import heading_error, position_error
from validation.sim.plant import PlantSpec
from validation.sim.references import get_reference
from validation.sim.simulate import Setup, casadi_step, run_c, run_python

pytestmark = pytest.mark.closedloop


def test_diag_errors_equal_the_geometric_ones(paper_runs):
    # e and psi_e from the controller's diag vs from positions alone: the same
    # quantities by different formulas, rounding only (positions ~800 m: 1e-12).
    for run in paper_runs.values():
        n = run.signals.t.size
        assert np.max(np.abs(run.signals.e - position_error(run.c)[:n])) < 1e-10
        assert np.max(np.abs(run.signals.psi_e - heading_error(run.c)[:n])) < 1e-10


@pytest.mark.parametrize("name", ["dubins", "sinusoid"])
def test_ud_rd_rates_match_differences_of_the_recorded_signals(cfg, casadi_functions, loop, name):
    # Noise off so ud, rd are smooth between samples. Central differences of
    # the recorded ud, rd vs the exact AD rates: measured 99th percentile
    # <= 7e-5 (rd, scale 0.1 rad/s^2), <= 9e-7 (ud); the tail comes from the
    # input's steps (kinks of v, r). Bounds 10x the measured 99th percentile;
    # a wrong rate (e.g. a missing reference term) is off by > 1e-3 everywhere.
    s = Setup.paper(get_reference(name), cfg, noise_std=0.0, duration=300.0 if name == "sinusoid" else 600.0)
    sig = analyse(run_c(s, loop), casadi_functions["rhs"], cfg)
    keep = np.ones(sig.t.size, bool)
    keep[:101] = keep[-1:] = False  # the first second is the start transient
    for j in s.reference.joints:  # the differences straddle a jump of curvature
        keep &= np.abs(sig.t - j) > 2.5 * s.dt
    for q, exact, bound in (("ud", sig.ud_dot, 1e-5), ("rd", sig.rd_dot, 1e-3)):
        fd = np.gradient(sig[q], s.dt)
        assert np.percentile(np.abs(fd - exact)[keep], 99) < bound, q


def test_lumped_terms_are_the_papers_formulas_on_the_nominal_plant(cfg, casadi_functions):
    # With plant = nominal model, (13), (25), (33) and the printed definitions
    # F1 = m22 v r - d11 u + tau_w1 - m11 ud_dot, F2 = -m11 u r - d22 v + tau_w2,
    # F3 = (m11 - m22) u v - d33 r + tau_w3 - m33 rd_dot coincide algebraically:
    # agreement to rounding (measured 7e-14 N) checks the masses and inputs used.
    p = cfg.vehicle
    s = Setup(get_reference("circle"), PlantSpec(p, bias(p)), duration=100.0)
    sig = analyse(run_python(s, casadi_step(casadi_functions["step"])), casadi_functions["rhs"], cfg)
    u, v, r = sig.X[:, 3:].T
    lam = sig.trajectory.lam
    mod = np.sin(0.01 * sig.t) - 1
    tw = [b + lam[:, i] * mod for i, b in enumerate(bias(p))]
    F1 = p.m22 * v * r - d11(NUMPY, p, u) * u + tw[0] - p.m11 * sig.ud_dot
    F2 = -p.m11 * u * r - d22(NUMPY, p, v) * v + tw[1]
    F3 = (p.m11 - p.m22) * u * v - d33(NUMPY, p, r) * r + tw[2] - p.m33 * sig.rd_dot
    assert np.max(np.abs(np.column_stack([F1, F2, F3]) - sig.F)) < 1e-9
