"""Hidden tests of notebook 04 (the particle filter).

Points: ``init_particles`` 2 (box 0.5, uniform 1, bad input 0.5), ``ips_likelihood`` 3
(differences 1, wrapped 1, perfect particle 0.5, bad input 0.5), ``normalize_log_weights`` 2
(values 0.5, extreme 1, bad input 0.5), ``effective_sample_size`` 1 (0.5 and bad input 0.5),
``resampling_wheel`` 3 (indices 0.5, multinomial 1, count variance 0.5, random start 0.5, bad
input 0.5), ``low_variance_resample`` 3 (indices 0.5, bounds 1, unbiased 1, bad input 0.5),
``estimate_pose`` 2 (x, y 0.5, circular yaw 1, bad input 0.5) and ``particle_filter_step`` 4
(predict 1, resampling policy 1, posterior 1.5, bad input 0.5). The tests of the wheel's random
start and of bad input came with issue 14 (a wheel that always started at particle 0 kept full
marks; every promise of a stub's docstring graded); their points were taken from the tests of
shapes and indices and, for the step, from the posterior test.

Instructors only. Loaded by path by :func:`autograder.grade.grade_notebook` with the plugin
:mod:`autograder.plugin` (fixtures ``student``, ``ref`` and ``given``). Deterministic functions
are compared exactly with independent formulas written here (log-sum-exp, Kish's ESS, the
weighted and circular means). The dependent ones (``ips_likelihood`` uses ``wrap_angle``, the
step uses every helper) expect what :mod:`autograder.carry_forward`'s compositions give with
``given``'s helpers: the reference's first, then the student's own, so that one wrong helper
costs only its own points (the compositions with the reference's helpers are tested against the
reference in ``tests/autograder/test_carry_forward.py``). Stochastic ones statistically, with
fixed seeds, so that the same submission always gets the same grade: Kolmogorov-Smirnov for the
initial particles, chi-square of pooled counts against the multinomial expectation for the
wheel, the count variance ``N w (1 - w)`` (which tells the wheel from systematic resampling),
the bounds ``floor(N w) <= count <= ceil(N w)`` and the unbiased mean for low-variance
resampling, and two-sample z-tests of the posterior's mean and spread against the reference over
many seeds for the filter step.

The wheel's distribution tests use weights whose largest weight is exactly 1/2. With them,
Thrun's resampling wheel (``beta += uniform(0, 2 max w)``, walk while ``beta > w[index]``) draws
exactly independent, exactly multinomial indices (each step moves the pointer by a uniform
fraction of the whole wheel), so a faithful loop implementation of the lecture's wheel is not
penalised for the small bias it has with other weights.

The wheel's start is tested with equal weights, where a random start makes every particle
equally likely to be drawn first and equally often (by symmetry, for Thrun's loop with a random
starting particle too, and for ``rng.choice``), and where a walk that always starts at particle 0
draws particle 0 first and only about 0.65 times as often as the others. The order of the wheel's
output ("in the order the wheel meets them") is not graded: the kit accepts Thrun's loop, which
goes round the wheel many times, and ``rng.choice``.

Statistical tests reject at p < 1e-4 (about 4 sigma); tolerances follow from the sample sizes.
Each test checks one aspect, so that each plausible wrong answer loses the tests of what it gets
wrong (``tests/autograder/test_hidden_04.py`` holds the matrix):

===========================================  =====================================
wrong answer                                 tests it fails
===========================================  =====================================
seed weight ``1 / (|dyaw| + d)``             every ips_likelihood test (but bad_input if checked)
yaw difference not wrapped / ``|a| - pi``    ips_wrapped_yaw
likelihood instead of log-likelihood         every ips_likelihood test (but bad_input if checked)
normalised in linear space                   normalize_extreme
ESS without normalising                      ess
wheel: indices never N-1 (modulo N-1)        wheel_indices, _multinomial_counts, _random_start
wheel: returns weights                       every wheel test but bad_input
wheel: systematic (starts in particle 0)     wheel_count_variance, wheel_random_start
wheel: always starts at particle 0           wheel_random_start
wheel: its walk starts at position 0         wheel_random_start
wheel: weights not normalised                wheel_multinomial_counts
wheel: constant steps of max w               wheel_multinomial_counts, _count_variance
low-variance: N random numbers               lv_count_bounds, lv_indices (not ascending)
low-variance: a fixed offset r               lv_unbiased
low-variance: indices not ascending          lv_indices
init: one pose for all / x and y one draw    init_uniform_and_rng
log of the density (-inf far away)           ips_perfect_particle_and_ref
yaw averaged arithmetically / not at all     pose_circular_yaw
yaw in [0, 2 pi)                             pose_circular_yaw
unweighted mean (seed)                       pose_xy_weighted
step: resamples always                       step_predict, step_resample_policy
step: never resamples                        step_resample_policy
step: changes its inputs in place            step_predict
step: np.random instead of rng               step_posterior
no input checks at all                       the function's bad_input test
===========================================  =====================================

Failure messages show one offending case at most, never the inputs in bulk.

One file per notebook, whatever its length: the grader runs one hidden test file per notebook,
``autograder/hidden/test_<notebook>.py`` (:func:`autograder.grade.hidden_test_file`); the helpers
every notebook's tests share live in :mod:`autograder.hidden._common`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy import stats

from autograder import carry_forward as cf
from autograder.hidden._common import (
    HINT,
    MISTAKE,
    NOISELESS,
    P_MIN,
    Z_MAX,
    Refusal,
    as_array,
    as_scalar,
    assert_headings_wrapped,
    assert_independent,
    assert_refuses,
    assert_same_moments,
    assert_same_particles,
    assert_seeded,
    assert_uniform,
    moved_without_noise,
    pose_moments,
    wrap,
)
from labkit.filtering import FilterParams

INIT = pytest.mark.exercise("init_particles")
IPS = pytest.mark.exercise("ips_likelihood")
NORM = pytest.mark.exercise("normalize_log_weights")
ESS = pytest.mark.exercise("effective_sample_size")
WHEEL = pytest.mark.exercise("resampling_wheel")
LV = pytest.mark.exercise("low_variance_resample")
POSE = pytest.mark.exercise("estimate_pose")
STEP = pytest.mark.exercise("particle_filter_step")


# ----------------------------------------------------------------------------- helpers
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


def _se2(x: float, y: float, th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def _pair(value: Any, n: int, call: str) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(value, tuple | list) or len(value) != 2:
        pytest.fail(f"{call} returned a {type(value).__name__}, expected (particles, weights)")
    p = as_array(value[0], call + " particles", (n, 3))
    w = as_array(value[1], call + " weights", (n,))
    return p, w


# ----------------------------------------------------------------------------- init_particles
BOXES = [(-7.5, -7.5, 7.5, 7.5), (1.0, -3.0, 4.0, 2.0), (-2.5, -1.5, 6.0, 5.5)]
"""(xmin, ymin, xmax, ymax): the seed's 15 m map, a box that a misread order would leave, the
lab room's floor."""


