"""Hidden tests of notebook 03 (motion models).

``velocity_motion`` (4 points: 1 per test, 0.5 for ``velocity_motion_wrapped`` and
``velocity_motion_bad_input``), ``sample_motion_velocity`` (4: 1 per test, 0.5 for
``velocity_sampler_noiseless`` and ``velocity_sampler_bad_input``) and ``sample_motion_odometry``
(5: 1 per test, 0.5 for ``odometry_noiseless`` and ``odometry_bad_input``). The bad-input tests
came with issue 14 (every promise of a stub's docstring graded); their points were taken from the
tests of wrapping and of the noiseless case, which other tests also exercise.

Instructors only. Loaded by path by :func:`autograder.grade.grade_notebook` with the plugin
:mod:`autograder.plugin` (fixtures ``student`` and ``ref``). The deterministic model is compared
with the reference (:mod:`solutions.motion_models`) to 1e-9; the samplers statistically, with
fixed seeds (the same submission always gets the same grade): sample means and covariances
against the reference's, with tolerances of :data:`Z` standard errors estimated from the
samples themselves; two-sample Kolmogorov-Smirnov tests on the marginals, one alpha at a time;
spreads against their analytic values where the model makes them simple; and the use of
``rng``. The student's samples and the reference's are drawn with different seeds, so that a
correct implementation drawing its noise in another order passes too.

Each test checks one aspect, so that each plausible wrong answer loses the tests of what it gets
wrong (``tests/autograder/test_hidden_03.py`` holds the matrix):

==================================  ==============================================
wrong answer                        tests it fails
==================================  ==============================================
v / omega with no straight branch   velocity_motion_straight
only ``omega == 0`` goes straight   velocity_motion_straight
heading not wrapped                 velocity_motion_wrapped; velocity_sampler_noiseless;
                                    odometry_noiseless, odometry_backward
x += d sin(theta), y += d cos       every velocity_motion test but wrapped
abs(v) (the seed's abs(dist))       velocity_motion_straight, _backward_and_one_pose
std = alpha v^2 (not its sqrt)      sampler moments and each_alpha (odometry: backward too)
alphas in the wrong order           sampler moments and each_alpha
np.random / a generator inside      the sampler's rng test only
table 5.6 as printed (rot1 = pi)    odometry_backward
the seed's odometry model           every odometry test but rng
no input checks at all              the function's bad_input test
==================================  ==============================================

``velocity_motion``'s docstring also allows arrays of velocities, one per pose; no test asks for
them, because the kit accepts a student's ``velocity_motion`` with a scalar ``if omega == 0``
branch (``tests/autograder/test_hidden_03.py``, ``CORRECT``), which cannot take arrays.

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

from autograder.hidden._common import (
    HINT,
    MISTAKE,
    TWO_PI,
    Refusal,
    as_array,
    assert_headings_wrapped,
    assert_refuses,
    wrap,
)

VM = pytest.mark.exercise("velocity_motion")
SMV = pytest.mark.exercise("sample_motion_velocity")
SMO = pytest.mark.exercise("sample_motion_odometry")
ATOL = 1e-9
"""Deterministic comparisons: absolute and relative tolerance, metres and radians."""
N = 20_000
"""Samples per statistical comparison, for the student and for the reference each."""
Z = 5.0
"""Allowed difference of a mean or covariance entry, in standard errors of the difference."""
KS_P = 1e-6
"""A two-sample KS test fails below this p-value (at most ~40 tests per submission)."""
REL_STD = 0.05
"""Analytic spreads: relative tolerance, about 7 standard errors (1 / sqrt(2 N) = 0.5 %)."""
NAMES = ("x", "y", "theta")


# ----------------------------------------------------------------------------- helpers
def _array(value: Any, call: str, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a finite float64 array of ``shape``, or fail saying what came back."""
    return as_array(value, call, shape, finite=True)


