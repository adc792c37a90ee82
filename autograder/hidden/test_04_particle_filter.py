"""Hidden tests of notebook 04 (the particle filter): ``init_particles`` (2 points),
``ips_likelihood`` (3), ``normalize_log_weights`` (2), ``effective_sample_size`` (1),
``resampling_wheel`` (3), ``low_variance_resample`` (3), ``estimate_pose`` (2) and
``particle_filter_step`` (4).

Instructors only. Loaded by path by :func:`autograder.grade.grade_notebook` with the plugin
:mod:`autograder.plugin` (fixtures ``student`` and ``ref``). Deterministic functions are
compared exactly with independent formulas written here (the Gaussian log-density up to a
constant, log-sum-exp, Kish's ESS, the weighted and circular means, the rigid odometry
displacement); stochastic ones statistically, with fixed seeds, so that the same submission
always gets the same grade: Kolmogorov-Smirnov for the initial particles, chi-square of pooled
counts against the multinomial expectation for the wheel, the count variance ``N w (1 - w)``
(which tells the wheel from systematic resampling), the bounds ``floor(N w) <= count <=
ceil(N w)`` and the unbiased mean for low-variance resampling, and two-sample z-tests of the
posterior's mean and spread against the reference over many seeds for the filter step.

The wheel's distribution tests use weights whose largest weight is exactly 1/2. With them,
Thrun's resampling wheel (``beta += uniform(0, 2 max w)``, walk while ``beta > w[index]``) draws
exactly independent, exactly multinomial indices (each step moves the pointer by a uniform
fraction of the whole wheel), so a faithful loop implementation of the lecture's wheel is not
penalised for the small bias it has with other weights.

Statistical tests reject at p < 1e-4 (about 4 sigma); tolerances follow from the sample sizes.
Each test checks one aspect, so that each plausible wrong answer loses the tests of what it gets
wrong (``tests/autograder/test_hidden_04.py`` holds the matrix):

===========================================  =====================================
wrong answer                                 tests it fails
===========================================  =====================================
seed weight ``1 / (|dyaw| + d)``             every ips_likelihood test
yaw difference not wrapped / ``|a| - pi``    ips_wrapped_yaw
likelihood instead of log-likelihood         every ips_likelihood test
normalised in linear space                   normalize_extreme
ESS without normalising                      ess
wheel: indices never N-1 (modulo N-1)        wheel_indices, wheel_multinomial_counts
wheel: returns weights                       every wheel test
wheel: systematic                            wheel_count_variance
low-variance: N random numbers               lv_count_bounds
yaw averaged arithmetically / not at all     pose_circular_yaw
unweighted mean (seed)                       pose_xy_weighted
step: resamples always                       step_predict, step_resample_policy
step: never resamples                        step_resample_policy
step: changes its inputs in place            step_predict
step: np.random instead of rng               step_posterior
===========================================  =====================================

Failure messages show one offending case at most, never the inputs in bulk.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy import stats

from labkit.filtering import FilterParams

INIT = pytest.mark.exercise("init_particles")
IPS = pytest.mark.exercise("ips_likelihood")
NORM = pytest.mark.exercise("normalize_log_weights")
ESS = pytest.mark.exercise("effective_sample_size")
WHEEL = pytest.mark.exercise("resampling_wheel")
LV = pytest.mark.exercise("low_variance_resample")
POSE = pytest.mark.exercise("estimate_pose")
STEP = pytest.mark.exercise("particle_filter_step")

TWO_PI = 2.0 * math.pi
P_MIN = 1e-4
"""Statistical tests fail below this p-value."""
Z_MAX = 4.5
"""Two-sample z-tests fail above this |z| (two-sided p about 7e-6 per statistic)."""


# ----------------------------------------------------------------------------- helpers
def _wrap(a: Any) -> np.ndarray:
    w = np.mod(np.asarray(a, dtype=np.float64) + math.pi, TWO_PI) - math.pi
    return np.where(w >= math.pi, w - TWO_PI, w)


def _array(value: Any, call: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a float64 array (of ``shape``), or fail saying what came back instead."""
    if value is None:
        pytest.fail(f"{call} returned None: did you forget the `return`?")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        pytest.fail(f"{call} returned a {type(value).__name__}, expected an array of floats")
    if shape is not None and arr.shape != shape:
        pytest.fail(f"{call} returned shape {arr.shape}, expected {shape}")
    return arr


