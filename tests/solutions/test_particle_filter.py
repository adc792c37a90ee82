"""Kit tests of the reference particle filter (notebook 04), against independent oracles.

Oracles (written here, sharing no code with ``solutions``): scipy's distributions and
``softmax``/``circmean``, the multinomial law (chi-square of pooled counts, per-call count
variance ``N w (1 - w)``), the systematic-resampling count bounds and the Gaussian conjugate
posterior. The whole filter on the shipped runs is tested in ``test_filter_run.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import special, stats

from labkit.filtering import FilterParams
from solutions.particle_filter import (
    effective_sample_size,
    estimate_pose,
    init_particles,
    ips_likelihood,
    low_variance_resample,
    normalize_log_weights,
    particle_filter_step,
    resampling_wheel,
)


def wrapped_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A - b on the circle, through complex numbers (independent of any wrap helper)."""
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


# --------------------------------------------------------------------------------------------
# init_particles
# --------------------------------------------------------------------------------------------


def test_init_particles_uniform_over_box_and_yaw():
    bounds = (-2.0, 1.0, 3.0, 1.5)  # xmin, ymin, xmax, ymax
    p = init_particles(20000, bounds, np.random.default_rng(0))
    assert p.shape == (20000, 3) and p.dtype == np.float64
    assert np.all((p[:, 0] >= -2.0) & (p[:, 0] < 3.0))
    assert np.all((p[:, 1] >= 1.0) & (p[:, 1] < 1.5))
    assert np.all((p[:, 2] >= -np.pi) & (p[:, 2] < np.pi))
    for col, lo, hi in ((0, -2.0, 3.0), (1, 1.0, 1.5), (2, -np.pi, np.pi)):
        assert stats.kstest(p[:, col], stats.uniform(lo, hi - lo).cdf).pvalue > 1e-3
    # independence of x and yaw: correlation within 5 standard errors of 0
    assert abs(np.corrcoef(p[:, 0], p[:, 2])[0, 1]) < 5 / math.sqrt(len(p))


def test_init_particles_reproducible_from_seed():
    a = init_particles(10, (0, 0, 1, 1), np.random.default_rng(7))
    b = init_particles(10, (0, 0, 1, 1), np.random.default_rng(7))
    assert np.array_equal(a, b)


@pytest.mark.parametrize(
    "n, bounds, match",
    [
        (0, (0, 0, 1, 1), "n must be an integer >= 1"),
        (-3, (0, 0, 1, 1), "n must be"),
        (2.5, (0, 0, 1, 1), "n must be"),
        (True, (0, 0, 1, 1), "n must be"),
        (5, (0, 0, 1), "bounds must be 4 finite"),
        (5, (0, 0, np.nan, 1), "bounds must be 4 finite"),
        (5, (1, 0, 0, 1), "xmin < xmax"),
        (5, (0, 1, 1, 1), "ymin < ymax"),
    ],
)
def test_init_particles_bad_input(n, bounds, match):
    with pytest.raises(ValueError, match=match):
        init_particles(n, bounds, np.random.default_rng(0))


# --------------------------------------------------------------------------------------------
# ips_likelihood
# --------------------------------------------------------------------------------------------


def test_ips_likelihood_is_the_gaussian_log_density():
    rng = np.random.default_rng(1)
    particles = np.column_stack(
        [rng.normal(0, 1, 50), rng.normal(0, 1, 50), rng.uniform(-np.pi, np.pi, 50)]
    )
    z = np.array([0.3, -0.2, 3.0])
    got = ips_likelihood(particles, z, 0.3, 0.2)
    dyaw = wrapped_diff(z[2], particles[:, 2])
    expected = (
        stats.norm.logpdf(z[0], particles[:, 0], 0.3)
        + stats.norm.logpdf(z[1], particles[:, 1], 0.3)
        + stats.norm.logpdf(dyaw, 0.0, 0.2)
    )
    # the docstring promises the full log density; any implementation may add a constant,
    # so the exact constant is checked here and differences separately
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