def _assert_poses(got: np.ndarray, want: np.ndarray, call: str, atol: float = ATOL) -> None:
    """Positions within ``atol`` (+ rtol 1e-9), headings equal modulo 2 pi within ``atol``."""
    tol = atol + ATOL * np.abs(want[..., :2])
    pos_bad = np.any(~(np.abs(got[..., :2] - want[..., :2]) <= tol), axis=-1)
    th_bad = ~(np.abs(wrap(got[..., 2] - want[..., 2])) <= atol + ATOL * np.abs(want[..., 2]))
    bad = np.flatnonzero(np.atleast_1d(pos_bad | th_bad))
    if bad.size:
        g, w = got.reshape(-1, 3)[bad[0]], want.reshape(-1, 3)[bad[0]]
        pytest.fail(
            f"{call}: pose {int(bad[0])} is ({g[0]:.6f}, {g[1]:.6f}, {g[2]:.6f}), expected "
            f"({w[0]:.6f}, {w[1]:.6f}, {w[2]:.6f})"
        )


def _random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack(
        [rng.uniform(-10, 10, n), rng.uniform(-10, 10, n), rng.uniform(-math.pi, math.pi, n)]
    )


def _deviations(samples: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Samples minus the noiseless pose, headings as wrapped differences: (n, 3)."""
    d = samples - centre
    d[:, 2] = wrap(d[:, 2])
    return d


def _assert_moments(got: np.ndarray, want: np.ndarray, centre: np.ndarray, case: str) -> None:
    """Means and covariances of two samples equal within :data:`Z` standard errors.

    The standard error of a mean is ``std / sqrt(n)``; that of a covariance entry
    ``std((d_i - m_i)(d_j - m_j)) / sqrt(n)``, estimated from each sample (no Gaussian
    assumption); the two samples are independent, so their variances add.
    """
    a, b = _deviations(got, centre), _deviations(want, centre)
    n, m = len(a), len(b)
    se_mean = np.sqrt(a.var(axis=0) / n + b.var(axis=0) / m)
    diff = a.mean(axis=0) - b.mean(axis=0)
    for k in range(3):
        if not abs(diff[k]) <= Z * se_mean[k] + 1e-12:
            pytest.fail(
                f"{case}: the mean of {NAMES[k]} is off by {diff[k]:.4g} from the model's "
                f"(allowed {Z * se_mean[k]:.2g})"
            )
    ca, cb = a - a.mean(axis=0), b - b.mean(axis=0)
    for i in range(3):
        for j in range(i, 3):
            pa, pb = ca[:, i] * ca[:, j], cb[:, i] * cb[:, j]
            se = math.sqrt(pa.var() / n + pb.var() / m)
            d = pa.mean() - pb.mean()
            if not abs(d) <= Z * se + 1e-12:
                what = f"variance of {NAMES[i]}" if i == j else f"cov({NAMES[i]}, {NAMES[j]})"
                pytest.fail(
                    f"{case}: the {what} is {pa.mean():.4g}, the model's {pb.mean():.4g} "
                    f"(allowed difference {Z * se:.2g})"
                )


def _assert_marginals(got: np.ndarray, want: np.ndarray, centre: np.ndarray, case: str) -> None:
    """Two-sample KS test on each marginal; a component without noise must match exactly."""
    a, b = _deviations(got, centre), _deviations(want, centre)
    for k in range(3):
        if np.ptp(b[:, k]) <= 1e-12:  # no noise in the model: no spread allowed either
            if not np.all(np.abs(a[:, k] - b[0, k]) <= 1e-9):
                pytest.fail(
                    f"{case}: {NAMES[k]} must have no noise, yours spreads by "
                    f"{a[:, k].std():.3g} (alphas in the wrong place?)"
                )
            continue
        p = stats.ks_2samp(a[:, k], b[:, k]).pvalue
        if not p >= KS_P:
            pytest.fail(
                f"{case}: the distribution of {NAMES[k]} differs from the model's (KS p = "
                f"{p:.1e}; std {a[:, k].std():.4g}, model {b[:, k].std():.4g})"
            )


def _assert_rng(sample: Any, case: str) -> None:
    """Fail unless ``sample(n, rng)`` draws its noise from ``rng``, and only from it.

    ``sample`` returns a :class:`~autograder.plugin.StudentCall` whose last argument is ``rng``.
    Same seed, same samples, whatever the global ``np.random`` state; a second call with the
    generator as the first call left it gives other samples; other seeds differ; the
    generator's state advances; particles at one pose get different noise. (The student's
    function gets a copy of ``rng``: the copy, as the call left it, is ``call.args[-1]``.)
    """
    saved = np.random.get_state()  # noqa: NPY002  (restored below)
    try:
        n = 64
        np.random.seed(1)  # noqa: NPY002  (a global state the function must not depend on)
        rng = np.random.default_rng(544_300)
        first_call = sample(n, rng)
        used = first_call.args[-1]
        advanced = used.bit_generator.state != rng.bit_generator.state
        second = _as_array(sample(n, used).result)
        np.random.seed(2)  # noqa: NPY002
        again = _as_array(sample(n, np.random.default_rng(544_300)).result)
        other = _as_array(sample(n, np.random.default_rng(544_301)).result)
    finally:
        np.random.set_state(saved)  # noqa: NPY002
    first = _as_array(first_call.result)
    assert np.array_equal(first, again), (
        f"{case}: the same seed gave different samples: take the noise from rng (rng.normal), "
        "not from np.random or a new generator"
    )
    assert advanced, f"{case}: the rng was not used (its state did not change)"
    assert not np.array_equal(first, second), (
        f"{case}: two calls with the same rng gave identical samples (is a generator created "
        "inside the function?)"
    )
    assert not np.array_equal(first, other), f"{case}: different seeds gave identical samples"
    assert first.ndim == 2 and np.all(np.ptp(first, axis=0) > 0), (
        f"{case}: particles starting at one pose all got the same noise; draw it per particle"
    )


def _as_array(value: Any) -> np.ndarray:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        pytest.fail(f"returned a {type(value).__name__}, expected an array of floats")


# ----------------------------------------------------------------------------- velocity_motion
def _vm_case(
    student: Any, ref: Any, poses: np.ndarray, v: float, omega: float, dt: float, atol: float
) -> np.ndarray:
    call = f"velocity_motion(v={v:.4g}, omega={omega:.4g}, dt={dt:.4g}) on {poses.shape} poses"
    want = ref.velocity_motion(poses.copy(), v, omega, dt)
    got = _array(student.velocity_motion(poses, v, omega, dt), call, want.shape)
    _assert_poses(got, want, call, atol)
    return got


@VM
@pytest.mark.points(1)
@MISTAKE("x += d sin(theta), y += d cos(theta): x and y swapped")
@HINT("Eq. 5.9: x' = x - (v/w) sin(theta) + (v/w) sin(theta + w dt); x goes with cos(theta).")
def test_velocity_motion_arcs(student: Any, ref: Any) -> None:
    """Driving forward along an arc, left and right, ends where the exact arc ends."""
    rng = np.random.default_rng(544_311)
    for _ in range(30):
        poses = _random_poses(rng, 20)
        v = float(rng.uniform(0.05, 1.5))
        omega = float(rng.uniform(0.05, 3.0) * rng.choice([-1.0, 1.0]))
        _vm_case(student, ref, poses, v, omega, float(rng.uniform(0.05, 2.0)), ATOL)


@VM
@pytest.mark.points(1)
@MISTAKE("no straight-line branch: v / omega divides by zero")
@HINT("For |omega| < 1e-9 rad/s drive the straight line x' = x + v dt cos(theta).")
def test_velocity_motion_straight(student: Any, ref: Any) -> None:
    """With omega zero or almost zero the robot drives a straight line, forwards or backwards."""
    rng = np.random.default_rng(544_312)
    for omega in (0.0, -0.0, 1e-12, -1e-12, 1e-11, -3e-12):
        for sign in (1.0, -1.0):
            poses = _random_poses(rng, 20)
            v = sign * float(rng.uniform(0.1, 1.5))
            _vm_case(student, ref, poses, v, omega, float(rng.uniform(0.5, 2.0)), 1e-7)


@VM
@pytest.mark.points(0.5)
@MISTAKE("heading not wrapped to [-pi, pi)")
@HINT("Wrap the final heading theta + omega dt to [-pi, pi), as wrap_angle does.")
def test_velocity_motion_wrapped(student: Any, ref: Any) -> None:
    """Turns across +-pi and over several turns end with headings wrapped to [-pi, pi)."""
    rng = np.random.default_rng(544_313)
    for k in range(20):
        poses = _random_poses(rng, 20)
        sign = 1.0 if k % 2 == 0 else -1.0
        poses[:, 2] = sign * rng.uniform(2.0, 3.1, 20)  # near pi, turning towards it
        omega = sign * float(rng.uniform(0.5, 10.0))
        dt = float(rng.uniform(0.5, 2.0))
        call = f"velocity_motion(omega={omega:.4g}, dt={dt:.4g}) from headings near pi"
        want = ref.velocity_motion(poses.copy(), 0.5, omega, dt)
        got = _array(student.velocity_motion(poses, 0.5, omega, dt), call, want.shape)
        assert_headings_wrapped(got, call, fmt=".6f")
        bad = np.flatnonzero(~(np.abs(got[:, 2] - want[:, 2]) <= 1e-9))
        if bad.size:
            i = int(bad[0])
            pytest.fail(f"{call}: heading {got[i, 2]:.6f}, expected {want[i, 2]:.6f}")


@VM
@pytest.mark.points(1)
@MISTAKE("abs(v): backward motion driven forwards")
@HINT("A negative v drives backwards: keep its sign; one pose (3,) gives one pose back.")
def test_velocity_motion_backward_and_one_pose(student: Any, ref: Any) -> None:
    """Backward arcs work; one pose (3,) gives one pose (3,); the input is not modified."""
    rng = np.random.default_rng(544_314)
    for _ in range(20):
        poses = _random_poses(rng, 20)
        v = -float(rng.uniform(0.05, 1.5))
        omega = float(rng.uniform(0.05, 3.0) * rng.choice([-1.0, 1.0]))
        _vm_case(student, ref, poses, v, omega, float(rng.uniform(0.05, 2.0)), ATOL)
    for v, omega in [(0.7, 0.9), (-0.4, -1.3), (1.0, 0.3)]:
        pose = _random_poses(rng, 1)[0]
        call = f"velocity_motion(one pose of shape (3,), v={v}, omega={omega}, dt=1)"
        result = student.velocity_motion.call(pose, v, omega, 1.0)
        assert np.array_equal(result.args[0], pose), (
            "velocity_motion changed its input poses in place; return a new array"
        )
        got = _array(result.result, call, (3,))
        _assert_poses(got, ref.velocity_motion(pose.copy(), v, omega, 1.0), call)


@VM
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check the poses' shape, that every number is finite and that dt >= 0; raise ValueError.")
def test_velocity_motion_bad_input(student: Any) -> None:
    """Poses of a wrong shape, non-finite numbers or a negative dt raise ValueError."""
    p = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.5]])
    cases: list[Refusal] = [
        ("poses of shape (4,)", (np.zeros(4), 0.5, 0.1, 1.0), ""),
        ("poses of shape (2, 2)", (np.zeros((2, 2)), 0.5, 0.1, 1.0), ""),
        ("a pose with nan", (np.array([0.0, math.nan, 0.0]), 0.5, 0.1, 1.0), ""),
        ("v = nan", (p, math.nan, 0.1, 1.0), ""),
        ("omega = inf", (p, 0.5, math.inf, 1.0), ""),
        ("dt = -1", (p, 0.5, 0.1, -1.0), ""),
    ]
    assert_refuses(student.velocity_motion, "velocity_motion", cases)


# ----------------------------------------------------------------------- sample_motion_velocity
SMV_COMMANDS = [  # (v m/s, omega rad/s, dt s): forwards, backwards, left, right, on the spot
    (0.8, 0.6, 0.5),
    (-0.5, 0.9, 1.0),
    (0.6, -1.2, 0.8),
    (-0.7, -0.4, 1.0),
    (0.0, 1.5, 0.5),
    (1.2, 0.0, 1.0),
]
SMV_ALPHAS = (0.1, 0.02, 0.05, 0.1, 0.01, 0.03)


def _smv(fn: Any, pose: np.ndarray, n: int, v: float, w: float, dt: float, alphas, seed: int):
    return fn(np.tile(pose, (n, 1)), v, w, dt, alphas, np.random.default_rng(seed))


@SMV
@pytest.mark.points(0.5)
@MISTAKE("heading not wrapped to [-pi, pi)")
@HINT("With every alpha zero the sampler is exactly velocity_motion, heading wrapped.")
def test_velocity_sampler_noiseless(student: Any, ref: Any) -> None:
    """With every alpha zero the samples are exactly the velocity motion; the input is kept."""
    rng = np.random.default_rng(544_321)
    zero = (0.0,) * 6
    for v, omega, dt in [*SMV_COMMANDS, (0.9, 2.5, 2.0)]:
        poses = _random_poses(rng, 30)
        call = f"sample_motion_velocity(v={v}, omega={omega}, dt={dt}, alphas all zero)"
        result = student.sample_motion_velocity.call(
            poses, v, omega, dt, zero, np.random.default_rng(1)
        )
        assert np.array_equal(result.args[0], poses), (
            "sample_motion_velocity changed its input poses in place; return a new array"
        )
        got = _array(result.result, call, (30, 3))
        _assert_poses(got, ref.velocity_motion(poses.copy(), v, omega, dt), call)
        assert_headings_wrapped(got, call, fmt=".6f")
    pose = np.array([1.0, -2.0, 2.5])
    call = "sample_motion_velocity(one pose of shape (3,), alphas all zero)"
    got = _array(
        student.sample_motion_velocity(pose, 0.5, 1.0, 1.0, zero, np.random.default_rng(2)),
        call,
        (3,),
    )
    _assert_poses(got, ref.velocity_motion(pose.copy(), 0.5, 1.0, 1.0), call)


@SMV
@pytest.mark.points(1)
@MISTAKE("variance used as standard deviation")
@HINT("Table 5.3 gives variances: the noise's standard deviation is their square root.")
def test_velocity_sampler_moments(student: Any, ref: Any) -> None:
    """The samples' mean and covariance are the model's; the spread grows with the speed."""
    # 20000 samples, backwards and clockwise too; analytic spread sqrt(alpha1) |v| dt
    pose = np.array([2.0, -1.0, 0.7])
    for k, (v, omega, dt) in enumerate(SMV_COMMANDS):
        case = f"sample_motion_velocity(v={v}, omega={omega}, dt={dt}, alphas={SMV_ALPHAS})"
        got = _array(
            _smv(student.sample_motion_velocity, pose, N, v, omega, dt, SMV_ALPHAS, 100 + k),
            case,
            (N, 3),
        )
        want = _smv(ref.sample_motion_velocity, pose, N, v, omega, dt, SMV_ALPHAS, 200 + k)
        _assert_moments(got, want, ref.velocity_motion(pose, v, omega, dt), case)
    alphas = (0.04, 0.0, 0.0, 0.0, 0.0, 0.0)  # only v is noisy: x = v_hat dt along theta = 0
    for k, v in enumerate((0.25, 0.5, 1.0, -1.0, 2.0)):
        case = f"sample_motion_velocity(v={v}, omega=0, dt=1, alphas={alphas})"
        got = _array(
            _smv(student.sample_motion_velocity, np.zeros(3), N, v, 0.0, 1.0, alphas, 300 + k),
            case,
            (N, 3),
        )
        want_std = math.sqrt(alphas[0]) * abs(v)
        std = float(got[:, 0].std())
        assert abs(std - want_std) <= REL_STD * want_std, (
            f"{case}: std of x is {std:.4g} m, expected sqrt(alpha1) |v| dt = {want_std:.4g}"
        )
        assert abs(float(got[:, 0].mean()) - v) <= Z * want_std / math.sqrt(N), (
            f"{case}: the mean of x is {float(got[:, 0].mean()):.4g} m, expected {v}"
        )


@SMV
@pytest.mark.points(1)
@MISTAKE("alphas in the wrong places (alpha2 and alpha3 swapped)")
@HINT("alpha1, alpha2 scale the noise on v; alpha3, alpha4 on omega; alpha5, alpha6 on gamma.")
def test_velocity_sampler_each_alpha(student: Any, ref: Any) -> None:
    """Each alpha alone adds the model's noise, in the right place (distributions compared)."""
    pose = np.array([-1.0, 3.0, -2.0])
    n = 5000
    for i in range(6):
        alphas = tuple(0.02 if j == i else 0.0 for j in range(6))
        for k, (v, omega, dt) in enumerate([(0.8, 0.6, 1.0), (-0.6, -0.9, 1.0)]):
            case = f"sample_motion_velocity(v={v}, omega={omega}, dt={dt}, alpha{i + 1} = 0.02)"
            seed = 400 + 10 * i + k
            got = _array(
                _smv(student.sample_motion_velocity, pose, n, v, omega, dt, alphas, seed),
                case,
                (n, 3),
            )
            want = _smv(ref.sample_motion_velocity, pose, n, v, omega, dt, alphas, seed + 5)
            _assert_marginals(got, want, ref.velocity_motion(pose, v, omega, dt), case)