def _scalar(value: Any, call: str) -> float:
    if value is None:
        pytest.fail(f"{call} returned None: did you forget the `return`?")
    if np.ndim(value) != 0:
        pytest.fail(f"{call} returned shape {np.shape(value)}, expected a single float")
    try:
        return float(value)
    except (TypeError, ValueError):
        pytest.fail(f"{call} returned a {type(value).__name__}, expected a float")


def _indices(value: Any, n: int, call: str) -> np.ndarray:
    """Integer indices of shape (n,) in [0, n), or fail naming what is wrong."""
    if value is None:
        pytest.fail(f"{call} returned None: did you forget the `return`?")
    arr = np.asarray(value)
    if arr.shape != (n,):
        pytest.fail(f"{call} returned shape {arr.shape}, expected ({n},): one index per draw")
    if arr.dtype.kind not in "iu":
        pytest.fail(f"{call} returned dtype {arr.dtype}, expected integer indices (int64)")
    if arr.min() < 0 or arr.max() >= n:
        pytest.fail(
            f"{call} returned index {int(arr.min() if arr.min() < 0 else arr.max())}, "
            f"outside [0, {n})"
        )
    return arr.astype(np.int64)


def _log_gauss(particles: np.ndarray, z: np.ndarray, sxy: float, syaw: float) -> np.ndarray:
    """The Gaussian IPS log-likelihood without its constant, written out per coordinate."""
    d2 = (particles[:, 0] - z[0]) ** 2 + (particles[:, 1] - z[1]) ** 2
    dyaw = _wrap(particles[:, 2] - z[2])
    return -0.5 * d2 / sxy**2 - 0.5 * dyaw**2 / syaw**2


def _assert_up_to_constant(got: np.ndarray, want: np.ndarray, call: str) -> None:
    """``got - want`` is one constant, to 1e-9 of the values' scale."""
    if not np.all(np.isfinite(got)):
        i = int(np.flatnonzero(~np.isfinite(got))[0])
        pytest.fail(f"{call}: particle {i} has log-likelihood {got[i]!r}, expected a finite value")
    d = got - want
    tol = 1e-9 * (1.0 + float(np.max(np.abs(want))))
    i = int(np.argmax(np.abs(d - d[0])))
    if abs(d[i] - d[0]) > tol:
        pytest.fail(
            f"{call}: log-likelihood differences are wrong: particle {i} minus particle 0 is "
            f"{got[i] - got[0]:.6g}, expected {want[i] - want[0]:.6g}"
        )


def _softmax(lw: np.ndarray) -> np.ndarray:
    """Normalised weights through scipy's logsumexp (another route than the reference's)."""
    from scipy.special import logsumexp

    return np.exp(lw - logsumexp(lw))


def _rigid_move(p: np.ndarray, prev: np.ndarray, now: np.ndarray) -> np.ndarray:
    """Poses moved by the odometry displacement, as a homogeneous transform per particle."""
    out = np.empty_like(p)
    for i, (x, y, th) in enumerate(p):  # plain matrices: an oracle, not a model answer
        t_prev = _se2(*prev)
        t_now = _se2(*now)
        t = _se2(x, y, th) @ np.linalg.inv(t_prev) @ t_now
        out[i] = (t[0, 2], t[1, 2], math.atan2(t[1, 0], t[0, 0]))
    out[:, 2] = _wrap(out[:, 2])
    return out


