"""codegen.reciprocals: divisions rewritten where it saves some, values kept to the stated rounding.

The pass runs inside codegen.functions, so the emitted C and the CasADi
Functions are the same rewritten graph (tests/generated_c compares them bit
for bit). Here the rewritten graph is compared with the graph as CasADi's CSE
leaves it, divisions and all.
"""

from __future__ import annotations

import itertools
import math

import casadi as ca
import numpy as np
import pytest

from codegen import functions
from codegen.reciprocals import division_count, reciprocal_divisions
from symbolic.config import load_config

pytestmark = pytest.mark.codegen


def _divides(f: ca.Function) -> int:
    """Divisions and reciprocals (OP_DIV, OP_INV) in an SX Function: each is one VDIV on the Cortex-M4F."""
    return sum(f.instruction_id(k) in (ca.OP_DIV, ca.OP_INV) for k in range(f.n_instructions()))


def _step_status_graphs(cfg):
    """(as CasADi's CSE leaves it, rewritten): the step_status outputs over the same input symbols."""
    inputs, dt, step = functions._step(cfg)
    inputs = inputs + [dt]
    ctrl_next = ca.vertcat(*step.ctrl_next)
    outs = ca.cse([ctrl_next, ctrl_next[0:2], ca.vertcat(*step.flags)])
    plain = ca.Function("plain", inputs, outs)
    return plain, ca.Function("rewritten", inputs, reciprocal_divisions(inputs, outs))


def _stripped_divisors(f: ca.Function) -> set[int]:
    """Work indices of the non-constant divisors of f, constant factors (c * d, 2 d) taken off: found by walking f."""
    f = ca.Function("walk", f.sx_in(), f.call(f.sx_in()), {"live_variables": False})
    const, made = set(), {}
    for k in range(f.n_instructions()):
        op, a, o = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_CONST:
            const.add(o[0])
        elif op == ca.OP_TWICE:
            made[o[0]] = a[0]
        elif op == ca.OP_MUL and (a[0] in const) != (a[1] in const):
            made[o[0]] = a[1] if a[0] in const else a[0]
    divs = set()
    for k in range(f.n_instructions()):
        if f.instruction_id(k) == ca.OP_DIV and f.instruction_input(k)[1] not in const:
            d = f.instruction_input(k)[1]
            divs.add(made.get(d, d))
    return divs


def _paper_config(guards: bool):
    """The paper's configuration, with or without the guards."""
    cfg = load_config(None)
    return cfg if guards else cfg.with_options(guards=False)


@pytest.mark.parametrize("guards", [True, False])
def test_one_division_per_distinct_divisor(guards):
    plain, new = _step_status_graphs(_paper_config(guards))
    # The law divides by vp, E and rd's divisor vp cos(psi_e) (floored with guards),
    # each several times; every other division is by a vehicle constant.
    assert len(_stripped_divisors(plain)) == 3
    assert _divides(plain) > 3 * 4
    assert _divides(new) == 3
    assert division_count(new) == 0  # the three are reciprocals, 1/d


def test_committed_step_has_the_rewritten_graph():
    f = functions.step_status_function(load_config(None))
    assert _divides(f) == 3


def _random_inputs(rng: np.random.Generator, n: int) -> list[list[np.ndarray]]:
    """Plausible operating points: positions within 20 m of the reference, speeds ~1 m/s, any heading."""
    rows = []
    for _ in range(n):
        eta = np.r_[rng.normal(0, 20, 2), rng.uniform(-np.pi, np.pi)]
        nu = np.r_[rng.normal(1, 0.5), rng.normal(0, 0.2, 2)]
        ctrl = rng.normal(0, 100, 5)
        ref = np.r_[rng.normal(0, 20, 2), rng.normal(0, 1, 2), rng.normal(0, 0.2, 2)]
        rows.append([eta, nu, ctrl, ref, np.array([0.05])])
    return rows


