"""The campaign's intervals: Wilson against its closed form by hand; the paired ones against a published example
and by Monte Carlo coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from validation.campaign.stats import paired_bootstrap_ratio, paired_difference, wilson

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


def test_paired_difference_against_the_published_example():
    # Fagerland, Lydersen & Laake (2017), ch. 8, Newcombe's square-and-add interval for paired proportions on
    # Cavo et al. (2012): 59 both, 6 first only, 16 second only, 80 neither -> -0.0621 (95 % CI -0.1186 to -0.0046)
    # (the value the book's R package contingencytables prints, to 4 digits)
    d, lo, hi = paired_difference(59, 6, 16, 80)
    assert (d, lo, hi) == (
        pytest.approx(-0.0621, abs=5e-5),
        pytest.approx(-0.1186, abs=5e-5),
        pytest.approx(-0.0046, abs=5e-5),
    )
    # no discordant pair: the point estimate 0 inside a non-degenerate interval; all pairs one way: -1 or 1 bound
    d, lo, hi = paired_difference(50, 0, 0, 50)
    assert d == 0 and lo < 0 < hi
    assert paired_difference(0, 10, 0, 0)[0] == 1.0 and paired_difference(0, 10, 0, 0)[2] == 1.0
    assert all(math.isnan(x) for x in paired_difference(0, 0, 0, 0))


def test_paired_difference_covers_the_true_difference_about_95_percent_of_the_time():
    """Monte Carlo: pairs with P(A) = 0.90, P(B) = 0.95, correlated; 2,000 samples of 200 pairs. The coverage must be
    within 0.93-0.97: +-4 standard errors (0.49 %) of 2,000 Bernoulli trials around 0.95; Newcombe (1998) reports
    method 10's coverage within about a point of nominal for n this size."""
    rng = np.random.default_rng(11)
    # joint law of (A, B): both 0.88, B only 0.07, A only 0.02, neither 0.03 -> P(A) 0.90, P(B) 0.95, true d = +0.05
    probs = [0.88, 0.07, 0.02, 0.03]
    hits = 0
    for counts in rng.multinomial(200, probs, size=2000):
        _, lo, hi = paired_difference(*map(int, counts))
        hits += lo <= 0.05 <= hi
    assert 0.93 <= hits / 2000 <= 0.97, hits / 2000


def test_paired_bootstrap_ratio_is_exact_for_a_scaled_copy_and_reproducible():
    a = np.random.default_rng(3).lognormal(size=500)
    assert paired_bootstrap_ratio(a, 2 * a, seed=1) == pytest.approx((2.0, 2.0, 2.0), rel=1e-12)
    b = a * np.random.default_rng(4).lognormal(0.1, 0.3, size=500)
    assert paired_bootstrap_ratio(a, b, seed=5) == paired_bootstrap_ratio(a, b, seed=5)  # seeded
    assert paired_bootstrap_ratio(a, b, seed=5) != paired_bootstrap_ratio(a, b, seed=6)
    with pytest.raises(ValueError):
        paired_bootstrap_ratio(a, b[:-1], seed=0)


def test_paired_bootstrap_ratio_covers_the_true_median_ratio_and_is_not_too_wide():
    """Monte Carlo: a ~ lognormal(0, 1), b = a x lognormal(ln 1.2, 0.3), so median(b) / median(a) = 1.2 exactly;
    200 samples of 300 pairs, 400 resamples each. The bootstrap overstates a median's spread at this size (measured:
    its standard deviation 16 % above the estimates' true one, coverage 0.99; 6 % and 0.99 at 3,000 pairs), so the
    interval is conservative: coverage must be >= 0.90 (5 standard errors of 200 trials below 0.97) and its
    half-width between 1.6 and 2.8 true standard deviations (1.96 nominal, ~2.3 with the 16 %)."""
    rng = np.random.default_rng(21)
    hits, est, half = 0, [], []
    for k in range(200):
        a = rng.lognormal(0.0, 1.0, 300)
        b = a * rng.lognormal(math.log(1.2), 0.3, 300)
        r, lo, hi = paired_bootstrap_ratio(a, b, seed=k, resamples=400)
        hits += lo <= 1.2 <= hi
        est.append(r)
        half.append((hi - lo) / 2)
    assert hits / 200 >= 0.90, hits / 200
    assert 1.6 <= np.mean(half) / np.std(est) <= 2.8, np.mean(half) / np.std(est)