def _se2(x: float, y: float, th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def _pair(value: Any, n: int, call: str) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(value, tuple | list) or len(value) != 2:
        pytest.fail(f"{call} returned a {type(value).__name__}, expected (particles, weights)")
    p = _array(value[0], call + " particles", (n, 3))
    w = _array(value[1], call + " weights", (n,))
    return p, w


# ----------------------------------------------------------------------------- init_particles
BOXES = [(-7.5, -7.5, 7.5, 7.5), (1.0, -3.0, 4.0, 2.0), (-2.5, -1.5, 6.0, 5.5)]
"""(xmin, ymin, xmax, ymax): the seed's 15 m map, a box that a misread order would leave, the
lab room's floor."""


@INIT
@pytest.mark.points(1)
def test_init_box_and_shape(student: Any) -> None:
    """Shape (n, 3) (n = 1 too), x and y in the box, every yaw in [-pi, pi)."""
    for k, box in enumerate(BOXES):
        xmin, ymin, xmax, ymax = box
        for n in (1, 3000):
            call = f"init_particles({n}, bounds={box})"
            p = _array(student.init_particles(n, box, np.random.default_rng(40 + k)), call, (n, 3))
            inside = (p[:, 0] >= xmin) & (p[:, 0] <= xmax) & (p[:, 1] >= ymin) & (p[:, 1] <= ymax)
            if not np.all(inside):
                i = int(np.flatnonzero(~inside)[0])
                pytest.fail(
                    f"{call}: particle {i} at ({p[i, 0]:.3f}, {p[i, 1]:.3f}) is outside the box "
                    "(bounds = (xmin, ymin, xmax, ymax))"
                )
            bad = np.flatnonzero(~((p[:, 2] >= -math.pi) & (p[:, 2] < math.pi)))
            if bad.size:
                pytest.fail(f"{call}: yaw {p[bad[0], 2]:.4f} is outside [-pi, pi)")


@INIT
@pytest.mark.points(1)
def test_init_uniform_and_rng(student: Any) -> None:
    """KS tests of x, y and (wrapped) yaw against the uniform laws, no correlation, and the
    particles come from rng: the same seed gives the same set, another seed another.
    """
    n = 5000
    for k, box in enumerate(BOXES):
        xmin, ymin, xmax, ymax = box
        call = f"init_particles({n}, bounds={box})"
        p = _array(student.init_particles(n, box, np.random.default_rng(50 + k)), call, (n, 3))
        cols = [("x", p[:, 0], xmin, xmax), ("y", p[:, 1], ymin, ymax)]
        cols.append(("yaw", _wrap(p[:, 2]), -math.pi, math.pi))
        for name, col, lo, hi in cols:
            pvalue = stats.kstest(col, stats.uniform(loc=lo, scale=hi - lo).cdf).pvalue
            assert pvalue >= P_MIN, (
                f"{call}: {name} is not uniform on [{lo}, {hi}] (Kolmogorov-Smirnov p = "
                f"{pvalue:.2g}; mean {col.mean():.3f}, std {col.std():.3f})"
            )
        corr = np.corrcoef(p.T)[np.triu_indices(3, 1)]
        assert np.all(np.abs(corr) < 5.0 / math.sqrt(n)), (
            f"{call}: x, y and yaw are correlated (largest |correlation| "
            f"{np.abs(corr).max():.3f}): draw them independently"
        )
    box = BOXES[1]
    a = student.init_particles(200, box, np.random.default_rng(9))
    b = student.init_particles(200, box, np.random.default_rng(9))
    c = student.init_particles(200, box, np.random.default_rng(10))
    assert np.array_equal(np.asarray(a), np.asarray(b)), (
        "init_particles gave different particles for two generators with the same seed: draw "
        "from rng, not from np.random"
    )
    assert not np.array_equal(np.asarray(a), np.asarray(c)), (
        "init_particles gave the same particles for different seeds: it ignores rng"
    )


# ----------------------------------------------------------------------------- ips_likelihood
def _near_particles(
    rng: np.random.Generator, z: np.ndarray, n: int, yaw_spread: float
) -> np.ndarray:
    return np.column_stack(
        [
            z[0] + rng.normal(0.0, 0.8, n),
            z[1] + rng.normal(0.0, 0.8, n),
            z[2] + rng.uniform(-yaw_spread, yaw_spread, n),
        ]
    )


@IPS
@pytest.mark.points(1)
def test_ips_gaussian_differences(student: Any) -> None:
    """Differences of log-likelihoods equal the Gaussian's, for several sigmas (no yaw near
    +-pi: that is the next test).
    """
    rng = np.random.default_rng(4401)
    for sxy, syaw in [(0.3, 0.2), (0.05, 0.5), (1.5, 0.02)]:
        z = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-1.0, 1.0)])
        p = _near_particles(rng, z, 300, 1.5)
        call = f"ips_likelihood(300 particles, sigma_xy={sxy}, sigma_yaw={syaw})"
        got = _array(student.ips_likelihood(p, z, sxy, syaw), call, (300,))
        _assert_up_to_constant(got, _log_gauss(p, z, sxy, syaw), call)


@IPS
@pytest.mark.points(1)
def test_ips_wrapped_yaw(student: Any) -> None:
    """Yaw differences across +-pi, and IPS yaws in the seed lab's [-2 pi, 0): the difference is
    wrapped before it is squared.
    """
    rng = np.random.default_rng(4402)
    for z_yaw in (3.0, -3.0, -5.5, -0.4):  # -5.5 and -0.4: the seed IPS's [-2 pi, 0)
        z = np.array([1.0, -2.0, z_yaw])
        p = _near_particles(rng, z, 200, 0.6)
        p[:, 2] = _wrap(p[:, 2] + rng.choice([0.0, math.pi], 200))  # both ends of the circle
        call = f"ips_likelihood(200 particles, ips_pose yaw = {z_yaw})"
        got = _array(student.ips_likelihood(p, z, 0.3, 0.2), call, (200,))
        _assert_up_to_constant(got, _log_gauss(p, z, 0.3, 0.2), call)


