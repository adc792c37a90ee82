"""Hidden tests of notebook 03 (motion models): ``velocity_motion`` (4 points),
``sample_motion_velocity`` (4) and ``sample_motion_odometry`` (5).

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
==================================  ==============================================

Failure messages show one offending case at most, never the inputs in bulk.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy import stats

VM = pytest.mark.exercise("velocity_motion")
SMV = pytest.mark.exercise("sample_motion_velocity")
SMO = pytest.mark.exercise("sample_motion_odometry")

TWO_PI = 2.0 * math.pi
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
def _wrap(a: Any) -> np.ndarray:
    return np.mod(np.asarray(a, dtype=np.float64) + math.pi, TWO_PI) - math.pi


def _array(value: Any, call: str, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a finite float64 array of ``shape``, or fail saying what came back."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        pytest.fail(f"{call} returned a {type(value).__name__}, expected an array of floats")
    if arr.shape != shape:
        pytest.fail(f"{call} returned shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        pytest.fail(f"{call} returned nan or inf")
    return arr


def _assert_poses(got: np.ndarray, want: np.ndarray, call: str, atol: float = ATOL) -> None:
    """Positions within ``atol`` (+ rtol 1e-9), headings equal modulo 2 pi within ``atol``."""
    tol = atol + ATOL * np.abs(want[..., :2])
    pos_bad = np.any(~(np.abs(got[..., :2] - want[..., :2]) <= tol), axis=-1)
    th_bad = ~(np.abs(_wrap(got[..., 2] - want[..., 2])) <= atol + ATOL * np.abs(want[..., 2]))
    bad = np.flatnonzero(np.atleast_1d(pos_bad | th_bad))
    if bad.size:
        g, w = got.reshape(-1, 3)[bad[0]], want.reshape(-1, 3)[bad[0]]
        pytest.fail(
            f"{call}: pose {int(bad[0])} is ({g[0]:.6f}, {g[1]:.6f}, {g[2]:.6f}), expected "
            f"({w[0]:.6f}, {w[1]:.6f}, {w[2]:.6f})"
        )


def _assert_wrapped(got: np.ndarray, call: str) -> None:
    th = got[..., 2]
    bad = np.flatnonzero(np.atleast_1d(~((th >= -math.pi) & (th < math.pi))))
    if bad.size:
        pytest.fail(f"{call}: heading {float(th.ravel()[bad[0]]):.6f} is outside [-pi, pi)")


def _random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack(
        [rng.uniform(-10, 10, n), rng.uniform(-10, 10, n), rng.uniform(-math.pi, math.pi, n)]
    )


def _deviations(samples: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Samples minus the noiseless pose, headings as wrapped differences: (n, 3)."""
    d = samples - centre
    d[:, 2] = _wrap(d[:, 2])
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
    """``sample(n, rng)`` (a :class:`~autograder.plugin.StudentCall`, ``rng`` its last
    argument) draws its noise from ``rng``, and only from it.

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
def test_velocity_motion_arcs(student: Any, ref: Any) -> None:
    """Forward arcs, left and right, from random poses: the exact arc (headings modulo 2 pi)."""
    rng = np.random.default_rng(544_311)
    for _ in range(30):
        poses = _random_poses(rng, 20)
        v = float(rng.uniform(0.05, 1.5))
        omega = float(rng.uniform(0.05, 3.0) * rng.choice([-1.0, 1.0]))
        _vm_case(student, ref, poses, v, omega, float(rng.uniform(0.05, 2.0)), ATOL)


@VM
@pytest.mark.points(1)
def test_velocity_motion_straight(student: Any, ref: Any) -> None:
    """Omega = 0 and |omega| <= 1e-11 rad/s, forwards and backwards: the straight line, 1e-7 m."""
    rng = np.random.default_rng(544_312)
    for omega in (0.0, -0.0, 1e-12, -1e-12, 1e-11, -3e-12):
        for sign in (1.0, -1.0):
            poses = _random_poses(rng, 20)
            v = sign * float(rng.uniform(0.1, 1.5))
            _vm_case(student, ref, poses, v, omega, float(rng.uniform(0.5, 2.0)), 1e-7)


@VM
@pytest.mark.points(1)
def test_velocity_motion_wrapped(student: Any, ref: Any) -> None:
    """Turns across +-pi and over several turns: headings in [-pi, pi), equal to the model's."""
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
        _assert_wrapped(got, call)
        bad = np.flatnonzero(~(np.abs(got[:, 2] - want[:, 2]) <= 1e-9))
        if bad.size:
            i = int(bad[0])
            pytest.fail(f"{call}: heading {got[i, 2]:.6f}, expected {want[i, 2]:.6f}")