@SMV
@pytest.mark.points(1)
@MISTAKE("noise not drawn from rng (np.random, or a new generator every call)")
@HINT("Draw every random number from the rng argument: rng.normal(...) or rng.standard_normal.")
def test_velocity_sampler_rng(student: Any) -> None:
    """The noise comes from rng alone: reproducible, fresh on every call, one per particle."""
    alphas = (0.05,) * 6
    _assert_rng(
        lambda n, rng: student.sample_motion_velocity.call(
            np.zeros((n, 3)), 0.6, 0.4, 1.0, alphas, rng
        ),
        "sample_motion_velocity",
    )


@SMV
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check the poses, that v, omega are finite, dt >= 0 and six alphas >= 0; raise ValueError.")
def test_velocity_sampler_bad_input(student: Any) -> None:
    """An empty or non-finite set, dt < 0 or alphas that are not six numbers >= 0 raise."""
    p, a, g = np.zeros((4, 3)), SMV_ALPHAS, np.random.default_rng(0)
    cases: list[Refusal] = [
        ("no particles (shape (0, 3))", (np.zeros((0, 3)), 0.5, 0.1, 1.0, a, g), ""),
        ("a particle with inf", (np.array([[0.0, math.inf, 0.0]]), 0.5, 0.1, 1.0, a, g), ""),
        ("v = nan", (p, math.nan, 0.1, 1.0, a, g), ""),
        ("dt = -0.5", (p, 0.5, 0.1, -0.5, a, g), ""),
        ("five alphas", (p, 0.5, 0.1, 1.0, a[:5], g), ""),
        ("a negative alpha", (p, 0.5, 0.1, 1.0, (0.1, -0.02, 0.05, 0.1, 0.01, 0.03), g), ""),
    ]
    assert_refuses(student.sample_motion_velocity, "sample_motion_velocity", cases)