@IPS
@pytest.mark.points(1)
def test_ips_perfect_particle_and_ref(student: Any, ref: Any) -> None:
    """A particle exactly at the reading gets a finite, highest value; N = 1 works; the values
    equal the reference's up to a constant; the inputs are not changed.
    """
    rng = np.random.default_rng(4403)
    z = np.array([2.0, 1.0, 0.7])
    p = np.vstack([z, _near_particles(rng, z, 50, 2.0)])
    call = "ips_likelihood(a particle exactly at the reading and 50 others)"
    result = student.ips_likelihood.call(p, z, 0.3, 0.2)
    got = _array(result.result, call, (51,))
    assert np.isfinite(got[0]), f"{call}: the perfect particle got {got[0]!r}, not a finite value"
    assert np.all(got[0] > got[1:]), f"{call}: the perfect particle is not the most likely one"
    assert np.array_equal(result.args[0], p) and np.array_equal(result.args[1], z), (
        "ips_likelihood changed its input arrays"
    )
    _assert_up_to_constant(got, ref.ips_likelihood(p, z, 0.3, 0.2), call)
    one = _array(student.ips_likelihood(p[3:4], z, 0.3, 0.2), "ips_likelihood(1 particle)", (1,))
    assert np.isfinite(one[0]), "ips_likelihood(1 particle) is not finite"