@VM
@pytest.mark.points(1)
def test_velocity_motion_backward_and_one_pose(student: Any, ref: Any) -> None:
    """Backward arcs (v < 0); one pose (3,) gives one pose (3,); the input is not modified."""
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
@pytest.mark.points(1)
def test_velocity_sampler_noiseless(student: Any, ref: Any) -> None:
    """All alphas zero: exactly the velocity motion model, wrapped; shapes; no mutation."""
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
        _assert_wrapped(got, call)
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
def test_velocity_sampler_moments(student: Any, ref: Any) -> None:
    """Mean and covariance of 20000 samples equal the model's, backwards and clockwise too;
    the spread grows in proportion to the speed (analytic: sqrt(alpha1) |v| dt).
    """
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
def test_velocity_sampler_each_alpha(student: Any, ref: Any) -> None:
    """One alpha at a time: the marginals' distributions equal the model's (KS tests)."""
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
def test_velocity_sampler_rng(student: Any) -> None:
    """The noise comes from ``rng`` alone: reproducible, fresh on every call, per particle."""
    alphas = (0.05,) * 6
    _assert_rng(
        lambda n, rng: student.sample_motion_velocity.call(
            np.zeros((n, 3)), 0.6, 0.4, 1.0, alphas, rng
        ),
        "sample_motion_velocity",
    )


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
    _assert_wrapped(got, call)


@SMO
@pytest.mark.points(1)
def test_odometry_noiseless(student: Any, ref: Any) -> None:
    """All alphas zero: each particle moves by the odometry step in its own frame (forward
    steps, turns, pure rotations; odometry headings not wrapped); shapes; no mutation.
    """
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
def test_odometry_backward(student: Any, ref: Any) -> None:
    """Reversing: exact without noise, and with AMCL's default alphas (0.2 each) the same
    distribution as the model's, whose rotations stay small (no half turn).
    """
    rng = np.random.default_rng(544_332)
    for _ in range(10):
        prev, now = _odometry_step(rng, backward=True)
        _smo_noiseless(student, ref, rng, prev, now, "a backward step")
    alphas = (0.2, 0.2, 0.2, 0.2)
    pose = np.array([0.5, 1.5, -0.4])
    for k in range(3):
        prev, now = _odometry_step(rng, backward=True)
        case = f"sample_motion_odometry(a backward step, alphas={alphas})"
        got = _array(
            _smo(student.sample_motion_odometry, pose, N, prev, now, alphas, 500 + k),
            case,
            (N, 3),
        )
        want = _smo(ref.sample_motion_odometry, pose, N, prev, now, alphas, 510 + k)
        centre = ref.sample_motion_odometry(pose, prev, now, (0.0,) * 4, rng)
        _assert_moments(got, want, centre, case)


SMO_ALPHAS = (0.05, 0.1, 0.2, 0.02)


@SMO
@pytest.mark.points(1)
def test_odometry_moments(student: Any, ref: Any) -> None:
    """Mean and covariance of 20000 samples equal the model's: forward steps with turns left and
    right, and a pure rotation.
    """
    rng = np.random.default_rng(544_333)
    pose = np.array([-3.0, 2.0, 2.9])
    steps = [_odometry_step(rng) for _ in range(4)]
    steps.append((np.zeros(3), np.array([0.0, 0.0, -0.9])))  # on the spot, clockwise
    for k, (prev, now) in enumerate(steps):
        case = f"sample_motion_odometry(step {k + 1} of 5, alphas={SMO_ALPHAS})"
        got = _array(
            _smo(student.sample_motion_odometry, pose, N, prev, now, SMO_ALPHAS, 600 + k),
            case,
            (N, 3),
        )
        want = _smo(ref.sample_motion_odometry, pose, N, prev, now, SMO_ALPHAS, 610 + k)
        centre = ref.sample_motion_odometry(pose, prev, now, (0.0,) * 4, rng)
        _assert_moments(got, want, centre, case)


@SMO
@pytest.mark.points(1)
def test_odometry_each_alpha(student: Any, ref: Any) -> None:
    """One alpha at a time, on a left and a right turning step: the marginals' distributions
    equal the model's (KS tests).
    """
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
            case = f"sample_motion_odometry(a {side} turn, alpha{i + 1} = 0.05)"
            seed = 700 + 10 * i + k
            got = _array(
                _smo(student.sample_motion_odometry, pose, n, prev, now, alphas, seed),
                case,
                (n, 3),
            )
            want = _smo(ref.sample_motion_odometry, pose, n, prev, now, alphas, seed + 5)
            centre = ref.sample_motion_odometry(
                pose, prev, now, (0.0,) * 4, np.random.default_rng(0)
            )
            _assert_marginals(got, want, centre, case)


@SMO
@pytest.mark.points(1)
def test_odometry_rng(student: Any) -> None:
    """The noise comes from ``rng`` alone: reproducible, fresh on every call, per particle."""
    prev, now = np.array([0.0, 0.0, 0.3]), np.array([0.4, 0.2, 0.8])
    _assert_rng(
        lambda n, rng: student.sample_motion_odometry.call(
            np.zeros((n, 3)), prev, now, (0.2,) * 4, rng
        ),
        "sample_motion_odometry",
    )