def test_ips_likelihood_wraps_the_yaw_difference():
    # particles at +3.1 and -3.1 rad are 0.083 rad apart across +-pi
    p = np.array([[0.0, 0.0, 3.1], [0.0, 0.0, -3.1]])
    z = [0.0, 0.0, -3.1]
    ll = ips_likelihood(p, z, 0.3, 0.2)
    gap = 2 * np.pi - 6.2
    assert ll[1] - ll[0] == pytest.approx(0.5 * gap**2 / 0.04, rel=1e-9)
    # the seed lab's IPS yaw in [-2 pi, 0) gives the same likelihoods
    seed_z = [0.0, 0.0, -3.1 - 2 * np.pi]
    np.testing.assert_allclose(ips_likelihood(p, seed_z, 0.3, 0.2), ll, atol=1e-12)


def test_ips_likelihood_finite_far_away():
    ll = ips_likelihood(np.array([[1e4, -1e4, 0.0]]), [0, 0, np.pi - 1e-9], 0.3, 0.2)
    assert np.isfinite(ll).all() and ll[0] < -1e8


@pytest.mark.parametrize(
    "particles, z, sxy, syaw, match",
    [
        (np.zeros((0, 3)), [0, 0, 0], 0.3, 0.2, "empty particle set"),
        (np.zeros((3, 2)), [0, 0, 0], 0.3, 0.2, r"shape \(N, 3\)"),
        (np.zeros((3, 3)), [0, 0], 0.3, 0.2, "ips_pose must be one pose"),
        (np.zeros((3, 3)), [0, np.nan, 0], 0.3, 0.2, "ips_pose must be finite"),
        (np.zeros((3, 3)), [0, 0, 0], 0.0, 0.2, "sigma_xy must be"),
        (np.zeros((3, 3)), [0, 0, 0], 0.3, -1.0, "sigma_yaw must be"),
        (np.full((3, 3), np.inf), [0, 0, 0], 0.3, 0.2, "particles must be finite"),
    ],
)
def test_ips_likelihood_bad_input(particles, z, sxy, syaw, match):
    with pytest.raises(ValueError, match=match):
        ips_likelihood(particles, z, sxy, syaw)


# --------------------------------------------------------------------------------------------
# normalize_log_weights, effective_sample_size
# --------------------------------------------------------------------------------------------


def test_normalize_log_weights_matches_softmax_and_survives_minus_1e4():
    rng = np.random.default_rng(2)
    lw = rng.normal(0, 3, 100)
    np.testing.assert_allclose(normalize_log_weights(lw), special.softmax(lw), rtol=1e-12)
    # shifted to -1e4 (exp underflows to 0 in float64): the same weights
    shifted = normalize_log_weights(lw - 1e4)
    np.testing.assert_allclose(shifted, special.softmax(lw), rtol=1e-9)
    assert shifted.sum() == pytest.approx(1.0, abs=1e-12)
    # and a few very different scales at once
    w = normalize_log_weights([-1e4, -1e4 - math.log(4.0), -2e4])
    np.testing.assert_allclose(w, [0.8, 0.2, 0.0], atol=1e-15)


def test_normalize_log_weights_minus_inf_is_zero_weight():
    assert normalize_log_weights([-np.inf, 0.0, 0.0]).tolist() == [0.0, 0.5, 0.5]


@pytest.mark.parametrize(
    "lw, match",
    [
        ([], "empty"),
        ([[0.0, 1.0]], "1-D"),
        ([0.0, np.nan], "nan"),
        ([0.0, np.inf], r"\+inf"),
        ([-np.inf, -np.inf], "all -inf"),
    ],
)
def test_normalize_log_weights_bad_input(lw, match):
    with pytest.raises(ValueError, match=match):
        normalize_log_weights(lw)