@INIT
@pytest.mark.points(0.5)
@MISTAKE("bounds read as (xmin, xmax, ymin, ymax), or yaw drawn in [0, 2 pi)")
@HINT("bounds is (xmin, ymin, xmax, ymax); draw the yaw in [-pi, pi).")
def test_init_box_and_shape(student: Any) -> None:
    """N particles (N = 1 too) as float64 (N, 3), x and y in the box, every yaw in [-pi, pi)."""
    for k, box in enumerate(BOXES):
        xmin, ymin, xmax, ymax = box
        for n in (1, 3000):
            call = f"init_particles({n}, bounds={box})"
            value = student.init_particles(n, box, np.random.default_rng(40 + k))
            p = as_array(value, call, (n, 3))
            if not (isinstance(value, np.ndarray) and value.dtype == np.float64):
                pytest.fail(f"{call} returned {type(value).__name__}, expected a float64 array")
            inside = (p[:, 0] >= xmin) & (p[:, 0] <= xmax) & (p[:, 1] >= ymin) & (p[:, 1] <= ymax)
            if not np.all(inside):
                i = int(np.flatnonzero(~inside)[0])
                pytest.fail(
                    f"{call}: particle {i} at ({p[i, 0]:.3f}, {p[i, 1]:.3f}) is outside the box "
                    "(bounds = (xmin, ymin, xmax, ymax))"
                )
            assert_headings_wrapped(p, call, "yaw")


@INIT
@pytest.mark.points(1)
@MISTAKE("particles not drawn independently and uniformly from rng")
@HINT("Draw x, y and yaw independently and uniformly, every number from the rng argument.")
def test_init_uniform_and_rng(student: Any) -> None:
    """X, y and yaw are uniform and independent, drawn from rng (same seed, same particles)."""
    # Kolmogorov-Smirnov tests against the uniform laws, correlations, seeds
    n = 5000
    for k, box in enumerate(BOXES):
        xmin, ymin, xmax, ymax = box
        call = f"init_particles({n}, bounds={box})"
        p = as_array(student.init_particles(n, box, np.random.default_rng(50 + k)), call, (n, 3))
        assert_uniform(p[:, 0], xmin, xmax, f"{call}: x")
        assert_uniform(p[:, 1], ymin, ymax, f"{call}: y")
        assert_uniform(wrap(p[:, 2]), -math.pi, math.pi, f"{call}: yaw")
        assert_independent(p, call, "x, y and yaw")
    box = BOXES[1]
    assert_seeded(student.init_particles, (200, box), "init_particles", "particles", (9, 10))


