"""The compiled C (both precisions) against the independent oracle, with every guard and flag on both sides.

Three builds (conftest.BUILDS): the committed generated/ (paper law, sgn) and
exports with the corrected F2 law + sat switching + gamma_i != 1 and with tanh
switching. Inputs: each threshold family of :mod:`tests.oracle.cases`, and
random rows of the non-singular domain and of the whole heading circle.
Tolerances: :mod:`tests.oracle.compare`.
"""

from __future__ import annotations

import numpy as np
import pytest

from validation.host.api import STATUS, CompiledApi

from . import cases, spec
from .compare import RTOL_F32, RTOL_F64, problems, rows

pytestmark = pytest.mark.sil

BITS = [STATUS[n.upper()] for n in spec.FLAGS]


def test_threshold_families_reach_both_sides(build):
    # Not vacuous: each flag is both set and clear over the threshold rows, and
    # each hold (anti-windup, projection) both happens and does not.
    labels, (eta, nu, ctrl, ref, dt) = rows(build.law, cases.F64_OFFSETS)
    nxt, flags, res = spec.step(build.law, eta, nu, ctrl, ref, dt)
    assert np.all(flags.any(axis=0)) and np.all((flags == 0).any(axis=0))
    for family, cols in (("windup", [0, 1]), ("projection F", [2, 3, 4])):
        fam = np.array([s.startswith(family) for s in labels])
        held = fam & np.any(res.ctrl_dot[:, cols] == 0, axis=1)
        assert held.any() and (fam & ~held).any(), family


def test_double_rhs_and_step_equal_the_oracle(build):
    labels, (eta, nu, ctrl, ref, dt) = rows(build.law, cases.F64_OFFSETS)
    raw = build.raw
    rhs = [raw.rhs(eta[i], nu[i], ctrl[i], ref[i]) for i in range(len(labels))]
    st = [raw.step_status(eta[i], nu[i], ctrl[i], ref[i], [dt[i]]) for i in range(len(labels))]
    nxt, flags, res = spec.step(build.law, eta, nu, ctrl, ref, dt)
    got_rhs = (np.array([r[0] for r in rhs]), np.array([r[1] for r in rhs]))
    got_next = np.array([s[0] for s in st])
    assert not problems(labels, nxt, flags, got_next, np.array([s[2] for s in st]), RTOL_F64, got_rhs, res)
    # Clamps and holds are exact operations: clamped values are exactly the bound, held rates exactly 0.
    bounds = (build.law.tau_u_max, build.law.tau_r_max, build.law.F1_hat_max, build.law.F2_hat_max, build.law.F3_hat_max)
    for k, bound in enumerate(bounds):
        at = np.abs(nxt[:, k]) == bound
        assert np.array_equal(np.abs(got_next[at, k]), np.full(at.sum(), bound)), k
    held = res.ctrl_dot == 0
    assert np.array_equal(got_rhs[0][held], np.zeros(held.sum()))


@pytest.mark.parametrize("prefix", ["uuv_dsmc", "uuv_dsmc_f32"])
def test_api_equals_the_oracle(build, prefix):
    # The API as firmware calls it: state, status bits and output against the oracle.
    f32 = prefix.endswith("_f32")
    labels, arrays = rows(build.law, cases.F32_OFFSETS if f32 else cases.F64_OFFSETS)
    if f32:  # what the float32 C receives
        arrays = tuple(a.astype(np.float32).astype(float) for a in arrays)
    eta, nu, ctrl, ref, dt = arrays
    api = CompiledApi(build.api_lib, prefix)
    got, status = [], []
    for i in range(len(labels)):
        api.reset(ctrl[i])
        res = api.step(eta[i], nu[i], ref[i], float(dt[i]))
        got.append(api.ctrl)
        status.append(res.status)
        assert np.array_equal(res.tau, api.ctrl[:2])
    nxt, flags, _ = spec.step(build.law, eta, nu, ctrl, ref, dt)
    bits = np.array([[bool(s & b) for b in BITS] for s in status], dtype=float)
    assert not problems(labels, nxt, flags, np.array(got), bits, RTOL_F32 if f32 else RTOL_F64)