@pytest.mark.parametrize(
    "weights, ess",
    [
        (np.full(10, 0.1), 10.0),
        ([1.0, 0.0, 0.0, 0.0], 1.0),
        ([0.25, 0.25, 0.25, 0.25, 0.0, 0.0], 4.0),
        ([0.5, 0.25, 0.25], 1 / (0.25 + 0.0625 + 0.0625)),
        ([0.9, 0.1], 1 / 0.82),
    ],
)
def test_effective_sample_size_known_weights(weights, ess):
    assert effective_sample_size(weights) == pytest.approx(ess, rel=1e-12)


@pytest.mark.parametrize(
    "weights, match",
    [
        ([], "empty"),
        ([0.0, 0.0], "all zero"),
        ([0.5, np.nan], "finite"),
        ([1.5, -0.5], ">= 0"),
    ],
)
def test_weights_bad_input(weights, match):
    for fn in (effective_sample_size,):
        with pytest.raises(ValueError, match=match):
            fn(weights)
    for fn in (resampling_wheel, low_variance_resample):
        with pytest.raises(ValueError, match=match):
            fn(weights, np.random.default_rng(0))


# --------------------------------------------------------------------------------------------
# resampling
# --------------------------------------------------------------------------------------------

WEIGHT_CASES = {
    "skewed": np.array([0.5, 0.2, 0.1, 0.1, 0.05, 0.05]),
    "one_heavy": np.array([0.02] * 5 + [0.9]),
    "with_zeros": np.array([0.0, 0.3, 0.0, 0.3, 0.4, 0.0, 0.0]),
    "dirichlet": np.random.default_rng(3).dirichlet(np.full(12, 0.7)),
}


@pytest.mark.parametrize("case", sorted(WEIGHT_CASES))
def test_resampling_wheel_is_multinomial(case):
    w = WEIGHT_CASES[case]
    n, calls = len(w), 20000
    rng = np.random.default_rng(10)
    counts = np.array([np.bincount(resampling_wheel(w, rng), minlength=n) for _ in range(calls)])
    assert np.all(counts[:, w == 0] == 0), "a weight-0 particle was drawn"
    pos = w > 0
    # pooled over all calls: multinomial(calls * n, w) -> chi-square goodness of fit
    pooled = counts.sum(axis=0)[pos]
    expected = calls * n * w[pos] / w[pos].sum()
    assert stats.chisquare(pooled, expected).pvalue > 1e-3
    # jointly multinomial within a call: count variance N w (1 - w) (low-variance resampling
    # would give at most 1/4), covariance -N w_i w_j. Sample variance of `calls` draws has a
    # relative standard error of about sqrt(2 / calls) (plus excess kurtosis, tiny here), so
    # 6 standard errors plus a margin for kurtosis.
    var = counts.var(axis=0, ddof=1)[pos]
    mvar = n * w[pos] * (1 - w[pos])
    np.testing.assert_allclose(var, mvar, rtol=6 * math.sqrt(2 / calls) + 0.02)
    i, j = np.argsort(w)[-2:]
    cov = np.cov(counts[:, i], counts[:, j])[0, 1]
    se = math.sqrt((mvar.max() ** 2 + (n * w[i] * w[j]) ** 2) / calls)
    assert abs(cov + n * w[i] * w[j]) < 6 * se


def test_resampling_wheel_types_and_reproducibility():
    w = np.random.default_rng(4).random(1000)
    a = resampling_wheel(w, np.random.default_rng(5))
    b = resampling_wheel(w, np.random.default_rng(5))
    assert a.dtype == np.int64 and a.shape == (1000,) and np.array_equal(a, b)
    assert a.min() >= 0 and a.max() < 1000
    assert np.array_equal(resampling_wheel([0.0, 0.0, 1.0], np.random.default_rng(0)), [2, 2, 2])


def test_low_variance_count_bounds():
    rng = np.random.default_rng(6)
    for trial in range(300):
        n = int(rng.integers(1, 60))
        w = rng.dirichlet(np.full(n, rng.choice([0.05, 0.5, 5.0])))
        if trial % 3 == 0:
            w[rng.random(n) < 0.3] = 0.0
            if not w.any():
                w[0] = 1.0
        w = w / w.sum()
        counts = np.bincount(low_variance_resample(w, rng), minlength=n)
        assert counts.sum() == n
        nw = n * w
        # tiny slack for rounding of the cumulative sums at exact integers
        assert np.all(counts >= np.floor(nw - 1e-9)) and np.all(counts <= np.ceil(nw + 1e-9))
        assert np.all(counts[w == 0] == 0)