# ----------------------------------------------------------------------- sample_motion_odometry
def _odometry_step(rng: np.random.Generator, backward: bool = False):
    """A random odometry step from a random odometry pose: forward (or backward) with turns."""
    prev = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi)])
    ahead = rng.uniform(0.05, 0.6) * (-1.0 if backward else 1.0)
    side = rng.uniform(-0.3, 0.3)
    c, s = math.cos(prev[2]), math.sin(prev[2])
    now = prev + np.array([c * ahead - s * side, s * ahead + c * side, rng.uniform(-1.0, 1.0)])
    now[2] += TWO_PI * rng.integers(-1, 2)  # odometry headings need not be wrapped
    return prev, now


def _smo(fn: Any, pose: np.ndarray, n: int, prev, now, alphas, seed: int):
    return fn(np.tile(pose, (n, 1)), prev, now, alphas, np.random.default_rng(seed))


def _smo_samples(
    student: Any,
    ref: Any,
    step: tuple[np.ndarray, np.ndarray, tuple[float, ...]],
    pose: np.ndarray,
    n: int,
    seeds: tuple[int, int],
    centre_rng: np.random.Generator,
    case: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` samples of the student's (seed 0) and the reference's (seed 1) from ``pose``.

    Also the noiseless pose, drawn with ``centre_rng`` (alphas 0 make it exact, but the draws
    advance it).
    """
    prev, now, alphas = step
    fn = student.sample_motion_odometry
    got = _array(_smo(fn, pose, n, prev, now, alphas, seeds[0]), case, (n, 3))
    want = _smo(ref.sample_motion_odometry, pose, n, prev, now, alphas, seeds[1])
    centre = ref.sample_motion_odometry(pose, prev, now, (0.0,) * 4, centre_rng)
    return got, want, centre


def _smo_noiseless(student: Any, ref: Any, rng: np.random.Generator, prev, now, label: str):
    poses = _random_poses(rng, 30)
    zero = (0.0, 0.0, 0.0, 0.0)
    call = f"sample_motion_odometry({label}, alphas all zero)"
    result = student.sample_motion_odometry.call(poses, prev, now, zero, np.random.default_rng(3))
    assert np.array_equal(result.args[0], poses), (
        "sample_motion_odometry changed its input poses in place; return a new array"
    )
    assert np.array_equal(result.args[1], prev) and np.array_equal(result.args[2], now), (
        "sample_motion_odometry changed odom_prev or odom_now in place"
    )
    got = _array(result.result, call, (30, 3))
    want = ref.sample_motion_odometry(poses.copy(), prev, now, zero, np.random.default_rng(3))
    _assert_poses(got, want, call)
    assert_headings_wrapped(got, call, fmt=".6f")


@SMO
@pytest.mark.points(0.5)
@MISTAKE("the odometry step applied in the odometry frame, not in each particle's own frame")
@HINT("Decompose the step into rot1, trans, rot2, then apply them from each particle's heading.")
def test_odometry_noiseless(student: Any, ref: Any) -> None:
    """With every alpha zero each particle moves by the odometry step in its own frame."""
    # forward steps, turns, pure rotations; odometry headings not wrapped; shapes; no mutation
    rng = np.random.default_rng(544_331)
    for _ in range(15):
        prev, now = _odometry_step(rng)
        _smo_noiseless(student, ref, rng, prev, now, "a forward step")
    for turn in (0.8, -2.0, 3.0):
        prev = np.array([1.0, 2.0, 0.0])
        now = prev + np.array([0.0, 0.0, turn])
        _smo_noiseless(student, ref, rng, prev, now, "a pure rotation")
    pose = np.array([1.0, -2.0, 2.5])
    prev, now = _odometry_step(rng)
    call = "sample_motion_odometry(one pose of shape (3,), alphas all zero)"
    got = _array(
        student.sample_motion_odometry(pose, prev, now, (0.0,) * 4, np.random.default_rng(4)),
        call,
        (3,),
    )
    want = ref.sample_motion_odometry(pose, prev, now, (0.0,) * 4, np.random.default_rng(4))
    _assert_poses(got, want, call)


@SMO
@pytest.mark.points(1)
@MISTAKE("backward motion as a half turn (table 5.6 as printed), or driven forwards (abs)")
@HINT("When the step points behind the heading, trans is negative and rot1, rot2 stay small.")
def test_odometry_backward(student: Any, ref: Any) -> None:
    """Reversing moves the particles backwards, with the model's noise and no half turn."""
    # exact without noise; with AMCL's default alphas (0.2 each) the model's distribution
    rng = np.random.default_rng(544_332)
    for _ in range(10):
        prev, now = _odometry_step(rng, backward=True)
        _smo_noiseless(student, ref, rng, prev, now, "a backward step")
    alphas = (0.2, 0.2, 0.2, 0.2)
    pose = np.array([0.5, 1.5, -0.4])
    for k in range(3):
        prev, now = _odometry_step(rng, backward=True)
        case = f"sample_motion_odometry(a backward step, alphas={alphas})"
        step = (prev, now, alphas)
        got, want, centre = _smo_samples(student, ref, step, pose, N, (500 + k, 510 + k), rng, case)
        _assert_moments(got, want, centre, case)


SMO_ALPHAS = (0.05, 0.1, 0.2, 0.02)


@SMO
@pytest.mark.points(1)
@MISTAKE("variance used as standard deviation")
@HINT("Table 5.6 gives variances: the noise's standard deviation is their square root.")
def test_odometry_moments(student: Any, ref: Any) -> None:
    """The samples' mean and covariance are the model's, for turns either way and on the spot."""
    rng = np.random.default_rng(544_333)
    pose = np.array([-3.0, 2.0, 2.9])
    steps = [_odometry_step(rng) for _ in range(4)]
    steps.append((np.zeros(3), np.array([0.0, 0.0, -0.9])))  # on the spot, clockwise
    for k, (prev, now) in enumerate(steps):
        case = f"sample_motion_odometry(step {k + 1} of 5, alphas={SMO_ALPHAS})"
        step = (prev, now, SMO_ALPHAS)
        got, want, centre = _smo_samples(student, ref, step, pose, N, (600 + k, 610 + k), rng, case)
        _assert_moments(got, want, centre, case)


@SMO
@pytest.mark.points(1)
@MISTAKE("alphas in the wrong places (alpha2 and alpha3 swapped)")
@HINT("alpha1: rotation noise from rotation, alpha2: from translation; alpha3, alpha4: trans.")
def test_odometry_each_alpha(student: Any, ref: Any) -> None:
    """Each alpha alone adds the model's noise, in the right place, turning left and right."""
    pose = np.array([1.0, 1.0, -1.0])
    n = 5000
    # rot1, trans, rot2 = (0.4, 0.5, -0.3) to the left, mirrored to the right
    steps = []
    for sign in (1.0, -1.0):
        rot1, trans, rot2 = sign * 0.4, 0.5, -sign * 0.3
        now = np.array([trans * math.cos(rot1), trans * math.sin(rot1), rot1 + rot2])
        steps.append((np.zeros(3), now))
    for i in range(4):
        alphas = tuple(0.05 if j == i else 0.0 for j in range(4))
        for k, (prev, now) in enumerate(steps):
            side = "left" if k == 0 else "right"
            seed = 700 + 10 * i + k
            case = f"sample_motion_odometry(a {side} turn, alpha{i + 1} = 0.05)"
            step = (prev, now, alphas)
            got, want, centre = _smo_samples(
                student, ref, step, pose, n, (seed, seed + 5), np.random.default_rng(0), case
            )
            _assert_marginals(got, want, centre, case)


@SMO
@pytest.mark.points(1)
@MISTAKE("noise not drawn from rng (np.random, or a new generator every call)")
@HINT("Draw every random number from the rng argument, never from np.random or a new generator.")
def test_odometry_rng(student: Any) -> None:
    """The noise comes from rng alone: reproducible, fresh on every call, one per particle."""
    prev, now = np.array([0.0, 0.0, 0.3]), np.array([0.4, 0.2, 0.8])
    _assert_rng(
        lambda n, rng: student.sample_motion_odometry.call(
            np.zeros((n, 3)), prev, now, (0.2,) * 4, rng
        ),
        "sample_motion_odometry",
    )


@SMO
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check poses, odom_prev, odom_now and the four alphas; raise ValueError naming the bad one.")
def test_odometry_bad_input(student: Any) -> None:
    """An empty set, a bad pose or alphas that are not four numbers >= 0 raise, naming it."""
    p, a, g = np.zeros((4, 3)), (0.1,) * 4, np.random.default_rng(0)
    prev, now = np.array([0.0, 0.0, 0.3]), np.array([0.4, 0.2, 0.8])
    cases: list[Refusal] = [
        ("no particles (shape (0, 3))", (np.zeros((0, 3)), prev, now, a, g), "poses"),
        ("poses of shape (4, 2)", (np.zeros((4, 2)), prev, now, a, g), "poses"),
        ("a particle with nan", (np.array([[0.0, 0.0, math.nan]]), prev, now, a, g), "poses"),
        ("odom_prev with nan", (p, np.array([0.0, math.nan, 0.3]), now, a, g), "odom_prev"),
        ("odom_now of shape (2,)", (p, prev, now[:2].copy(), a, g), "odom_now"),
        ("three alphas", (p, prev, now, (0.1,) * 3, g), "alphas"),
        ("a negative alpha", (p, prev, now, (0.1, -0.1, 0.1, 0.1), g), "alphas"),
    ]
    assert_refuses(student.sample_motion_odometry, "sample_motion_odometry", cases)
