"""Software in the loop: the compiled generated C against CasADi and against an independent NumPy spec."""

from __future__ import annotations

import numpy as np
import pytest

from symbolic.signals import CTRL_DOT, DIAG
from tests import spec_numpy
from tests.tolerance import assert_close_columns
from validation.host.build import BuildError, build_shared
from validation.host.sampling import random_inputs

pytestmark = pytest.mark.sil

N = 10_000


def _call_all(fn, x, with_dt):
    rows = [fn(*(x.row(i) if with_dt else x.row(i)[:4])) for i in range(len(x))]
    return [np.array([r[k] for r in rows]) for k in range(len(rows[0]))]


@pytest.fixture(scope="module")
def inputs():
    return random_inputs(N, np.random.default_rng(7))


def test_c_equals_casadi_rhs(compiled, casadi_functions, inputs):
    # 1e-12: the C is CasADi's own instruction list, compiled without FMA
    # contraction; remaining differences come from libm vs CasADi's calls to
    # the same libm and constant folding, a few ulp. Measured worst ~1e-15.
    ctrl_dot, diag = _call_all(compiled.rhs, inputs, with_dt=False)
    ref = casadi_functions["rhs"].map(N)(inputs.eta.T, inputs.nu.T, inputs.ctrl.T, inputs.ref.T)
    assert_close_columns(ctrl_dot, np.asarray(ref[0]).T, 1e-12, CTRL_DOT)
    assert_close_columns(diag, np.asarray(ref[1]).T, 1e-12, DIAG)


def test_c_equals_casadi_step(compiled, casadi_functions, inputs):
    ctrl_next, tau = _call_all(compiled.step, inputs, with_dt=True)
    ref = casadi_functions["step"].map(N)(inputs.eta.T, inputs.nu.T, inputs.ctrl.T, inputs.ref.T, inputs.dt.T)
    assert_close_columns(ctrl_next, np.asarray(ref[0]).T, 1e-12, ("tau_u", "tau_r", "F1_hat", "F2_hat", "F3_hat"))
    assert np.array_equal(tau, ctrl_next[:, :2]), "tau must be the first two entries of ctrl_next"


def test_c_equals_independent_numpy_spec(compiled, inputs):
    # 1e-10: the NumPy spec computes the same quantities by other formulas
    # (closed-form derivatives, (28) instead of (25), wrapped angles), so
    # rounding differs by the conditioning of rd's division by vp cos(psi_e)
    # (|cos| >= 0.2 here, vp >= 0.2: up to 25x) on top of a few 1e-14.
    ctrl_dot, diag = _call_all(compiled.rhs, inputs, with_dt=False)
    exp_dot, exp_diag = spec_numpy.controller(inputs.eta, inputs.nu, inputs.ctrl, inputs.ref)
    assert_close_columns(ctrl_dot, exp_dot, 1e-10, CTRL_DOT)
    assert_close_columns(diag, exp_diag, 1e-10, DIAG)
    ctrl_next, _ = _call_all(compiled.step, inputs, with_dt=True)
    assert_close_columns(ctrl_next, inputs.ctrl + inputs.dt * exp_dot, 1e-10, CTRL_DOT)


def test_missing_compiler_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    (tmp_path / "x.c").write_text("int x;\n")
    with pytest.raises(BuildError, match="no C compiler found.*no-such-compiler-xyz"):
        build_shared([tmp_path / "x.c"], tmp_path / "x.so")


def test_missing_source_is_a_clear_error(tmp_path):
    with pytest.raises(BuildError, match="does not exist; run `python -m codegen.export`"):
        build_shared([tmp_path / "absent.c"], tmp_path / "x.so")


@pytest.mark.parametrize("psi", [np.pi, -np.pi, 3 * np.pi, -3 * np.pi])
def test_reported_psi_e_is_wrapped_to_half_open_interval(compiled, psi):
    # Heading opposite to an eastward reference: atan2 lands on -pi for
    # psi = -pi; the wrap to (-pi, pi] must report +pi, never -pi.
    # (At +-3 pi, sin(psi) rounds to -+3.7e-16: a value next to -pi is as right as pi.)
    _, diag = compiled.rhs(np.array([0.0, 0.0, psi]), np.zeros(3), np.zeros(5), np.array([0, 0, 1.0, -0.0, 0, 0]))
    assert -np.pi < diag[2] <= np.pi
    assert abs(abs(diag[2]) - np.pi) < 1e-12
