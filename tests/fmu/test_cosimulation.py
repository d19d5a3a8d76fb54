"""The FMU driven by fmpy against the compiled C: input tables, the closed loop bit for bit, roll-back."""

from __future__ import annotations

import numpy as np
import pytest

from validation.fmu.__main__ import TABLE_TOL
from validation.fmu.checks import compare_closed_loop, rollback_reproduces, simulate_table
from validation.fmu.ecos import ecos_unavailable
from validation.fmu.rebuild import rebuild_from_sources
from validation.sim.simulate import run_c

from tests.toolchains import require_tools

pytestmark = [pytest.mark.fmu, pytest.mark.closedloop]


def test_simulate_fmu_with_input_table_reproduces_the_c_loops_tau(fmu_path, circle, circle_loop):
    short = run_c(circle.with_(duration=20.0), circle_loop)
    res = simulate_table(fmu_path, short)
    assert len(res) == short.completed + 1 and res["time"][-1] == pytest.approx(20.0, abs=1e-9)
    # Sample 0 is before any step: ctl_init's zero output. TABLE_TOL: fmpy's step sizes are
    # (k+1)h - kh, a few ulp away from h (the reason is spelt out at TABLE_TOL).
    assert res["tau_u"][0] == 0.0 and res["tau_r"][0] == 0.0
    np.testing.assert_allclose(res["tau_u"][1:], short.tau[:, 0], rtol=0, atol=TABLE_TOL)
    np.testing.assert_allclose(res["tau_r"][1:], short.tau[:, 1], rtol=0, atol=TABLE_TOL)
    assert np.all(res["status"] & 3 == 0)  # no step refused on the circle


def test_closed_loop_through_fmpy_equals_the_c_loop_bit_for_bit(fmu_path, circle, circle_loop):
    cmp = compare_closed_loop(circle, fmu_path, circle_loop)
    assert cmp.c.completed == circle.n_steps == 60000
    assert cmp.fmu.completed == cmp.c.completed
    # Exact equality, no tolerance: the same C (generated/uuv_dsmc*.c) with the same flags on the same
    # inputs, and the same compiled plant step, must round identically.
    assert cmp.differing == {"X": 0, "ctrl": 0, "tau": 0}
    assert cmp.identical
    # and the loop is not trivially idle: the vehicle went round the circle
    assert np.ptp(cmp.fmu.X[:, 0]) > 150.0


def test_fmu_state_rollback_reproduces_the_steps_exactly(fmu_path, circle, circle_loop):
    traj = run_c(circle.with_(duration=15.0), circle_loop)
    assert rollback_reproduces(fmu_path, traj, 1000, 50)


def test_closed_loop_through_ecos_equals_the_c_loop_bit_for_bit(fmu_path, circle, circle_loop):
    """Ecos (ecospy, optional: not in the test extra) as a second importer; the first 100 s of the circle
    (the full 600 s run is in `python -m validation.fmu`)."""
    why = ecos_unavailable()
    if why is not None:
        pytest.skip(why)
    cmp = compare_closed_loop(circle.with_(duration=100.0), fmu_path, circle_loop, "ecos")
    assert cmp.c.completed == cmp.fmu.completed == 10000
    assert cmp.differing == {"X": 0, "ctrl": 0, "tau": 0}


def test_sources_rebuilt_by_fmpys_cmake_project_give_the_same_loop(fmu_path, circle, circle_loop, tmp_path):
    """What an importer does with a source FMU: build sources/ from the FMU's own description (fmpy's
    CMake project, all warnings on). The rebuilt binary must be warning-free and run the loop bit for bit
    (the first 20 s here; the whole circle in `python -m validation.fmu`)."""
    require_tools("cmake")
    rebuilt, warnings = rebuild_from_sources(fmu_path, tmp_path)
    assert warnings == ""
    cmp = compare_closed_loop(circle.with_(duration=20.0), rebuilt, circle_loop)
    assert cmp.fmu.completed == 2000 and cmp.identical
