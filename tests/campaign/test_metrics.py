"""The C loop's metric accumulators against the NumPy oracle (tests/campaign/oracle.py) on the loop's own traces."""

from __future__ import annotations

import dataclasses
import math

import pytest

from validation.campaign.engine import simulate
from validation.campaign.metrics import METRICS

from .oracle import oracle_metrics

pytestmark = pytest.mark.campaign

#: Sums over the samples: the C adds up to 60,000 nonnegative terms in sequence (relative rounding error below
#: (n - 1) u = 6.7e-12, u = 2^-53), NumPy pairwise (far less); 1e-11 covers that bound and nothing more.
SUMMED = {"e_rms_last_quarter", "e_rms_last_half", "tv_tau_u", "tv_tau_r", "mean_abs_tau_u", "mean_abs_tau_r"}
#: |psi_e| at the end: atan2/sin/cos of libm (C) against math and NumPy's arctan2 (oracle): a few ulp.
ANGLE = {"psi_e_abs_final"}


def _same(name: str, got, want) -> bool:
    if isinstance(want, float) and math.isnan(want):
        return isinstance(got, float) and math.isnan(got)
    if name in SUMMED:
        return got == pytest.approx(want, rel=1e-11, abs=0.0)
    if name in ANGLE:
        return got == pytest.approx(want, rel=0.0, abs=1e-14)
    # counts, flags, maxima, first/last times and ratios of counts: the same operations on the same numbers
    return got == want and type(got) is type(want)


def _check(sim) -> None:
    want = oracle_metrics(sim)
    assert set(sim.metrics) == set(want) == set(METRICS)
    bad = {k: (sim.metrics[k], want[k]) for k in want if not _same(k, sim.metrics[k], want[k])}
    assert not bad, bad


def test_accumulators_equal_the_oracle_on_the_small_campaign(small_runs):
    """Every factor of the default spec (noise, delay, lag, float32, both laws, three scenarios) in 24 runs."""
    for run in small_runs:
        sim = simulate(run, traces=True)
        _check(sim)
        # metrics only (the campaign's path) is the same loop: identical numbers
        assert _nan_equal(simulate(run, traces=False).metrics, sim.metrics), run.run_id


def _nan_equal(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)) for x, y in ((a[k], b[k]) for k in a)
    )


@pytest.mark.parametrize("factor", [1e-3, 0.05])
def test_a_run_that_blows_up_is_judged_over_what_it_reached(small_runs, factor):
    """Inertias scaled down 20-1000x make RK4 at dt = 0.1 s unstable: the plant state overflows within 2-12
    steps, long before the last quarter, so the windows fall back to the last quarter/half of the samples reached."""
    run = dataclasses.replace(small_runs[0], dt=0.1, f_m=factor, f_X_udot=factor, f_Iz=factor, f_N_rdot=factor)
    sim = simulate(run, traces=True)
    assert not sim.metrics["finite"] and sim.result.completed < 0.5 * sim.setup.n_steps
    assert not sim.metrics["converged"] and not sim.metrics["reversed"]
    _check(sim)