def test_low_variance_unbiased_and_low_variance():
    w = WEIGHT_CASES["dirichlet"]
    n, calls = len(w), 20000
    rng = np.random.default_rng(8)
    counts = np.array(
        [np.bincount(low_variance_resample(w, rng), minlength=n) for _ in range(calls)]
    )
    # each count is floor or ceil of N w: variance <= 1/4, so the mean over `calls` has a
    # standard error <= 0.5 / sqrt(calls)
    assert np.all(np.abs(counts.mean(axis=0) - n * w) < 6 * 0.5 / math.sqrt(calls))
    assert np.all(counts.var(axis=0) <= 0.25 + 1e-9)
    assert np.all(counts.var(axis=0) < n * w * (1 - w) + 1e-12)
    # equal weights are kept exactly
    assert low_variance_resample(np.full(7, 1 / 7), rng).tolist() == list(range(7))


# --------------------------------------------------------------------------------------------
# estimate_pose
# --------------------------------------------------------------------------------------------


def test_estimate_pose_circular_mean_across_pi():
    p = np.array([[0.0, 0.0, np.pi - 0.1], [2.0, 4.0, -np.pi + 0.1]])
    est = estimate_pose(p, [0.5, 0.5])
    assert est[:2].tolist() == [1.0, 2.0]
    assert abs(wrapped_diff(est[2], np.pi)) < 1e-12
    assert -np.pi <= est[2] < np.pi


def test_estimate_pose_matches_scipy_circmean_and_weighted_mean():
    rng = np.random.default_rng(9)
    p = np.column_stack(
        [rng.normal(3, 1, 40), rng.normal(-1, 2, 40), rng.normal(3.0, 0.4, 40)]
    )  # yaw around 3 rad: straddles +-pi
    p[:, 2] = wrapped_diff(p[:, 2], 0.0)
    ints = rng.integers(1, 5, 40)  # integer weights: the same as repeating particles
    est = estimate_pose(p, ints / ints.sum())
    rep = np.repeat(p, ints, axis=0)
    assert est[0] == pytest.approx(rep[:, 0].mean(), abs=1e-12)
    assert est[1] == pytest.approx(rep[:, 1].mean(), abs=1e-12)
    ref = stats.circmean(rep[:, 2], high=np.pi, low=-np.pi)
    assert abs(wrapped_diff(est[2], ref)) < 1e-9


def test_estimate_pose_bad_input():
    with pytest.raises(ValueError, match="one entry per particle"):
        estimate_pose(np.zeros((3, 3)), [0.5, 0.5])
    with pytest.raises(ValueError, match="empty particle set"):
        estimate_pose(np.zeros((0, 3)), [])
    with pytest.raises(ValueError, match="all zero"):
        estimate_pose(np.zeros((2, 3)), [0.0, 0.0])


# --------------------------------------------------------------------------------------------
# particle_filter_step
# --------------------------------------------------------------------------------------------


def test_step_noiseless_moves_each_particle_in_its_own_frame():
    p = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, np.pi / 2], [-1.0, 2.0, -3.0]])
    params = FilterParams(alphas=(0, 0, 0, 0))
    moved, w = particle_filter_step(
        p,
        np.full(3, 1 / 3),
        [5.0, 5.0, np.pi],
        [4.0, 5.0, np.pi],
        None,
        params,
        np.random.default_rng(0),
    )  # odometry: 1 m straight ahead in the odom frame (heading pi, moving -x)
    forward = p[:, :2] + np.column_stack([np.cos(p[:, 2]), np.sin(p[:, 2])])
    np.testing.assert_allclose(moved[:, :2], forward, atol=1e-12)
    np.testing.assert_allclose(wrapped_diff(moved[:, 2], p[:, 2]), 0.0, atol=1e-12)
    np.testing.assert_allclose(w, 1 / 3)