@INIT
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check that n is an integer >= 1 and bounds four finite numbers, xmin < xmax, ymin < ymax.")
def test_init_bad_input(student: Any) -> None:
    """A count that is not an integer >= 1, or a box that is not a box, raises ValueError."""
    box, g = BOXES[1], np.random.default_rng(0)
    cases: list[Refusal] = [
        ("n = 0", (0, box, g), ""),
        ("n = -5", (-5, box, g), ""),
        ("n = 2.5", (2.5, box, g), ""),
        ("xmin > xmax", (10, (4.0, -3.0, 1.0, 2.0), g), ""),
        ("ymin = ymax", (10, (1.0, 2.0, 4.0, 2.0), g), ""),
        ("a box with nan", (10, (1.0, math.nan, 4.0, 2.0), g), ""),
        ("a box of 3 numbers", (10, (1.0, -3.0, 4.0), g), ""),
    ]
    assert_refuses(student.init_particles, "init_particles", cases)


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
@MISTAKE("not a Gaussian log-likelihood (the seed's 1 / (|dyaw| + d), or sigma instead of sigma^2)")
@HINT("log p = -(dx^2 + dy^2) / (2 sigma_xy^2) - dyaw^2 / (2 sigma_yaw^2) + a constant.")
def test_ips_gaussian_differences(student: Any, given: Any) -> None:
    """Log-likelihoods differ between particles as the Gaussian's do, for several sigmas."""
    # no yaw near +-pi: that is the next test
    rng = np.random.default_rng(4401)
    for sxy, syaw in [(0.3, 0.2), (0.05, 0.5), (1.5, 0.02)]:
        z = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-1.0, 1.0)])
        p = _near_particles(rng, z, 300, 1.5)
        call = f"ips_likelihood(300 particles, sigma_xy={sxy}, sigma_yaw={syaw})"
        got = as_array(student.ips_likelihood(p, z, sxy, syaw), call, (300,))
        _assert_up_to_constant(got, cf.ips_likelihood(given, p, z, sxy, syaw), call)


@IPS
@pytest.mark.points(1)
@MISTAKE("yaw difference not wrapped")
@HINT("Wrap the yaw difference to [-pi, pi) before squaring it: 3.1 and -3.1 rad are close.")
def test_ips_wrapped_yaw(student: Any, given: Any) -> None:
    """The yaw difference is wrapped before it is squared, also for readings in [-2 pi, 0)."""
    rng = np.random.default_rng(4402)
    for z_yaw in (3.0, -3.0, -5.5, -0.4):  # -5.5 and -0.4: the seed IPS's [-2 pi, 0)
        z = np.array([1.0, -2.0, z_yaw])
        p = _near_particles(rng, z, 200, 0.6)
        p[:, 2] = wrap(p[:, 2] + rng.choice([0.0, math.pi], 200))  # both ends of the circle
        call = f"ips_likelihood(200 particles, ips_pose yaw = {z_yaw})"
        got = as_array(student.ips_likelihood(p, z, 0.3, 0.2), call, (200,))
        # the Gaussian with the yaw wrapped by given.wrap_angle (error carried forward)
        _assert_up_to_constant(got, cf.ips_likelihood(given, p, z, 0.3, 0.2), call)


@IPS
@pytest.mark.points(0.5)
@MISTAKE("the likelihood computed and then logged: -inf or a division by zero")
@HINT("Compute the log-likelihood directly, never log(exp(...)): far particles stay finite.")
def test_ips_perfect_particle_and_ref(student: Any, given: Any) -> None:
    """Every value is finite, the perfect particle's highest, far particles' too; inputs kept."""
    # N = 1 works; the values equal the reference's up to a constant
    rng = np.random.default_rng(4403)
    z = np.array([2.0, 1.0, 0.7])
    far = z + np.array([[60.0, 0.0, 0.0], [-45.0, 80.0, 3.0], [0.0, -500.0, -2.0]])
    p = np.vstack([z, _near_particles(rng, z, 50, 2.0), far])
    call = "ips_likelihood(a particle exactly at the reading, 50 others and 3 far away)"
    result = student.ips_likelihood.call(p, z, 0.3, 0.2)
    got = as_array(result.result, call, (54,))
    assert np.isfinite(got[0]), f"{call}: the perfect particle got {got[0]!r}, not a finite value"
    assert np.all(got[0] > got[1:]), f"{call}: the perfect particle is not the most likely one"
    assert np.array_equal(result.args[0], p) and np.array_equal(result.args[1], z), (
        "ips_likelihood changed its input arrays"
    )
    want = cf.ips_likelihood(given, p, z, 0.3, 0.2)
    _assert_up_to_constant(got[:51], want[:51], call)  # the tolerance scales with the values:
    _assert_up_to_constant(got[[0, 51, 52, 53]], want[[0, 51, 52, 53]], call)  # far ones apart
    one = as_array(student.ips_likelihood(p[3:4], z, 0.3, 0.2), "ips_likelihood(1 particle)", (1,))
    assert np.isfinite(one[0]), "ips_likelihood(1 particle) is not finite"