@pytest.mark.parametrize("guards", [True, False])
def test_values_within_a_few_roundings(guards):
    plain, new = _step_status_graphs(_paper_config(guards))
    worst = 0.0
    for row in _random_inputs(np.random.default_rng(14), 2000):
        for a, b in zip(plain(*row), new(*row)):
            a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
            scale = np.maximum(np.abs(a), 1.0)  # ctrl_next is in N / N m: 1 as the floor of its scale
            worst = max(worst, float(np.max(np.abs(a - b) / scale)))
    # Each rewritten division adds one or two roundings (2^-53 relative each) to a quantity
    # that the rest of the step multiplies by gains of order 1-300 and sums; measured
    # worst 3e-14 over these rows. 1e-11 is 2^-53 times about 1e5: room for
    # that amplification, yet a wrong rewrite (a lost factor, 1/c for c) is off by O(1).
    assert worst <= 1e-11


def _one_graph(expr_of, x: ca.SX, d: ca.SX) -> ca.Function:
    return ca.Function("g", [x, d], reciprocal_divisions([x, d], [expr_of(x, d)]))


def test_power_of_two_constants_exact():
    x, d = ca.SX.sym("x"), ca.SX.sym("d")
    g = _one_graph(lambda x, d: ca.vertcat(x / 4, x / 0.5, x / 1024), x, d)
    assert _divides(g) == 0
    xs = np.random.default_rng(2).normal(0, 1e3, 500)
    got = np.array([np.asarray(g(v, 3.0)).ravel() for v in xs])
    np.testing.assert_array_equal(got[:, 0], xs / 4)  # a power of two: 1/c exact, so bit for bit
    np.testing.assert_array_equal(got[:, 1], xs / 0.5)
    np.testing.assert_array_equal(got[:, 2], xs / 1024)


def test_the_rule_depends_on_the_division_alone():
    # A divisor's only division is rewritten too, so adding outputs (the step's status flags)
    # cannot change how the others are computed: both Functions agree bit for bit.
    x, d = ca.SX.sym("x"), ca.SX.sym("d")
    alone = _one_graph(lambda x, d: x / d, x, d)
    more = _one_graph(lambda x, d: ca.vertcat(x / d, (x - 1) / (2 * d)), x, d)
    assert division_count(alone) == 0 and _divides(alone) == _divides(more) == 1
    rng = np.random.default_rng(4)
    for xv, dv in zip(rng.normal(0, 10, 300), rng.normal(0, 10, 300)):
        assert float(alone(xv, dv)) == float(np.asarray(more(xv, dv)).ravel()[0])


def test_other_constant_within_one_rounding():
    x, d = ca.SX.sym("x"), ca.SX.sym("d")
    g = _one_graph(lambda x, d: x / 215.0, x, d)
    assert division_count(g) == 0
    xs = np.random.default_rng(3).normal(0, 1e3, 500)
    got = np.array([float(g(v, 1.0)) for v in xs])
    # x * fl(1/215) vs fl(x/215): the reciprocal's rounding plus the product's, 2 ulp at most.
    assert np.all(np.abs(got - xs / 215.0) <= 2 * np.spacing(np.abs(xs / 215.0)))


def test_shared_divisor_special_values_as_division():
    x, d = ca.SX.sym("x"), ca.SX.sym("d")
    g = _one_graph(lambda x, d: ca.vertcat(x / d, (x + 1) / d, x / (2 * d)), x, d)
    assert _divides(g) == 1
    specials = [0.0, -0.0, 1.0, -3.0, 1e-3, math.inf, -math.inf, math.nan]
    with np.errstate(all="ignore"):
        for xv, dv in itertools.product(specials, repeat=2):
            got = np.asarray(g(xv, dv)).ravel()
            want = np.divide([xv, xv + 1, xv], [dv, dv, 2 * dv])
            assert np.array_equal(np.isnan(got), np.isnan(want)), (xv, dv, got, want)
            ok = ~np.isnan(want)
            # finite results may differ by the extra rounding; zeros, infinities and their signs exactly
            np.testing.assert_allclose(got[ok], want[ok], rtol=4e-16)
            assert np.array_equal(np.signbit(got[ok]), np.signbit(want[ok])), (xv, dv)