def test_step_is_bayes_rule_gaussian_conjugate():
    # no motion, no resampling: posterior mean of x from a N(0, 0.5^2) prior and a reading
    # z = 0.6 with sigma 0.3 is z s0^2 / (s0^2 + s^2) (conjugate normal); likewise y and yaw
    n, s0 = 200_000, 0.5
    rng = np.random.default_rng(11)
    p = np.column_stack([rng.normal(0, s0, n), rng.normal(0, s0, n), rng.normal(0, 0.3, n)])
    params = FilterParams(resample_threshold=1e-9)
    z = np.array([0.6, -0.3, 0.2])
    moved, w = particle_filter_step(p, np.full(n, 1 / n), [0, 0, 0], [0, 0, 0], z, params, rng)
    assert np.array_equal(moved, p)  # zero odometry: zero noise
    for col, prior_sd, sd in ((0, s0, 0.3), (1, s0, 0.3), (2, 0.3, 0.2)):
        post_mean = z[col] * prior_sd**2 / (prior_sd**2 + sd**2)
        post_sd = math.sqrt(1 / (1 / prior_sd**2 + 1 / sd**2))
        ess = 1 / np.sum(w**2)
        assert abs(w @ moved[:, col] - post_mean) < 6 * post_sd / math.sqrt(ess)


def test_step_resamples_only_below_threshold():
    rng = np.random.default_rng(12)
    p = init_particles(500, (0, 0, 10, 10), rng)
    w0 = np.full(500, 1 / 500)
    params = FilterParams(alphas=(0, 0, 0, 0))
    # a sharp reading: ESS collapses -> resampled, equal weights, particles copied from the set
    p1, w1 = particle_filter_step(p, w0, [0, 0, 0], [0, 0, 0], [5, 5, 0], params, rng)
    assert np.all(w1 == 1 / 500)
    assert {tuple(r) for r in p1} <= {tuple(r) for r in p}
    assert len({tuple(r) for r in p1}) < 50
    # an almost flat reading: ESS stays above N/2 -> weights kept
    flat = FilterParams(alphas=(0, 0, 0, 0), sigma_xy=100.0, sigma_yaw=100.0)
    p2, w2 = particle_filter_step(p, w0, [0, 0, 0], [0, 0, 0], [5, 5, 0], flat, rng)
    assert np.array_equal(p2, p) and not np.all(w2 == w2[0])
    assert w2.sum() == pytest.approx(1.0)
    # the wheel resampler is used when asked
    p3, _ = particle_filter_step(
        p,
        w0,
        [0, 0, 0],
        [0, 0, 0],
        [5, 5, 0],
        FilterParams(alphas=(0,) * 4, resampler="wheel"),
        np.random.default_rng(0),
    )
    assert {tuple(r) for r in p3} <= {tuple(r) for r in p}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"weights": np.zeros(4)}, "all zero"),
        ({"weights": np.full(4, np.nan)}, "finite"),
        ({"weights": np.array([0.5, 0.5, 0.5, -0.5])}, ">= 0"),
        ({"weights": np.full(3, 1 / 3)}, "one entry per particle"),
        ({"particles": np.zeros((0, 3)), "weights": np.zeros(0)}, "empty particle set"),
        ({"odom_now": [0.0, np.inf, 0.0]}, "odom_now must be finite"),
        ({"odom_prev": [0.0, 0.0]}, "odom_prev must be one pose"),
        ({"params": {"sigma_xy": 0.3}}, "FilterParams"),
    ],
)
def test_step_bad_input(kwargs, match):
    args = {
        "particles": np.zeros((4, 3)),
        "weights": np.full(4, 0.25),
        "odom_prev": [0.0, 0.0, 0.0],
        "odom_now": [0.1, 0.0, 0.0],
        "ips_pose": [0.0, 0.0, 0.0],
        "params": FilterParams(),
        "rng": np.random.default_rng(0),
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        particle_filter_step(**args)
