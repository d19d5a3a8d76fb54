"""The compiled C (both precisions) against the independent oracle, with every guard and flag on both sides.

Three builds (conftest.BUILDS): the committed generated/ (paper law, sgn) and
exports with the corrected F2 law + sat switching and with tanh switching.
Inputs: each threshold family of :mod:`tests.oracle.cases`, and random rows of
the non-singular domain and of the whole heading circle.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.tolerance import assert_close_columns
from validation.host.api import STATUS, CompiledApi
from validation.host.sampling import random_inputs

from . import cases, spec

pytestmark = pytest.mark.sil

BITS = [STATUS[n.upper()] for n in spec.FLAGS]
CTRL = ("tau_u", "tau_r", "F1_hat", "F2_hat", "F3_hat")

# Double: the oracle reaches the same real numbers by other formulas (body-frame
# closed forms, (25) instead of differentiated code), so the two roundings differ
# by a few ulp of the terms summed, amplified by the floored divisions (1/rd_den_min
# = 20 in rd, 1/vp_min^2 = 400 in psi_d_dot): measured 6e-14 (column-scaled,
# tests.tolerance). 1e-11 keeps two orders of margin; a changed term shows at 1e-4 or more.
RTOL_F64 = 1e-11
# float32 against the double oracle fed the float-rounded inputs: float rounding
# (u = 6e-8) of ~200 operations, with cancellation in vp cos(psi_e) near the rd
# floor (terms of size vp = 1 summing to 0.05: x20) and the same divisions:
# measured 3.5e-7 (F3_hat, at the reverse threshold rows); 5e-6 is ~14x that
# and still 1e3 below a changed term.
RTOL_F32 = 5e-6


def _rows(law: spec.Law, offsets) -> tuple[list[str], tuple[np.ndarray, ...]]:
    rows = cases.threshold_rows(law, offsets)
    labels, arrays = list(rows.label), list(rows.arrays())
    for k, min_cos in enumerate((0.2, 0.0)):
        x = random_inputs(400, np.random.default_rng(16 + k), min_cos=min_cos)
        for a, new in enumerate((x.eta, x.nu, x.ctrl, x.ref, x.dt[:, 0])):
            arrays[a] = np.concatenate([arrays[a], new])
        labels += [f"random min_cos {min_cos} #{i}" for i in range(len(x))]
    return labels, tuple(arrays)


def _flag_mismatches(labels, got, want):
    return [f"{labels[i]}: C {got[i]} oracle {want[i]}" for i in np.flatnonzero(np.any(got != want, axis=1))]


def test_threshold_families_reach_both_sides(build):
    # Not vacuous: each flag is both set and clear over the threshold rows, and
    # each anti-windup hold both happens and does not.
    labels, (eta, nu, ctrl, ref, dt) = _rows(build.law, cases.F64_OFFSETS)
    nxt, flags, res = spec.step(build.law, eta, nu, ctrl, ref, dt)
    assert np.all(flags.any(axis=0)) and np.all((flags == 0).any(axis=0))
    windup = np.array(["windup" in s for s in labels])
    held = windup & (res.ctrl_dot[:, 0] == 0) | windup & (res.ctrl_dot[:, 1] == 0)
    assert held.any() and (windup & ~held).any()


def test_double_rhs_and_step_equal_the_oracle(build):
    labels, (eta, nu, ctrl, ref, dt) = _rows(build.law, cases.F64_OFFSETS)
    raw = build.raw
    rhs = [raw.rhs(eta[i], nu[i], ctrl[i], ref[i]) for i in range(len(labels))]
    st = [raw.step_status(eta[i], nu[i], ctrl[i], ref[i], [dt[i]]) for i in range(len(labels))]
    nxt, flags, res = spec.step(build.law, eta, nu, ctrl, ref, dt)
    assert_close_columns(np.array([r[0] for r in rhs]), res.ctrl_dot, RTOL_F64, spec.CTRL_DOT)
    assert_close_columns(np.array([r[1] for r in rhs]), res.diag, RTOL_F64, spec.DIAG)
    assert_close_columns(np.array([s[0] for s in st]), nxt, RTOL_F64, CTRL)
    assert not _flag_mismatches(labels, np.array([s[2] for s in st]), flags)
    # Anti-windup and clamp are exact operations: held rates are exactly 0 and clamped inputs exactly the limit.
    got_next = np.array([s[0] for s in st])
    for k, limit in ((0, build.law.tau_u_max), (1, build.law.tau_r_max)):
        at = np.abs(nxt[:, k]) == limit
        assert np.array_equal(np.abs(got_next[at, k]), np.full(at.sum(), limit))
    held = res.ctrl_dot == 0
    assert np.array_equal(np.array([r[0] for r in rhs])[held], np.zeros(held.sum()))


@pytest.mark.parametrize("prefix", ["uuv_dsmc", "uuv_dsmc_f32"])
def test_api_equals_the_oracle(build, prefix):
    # The API as firmware calls it: state, status bits and output against the oracle.
    f32 = prefix.endswith("_f32")
    labels, arrays = _rows(build.law, cases.F32_OFFSETS if f32 else cases.F64_OFFSETS)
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
    assert_close_columns(np.array(got), nxt, RTOL_F32 if f32 else RTOL_F64, CTRL)
    bits = np.array([[bool(s & b) for b in BITS] for s in status], dtype=float)
    assert not _flag_mismatches(labels, bits, flags)