@IPS
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check particles (N, 3), ips_pose (3,) and that both sigmas are > 0; name the bad one.")
def test_ips_bad_input(student: Any) -> None:
    """Bad particles, a bad reading or a sigma that is not > 0 raise ValueError naming them."""
    p, z = np.zeros((5, 3)), np.array([1.0, 2.0, 0.5])
    cases: list[Refusal] = [
        ("particles of shape (5, 2)", (np.zeros((5, 2)), z, 0.3, 0.2), "particles"),
        ("no particles (shape (0, 3))", (np.zeros((0, 3)), z, 0.3, 0.2), "particles"),
        ("a particle with nan", (np.array([[0.0, math.nan, 0.0]]), z, 0.3, 0.2), "particles"),
        ("ips_pose of shape (2,)", (p, z[:2].copy(), 0.3, 0.2), "ips_pose"),
        ("ips_pose with inf", (p, np.array([1.0, math.inf, 0.0]), 0.3, 0.2), "ips_pose"),
        ("sigma_xy = 0", (p, z, 0.0, 0.2), "sigma_xy"),
        ("sigma_yaw = -0.2", (p, z, 0.3, -0.2), "sigma_yaw"),
        ("sigma_xy = nan", (p, z, math.nan, 0.2), "sigma_xy"),
    ]
    assert_refuses(student.ips_likelihood, "ips_likelihood", cases)


