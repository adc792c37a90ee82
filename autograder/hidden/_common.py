"""Helpers shared by the hidden tests of every notebook (instructors only).

Imported by the test modules as ``autograder.hidden._common``: the grader runs pytest on one
``test_<notebook>.py`` at a time with ``--import-mode=importlib`` (nothing is added to
``sys.path``), and collects only the file it is given, so this module is never collected as
a test file; its name does not start with ``test``. Like the tests, it ships in the Gradescope
bundle and never in the student release (:mod:`autograder.release`, :mod:`autograder.leaks`).

Each helper turns a student's return value into what a test compares, or fails the test with a
one-line message that names the call and what came back, never the inputs in bulk. The
statistical helpers (:func:`assert_uniform`, :func:`assert_independent`, :func:`two_sample_z`,
:func:`assert_same_moments`, :func:`assert_seeded`) are those of the sampling notebooks (03 to
05); they reject at :data:`P_MIN` or :data:`Z_MAX`, with fixed seeds chosen by the tests, so that
the same submission always gets the same grade.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pytest
from scipy import stats

from autograder.jail.limits import Kind
from autograder.plugin import NotImplementedByStudent, StudentError

__all__ = [
    "HINT",
    "MISTAKE",
    "MOMENTS",
    "NOISELESS",
    "P_MIN",
    "TWO_PI",
    "Z_MAX",
    "Refusal",
    "as_array",
    "as_scalar",
    "assert_headings_wrapped",
    "assert_independent",
    "assert_refuses",
    "assert_same_moments",
    "assert_same_particles",
    "assert_seeded",
    "assert_uniform",
    "moved_without_noise",
    "pose_moments",
    "show",
    "two_sample_z",
    "wrap",
]

TWO_PI = 2.0 * math.pi

MISTAKE = pytest.mark.misconception
"""``@MISTAKE("round() instead of floor()")``: the typical mistake a test catches, in an
instructor's words (counted in the class summary)."""
HINT = pytest.mark.hint
"""``@HINT("...")``: a hint shown to a student whose submission fails the test; no hidden values."""

P_MIN = 1e-4
"""Statistical tests fail below this p-value."""
Z_MAX = 4.5
"""Two-sample z-tests fail above this |z| (two-sided p about 7e-6 per statistic)."""
NOISELESS = (0.0, 0.0, 0.0, 0.0)
"""Odometry noise parameters ``alphas`` of a motion without noise."""
MOMENTS = ("mean x", "mean y", "mean yaw", "var x", "var y", "var yaw")
"""The names of :func:`pose_moments`' six numbers, in order."""


def wrap(angle: Any) -> np.ndarray:
    """Angles wrapped to ``[-pi, pi)``: ``np.mod`` and a correction of the rounding to ``pi``."""
    w = np.mod(np.asarray(angle, dtype=np.float64) + math.pi, TWO_PI) - math.pi
    return np.where(w >= math.pi, w - TWO_PI, w)


def as_array(
    value: Any,
    call: str,
    shape: tuple[int, ...] | None = None,
    *,
    dtype: Any = np.float64,
    finite: bool = False,
) -> np.ndarray:
    """``value`` as an array of ``dtype`` (``None``: its own), or fail saying what came back.

    Fails on ``None`` (a forgotten ``return``), on what does not convert, on another ``shape``
    than the one given and, with ``finite``, on nan or inf.
    """
    if value is None:
        pytest.fail(f"{call} returned None: did you forget the `return`?")
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        what = "floats" if dtype is np.float64 else "numbers"
        pytest.fail(f"{call} returned a {type(value).__name__}, expected an array of {what}")
    if shape is not None and arr.shape != shape:
        pytest.fail(f"{call} returned shape {arr.shape}, expected {shape}")
    if finite and not np.all(np.isfinite(arr)):
        pytest.fail(f"{call} returned nan or inf")
    return arr


def as_scalar(value: Any, call: str) -> float:
    """``value`` as one float, or fail saying what came back instead."""
    if value is None:
        pytest.fail(f"{call} returned None: did you forget the `return`?")
    if np.ndim(value) != 0:
        pytest.fail(f"{call} returned shape {np.shape(value)}, expected a single float")
    try:
        return float(value)
    except (TypeError, ValueError):
        pytest.fail(f"{call} returned a {type(value).__name__}, expected a float")


def show(values: Any, fmt: str = ".6g") -> str:
    """Numbers as a short tuple for a message: ``(1.5, -2)``."""
    return "(" + ", ".join(f"{v:{fmt}}" for v in np.ravel(values)) + ")"


Refusal = tuple[str, tuple[Any, ...], str]
"""One bad call a function must refuse: ``(what is wrong, arguments, argument named)``.

The argument named is ``""`` where the contract asks for a ValueError with any message."""