# ----------------------------------------------------------------------------- normalize
@NORM
@pytest.mark.points(1)
def test_normalize_values(student: Any) -> None:
    """Moderate log-weights (and some -inf) give exp(l) / sum(exp(l)); input unchanged."""
    rng = np.random.default_rng(4501)
    for n in (1, 7, 500):
        lw = rng.normal(-3.0, 4.0, n)
        if n > 1:
            lw[rng.permutation(n)[: max(1, n // 10)]] = -np.inf
        call = f"normalize_log_weights({n} log-weights)"
        res = student.normalize_log_weights.call(lw)
        got = _array(res.result, call, (n,))
        want = _softmax(lw)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-15), (
            f"{call}: weight {int(np.argmax(np.abs(got - want)))} is wrong "
            f"(largest error {np.nanmax(np.abs(got - want)):.3g})"
        )
        assert np.array_equal(res.args[0], lw), "normalize_log_weights changed its input array"


@NORM
@pytest.mark.points(1)
def test_normalize_extreme(student: Any) -> None:
    """Log-weights far below (-1e4) or above (+1000) zero, spread over hundreds: exp would
    underflow or overflow; in log space they are ordinary.
    """
    rng = np.random.default_rng(4502)
    for centre, spread in [(-1e4, 3.0), (-745.5, 2.0), (1000.0, 5.0), (-2e5, 300.0)]:
        lw = centre + rng.normal(0.0, spread, 300)
        call = f"normalize_log_weights(300 log-weights around {centre:g})"
        got = _array(student.normalize_log_weights(lw), call, (300,))
        want = _softmax(lw)
        assert np.all(np.isfinite(got)), f"{call} returned nan or inf: normalise in log space"
        assert np.allclose(got, want, rtol=1e-9, atol=1e-15), (
            f"{call}: largest error {np.max(np.abs(got - want)):.3g}"
        )


# ----------------------------------------------------------------------------- ESS
@ESS
@pytest.mark.points(1)
def test_ess(student: Any) -> None:
    """Kish's ESS (sum w)^2 / sum(w^2): known cases, random weights, unnormalised weights."""
    rng = np.random.default_rng(4601)
    cases = [np.full(10, 0.1), np.eye(5)[2], np.array([0.5, 0.5, 0, 0]), np.ones(6)]
    cases += [rng.dirichlet(np.full(100, 0.3)), 7.0 * rng.dirichlet(np.ones(40))]
    for w in cases:
        want = float(w.sum() ** 2 / np.sum(w**2))
        call = f"effective_sample_size(weights summing to {w.sum():g}, N = {w.size})"
        got = _scalar(student.effective_sample_size(w), call)
        assert abs(got - want) <= 1e-9 * want, f"{call} = {got!r}, expected {want!r}"


# ----------------------------------------------------------------------------- resampling
def _half_weights(rng: np.random.Generator, n: int, heavy: int) -> np.ndarray:
    """Weights with w[heavy] = 1/2 (the largest) and the other half spread at random."""
    rest = rng.dirichlet(np.full(n - 1, 5.0)) * 0.5
    rest = np.minimum(rest, 0.45)
    rest *= 0.5 / rest.sum()
    return np.insert(rest, heavy, 0.5)


def _count_matrix(fn: Any, w: np.ndarray, seeds: range, call: str) -> np.ndarray:
    return np.array(
        [
            np.bincount(_indices(fn(w, np.random.default_rng(s)), w.size, call), minlength=w.size)
            for s in seeds
        ]
    )


def _check_indices_basics(fn: Any, name: str) -> None:
    """Integer indices, shape (N,), in range; weight 0 never drawn; both ends drawable."""
    rng = np.random.default_rng(4700)
    w = rng.dirichlet(np.ones(60))
    w[[3, 17, 59]] = 0.0
    w /= w.sum()
    counts = _count_matrix(fn, w, range(20), f"{name}(60 weights)").sum(axis=0)
    assert counts[[3, 17, 59]].sum() == 0, f"{name} drew a particle of weight 0"
    for end in (0, 9):
        w = np.full(10, 0.5 / 9)
        w[end] = 0.5
        counts = _count_matrix(fn, w, range(100, 120), f"{name}(10 weights)").sum(axis=0)
        assert counts[end] > 0, (
            f"{name} never drew index {end} in 20 calls although it has half the weight "
            "(an off-by-one?)"
        )


@WHEEL
@pytest.mark.points(1)
def test_wheel_indices(student: Any) -> None:
    """N integer indices in [0, N); weight-0 particles never drawn; first and last drawable."""
    _check_indices_basics(student.resampling_wheel, "resampling_wheel")


@WHEEL
@pytest.mark.points(1)
def test_wheel_multinomial_counts(student: Any) -> None:
    """Counts pooled over many calls (1800 to 2400 draws): chi-square against the multinomial
    expectation.
    """
    rng = np.random.default_rng(4711)
    for n, heavy, calls in [(40, 0, 60), (24, 23, 100), (6, 2, 300)]:
        w = _half_weights(rng, n, heavy)
        counts = _count_matrix(
            student.resampling_wheel, w, range(5000, 5000 + calls), f"resampling_wheel({n})"
        ).sum(axis=0)
        expected = calls * n * w
        pvalue = stats.chisquare(counts, expected).pvalue
        assert pvalue >= P_MIN, (
            f"resampling_wheel({n} weights, {calls} calls): the counts do not follow the "
            f"weights (chi-square p = {pvalue:.2g}); e.g. index {heavy} of weight 0.5 was drawn "
            f"{counts[heavy]} times, expected about {expected[heavy]:.0f}"
        )


@WHEEL
@pytest.mark.points(1)
def test_wheel_count_variance(student: Any) -> None:
    """Between calls each count varies like a binomial's, N w (1 - w): the mean of
    (count - N w)^2 / (N w (1 - w)) over 120 calls and 30 indices is 1 (sd about 0.04);
    systematic resampling gives far less.
    """
    rng = np.random.default_rng(4712)
    n, calls = 30, 120
    w = _half_weights(rng, n, 4)
    c = _count_matrix(student.resampling_wheel, w, range(6000, 6000 + calls), "wheel")
    ratio = float(np.mean((c - n * w) ** 2 / (n * w * (1 - w))))
    assert 0.8 <= ratio <= 1.25, (
        f"resampling_wheel: the counts' variance between {calls} calls is {ratio:.2f} times "
        "the multinomial's N w (1 - w), expected 1: "
        + ("too regular for independent draws (systematic?)" if ratio < 1 else "too spread")
    )


@LV
@pytest.mark.points(1)
def test_lv_indices(student: Any) -> None:
    """N integer indices in [0, N); weight-0 particles never drawn; first and last drawable."""
    _check_indices_basics(student.low_variance_resample, "low_variance_resample")


@LV
@pytest.mark.points(1)
def test_lv_count_bounds(student: Any) -> None:
    """Every count within floor(N w) and ceil(N w), for random weights and many seeds; equal
    weights keep every particle once.
    """
    rng = np.random.default_rng(4801)
    for trial in range(12):
        n = int(rng.integers(2, 300))
        w = rng.dirichlet(np.full(n, rng.choice([0.2, 1.0, 5.0])))
        lo, hi = np.floor(n * w + 1e-9), np.ceil(n * w - 1e-9)
        for s in range(8):
            idx = _indices(
                student.low_variance_resample(w, np.random.default_rng(100 * trial + s)),
                n,
                f"low_variance_resample({n} weights)",
            )
            c = np.bincount(idx, minlength=n)
            bad = np.flatnonzero((c < lo) | (c > hi))
            if bad.size:
                i = int(bad[0])
                pytest.fail(
                    f"low_variance_resample({n} weights): index {i} drawn {c[i]} times, "
                    f"expected {lo[i]:.0f} to {hi[i]:.0f} (N w = {n * w[i]:.3f})"
                )
    for n in (1, 13, 256):
        idx = student.low_variance_resample(np.full(n, 1.0 / n), np.random.default_rng(n))
        idx = _indices(idx, n, f"low_variance_resample({n} equal weights)")
        assert np.array_equal(np.sort(idx), np.arange(n)), (
            f"low_variance_resample({n} equal weights) did not keep every particle once"
        )


@LV
@pytest.mark.points(1)
def test_lv_unbiased(student: Any) -> None:
    """Mean counts over 150 calls equal N w (a z-test with the counts' own spread: at most 1/4
    for systematic resampling, none at all when r is fixed); weights that do not sum to 1 work
    the same.
    """
    rng = np.random.default_rng(4802)
    calls = 150
    for scale in (1.0, 40.0):
        w = rng.dirichlet(np.ones(9)) * scale
        counts = _count_matrix(
            student.low_variance_resample, w, range(7000, 7000 + calls), "low_variance_resample"
        )
        mean = counts.mean(axis=0)
        want = w.size * w / w.sum()
        tol = Z_MAX * counts.std(axis=0, ddof=1) / math.sqrt(calls) + 1e-9
        i = int(np.argmax(np.abs(mean - want) - tol))
        assert abs(mean[i] - want[i]) <= tol[i], (
            f"low_variance_resample(9 weights summing to {w.sum():g}): index {i} is drawn "
            f"{mean[i]:.3f} times on average over {calls} calls, expected N w = {want[i]:.3f}"
        )


# ----------------------------------------------------------------------------- estimate_pose
@POSE
@pytest.mark.points(1)
def test_pose_xy_weighted(student: Any) -> None:
    """X and y are the weighted means (weights normalised or not); inputs unchanged."""
    rng = np.random.default_rng(4901)
    for n, scale in [(1, 1.0), (50, 1.0), (400, 25.0)]:
        p = np.column_stack(
            [rng.normal(3, 2, n), rng.normal(-1, 2, n), rng.uniform(-math.pi, math.pi, n)]
        )
        w = rng.dirichlet(np.full(n, 0.5)) * scale
        res = student.estimate_pose.call(p, w)
        got = _array(res.result, f"estimate_pose({n} particles)")
        if got.ndim != 1 or got.size < 2:
            pytest.fail(f"estimate_pose returned shape {got.shape}, expected (3,)")
        want = (w @ p[:, :2]) / w.sum()
        assert np.allclose(got[:2], want, rtol=0, atol=1e-9), (
            f"estimate_pose({n} particles): (x, y) = ({got[0]:.4f}, {got[1]:.4f}), expected "
            f"the weighted mean ({want[0]:.4f}, {want[1]:.4f})"
        )
        assert np.array_equal(res.args[0], p) and np.array_equal(res.args[1], w), (
            "estimate_pose changed its input arrays"
        )


@POSE
@pytest.mark.points(1)
def test_pose_circular_yaw(student: Any) -> None:
    """The yaw is the circular mean, also for clouds straddling +-pi; shape (3,)."""
    rng = np.random.default_rng(4902)
    for centre in (math.pi - 0.05, -math.pi + 0.2, 0.4, -2.0, math.pi / 2):
        n = 200
        yaw = _wrap(centre + rng.normal(0, 0.3, n))
        p = np.column_stack([rng.normal(0, 1, n), rng.normal(0, 1, n), yaw])
        w = rng.dirichlet(np.ones(n))
        got = _array(student.estimate_pose(p, w), "estimate_pose", (3,))
        want = math.atan2(float(w @ np.sin(yaw)), float(w @ np.cos(yaw)))
        err = abs(float(_wrap(got[2] - want)))
        assert err <= 1e-9, (
            f"estimate_pose(a cloud of yaws around {centre:.3f}): yaw {got[2]:.4f}, expected the "
            f"circular mean {want:.4f}"
        )


# ----------------------------------------------------------------------------- filter step
def _cloud(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack(
        [rng.normal(1.0, 0.4, n), rng.normal(2.0, 0.4, n), _wrap(rng.normal(3.0, 0.3, n))]
    )


ODOM_STEPS = [
    (np.array([0.0, 0.0, 0.0]), np.array([0.3, 0.02, 0.1])),
    (
        np.array([2.0, -1.0, 2.8]),
        np.array([2.0 + 0.2 * math.cos(2.8), -1.0 + 0.2 * math.sin(2.8), -3.0]),
    ),
    (np.array([-1.0, 4.0, -1.0]), np.array([-0.9, 3.7, -0.4])),
]
"""Forward odometry steps (odom_prev, odom_now); the second one turns across +-pi."""


@STEP
@pytest.mark.points(1)
def test_step_predict(student: Any) -> None:
    """Alphas 0 and a vague reading (ESS stays near N): the particles move by the rigid
    odometry displacement in their own frames, in order; weights = normalise(w * likelihood);
    the inputs are not changed.
    """
    rng = np.random.default_rng(5001)
    params = FilterParams(alphas=(0.0, 0.0, 0.0, 0.0), sigma_xy=50.0, sigma_yaw=50.0)
    for prev, now in ODOM_STEPS:
        n = 40
        p0 = _cloud(rng, n)
        w0 = rng.dirichlet(np.full(n, 20.0))
        z = np.array([1.2, 2.1, 3.1])
        call = "particle_filter_step(40 particles, alphas 0, sigmas 50)"
        res = student.particle_filter_step.call(p0, w0, prev, now, z, params, rng)
        p, w = _pair(res.result, n, call)
        want = _rigid_move(p0, prev, now)
        err = np.abs(p - want)
        err[:, 2] = np.abs(_wrap(p[:, 2] - want[:, 2]))
        if not np.all(err <= 1e-7):
            i = int(np.argmax(err.max(axis=1)))
            pytest.fail(
                f"{call}: particle {i} is at {np.round(p[i], 4).tolist()}, expected "
                f"{np.round(want[i], 4).tolist()} (moved by the odometry in its own frame, no "
                "resampling while the ESS is high)"
            )
        want_w = _softmax(np.log(w0) + _log_gauss(want, z, 50.0, 50.0))
        assert np.allclose(w, want_w, rtol=1e-7, atol=1e-12), (
            f"{call}: the weights are not normalise(log(weights) + log-likelihood): largest "
            f"error {np.max(np.abs(w - want_w)):.3g}"
        )
        for k, (name, before) in enumerate(
            [
                ("particles", p0),
                ("weights", w0),
                ("odom_prev", prev),
                ("odom_now", now),
                ("ips_pose", z),
            ]
        ):
            assert np.array_equal(res.args[k], before), (
                f"particle_filter_step changed its {name} argument in place"
            )


@STEP
@pytest.mark.points(1)
def test_step_resample_policy(student: Any) -> None:
    """Resample exactly when the ESS after weighting is below resample_threshold * N (then
    weights 1 / N and particles drawn from the moved set); no reading: predict only.
    """
    rng = np.random.default_rng(5002)
    zero = (0.0, 0.0, 0.0, 0.0)
    prev, now = ODOM_STEPS[0]
    n = 60
    for sxy, threshold, resampler in [
        (0.05, 0.5, "low_variance"),
        (0.05, 0.5, "wheel"),
        (0.6, 0.9, "low_variance"),
        (0.6, 0.1, "wheel"),
        (2.0, 0.5, "low_variance"),
        (0.25, 0.3, "wheel"),
    ]:
        p0 = _cloud(rng, n)
        w0 = rng.dirichlet(np.full(n, 10.0))
        z = np.array([1.3, 2.0, 3.05])
        params = FilterParams(
            alphas=zero,
            sigma_xy=sxy,
            sigma_yaw=0.3,
            resample_threshold=threshold,
            resampler=resampler,
        )
        moved = _rigid_move(p0, prev, now)
        w_new = _softmax(np.log(w0) + _log_gauss(moved, z, sxy, 0.3))
        ess = 1.0 / np.sum(w_new**2)
        if abs(ess - threshold * n) < 1.0:
            raise AssertionError("test case too close to the threshold; choose another")
        should = ess < threshold * n
        call = (
            f"particle_filter_step(N = {n}, ESS after weighting {ess:.1f}, resample_threshold "
            f"{threshold}, resampler {resampler!r})"
        )
        p, w = _pair(
            student.particle_filter_step(p0, w0, prev, now, z, params, np.random.default_rng(7)),
            n,
            call,
        )
        uniform = np.allclose(w, 1.0 / n, rtol=0, atol=1e-12)
        from_moved = all(np.any(np.all(np.abs(moved - row) <= 1e-7, axis=1)) for row in p)
        same_order = np.allclose(p, moved, rtol=0, atol=1e-7)
        if should:
            assert uniform and from_moved, (
                f"{call}: expected resampling (ESS < {threshold * n:.1f}): particles drawn from "
                "the moved ones, every weight 1 / N"
            )
        else:
            assert same_order and np.allclose(w, w_new, rtol=1e-7, atol=1e-12), (
                f"{call}: expected no resampling (ESS >= {threshold * n:.1f}): the moved "
                "particles in order, with their new weights"
            )
    p0, w0 = _cloud(rng, n), rng.dirichlet(np.ones(n))
    call = "particle_filter_step(..., ips_pose=None, ...)"
    p, w = _pair(
        student.particle_filter_step(
            p0, w0, prev, now, None, FilterParams(alphas=zero), np.random.default_rng(8)
        ),
        n,
        call,
    )
    assert np.allclose(p, _rigid_move(p0, prev, now), rtol=0, atol=1e-7), (
        f"{call}: without a reading, only predict (no resampling)"
    )
    assert np.allclose(w, w0 / w0.sum(), rtol=1e-9, atol=1e-12), (
        f"{call}: without a reading the weights stay as they were (normalised)"
    )


def _posterior_stats(result: Any, n: int, call: str) -> np.ndarray:
    """Weighted mean and variance of x, y and yaw (about the circular mean) of one step."""
    p, w = _pair(result, n, call)
    if not (np.all(np.isfinite(w)) and np.all(w >= 0) and abs(w.sum() - 1.0) < 1e-9):
        pytest.fail(f"{call}: the weights are not finite, non-negative and summing to 1")
    yaw_mean = math.atan2(float(w @ np.sin(p[:, 2])), float(w @ np.cos(p[:, 2])))
    dyaw = _wrap(p[:, 2] - yaw_mean)
    mx, my = float(w @ p[:, 0]), float(w @ p[:, 1])
    return np.array(
        [
            mx,
            my,
            yaw_mean,
            float(w @ (p[:, 0] - mx) ** 2),
            float(w @ (p[:, 1] - my) ** 2),
            float(w @ dyaw**2),
        ]
    )


@STEP
@pytest.mark.points(2)
def test_step_posterior(student: Any, ref: Any) -> None:
    """The posterior of one noisy step (default alphas, IPS 0.3 m / 0.2 rad), over 200 seeds:
    the mean and the spread of x, y and yaw agree with the reference's (two-sample z-tests),
    with either resampler; and the same seed gives the same result.
    """
    rng = np.random.default_rng(5003)
    n, runs = 40, 200
    p0 = _cloud(rng, n)
    w0 = rng.dirichlet(np.full(n, 5.0))
    prev, now = ODOM_STEPS[1]  # a step whose headings cross +-pi
    z = np.array([1.1, 2.1, -3.05])
    names = ["mean x", "mean y", "mean yaw", "var x", "var y", "var yaw"]
    for resampler, threshold in [("low_variance", 0.5), ("wheel", 1.0)]:
        params = FilterParams(resampler=resampler, resample_threshold=threshold)
        call = f"particle_filter_step(40 particles, resampler {resampler!r})"
        mine = np.array(
            [
                _posterior_stats(
                    student.particle_filter_step(
                        p0, w0, prev, now, z, params, np.random.default_rng(s)
                    ),
                    n,
                    call,
                )
                for s in range(runs)
            ]
        )
        theirs = np.array(
            [
                _posterior_stats(
                    ref.particle_filter_step(
                        p0, w0, prev, now, z, params, np.random.default_rng(10_000 + s)
                    ),
                    n,
                    "ref",
                )
                for s in range(runs)
            ]
        )
        mine[:, 2] = _wrap(mine[:, 2] - z[2])  # yaw means relative to the reading: no wrap
        theirs[:, 2] = _wrap(theirs[:, 2] - z[2])
        se = np.sqrt(mine.var(axis=0, ddof=1) / runs + theirs.var(axis=0, ddof=1) / runs)
        zs = (mine.mean(axis=0) - theirs.mean(axis=0)) / np.maximum(se, 1e-12)
        k = int(np.argmax(np.abs(zs)))
        assert abs(zs[k]) <= Z_MAX, (
            f"{call}: the posterior's {names[k]} is {mine[:, k].mean():.4f} on average over "
            f"{runs} seeds, the reference's {theirs[:, k].mean():.4f} (z = {zs[k]:.1f})"
        )
    params = FilterParams()
    a = student.particle_filter_step(p0, w0, prev, now, z, params, np.random.default_rng(3))
    b = student.particle_filter_step(p0, w0, prev, now, z, params, np.random.default_rng(3))
    assert all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b, strict=True)), (
        "particle_filter_step gave different results for two generators with the same seed: "
        "draw every random number from rng (the motion noise and the resampling)"
    )