# ----------------------------------------------------------------------------- normalize
@NORM
@pytest.mark.points(0.5)
@HINT("w_i = exp(l_i) / sum_j exp(l_j); a log-weight of -inf is a weight of 0.")
def test_normalize_values(student: Any) -> None:
    """Log-weights (some -inf) give exp(l) / sum(exp(l)); the input is not changed."""
    rng = np.random.default_rng(4501)
    for n in (1, 7, 500):
        lw = rng.normal(-3.0, 4.0, n)
        if n > 1:
            lw[rng.permutation(n)[: max(1, n // 10)]] = -np.inf
        call = f"normalize_log_weights({n} log-weights)"
        res = student.normalize_log_weights.call(lw)
        got = as_array(res.result, call, (n,))
        want = _softmax(lw)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-15), (
            f"{call}: weight {int(np.argmax(np.abs(got - want)))} is wrong "
            f"(largest error {np.nanmax(np.abs(got - want)):.3g})"
        )
        assert np.array_equal(res.args[0], lw), "normalize_log_weights changed its input array"


@NORM
@pytest.mark.points(1)
@MISTAKE("normalised in linear space: exp underflows to 0 (or overflows)")
@HINT("Subtract the largest log-weight before exp (log-sum-exp): the largest term becomes 1.")
def test_normalize_extreme(student: Any) -> None:
    """Log-weights far below or above zero give proper weights, not nan: normalised in log space."""
    rng = np.random.default_rng(4502)
    for centre, spread in [(-1e4, 3.0), (-745.5, 2.0), (1000.0, 5.0), (-2e5, 300.0)]:
        lw = centre + rng.normal(0.0, spread, 300)
        call = f"normalize_log_weights(300 log-weights around {centre:g})"
        got = as_array(student.normalize_log_weights(lw), call, (300,))
        want = _softmax(lw)
        assert np.all(np.isfinite(got)), f"{call} returned nan or inf: normalise in log space"
        assert np.allclose(got, want, rtol=1e-9, atol=1e-15), (
            f"{call}: largest error {np.max(np.abs(got - want)):.3g}"
        )


@NORM
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Refuse an empty or 2-D input, nan, +inf, and all -inf (no particle has any weight).")
def test_normalize_bad_input(student: Any) -> None:
    """Empty or 2-D log-weights, nan, +inf or all -inf raise ValueError."""
    cases: list[Refusal] = [
        ("no log-weights", (np.zeros(0),), ""),
        ("log-weights of shape (2, 3)", (np.zeros((2, 3)),), ""),
        ("a nan log-weight", (np.array([-1.0, math.nan, -2.0]),), ""),
        ("a log-weight of +inf", (np.array([-1.0, math.inf, -2.0]),), ""),
        ("all -inf", (np.full(4, -math.inf),), ""),
    ]
    assert_refuses(student.normalize_log_weights, "normalize_log_weights", cases)


# ----------------------------------------------------------------------------- ESS
@ESS
@pytest.mark.points(0.5)
@MISTAKE("ESS computed without normalising the weights")
@HINT("Normalise first: with w / sum(w), 1 / sum(w^2) is (sum w)^2 / sum(w^2).")
def test_ess(student: Any) -> None:
    """Kish's ESS 1 / sum(w^2) of the normalised weights, for weights normalised or not."""
    rng = np.random.default_rng(4601)
    cases = [np.full(10, 0.1), np.eye(5)[2], np.array([0.5, 0.5, 0, 0]), np.ones(6)]
    cases += [rng.dirichlet(np.full(100, 0.3)), 7.0 * rng.dirichlet(np.ones(40))]
    for w in cases:
        want = float(w.sum() ** 2 / np.sum(w**2))
        call = f"effective_sample_size(weights summing to {w.sum():g}, N = {w.size})"
        got = as_scalar(student.effective_sample_size(w), call)
        assert abs(got - want) <= 1e-9 * want, f"{call} = {got!r}, expected {want!r}"


def _weight_refusals() -> list[Refusal]:
    """Weights every function of them refuses (any ValueError message will do)."""
    return [
        ("no weights", (np.zeros(0),), ""),
        ("weights of shape (2, 3)", (np.full((2, 3), 1 / 6),), ""),
        ("a negative weight", (np.array([0.5, -0.1, 0.6]),), ""),
        ("a nan weight", (np.array([0.5, math.nan, 0.5]),), ""),
        ("an infinite weight", (np.array([0.5, math.inf, 0.5]),), ""),
        ("all weights zero", (np.zeros(4),), ""),
    ]


@ESS
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Refuse empty, 2-D, non-finite, negative or all-zero weights with a ValueError.")
def test_ess_bad_input(student: Any) -> None:
    """Empty, 2-D, non-finite, negative or all-zero weights raise ValueError."""
    assert_refuses(student.effective_sample_size, "effective_sample_size", _weight_refusals())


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


def _check_indices_basics(fn: Any, name: str, ascending: bool = False) -> None:
    """Integer indices, shape (N,), in range; weight 0 never drawn; both ends drawable.

    With ``ascending``, every call's indices are in ascending order too.
    """
    rng = np.random.default_rng(4700)
    w = rng.dirichlet(np.ones(60))
    w[[3, 17, 59]] = 0.0
    w /= w.sum()
    counts = _count_matrix(fn, w, range(20), f"{name}(60 weights)").sum(axis=0)
    assert counts[[3, 17, 59]].sum() == 0, f"{name} drew a particle of weight 0"
    if ascending:
        idx = _indices(fn(w, np.random.default_rng(20)), 60, f"{name}(60 weights)")
        assert np.all(np.diff(idx) >= 0), (
            f"{name}(60 weights) returned indices that are not in ascending order: the pointers "
            "r + k / N are ascending, and so are the particles under them"
        )
    for end in (0, 9):
        w = np.full(10, 0.5 / 9)
        w[end] = 0.5
        counts = _count_matrix(fn, w, range(100, 120), f"{name}(10 weights)").sum(axis=0)
        assert counts[end] > 0, (
            f"{name} never drew index {end} in 20 calls although it has half the weight "
            "(an off-by-one?)"
        )


@WHEEL
@pytest.mark.points(0.5)
@MISTAKE("an off-by-one: the last particle never drawn (index modulo N - 1)")
@HINT("Indices run from 0 to N - 1: when the walk passes particle N - 1 it comes back to 0.")
def test_wheel_indices(student: Any) -> None:
    """N integer indices in [0, N); weight-0 particles never drawn; first and last drawable."""
    _check_indices_basics(student.resampling_wheel, "resampling_wheel")


@WHEEL
@pytest.mark.points(1)
@MISTAKE("draws that do not follow the weights (steps not random, or weights not normalised)")
@HINT("Step by a random amount each time, and normalise the weights (or scale the wheel).")
def test_wheel_multinomial_counts(student: Any) -> None:
    """Over many calls each particle is drawn in proportion to its weight, normalised or not."""
    # counts pooled over 1800 to 2400 draws, chi-square against the multinomial expectation
    rng = np.random.default_rng(4711)
    cases = [(40, 0, 60, 1.0), (24, 23, 100, 1.0), (6, 2, 300, 1.0), (12, 5, 150, 40.0)]
    for n, heavy, calls, scale in cases:  # the last one: weights summing to 40
        w = _half_weights(rng, n, heavy)
        counts = _count_matrix(
            student.resampling_wheel, w * scale, range(5000, 5000 + calls), f"resampling_wheel({n})"
        ).sum(axis=0)
        expected = calls * n * w
        pvalue = stats.chisquare(counts, expected).pvalue
        assert pvalue >= P_MIN, (
            f"resampling_wheel({n} weights summing to {scale:g}, {calls} calls): the counts do "
            "not follow the "
            f"weights (chi-square p = {pvalue:.2g}); e.g. index {heavy} of weight 0.5 was drawn "
            f"{counts[heavy]} times, expected about {expected[heavy]:.0f}"
        )


@WHEEL
@pytest.mark.points(0.5)
@MISTAKE("systematic (low-variance) resampling instead of the wheel")
@HINT("The wheel draws N independent particles: its counts vary between calls like a binomial.")
def test_wheel_count_variance(student: Any) -> None:
    """Between calls each particle's count varies as independent draws make it vary."""
    # the mean of (count - N w)^2 / (N w (1 - w)) over 120 calls and 30 indices is 1 (sd about
    # 0.04); systematic resampling gives far less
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


START_CASES = [(10, 300), (25, 200)]
"""(N, calls) of the random-start test: at least 8 first draws expected per particle."""


@WHEEL
@pytest.mark.points(0.5)
@MISTAKE("the wheel always starts at particle 0 (its random start ignored)")
@HINT("Start the walk at a random position of the wheel drawn from rng, never at particle 0.")
def test_wheel_random_start(student: Any) -> None:
    """The walk starts at random: with equal weights no particle is favoured, first or overall."""
    # equal weights: the first draw of each call, and all draws pooled, chi-square against the
    # uniform law; a walk always started at particle 0 draws it first and about 0.65 times as
    # often as the others. Also: the same seed gives the same indices, another seed others.
    for n, calls in START_CASES:
        w = np.full(n, 1.0 / n)
        call = f"resampling_wheel({n} equal weights)"
        draws = np.array(
            [
                _indices(student.resampling_wheel(w, np.random.default_rng(8000 + s)), n, call)
                for s in range(calls)
            ]
        )
        first = np.bincount(draws[:, 0], minlength=n)
        pooled = np.bincount(draws.ravel(), minlength=n)
        for what, counts in [("first draw", first), ("draws", pooled)]:
            pvalue = stats.chisquare(counts).pvalue
            assert pvalue >= P_MIN, (
                f"{call}, {calls} calls: the {what} favour some particles (chi-square p = "
                f"{pvalue:.2g}; particle 0 {counts[0]} times, expected {counts.mean():.0f}): "
                "does the walk start at a uniformly random place of the wheel?"
            )
    w = np.full(12, 1 / 12)
    assert_seeded(student.resampling_wheel, (w,), "resampling_wheel", "indices", (5, 6))


@WHEEL
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Refuse empty, 2-D, non-finite, negative or all-zero weights with a ValueError.")
def test_wheel_bad_input(student: Any) -> None:
    """Empty, 2-D, non-finite, negative or all-zero weights raise ValueError."""
    g = np.random.default_rng(0)
    cases = [(label, (*args, g), arg) for label, args, arg in _weight_refusals()]
    assert_refuses(student.resampling_wheel, "resampling_wheel", cases)


@LV
@pytest.mark.points(0.5)
@MISTAKE("indices not in ascending order")
@HINT("The pointers r + k / N are ascending: walk them in order over the cumulative weights.")
def test_lv_indices(student: Any) -> None:
    """N integer indices in [0, N), ascending; weight-0 never drawn; first and last drawable."""
    _check_indices_basics(student.low_variance_resample, "low_variance_resample", ascending=True)


@LV
@pytest.mark.points(1)
@MISTAKE("N random pointers instead of one random offset and N equal steps")
@HINT("Draw one r in [0, 1/N) and use the pointers r + k / N: each count is floor or ceil of N w.")
def test_lv_count_bounds(student: Any) -> None:
    """Each particle is drawn floor(N w) or ceil(N w) times; equal weights keep each once."""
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
@MISTAKE("a fixed offset r (not drawn from rng), or weights not normalised")
@HINT("Draw the offset r from rng in every call, and normalise the weights first.")
def test_lv_unbiased(student: Any) -> None:
    """On average over calls each particle is drawn N w times, for weights normalised or not."""
    # a z-test with the counts' own spread: at most 1/4 for systematic resampling, none at all
    # when r is fixed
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


@LV
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Refuse empty, 2-D, non-finite, negative or all-zero weights with a ValueError.")
def test_lv_bad_input(student: Any) -> None:
    """Empty, 2-D, non-finite, negative or all-zero weights raise ValueError."""
    g = np.random.default_rng(0)
    cases = [(label, (*args, g), arg) for label, args, arg in _weight_refusals()]
    assert_refuses(student.low_variance_resample, "low_variance_resample", cases)


# ----------------------------------------------------------------------------- estimate_pose
@POSE
@pytest.mark.points(0.5)
@MISTAKE("x and y averaged without the weights (the seed)")
@HINT("x = sum(w_i x_i) / sum(w_i): weight every particle, normalised or not.")
def test_pose_xy_weighted(student: Any) -> None:
    """X and y are the weighted means, for weights normalised or not; inputs unchanged."""
    rng = np.random.default_rng(4901)
    for n, scale in [(1, 1.0), (50, 1.0), (400, 25.0)]:
        p = np.column_stack(
            [rng.normal(3, 2, n), rng.normal(-1, 2, n), rng.uniform(-math.pi, math.pi, n)]
        )
        w = rng.dirichlet(np.full(n, 0.5)) * scale
        res = student.estimate_pose.call(p, w)
        got = as_array(res.result, f"estimate_pose({n} particles)")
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
@MISTAKE("yaw averaged arithmetically (or not estimated): +3.1 and -3.1 give 0")
@HINT("Average the unit vectors: atan2(sum w sin(yaw), sum w cos(yaw)), in [-pi, pi).")
def test_pose_circular_yaw(student: Any) -> None:
    """The yaw is the circular mean in [-pi, pi), also for headings straddling +-pi."""
    rng = np.random.default_rng(4902)
    for centre in (math.pi - 0.05, -math.pi + 0.2, 0.4, -2.0, math.pi / 2):
        n = 200
        yaw = wrap(centre + rng.normal(0, 0.3, n))
        p = np.column_stack([rng.normal(0, 1, n), rng.normal(0, 1, n), yaw])
        w = rng.dirichlet(np.ones(n))
        got = as_array(student.estimate_pose(p, w), "estimate_pose", (3,))
        want = math.atan2(float(w @ np.sin(yaw)), float(w @ np.cos(yaw)))
        err = abs(float(wrap(got[2] - want)))
        assert -math.pi <= got[2] < math.pi, (
            f"estimate_pose(a cloud of yaws around {centre:.3f}): yaw {got[2]:.4f} is outside "
            "[-pi, pi)"
        )
        assert err <= 1e-9, (
            f"estimate_pose(a cloud of yaws around {centre:.3f}): yaw {got[2]:.4f}, expected the "
            f"circular mean {want:.4f}"
        )


@POSE
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check particles (N, 3), one valid weight per particle; raise ValueError otherwise.")
def test_pose_bad_input(student: Any) -> None:
    """A malformed or empty set, weights of another length or bad weights raise ValueError."""
    p, w = np.zeros((3, 3)), np.full(3, 1 / 3)
    cases: list[Refusal] = [
        ("no particles (shape (0, 3))", (np.zeros((0, 3)), np.zeros(0)), ""),
        ("particles of shape (3, 2)", (np.zeros((3, 2)), w), ""),
        ("a particle with nan", (np.array([[0.0, math.nan, 0.0]] * 3), w), ""),
        ("4 weights for 3 particles", (p, np.full(4, 0.25)), ""),
        ("a negative weight", (p, np.array([0.6, -0.1, 0.5])), ""),
        ("all weights zero", (p, np.zeros(3)), ""),
    ]
    assert_refuses(student.estimate_pose, "estimate_pose", cases)


# ----------------------------------------------------------------------------- filter step
def _cloud(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack(
        [rng.normal(1.0, 0.4, n), rng.normal(2.0, 0.4, n), wrap(rng.normal(3.0, 0.3, n))]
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
@MISTAKE("the inputs changed in place, or resampled although the ESS is high")
@HINT("Move a copy of the particles, multiply the old weights by the likelihood, then normalise.")
def test_step_predict(student: Any, given: Any) -> None:
    """Particles move by the odometry step in their own frames; weights become w p(z | x)."""
    # alphas 0 and a vague reading (the ESS stays near N): in order, inputs unchanged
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
        want = moved_without_noise(given, p0, prev, now)
        why = "moved by the odometry in its own frame, no resampling while the ESS is high"
        assert_same_particles(p, want, call, why)
        want_w = _weighted(given, w0, want, z, 50.0, 50.0)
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
@MISTAKE("resampling always or never, not when the ESS is below the threshold")
@HINT("Resample only if ESS < params.resample_threshold * N; then every weight is 1 / N.")
def test_step_resample_policy(student: Any, given: Any) -> None:
    """Resample exactly when the ESS after weighting is low; without a reading, only predict."""
    rng = np.random.default_rng(5002)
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
            alphas=NOISELESS,
            sigma_xy=sxy,
            sigma_yaw=0.3,
            resample_threshold=threshold,
            resampler=resampler,
        )
        moved = moved_without_noise(given, p0, prev, now)
        w_new = _weighted(given, w0, moved, z, sxy, 0.3)
        ess = float(given.effective_sample_size(w_new))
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
            p0, w0, prev, now, None, FilterParams(alphas=NOISELESS), np.random.default_rng(8)
        ),
        n,
        call,
    )
    assert np.allclose(p, moved_without_noise(given, p0, prev, now), rtol=0, atol=1e-7), (
        f"{call}: without a reading, only predict (no resampling)"
    )
    assert np.allclose(w, w0 / w0.sum(), rtol=1e-9, atol=1e-12), (
        f"{call}: without a reading the weights stay as they were (normalised)"
    )


def _weighted(
    given: Any, w0: np.ndarray, moved: np.ndarray, z: np.ndarray, sxy: float, syaw: float
) -> np.ndarray:
    """normalise(log w0 + log p(z | moved)), by given's likelihood and normalisation."""
    log_w = np.log(w0) + np.asarray(given.ips_likelihood(moved, z, sxy, syaw), dtype=np.float64)
    return np.asarray(given.normalize_log_weights(log_w), dtype=np.float64)


def _posterior_stats(result: Any, n: int, call: str) -> np.ndarray:
    """Weighted mean and variance of x, y and yaw (about the circular mean) of one step."""
    p, w = _pair(result, n, call)
    if not (np.all(np.isfinite(w)) and np.all(w >= 0) and abs(w.sum() - 1.0) < 1e-9):
        pytest.fail(f"{call}: the weights are not finite, non-negative and summing to 1")
    return pose_moments(p, w)


@STEP
@pytest.mark.points(1.5)
@MISTAKE("random numbers not drawn from rng, or a posterior of the wrong mean or spread")
@HINT("Draw the motion noise and the resampling from the rng argument, with params' noise.")
def test_step_posterior(student: Any, given: Any) -> None:
    """One noisy step gives the model's posterior (mean and spread), reproducibly from rng."""
    # default alphas, IPS 0.3 m / 0.2 rad, 200 seeds, two-sample z-tests, either resampler
    rng = np.random.default_rng(5003)
    n, runs = 40, 200
    p0 = _cloud(rng, n)
    w0 = rng.dirichlet(np.full(n, 5.0))
    prev, now = ODOM_STEPS[1]  # a step whose headings cross +-pi
    z = np.array([1.1, 2.1, -3.05])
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
                    cf.particle_filter_step(
                        given, p0, w0, prev, now, z, params, np.random.default_rng(10_000 + s)
                    ),
                    n,
                    "ref",
                )
                for s in range(runs)
            ]
        )
        mine[:, 2] = wrap(mine[:, 2] - z[2])  # yaw means relative to the reading: no wrap
        theirs[:, 2] = wrap(theirs[:, 2] - z[2])
        assert_same_moments(mine, theirs, call, "the reference's")
    params = FilterParams()
    a = student.particle_filter_step(p0, w0, prev, now, z, params, np.random.default_rng(3))
    b = student.particle_filter_step(p0, w0, prev, now, z, params, np.random.default_rng(3))
    assert all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b, strict=True)), (
        "particle_filter_step gave different results for two generators with the same seed: "
        "draw every random number from rng (the motion noise and the resampling)"
    )


