"""Projection on (the default) vs off: the paper's six reproduce runs are bit-identical in the C closed loop.

The default bounds (symbolic.config: F1_hat_max 2000 N, F2_hat_max 1000 N,
F3_hat_max 1000 N m) sit 8x-130x above the peaks these runs reach, so the
projection never acts, and where it does not act the law takes the paper's
branch exactly: equality here is exact, no tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from validation.sim.closed_loop import build_closed_loop
from validation.sim.references import REFERENCES, get_reference
from validation.sim.reproduce import DEFAULT_HEADINGS
from validation.sim.simulate import InitialOffset, Setup, run_c

pytestmark = pytest.mark.closedloop


def test_six_reproduce_runs_identical_with_projection_on_and_off(cfg, loop, tmp_path):
    off_cfg = cfg.with_options(projection=False)
    off = build_closed_loop(off_cfg, Setup.paper(get_reference("circle"), off_cfg).plant, 1, tmp_path)
    peaks = np.zeros(3)
    for name in REFERENCES:
        for h in DEFAULT_HEADINGS:
            s = Setup.paper(get_reference(name), cfg, offset=InitialOffset(heading=h))
            a, b = run_c(s, loop), run_c(s, off)
            assert a.finished and b.finished, (name, h)
            for k in ("X", "ctrl", "tau"):
                assert np.array_equal(getattr(a, k), getattr(b, k)), (name, h, k)
            peaks = np.maximum(peaks, np.abs(a.ctrl[:, 2:]).max(axis=0))
    o = cfg.options
    # The runs must stay clear of the bounds for the claim to mean anything (measured 236, 7.5, 49).
    assert np.all(peaks < 0.5 * np.array([o.F1_hat_max, o.F2_hat_max, o.F3_hat_max])), peaks
