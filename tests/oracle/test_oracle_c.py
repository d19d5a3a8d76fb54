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

from codegen.precision import by_prefix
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
    law = build.law
    boxes = (
        (law.tau_u_lo, law.tau_u_max),
        (-law.tau_r_max, law.tau_r_max),
        (-law.F1_hat_max, law.F1_hat_max),
        (-law.F2_hat_max, law.F2_hat_max),
        (-law.F3_hat_max, law.F3_hat_max),
    )
    for k, (lo, hi) in enumerate(boxes):
        at = (nxt[:, k] == lo) | (nxt[:, k] == hi)
        assert at.any() or k >= 2, f"no row clamped on axis {k}"
        assert np.array_equal(got_next[at, k], nxt[at, k]), k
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
    api = CompiledApi(build.api_lib, by_prefix(prefix))
    got, status = [], []
    for i in range(len(labels)):
        api.reset(ctrl[i])
        res = api.step(eta[i], nu[i], ref[i], float(dt[i]))
        got.append(api.ctrl)
        status.append(res.status)
        assert np.array_equal(res.tau, api.ctrl[:2])
    assert spec.in_domain(build.law, eta, nu, ref, dt).all()  # the rows lie inside the API's input domain
    nxt, flags, res = spec.step(build.law, eta, nu, ctrl, ref, dt)
    bits = np.array([[bool(s & b) for b in BITS] for s in status], dtype=float)
    if f32:
        # Ties float32 cannot decide: at "den +-1 exact" vp cos(psi_e) is exactly rd_den_min in real
        # numbers, but the float32 step computes it from vp = sqrt(..) and cos_d = xd_dot * (1/vp)
        # (codegen.reciprocals), a few roundings (u = 6e-8 each) away, so singular_guard's '<' goes
        # either way there. The flag is compared wherever |den| is more than 1e-6 relative from the
        # floor (every offset row: 1e-3 and beyond), and both sides of the tie stay tested in double.
        tie = np.abs(np.abs(res.den_raw) - build.law.rd_den_min) <= 1e-6 * build.law.rd_den_min
        # "den +-1 exact" and "vp exact" (vp = vp_min = rd_den_min, psi_e = 0) at most: it cannot hide a family.
        assert tie.sum() <= 3
        k = spec.FLAGS.index("singular_guard")
        bits[tie, k] = flags[tie, k]
    assert not problems(labels, nxt, flags, np.array(got), bits, RTOL_F32 if f32 else RTOL_F64)


def _domain_edges(law: spec.Law, beyond: float):
    """Rows with one input exactly at its domain bound or ``beyond`` it (relative), each sign, from a plain row."""
    base = ([3.0, -2.0, 0.5], [1.0, 0.1, 0.05], [0.0, 0.0, 1.0, 0.2, 0.01, 0.02], 0.01)
    # (which vector, index, bound); a position at POS_MAX with its reference
    # alongside (x = xd), y - yd at POS_ERR_MAX by moving y with yd = 0.
    edges = [
        ("eta", 0, law.pos_max),
        ("ref", 1, law.pos_max),
        ("eta", 1, law.pos_err_max),
        ("eta", 2, law.psi_max),
        ("nu", 0, law.vel_max),
        ("nu", 1, law.vel_max),
        ("ref", 2, law.vel_max),
        ("ref", 3, law.vel_max),
        ("nu", 2, law.yaw_rate_max),
        ("ref", 4, law.acc_max),
        ("ref", 5, law.acc_max),
        ("dt", 0, law.dt_max),
    ]
    out = []
    for where, i, bound in edges:
        for sign in (1.0,) if where == "dt" else (1.0, -1.0):
            for factor in (1.0, 1.0 + beyond):
                eta, nu, ref, dt = (list(base[0]), list(base[1]), list(base[2]), base[3])
                v = sign * bound * factor
                if where == "dt":
                    dt = v
                elif bound == law.pos_max:
                    ref[i], eta[i] = v, v
                else:
                    {"eta": eta, "nu": nu, "ref": ref}[where][i] = v
                out.append((f"{where}[{i}] = {v:g}", eta, nu, ref, dt))
    return out


@pytest.mark.parametrize("prefix", ["uuv_dsmc", "uuv_dsmc_f32"])
def test_api_input_domain_edges(build, prefix):
    # Each bound of the stated domain itself is accepted, 1e-6 beyond it (1e-3 in
    # float32, whose spacing at 1e7 is 1 m) refused with ERR_INPUT and the state untouched.
    f32 = prefix.endswith("_f32")
    api = CompiledApi(build.api_lib, by_prefix(prefix))
    rows_ = _domain_edges(build.law, 1e-3 if f32 else 1e-6)
    wrong = []
    for label, eta, nu, ref, dt in rows_:
        expect = bool(spec.in_domain(build.law, [eta], [nu], [ref], [dt])[0])
        api.reset([100.0, 10.0, -50.0, 20.0, 5.0])
        res = api.step(eta, nu, ref, dt)
        accepted = not res.status & STATUS["ERR_INPUT"]
        if accepted != expect or (not accepted and res.state_after != res.state_before):
            wrong.append(f"{label}: status {res.status:#x}, oracle {'accepts' if expect else 'refuses'}")
    assert sum(1 for r in rows_ if spec.in_domain(build.law, [r[1]], [r[2]], [r[3]], [r[4]])[0]) == len(rows_) // 2
    assert not wrong, wrong