def assert_refuses(fn: Callable[..., Any], name: str, cases: Sequence[Refusal]) -> None:
    """Fail unless the student's ``fn`` raises ValueError on each bad call of ``cases``.

    The message must name the argument where the case gives one (the contracts say "naming the
    argument"). A function that is not implemented, or that timed out or crashed, fails the
    test with the grader's own reason; any other exception, or a value returned, fails it with
    the case that was not refused.
    """
    for label, args, argument in cases:
        try:
            value = fn(*args)
        except NotImplementedByStudent:
            raise
        except StudentError as exc:
            if exc.kind != Kind.ERROR:
                raise  # a timeout, a crash, a result that cannot cross: the grader's own words
            if exc.exc_type != "ValueError":
                pytest.fail(
                    f"{name} with {label} raised {exc.exc_type}, expected a ValueError: check "
                    "the input first and raise ValueError with a message that says what is wrong"
                )
            if argument and argument not in exc.message:
                pytest.fail(
                    f"{name} with {label} raised ValueError, but its message does not name "
                    f"{argument!r}: say which argument is wrong, what was expected and what was "
                    "found"
                )
            continue
        pytest.fail(
            f"{name} with {label} returned a result ({_kind(value)}) instead of raising ValueError"
            + (f" naming {argument!r}" if argument else "")
        )


def _kind(value: Any) -> str:
    """What a returned value is, in a few words: ``array of shape (3, 2)``, ``float``."""
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape}"
    return type(value).__name__


def assert_headings_wrapped(
    poses: np.ndarray, call: str, name: str = "heading", fmt: str = ".4f"
) -> None:
    """Fail unless every heading ``poses[..., 2]`` lies in ``[-pi, pi)``.

    Parameters
    ----------
    poses : numpy.ndarray
        Poses ``(..., 3)`` as a student's function returned them.
    call : str
        The call, for the message.
    name : str, optional
        What the message calls the angle (``"yaw"``, ``"heading"``).
    fmt : str, optional
        How the message shows the first angle outside the interval.
    """
    th = poses[..., 2]
    bad = np.flatnonzero(np.atleast_1d(~((th >= -math.pi) & (th < math.pi))))
    if bad.size:
        pytest.fail(f"{call}: {name} {float(th.ravel()[bad[0]]):{fmt}} is outside [-pi, pi)")


def assert_same_particles(
    got: np.ndarray, want: np.ndarray, call: str, why: str, atol: float = 1e-7
) -> None:
    """Fail unless each particle of ``got`` is the one of ``want``, headings modulo 2 pi.

    Parameters
    ----------
    got, want : numpy.ndarray
        Particles ``(N, 3)``: the student's and the expected ones, in the same order.
    call : str
        The call, for the message.
    why : str
        Why ``want`` is expected, in a few words (the message's last part, in parentheses).
    atol : float, optional
        Largest difference allowed in each coordinate, metres and radians.
    """
    err = np.abs(got - want)
    err[:, 2] = np.abs(wrap(got[:, 2] - want[:, 2]))
    if not np.all(err <= atol):
        i = int(np.argmax(err.max(axis=1)))
        pytest.fail(
            f"{call}: particle {i} is at {np.round(got[i], 4).tolist()}, expected "
            f"{np.round(want[i], 4).tolist()} ({why})"
        )


def moved_without_noise(
    given: Any, particles: np.ndarray, odom_prev: np.ndarray, odom_now: np.ndarray
) -> np.ndarray:
    """The particles moved by one odometry step without noise, by ``given``'s motion model.

    Parameters
    ----------
    given : object
        The helpers a composition uses (the plugin's ``given`` fixture, or the reference's).
    particles : numpy.ndarray
        Particles ``(N, 3)`` before the step.
    odom_prev, odom_now : numpy.ndarray
        The odometry readings ``(3,)`` before and after the step.

    Returns
    -------
    numpy.ndarray
        The moved particles ``(N, 3)``, float64.
    """
    rng = np.random.default_rng(0)  # alphas 0: the draws are multiplied by 0
    moved = given.sample_motion_odometry(particles, odom_prev, odom_now, NOISELESS, rng)
    return np.asarray(moved, dtype=np.float64)


