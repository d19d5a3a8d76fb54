"""A fixed set of representative mutants, each of which the behaviour tests must kill (CI).

The full run (``python -m validation.mutation``) takes an hour or more; these are
the faults the issue found slipping through before the oracle, planted
in-process: the law rebuilt as CasADi Functions with one guard, flag or
default changed, compared with the oracle exactly as tests/oracle compares the
compiled C (:func:`tests.oracle.compare.problems`); and one C API template
fault, rendered, compiled and driven like the property tests do. The
unmutated law must pass the same comparison (control).
"""

from __future__ import annotations

import numpy as np
import pytest

from codegen.functions import rhs_function, step_status_function
from symbolic import guards
from symbolic.config import Config
from tests.oracle import cases, spec
from tests.oracle.compare import RTOL_F64, problems, rows

pytestmark = pytest.mark.mutation


def _law_problems(cfg: Config) -> list[str]:
    """The CasADi form of the (possibly mutated) law at the oracle's rows, against the default oracle."""
    labels, (eta, nu, ctrl, ref, dt) = rows(spec.LAW, cases.F64_OFFSETS)
    n = len(labels)
    st = step_status_function(cfg).map(n)(eta.T, nu.T, ctrl.T, ref.T, dt[None, :])
    rhs = rhs_function(cfg).map(n)(eta.T, nu.T, ctrl.T, ref.T)
    nxt, flags, res = spec.step(spec.LAW, eta, nu, ctrl, ref, dt)
    got_rhs = (np.asarray(rhs[0]).T, np.asarray(rhs[1]).T)
    return problems(labels, nxt, flags, np.asarray(st[0]).T, np.asarray(st[2]).T, RTOL_F64, got_rhs, res)


def test_the_unmutated_law_passes():
    assert _law_problems(Config()) == []


def _signed_floor_loses_sign(m, x, eps):
    return m.if_else(x >= 0, m.fmax(x, eps), m.fmin(x, eps))  # fmin(x, -eps) -> fmin(x, eps)


def _flag_vp_le(m, o, vp_sq, rd_den_raw, yaw_gain, cos_e, tau_u, tau_r):
    flags = list(ORIG["status_flags"](m, o, vp_sq, rd_den_raw, yaw_gain, cos_e, tau_u, tau_r))
    singular = m.logic_or(m.sqrt(vp_sq) <= o.vp_min, m.abs(rd_den_raw) < o.rd_den_min)  # vp < vp_min -> <=
    flags[0] = m.if_else(singular, 1, 0)
    return tuple(flags)


def _saturated_gt(m, o, vp_sq, rd_den_raw, yaw_gain, cos_e, tau_u, tau_r):
    flags = list(ORIG["status_flags"](m, o, vp_sq, rd_den_raw, yaw_gain, cos_e, tau_u, tau_r))
    sat = m.logic_or(m.abs(tau_u) > o.tau_u_max, m.abs(tau_r) >= o.tau_r_max)  # >= -> > on the surge axis
    flags[3] = m.if_else(sat, 1, 0)
    return tuple(flags)


def _windup_forgets_F3(m, o, tau_u, tau_r, ctrl_dot):
    held = ORIG["anti_windup_rates"](m, o, tau_u, tau_r, ctrl_dot)
    return (*held[:4], ctrl_dot[4])  # F3_hat keeps adapting while tau_r is held


def _windup_only_at_plus(m, tau, rate, limit, lower=None):
    return m.logic_and(tau >= limit, rate > 0)  # the -limit side forgotten


def _projection_holds_inward(m, F_hat, rate, bound):
    return m.if_else(m.logic_or(F_hat >= bound, F_hat <= -bound), 0, rate)  # zeroes the inward rate too


ORIG = {"status_flags": guards.status_flags, "anti_windup_rates": guards.anti_windup_rates}

GUARD_MUTANTS = {
    "rd divisor floor loses its sign": ("signed_floor", _signed_floor_loses_sign),
    "singular flag: vp < vp_min -> <=": ("status_flags", _flag_vp_le),
    "saturated flag: |tau_u| >= max -> >": ("status_flags", _saturated_gt),
    "anti-windup forgets F3_hat": ("anti_windup_rates", _windup_forgets_F3),
    "anti-windup only at +limit": ("pushes_out", _windup_only_at_plus),
    "projection zeroes the inward rate": ("project_rate", _projection_holds_inward),
}


@pytest.mark.parametrize("name", list(GUARD_MUTANTS))
def test_guard_mutant_is_killed(monkeypatch, name):
    attr, fn = GUARD_MUTANTS[name]
    monkeypatch.setattr(guards, attr, fn)
    assert _law_problems(Config()), f"mutant survived: {name}"


@pytest.mark.parametrize(
    "option, value",
    [("tau_r_max", 1001.0), ("vp_min", 0.051), ("rd_den_min", 0.06), ("yaw_gain_min", 0.11), ("F2_hat_max", 900.0)],
)
def test_changed_default_is_killed(option, value):
    # A default changed in config.py is what the generated C would bake in:
    # the oracle (its values typed from the docs) must see it.
    assert _law_problems(Config().with_options(**{option: value})), f"default {option} = {value} survived"


def test_template_mutant_dt_max_boundary_is_killed(tmp_path):
    # The C API template with dt <= DT_MAX -> dt < DT_MAX: the property test's
    # boundary (dt = DT_MAX accepted) must catch it on the compiled API.
    from codegen.export import export
    from codegen.precision import by_prefix
    from validation.host.api import ERROR_MASK, CompiledApi, compile_api

    export(Config(), tmp_path)
    for prefix in ("uuv_dsmc", "uuv_dsmc_f32"):
        c = tmp_path / f"{prefix}_api.c"
        text = c.read_text()
        needle = f"dt <= {prefix.upper()}_DT_MAX"
        assert text.count(needle) == 1
        c.write_text(text.replace(needle, f"dt < {prefix.upper()}_DT_MAX"))
    lib = compile_api(tmp_path, tmp_path / "build")
    for prefix in ("uuv_dsmc", "uuv_dsmc_f32"):
        res = CompiledApi(lib, by_prefix(prefix)).step(
            [1.0, 2.0, 0.3], [1.0, 0.1, 0.05], [0, 0, 1, 0.2, 0.01, 0.02], 1.0
        )
        assert res.status & ERROR_MASK, "the mutant accepts dt = DT_MAX: the check would not kill it"
