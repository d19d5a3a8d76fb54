"""The headline closed-loop figures (metrics table, sinusoid reversal), pinned within their measured spread.

Values typed from docs/validation.md (the README's "Closed-loop validation"
before it moved; C loop, dt = 0.01 s, seed 2015, guards on), not from a run of
the code under test. Spread measured
over 20 disturbance seeds (2010-2029) and dt halved to 0.005 s, both starts:
  e RMS last 1/4: at most 1.3e-4 m between seeds, < 1e-4 m with dt halved;
  sinusoid +0.3 rad reversal time 781.99-782.04 s (seeds), 782.00 s (dt/2);
  its peak |tau_r| 258.7-261.0 N m (seeds), 259.6 N m (dt/2), and docs/validation.md
  states "the same within 1 % for dt = 0.02-0.0025 s".
Tolerances: e RMS +-1e-3 m (the table's last digit, 5e-4, plus 3x the seed
spread); reversal time +-1 s (the page's rounding to 1 s); peak |tau_r|
+-4 N m (1.5 %: the seed spread of 2.3 N m plus the page's 1 % over dt).
"""

from __future__ import annotations

import pytest

from validation.sim.metrics import compute_metrics
from validation.sim.references import get_reference
from validation.sim.reproduce import start_label
from validation.sim.simulate import InitialOffset, Setup, run_c

pytestmark = pytest.mark.closedloop

#: docs/validation.md table: (scenario, heading) -> e RMS last 1/4 [m].
E_RMS = {
    ("circle", -0.3): 0.090,
    ("circle", 0.3): 0.087,
    ("dubins", -0.3): 0.090,
    ("dubins", 0.3): 0.088,
    ("sinusoid", -0.3): 0.162,
    ("sinusoid", 0.3): 0.182,
}
E_RMS_TOL = 1e-3
REVERSE_S, REVERSE_TOL = 782.0, 1.0  # docs/validation.md: "yes (782 s)"
PEAK_TAU_R, PEAK_TAU_R_TOL = 258.7, 4.0  # docs/validation.md: 258.7 N m in the table, "tau_r peak 259 N m"


def _metrics(cfg, loop, name, heading):
    s = Setup.paper(get_reference(name), cfg, offset=InitialOffset(heading=heading))
    return compute_metrics(run_c(s, loop), name, start_label(s.offset))


@pytest.mark.parametrize("name, heading", list(E_RMS))
def test_e_rms_is_the_readme_figure(cfg, loop, name, heading):
    m = _metrics(cfg, loop, name, heading)
    assert m.completed
    assert abs(m.e_rms_last_quarter - E_RMS[name, heading]) <= E_RMS_TOL, m.e_rms_last_quarter
    # Only the sinusoid turned away (+0.3 rad) reverses (docs/validation.md table, "reverse" column).
    assert m.reverse == (name == "sinusoid" and heading > 0)


def test_sinusoid_reversal_time_and_yaw_peak_are_the_readme_figures(cfg, loop):
    m = _metrics(cfg, loop, "sinusoid", 0.3)
    assert abs(m.reverse_time - REVERSE_S) <= REVERSE_TOL, m.reverse_time
    assert abs(m.peak_tau_r - PEAK_TAU_R) <= PEAK_TAU_R_TOL, m.peak_tau_r
    assert m.min_abs_cos_psi_e < 1e-3  # it passes the singular cos(psi_e) = 0 of rd (26) (docs/validation.md: 3e-4)
