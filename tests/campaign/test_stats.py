"""The Wilson score interval against values computed by hand from its closed form (Wilson 1927)."""

from __future__ import annotations

import math

import pytest

from validation.campaign.stats import wilson

pytestmark = pytest.mark.campaign


def test_wilson_known_values():
    # 0 of 10: [0, z^2 / (n + z^2)] = [0, 3.8415 / 13.8415]; 5 of 10: 0.5 +- 0.2634 (hand-computed, 4 digits)
    p, lo, hi = wilson(0, 10)
    assert p == 0 and lo == 0 and hi == pytest.approx(0.2775, abs=5e-5)
    p, lo, hi = wilson(5, 10)
    assert (lo, hi) == (pytest.approx(0.2366, abs=5e-5), pytest.approx(0.7634, abs=5e-5))
    p, lo, hi = wilson(10, 10)
    assert hi == 1 and lo == pytest.approx(1 - 0.2775, abs=5e-5)
    assert all(math.isnan(x) for x in wilson(0, 0))