@STEP
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT(
    "Check params, particles, weights (one per particle), odometry and reading; name the bad one."
)
def test_step_bad_input(student: Any) -> None:
    """Bad particles, weights, odometry, reading or params raise ValueError naming them."""
    p, w = _cloud(np.random.default_rng(5004), 6), np.full(6, 1 / 6)
    prev, now = ODOM_STEPS[0]
    z, fp, g = np.array([1.2, 2.0, 3.0]), FilterParams(), np.random.default_rng(0)
    bad_w = np.array([0.5, -0.1, 0.2, 0.2, 0.1, 0.1])
    cases: list[Refusal] = [
        ("particles of shape (6, 2)", (p[:, :2].copy(), w, prev, now, z, fp, g), "particles"),
        ("5 weights for 6 particles", (p, w[:5].copy(), prev, now, z, fp, g), "weights"),
        ("a negative weight", (p, bad_w, prev, now, z, fp, g), "weights"),
        ("odom_now with nan", (p, w, prev, np.array([0.1, math.nan, 0.0]), z, fp, g), "odom_now"),
        ("odom_prev of shape (2,)", (p, w, prev[:2].copy(), now, z, fp, g), "odom_prev"),
        ("ips_pose of shape (2,)", (p, w, prev, now, z[:2].copy(), fp, g), "ips_pose"),
        ("params as a dict", (p, w, prev, now, z, {"sigma_xy": 0.3}, g), "params"),
    ]
    assert_refuses(student.particle_filter_step, "particle_filter_step", cases)
