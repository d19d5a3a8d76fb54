"""The campaign loop's counter-based Gaussian generator: N(0, 1) numbers, independent streams,
a pure function of its counter.

Tolerances come from the sample size N: a sample mean of N unit-variance numbers has standard
deviation 1/sqrt(N), a sample variance sqrt(2/N), a correlation 1/sqrt(N); each bound is 5 of
those standard deviations (a correct generator fails one check with probability ~6e-7), so a
failure means a wrong generator, not bad luck, while a bias a quarter of that size would not
show. N = 10^6 per stream resolves a mean to 0.005 and a variance to 0.7 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from validation.host.sil import GENERATED
from validation.sim.campaign_loop import Draws, build_campaign_loop
from validation.sim.plant import PlantSpec, plant_parameters
from validation.sim.references import get_reference
from validation.sim.simulate import Setup

pytestmark = pytest.mark.closedloop

N = 1_000_000
KEY = 0x5DEECE66D1234567
SIGMAS = 5.0


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    return build_campaign_loop(GENERATED, tmp_path_factory.mktemp("campaign_rng"))


@pytest.fixture(scope="module")
def streams(loop):
    """Streams 0..8 of one key (3 disturbance axes + 6 sensors of a run), N numbers each."""
    return np.array([loop.gaussian(KEY, s, N) for s in range(9)])


def test_each_stream_has_mean_0_and_variance_1(streams):
    for s, z in enumerate(streams):
        assert abs(z.mean()) < SIGMAS / math.sqrt(N), s
        assert abs(z.var() - 1.0) < SIGMAS * math.sqrt(2.0 / N), s


def test_the_distribution_is_normal_including_the_tail(streams):
    """Kolmogorov-Smirnov against Phi on 9 N numbers, and the tail beyond the ziggurat's base (r = 3.654)."""
    z = np.sort(streams.ravel())
    n = z.size
    phi = 0.5 * (1.0 + np.frompyfunc(math.erf, 1, 1)(z / math.sqrt(2.0)).astype(float))
    d = max(np.max(np.arange(1, n + 1) / n - phi), np.max(phi - np.arange(n) / n))
    # KS: P(sqrt(n) D > 1.95) = 0.001 for a correct generator
    assert d < 1.95 / math.sqrt(n), d
    for c in (1.0, 2.0, 3.0, 3.6541528853610088, 4.5):  # inside the layers, at and beyond the tail start
        p = math.erfc(c / math.sqrt(2.0))  # P(|z| > c)
        got = np.count_nonzero(np.abs(z) > c) / n
        assert abs(got - p) < SIGMAS * math.sqrt(p * (1 - p) / n), (c, got, p)
    # symmetric: the sign bit is independent of the magnitude
    assert abs(np.count_nonzero(z > 0) / n - 0.5) < SIGMAS * 0.5 / math.sqrt(n)
    # fourth moment 3 (sd of the sample mean of z^4: sqrt((105 - 9) / n))
    assert abs(np.mean(z**4) - 3.0) < SIGMAS * math.sqrt(96.0 / n)


def test_streams_and_keys_are_independent(loop, streams):
    """Correlation between every pair of streams at the same steps, between the same stream of two adjacent keys,
    and between a stream and itself one step later: all within 5 / sqrt(N) of 0."""
    bound = SIGMAS / math.sqrt(N)
    c = np.corrcoef(streams)
    off = c[~np.eye(len(streams), dtype=bool)]
    assert np.max(np.abs(off)) < bound, np.max(np.abs(off))
    other = loop.gaussian(KEY + 1, 0, N)
    assert abs(np.corrcoef(streams[0], other)[0, 1]) < bound
    for z in streams:
        assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < bound
        # squares too: a dependence of magnitudes (e.g. shared layer index) would show here
        assert abs(np.corrcoef(z[:-1] ** 2, z[1:] ** 2)[0, 1]) < bound


def test_a_number_depends_on_its_counter_alone(loop):
    whole = loop.gaussian(KEY, 4, 1000)
    assert np.array_equal(loop.gaussian(KEY, 4, 300, k0=700), whole[700:])
    assert np.array_equal(loop.gaussian(KEY, 4, 1, k0=999), whole[999:])
    assert not np.array_equal(loop.gaussian(KEY, 5, 1000), whole)


def test_the_loop_applies_exactly_these_numbers(loop, cfg):
    """lambda drawn in the loop = lam_std x the streams 0..2 of lam_key; sensor noise drawn in the loop gives the
    same run, bit for bit, as the same numbers passed in as an array."""
    setup = Setup.paper(get_reference("circle"), cfg, duration=30.0)
    t = setup.times()
    n = setup.n_steps
    ref, x0 = setup.reference.ref(t), setup.offset.plant_state(setup.reference)
    p = np.array(plant_parameters(PlantSpec.paper(cfg.vehicle)))
    std = (0.1, 0.1, 0.01, 0.02, 0.0, 0.005)  # v without noise: a zero standard deviation draws nothing
    draws = Draws(lam_key=KEY, lam_std=1.7, noise_key=KEY ^ 1, noise_std=std)
    drawn = loop.run("double", setup.dt, t, ref, None, x0, p, delay=1, draws=draws)
    lam = np.column_stack([1.7 * loop.gaussian(KEY, i, n) for i in range(3)])
    assert np.array_equal(drawn.lam, lam)
    noise = np.column_stack([s * loop.gaussian(KEY ^ 1, i, n + 1) for i, s in enumerate(std)])
    given = loop.run("double", setup.dt, t, ref, lam, x0, p, noise=noise, delay=1)
    assert np.array_equal(drawn.X, given.X) and np.array_equal(drawn.tau, given.tau)
    np.testing.assert_array_equal(list(drawn.acc.values()), list(given.acc.values()))  # NaN = NaN (never reached)