def pose_moments(particles: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The weighted means and variances of a particle set, named by :data:`MOMENTS`.

    Parameters
    ----------
    particles : numpy.ndarray
        Particles ``(N, 3)``.
    weights : numpy.ndarray
        Their weights ``(N,)``, normalised.

    Returns
    -------
    numpy.ndarray
        ``(mean x, mean y, mean yaw, var x, var y, var yaw)``: the yaw's circular mean, and its
        variance about it of the wrapped differences.
    """
    p, w = particles, weights
    yaw = math.atan2(float(w @ np.sin(p[:, 2])), float(w @ np.cos(p[:, 2])))
    mx, my = float(w @ p[:, 0]), float(w @ p[:, 1])
    return np.array(
        [
            mx,
            my,
            yaw,
            float(w @ (p[:, 0] - mx) ** 2),
            float(w @ (p[:, 1] - my) ** 2),
            float(w @ wrap(p[:, 2] - yaw) ** 2),
        ]
    )


def two_sample_z(mine: np.ndarray, theirs: np.ndarray, floor: float = 1e-12) -> np.ndarray:
    """Two-sample z statistics of the means of two independent samples, runs along axis 0.

    Parameters
    ----------
    mine, theirs : numpy.ndarray
        The samples, one run a row (or one value a run).
    floor : float, optional
        Smallest standard error divided by (two samples without spread).

    Returns
    -------
    numpy.ndarray
        ``(mean(mine) - mean(theirs)) / se`` per column, ``se`` from the samples' own variances.
    """
    se = np.sqrt(mine.var(axis=0, ddof=1) / len(mine) + theirs.var(axis=0, ddof=1) / len(theirs))
    return (mine.mean(axis=0) - theirs.mean(axis=0)) / np.maximum(se, floor)


def assert_same_moments(mine: np.ndarray, theirs: np.ndarray, call: str, whose: str) -> None:
    """Fail unless the pose moments of two sets of runs agree, by z-tests at :data:`Z_MAX`.

    Parameters
    ----------
    mine, theirs : numpy.ndarray
        :func:`pose_moments` of each run ``(runs, 6)``: the student's and the expected ones.
    call : str
        The call, for the message.
    whose : str
        Whose moments ``theirs`` are, for the message (``"the reference's"``).
    """
    runs = len(mine)
    zs = two_sample_z(mine, theirs)
    k = int(np.argmax(np.abs(zs)))
    if not abs(zs[k]) <= Z_MAX:
        pytest.fail(
            f"{call}: the posterior's {MOMENTS[k]} is {mine[:, k].mean():.4f} on average over "
            f"{runs} seeds, {whose} {theirs[:, k].mean():.4f} (z = {zs[k]:.1f})"
        )


def assert_uniform(values: np.ndarray, lo: float, hi: float, what: str) -> None:
    """Fail unless ``values`` pass a Kolmogorov-Smirnov test of the uniform law on ``[lo, hi]``.

    Parameters
    ----------
    values : numpy.ndarray
        The sample, one-dimensional.
    lo, hi : float
        The interval.
    what : str
        The call and the quantity, for the message (``"init_particles(...): x"``).
    """
    pvalue = stats.kstest(values, stats.uniform(loc=lo, scale=hi - lo).cdf).pvalue
    if not pvalue >= P_MIN:
        pytest.fail(
            f"{what} is not uniform on [{lo:.6g}, {hi:.6g}] (Kolmogorov-Smirnov p = "
            f"{pvalue:.2g}; mean {values.mean():.3f}, std {values.std():.3f})"
        )


def assert_independent(samples: np.ndarray, call: str, names: str) -> None:
    """Fail unless the columns of ``samples`` are uncorrelated (each ``|r| < 5 / sqrt(n)``).

    Parameters
    ----------
    samples : numpy.ndarray
        The sample ``(n, k)``, one quantity a column.
    call : str
        The call, for the message.
    names : str
        The columns' names, for the message (``"x, y and yaw"``).
    """
    k = samples.shape[1]
    corr = np.corrcoef(samples.T)[np.triu_indices(k, 1)]
    if not np.all(np.abs(corr) < 5.0 / math.sqrt(len(samples))):
        pytest.fail(
            f"{call}: {names} are correlated (largest |correlation| {np.abs(corr).max():.3f}): "
            "draw them independently"
        )


def assert_seeded(
    fn: Callable[..., Any], args: tuple[Any, ...], name: str, what: str, seeds: tuple[int, int]
) -> None:
    """Fail unless a function draws from its ``rng``: one seed twice alike, another seed not.

    Parameters
    ----------
    fn : callable
        The student's function, called as ``fn(*args, np.random.default_rng(seed))``.
    args : tuple
        Its arguments before ``rng``.
    name : str
        The function's name, for the message.
    what : str
        What it returns, for the message (``"particles"``).
    seeds : tuple of int
        The seed drawn twice, then the other one.
    """
    same, other = seeds
    a, b, c = (np.asarray(fn(*args, np.random.default_rng(s))) for s in (same, same, other))
    if not np.array_equal(a, b):
        pytest.fail(
            f"{name} gave different {what} for two generators with the same seed: draw from rng, "
            "not from np.random"
        )
    if np.array_equal(a, c):
        pytest.fail(f"{name} gave the same {what} for different seeds: it ignores rng")
