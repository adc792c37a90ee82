"""Reference solutions of notebook 04 (the particle filter with the resampling wheel).

A particle set is a float64 array ``(N, 3)`` of poses ``(x, y, theta)`` (metres, radians,
theta in ``[-pi, pi)``, ROS frames), with weights ``(N,)``: non-negative float64 summing to 1.
Every stochastic function takes an explicit ``rng: numpy.random.Generator``; everything is
vectorised over the particles (no Python loop over them).

The filter tracks the robot with wheel odometry (the prediction, Probabilistic Robotics
table 5.6: :func:`solutions.motion_models.sample_motion_odometry`) and the indoor positioning
system (the correction, :func:`ips_likelihood`), as the seed lab did, without its mistakes: a
real likelihood instead of ``1 / (|dtheta| + d)``, weights normalised in log space, resampling
only when the effective sample size drops, and a pose estimate that includes the yaw (circular
mean).

Functions (the catalogue's exercises, :mod:`labkit.exercises`):

* :func:`init_particles` -- uniform over a box ``bounds = (xmin, ymin, xmax, ymax)`` and yaw;
* :func:`ips_likelihood` -- Gaussian log-likelihood of an IPS reading, wrapped yaw difference;
* :func:`normalize_log_weights` -- log-sum-exp normalisation;
* :func:`effective_sample_size` -- ``1 / sum(w^2)``;
* :func:`resampling_wheel` -- the wheel, walked with steps that make it exactly multinomial;
* :func:`low_variance_resample` -- systematic resampling (table 4.4);
* :func:`estimate_pose` -- weighted mean, circular mean for yaw;
* :func:`particle_filter_step` -- predict, weight, resample when needed.

The whole filter on a recorded :class:`labkit.world.RunLog` (:func:`run_filter`,
:class:`FilterTrack`, :func:`odometry_at`) is :mod:`solutions.filter_run`, re-exported here.

Why one file of some 700 lines: :mod:`autograder.solve` writes each exercise of the solved
notebook from this module's own source, the function with the module-level helpers it uses
(``_particles``, ``_weights``, ``_wheel``, ...); a helper imported from another module of
:mod:`solutions` is left out of the solved cell (only the carry-over cell's functions of
earlier notebooks stand in for such imports). So the eight exercises and their private helpers
stay together here, and everything that is not an exercise lives elsewhere.

Examples
--------
>>> from labkit.filtering import FilterParams
>>> rng = np.random.default_rng(0)
>>> particles = init_particles(1000, (0.0, 0.0, 4.0, 4.0), rng)
>>> weights = np.full(1000, 1e-3)
>>> ips = np.array([1.0, 2.0, 0.5])
>>> for _ in range(5):  # standing still, five IPS readings
...     particles, weights = particle_filter_step(
...         particles, weights, [0, 0, 0], [0, 0, 0], ips, FilterParams(), rng)
>>> bool(np.linalg.norm(estimate_pose(particles, weights)[:2] - ips[:2]) < 0.3)
True
"""

from __future__ import annotations

import importlib
import math
import numbers
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.filtering import FilterParams
from solutions.motion_models import _common_turns, _float_array, _odom_pose, _sample_odometry

__all__ = [
    "RESET_CHI2",  # noqa: F822 (solutions.filter_run, re-exported by __getattr__)
    "FilterTrack",  # noqa: F822 (solutions.filter_run, re-exported by __getattr__)
    "effective_sample_size",
    "estimate_pose",
    "init_particles",
    "ips_likelihood",
    "low_variance_resample",
    "normalize_log_weights",
    "odometry_at",  # noqa: F822 (solutions.filter_run, re-exported by __getattr__)
    "particle_filter_step",
    "resampling_wheel",
    "run_filter",  # noqa: F822 (solutions.filter_run, re-exported by __getattr__)
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_TWO_PI: Final[float] = 2.0 * math.pi
_LOG_2PI: Final[float] = math.log(_TWO_PI)

_DRIVER: Final = frozenset({"RESET_CHI2", "FilterTrack", "odometry_at", "run_filter"})
"""The names of :mod:`solutions.filter_run` that this module re-exports."""


def __getattr__(name: str) -> Any:
    """The whole-run driver's names (:data:`_DRIVER`), from :mod:`solutions.filter_run`.

    Re-exported on first use (PEP 562): that module imports this one, so a top-level import of
    it here would be circular.
    """
    if name in _DRIVER:
        return getattr(importlib.import_module("solutions.filter_run"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------


def _wrap(angle: ArrayLike) -> FloatArray:
    """Wrap angles to ``[-pi, pi)``; values already in range are returned bit-for-bit.

    The same computation as ``solutions.motion_models._wrap`` (its docstring says why it is
    written this way); kept here so that this module's functions stand on their own.
    """
    a = np.asarray(angle, dtype=np.float64)
    wrapped = a - _TWO_PI * np.floor((a + np.pi) / _TWO_PI)
    correction = np.subtract(wrapped >= np.pi, wrapped < -np.pi, dtype=np.float64)
    return wrapped - _TWO_PI * correction


def _particles(particles: ArrayLike, fn: str) -> FloatArray:
    """Validated particle set ``(N, 3)``, N >= 1, finite."""
    p = _float_array(particles, fn, "particles", "an (N, 3) array of poses")
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{fn}: particles must have shape (N, 3), found shape {p.shape}")
    if p.shape[0] == 0:
        raise ValueError(f"{fn}: particles is an empty particle set (shape {p.shape}); need N >= 1")
    if not np.isfinite(p).all():
        raise ValueError(f"{fn}: particles must be finite, found non-finite values")
    return p


def _positive(value: float, fn: str, name: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{fn}: {name} must be a finite number > 0 ({unit}), found {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{fn}: {name} must be a finite number > 0 ({unit}), found {value!r}")
    return v


def _weights(weights: ArrayLike, fn: str) -> FloatArray:
    """Validated weights ``(N,)``: finite, >= 0, positive sum (need not sum to 1)."""
    w = _float_array(weights, fn, "weights", "a 1-D array of non-negative numbers")
    if w.ndim != 1:
        raise ValueError(f"{fn}: weights must be a 1-D array (N,), found shape {w.shape}")
    if w.shape[0] == 0:
        raise ValueError(f"{fn}: weights is empty; need N >= 1 weights")
    if not np.isfinite(w).all():
        raise ValueError(
            f"{fn}: weights must be finite, found {int(np.sum(~np.isfinite(w)))} "
            "non-finite value(s) (nan or inf)"
        )
    if w.min() < 0:  # min: no boolean temporary (w is finite and not empty here)
        raise ValueError(f"{fn}: weights must be >= 0, found negative weight {float(w.min())!r}")
    total = float(w.sum())
    if not total > 0.0:
        raise ValueError(f"{fn}: weights are all zero; need at least one positive weight")
    if not math.isfinite(total):
        raise ValueError(f"{fn}: weights sum to {total!r}; scale them down (normalise first)")
    return w


def _particles_and_weights(
    particles: ArrayLike, weights: ArrayLike, fn: str
) -> tuple[FloatArray, FloatArray]:
    """Validated particles ``(N, 3)`` and their weights ``(N,)``, one weight per particle."""
    p = _particles(particles, fn)
    w = _weights(weights, fn)
    if w.shape[0] != p.shape[0]:
        raise ValueError(
            f"{fn}: weights must have one entry per particle: {p.shape[0]} particles, "
            f"found {w.shape[0]} weights"
        )
    return p, w


def _rng(rng: object, fn: str) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(
            f"{fn}: rng must be a numpy.random.Generator (np.random.default_rng(seed)), "
            f"found {type(rng).__name__}"
        )
    return rng


# --------------------------------------------------------------------------------------------
# the exercises
# --------------------------------------------------------------------------------------------


def init_particles(
    n: int, bounds: tuple[float, float, float, float], rng: np.random.Generator
) -> FloatArray:
    """``n`` particles drawn uniformly over a box of positions and over all headings.

    Parameters
    ----------
    n : int
        Number of particles, ``>= 1``.
    bounds : tuple of 4 floats
        The box ``(xmin, ymin, xmax, ymax)`` in metres, world frame, with ``xmin < xmax`` and
        ``ymin < ymax``: the order of :attr:`labkit.world.World.bounds` and
        :meth:`labkit.grid.GridSpec.covering`, so ``load_world("lab_room").bounds`` is a valid
        box (the whole map, walls included: the filter does not know where the floor is).
    rng : numpy.random.Generator
        Source of randomness: one call ``rng.random((n, 3))``.

    Returns
    -------
    ndarray of float64, shape (n, 3)
        ``x`` uniform in ``[xmin, xmax)``, ``y`` uniform in ``[ymin, ymax)``, ``theta`` uniform
        in ``[-pi, pi)``, independent.

    Raises
    ------
    ValueError
        If ``n`` is not an integer ``>= 1``, or ``bounds`` is not four finite numbers with
        ``xmin < xmax`` and ``ymin < ymax``.

    Examples
    --------
    >>> p = init_particles(5, (-7.5, -7.5, 7.5, 7.5), np.random.default_rng(0))
    >>> p.shape, bool(np.all(np.abs(p[:, :2]) <= 7.5)), bool(np.all(np.abs(p[:, 2]) <= np.pi))
    ((5, 3), True, True)
    >>> init_particles(0, (0, 0, 1, 1), np.random.default_rng(0))
    Traceback (most recent call last):
    ...
    ValueError: init_particles: n must be an integer >= 1 (a particle count), found 0
    """
    fn = "init_particles"
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise ValueError(f"{fn}: n must be an integer >= 1 (a particle count), found {n!r}")
    b = _float_array(bounds, fn, "bounds", "(xmin, ymin, xmax, ymax) in metres")
    if b.shape != (4,) or not np.all(np.isfinite(b)):
        raise ValueError(
            f"{fn}: bounds must be 4 finite numbers (xmin, ymin, xmax, ymax) in metres, "
            f"found {bounds!r}"
        )
    xmin, ymin, xmax, ymax = (float(v) for v in b)
    if not (xmin < xmax and ymin < ymax):
        raise ValueError(
            f"{fn}: bounds must satisfy xmin < xmax and ymin < ymax (order: xmin, ymin, xmax, "
            f"ymax), found {bounds!r}"
        )
    u = _rng(rng, fn).random((int(n), 3))
    out = np.empty((int(n), 3), dtype=np.float64)
    out[:, 0] = xmin + (xmax - xmin) * u[:, 0]
    out[:, 1] = ymin + (ymax - ymin) * u[:, 1]
    out[:, 2] = _wrap(-np.pi + _TWO_PI * u[:, 2])
    # rounding can land exactly on the upper edge: keep the half-open box
    out[:, 0] = np.where(out[:, 0] >= xmax, xmin, out[:, 0])
    out[:, 1] = np.where(out[:, 1] >= ymax, ymin, out[:, 1])
    return out


def ips_likelihood(
    particles: ArrayLike, ips_pose: ArrayLike, sigma_xy: float, sigma_yaw: float
) -> FloatArray:
    """Log-likelihood of one IPS reading for every particle.

    The IPS measures the pose with independent Gaussian errors: ``N(0, sigma_xy^2)`` in ``x``
    and in ``y``, and ``N(0, sigma_yaw^2)`` in the yaw, the yaw error taken as the *wrapped*
    difference (so a reading of ``-3.1`` supports a particle at ``+3.1``, and the seed lab's IPS
    yaw in ``[-2 pi, 0)`` works as is). For a particle ``(x, y, theta)`` and a reading
    ``(zx, zy, zyaw)``::

        log p(z | x) = - ((zx - x)^2 + (zy - y)^2) / (2 sigma_xy^2)
                       - wrap(zyaw - theta)^2 / (2 sigma_yaw^2)
                       - log(2 pi sigma_xy^2) - log(sqrt(2 pi) sigma_yaw)

    the log density of the reading (the yaw part is the normal density of the wrapped
    difference, which is the wrapped normal up to terms below ``exp(-2 pi^2 / sigma_yaw^2)``,
    negligible for ``sigma_yaw < 1`` rad). Only differences between particles matter to the
    filter: compare two implementations up to an additive constant.

    Parameters
    ----------
    particles : array_like of float, shape (N, 3)
        Particle poses, metres and radians.
    ips_pose : array_like of float, shape (3,)
        The IPS reading ``(x, y, yaw)``, metres and radians (yaw in any range).
    sigma_xy : float
        Position noise standard deviation, metres, ``> 0``.
    sigma_yaw : float
        Yaw noise standard deviation, radians, ``> 0``.

    Returns
    -------
    ndarray of float64, shape (N,)
        Log-likelihoods, finite (never ``-inf``: a far particle is unlikely, not impossible).

    Raises
    ------
    ValueError
        Naming the argument: particles not ``(N, 3)`` or empty or non-finite, a reading not
        ``(3,)`` or non-finite, a sigma that is not a finite number ``> 0``.

    Examples
    --------
    >>> p = np.array([[1.0, 2.0, 3.1], [1.3, 2.0, -3.1], [1.0, 2.0, 0.0]])
    >>> ll = ips_likelihood(p, [1.0, 2.0, -3.1], sigma_xy=0.3, sigma_yaw=0.2)
    >>> (ll - ll[0]).round(3).tolist()  # yaw 0.083 rad off the short way; 0.3 m; 3.1 rad
    [0.0, -0.414, -120.039]
    """
    fn = "ips_likelihood"
    p = _particles(particles, fn)
    z = _odom_pose(ips_pose, fn, "ips_pose")
    sxy = _positive(sigma_xy, fn, "sigma_xy", "metres")
    syaw = _positive(sigma_yaw, fn, "sigma_yaw", "radians")
    return _log_likelihood(p, z, sxy, syaw)


def _log_likelihood(p: FloatArray, z: FloatArray, sxy: float, syaw: float) -> FloatArray:
    """:func:`ips_likelihood` on validated input.

    The yaw difference is wrapped by subtracting the nearest multiple of ``2 pi``
    (``np.rint``): that is ``wrap(zyaw - theta)`` except that an exact ``+-pi`` may come out
    as ``+pi`` rather than ``-pi``, which the square cannot tell apart. Four array operations
    instead of :func:`_wrap`'s ten, for any ``theta`` and ``zyaw``.

    Computed in place in two arrays of N floats (three when the particles' yaw differences
    span more than one multiple of ``2 pi``), the first of them returned (the filter calls
    this at every step: fewer temporaries, less time), with the values of the formula
    ``(dx^2 + dy^2) (-1 / (2 sxy^2)) + dyaw^2 (-1 / (2 syaw^2)) + const`` evaluated in that
    order.
    """
    zx, zy, zyaw = z.tolist()
    out = np.subtract(zx, p[:, 0])  # dx, then the whole log-likelihood
    out *= out
    d = np.subtract(zy, p[:, 1])  # dy, then dyaw
    d *= d
    out += d  # dx^2 + dy^2
    out *= -0.5 / (sxy * sxy)
    np.subtract(zyaw, p[:, 2], out=d)  # dyaw
    common = _common_turns(d)
    if common is None:  # different turns: each element's own, in place in one array
        turns = np.divide(d, _TWO_PI)
        np.rint(turns, out=turns)
        turns *= _TWO_PI
        d -= turns  # dyaw wrapped
    elif common != 0:  # every element is in the same turn
        d -= _TWO_PI * common
    d *= d
    d *= -0.5 / (syaw * syaw)
    out += d
    out += -(_LOG_2PI + 2.0 * math.log(sxy)) - (0.5 * _LOG_2PI + math.log(syaw))
    return out


def normalize_log_weights(log_weights: ArrayLike) -> FloatArray:
    """Weights from log-weights: ``w_i = exp(l_i) / sum_j exp(l_j)``, computed stably.

    The log-sum-exp trick: subtract ``max(l)`` before exponentiating, so the largest term is
    ``exp(0) = 1`` and nothing overflows or underflows to an all-zero vector, whatever the
    scale (log-weights of ``-1e4`` are ordinary after a few IPS readings: ``exp(-1e4)`` is 0 in
    float64). ``-inf`` entries (particles ruled out) get weight 0.

    Parameters
    ----------
    log_weights : array_like of float, shape (N,)
        Unnormalised log-weights (natural log), finite or ``-inf``.

    Returns
    -------
    ndarray of float64, shape (N,)
        Non-negative weights summing to 1 (to rounding).

    Raises
    ------
    ValueError
        If the input is empty or not 1-D, holds ``nan`` or ``+inf``, or is all ``-inf`` (no
        particle has any weight).

    Examples
    --------
    >>> normalize_log_weights([-10000.0, -10000.0 + np.log(3.0)]).round(6).tolist()
    [0.25, 0.75]
    >>> normalize_log_weights([0.0, -np.inf]).tolist()
    [1.0, 0.0]
    """
    fn = "normalize_log_weights"
    lw = _float_array(log_weights, fn, "log_weights", "a 1-D array of log-weights")
    if lw.ndim != 1:
        raise ValueError(f"{fn}: log_weights must be a 1-D array (N,), found shape {lw.shape}")
    if lw.shape[0] == 0:
        raise ValueError(f"{fn}: log_weights is empty; need N >= 1")
    if np.any(np.isnan(lw)):
        raise ValueError(f"{fn}: log_weights must not hold nan, found {int(np.isnan(lw).sum())}")
    if np.any(lw == np.inf):
        raise ValueError(f"{fn}: log_weights must not hold +inf (an infinite weight)")
    top = float(lw.max())
    if top == -np.inf:
        raise ValueError(f"{fn}: log_weights are all -inf: every weight is zero")
    w = np.exp(lw - top)
    return w / w.sum()


def effective_sample_size(weights: ArrayLike) -> float:
    """Kish's effective sample size of weights, normalised first: ``1 / sum(w_i^2)``.

    ``N`` for equal weights, 1 when one particle holds all the weight. The weights need not sum
    to 1: with ``w_i / sum_j w_j`` in the formula, the result is ``(sum w)^2 / sum(w^2)`` of the
    weights given.

    Parameters
    ----------
    weights : array_like of float, shape (N,)
        Non-negative weights with a positive sum, normalised or not.

    Returns
    -------
    float
        In ``[1, N]``, a number of particles.

    Raises
    ------
    ValueError
        If the weights are empty, not 1-D, non-finite, negative or all zero.

    Examples
    --------
    >>> effective_sample_size(np.full(4, 0.25)), effective_sample_size([1.0, 0.0, 0.0])
    (4.0, 1.0)
    >>> effective_sample_size([0.5, 0.5, 0.0, 0.0])
    2.0
    """
    w = _weights(weights, "effective_sample_size")
    w = w / w.sum()
    return float(1.0 / np.dot(w, w))


def _cumulative(w: FloatArray) -> FloatArray:
    """Cumulative weights scaled so the last one is exactly N (the wheel's circumference)."""
    c = np.cumsum(w)
    c *= w.shape[0] / c[-1]
    c[-1] = w.shape[0]
    return c


def resampling_wheel(weights: ArrayLike, rng: np.random.Generator) -> IntArray:
    """Draw N particle indices with the resampling wheel: exactly multinomial(N, w).

    Thrun's resampling wheel (Udacity CS373, after Probabilistic Robotics' low-variance
    sampler) lays the particles around a wheel, particle ``i`` taking an arc of length ``w_i``,
    starts at a random particle and walks forwards by random steps ``U(0, 2 max w)``, taking
    the particle under the pointer after every step. Walked as a loop it costs ``O(N)`` steps
    on average, and as a picture it explains resampling well; but its steps make neighbouring
    draws correlated and its start (a random *particle*, not a random point of the wheel)
    favours light particles, so its draws are only approximately independent draws from
    ``w``: with very unequal weights the bias is measurable (weights ``(0.02,) * 5 + (0.9,)``,
    240,000 draws of Thrun's loop: the heavy particle drawn 0.903 of the time, the light one
    after it 0.0185 instead of 0.02, five standard errors off).

    This reference keeps the wheel and walks it with the steps that make it **exact**: a walk
    starting at a uniformly random point, then ``N`` steps with independent exponential
    lengths, scaled so the walk goes exactly once around, stops at ``N`` points that are
    distributed as ``N`` independent uniform points of the wheel, sorted (the spacings of
    sorted uniforms are normalised exponentials; Devroye, *Non-Uniform Random Variate
    Generation*, 1986, V.2). The particle under each point is then an independent draw from
    the weights: the counts are multinomial(N, w), and a particle of weight 0 is never drawn.
    Vectorised: one cumulative sum for the steps and one ``searchsorted`` for the particles
    under them.

    Parameters
    ----------
    weights : array_like of float, shape (N,)
        Non-negative weights with a positive sum (normalised or not).
    rng : numpy.random.Generator
        Source of randomness: one ``rng.random()`` (the start), then
        ``rng.standard_exponential(N + 1)`` (the steps).

    Returns
    -------
    ndarray of int64, shape (N,)
        Indices into the particle set, in the order the wheel meets them: entry ``k - 1`` is
        the particle under the ``k``-th pointer (ascending from the start, cyclically).

    Raises
    ------
    ValueError
        If the weights are empty, not 1-D, non-finite, negative or all zero.

    Examples
    --------
    >>> idx = resampling_wheel([0.0, 0.5, 0.0, 0.5], np.random.default_rng(0))
    >>> idx.dtype, idx.shape, sorted(set(idx.tolist())) <= [1, 3]
    (dtype('int64'), (4,), True)
    >>> idx = resampling_wheel(np.full(4, 0.25), np.random.default_rng(1))
    >>> int(np.bincount(idx, minlength=4).sum())
    4
    """
    fn = "resampling_wheel"
    return _wheel(_weights(weights, fn), _rng(rng, fn))


def _wheel(w: FloatArray, gen: np.random.Generator) -> IntArray:
    """:func:`resampling_wheel` on validated input."""
    n = w.shape[0]
    c = _cumulative(w)  # the wheel, circumference n
    start = gen.random() * n
    steps = gen.standard_exponential(n + 1)
    walk = np.cumsum(steps)
    pointer = start + walk[:n] * (n / walk[-1])  # n sorted uniforms on [start, start + n)
    pointer = np.mod(pointer, n)
    idx = np.searchsorted(c, pointer, side="right")
    return np.minimum(idx, n - 1).astype(np.int64, copy=False)


def low_variance_resample(weights: ArrayLike, rng: np.random.Generator) -> IntArray:
    """Draw N particle indices by low-variance (systematic) resampling.

    Probabilistic Robotics, table 4.4: one random offset ``r ~ U(0, 1/N)``, then the N
    equally spaced pointers ``r + k / N``, ``k = 0..N-1``, on the cumulative weights; particle
    ``i`` is taken once for every pointer in its interval ``[c_(i-1), c_i)``. Each draw still
    picks particle ``i`` with probability ``w_i``, but the count of particle ``i`` is always
    ``floor(N w_i)`` or ``ceil(N w_i)``: far less variance than multinomial (the counts'
    variance is at most 1/4 instead of ``N w_i (1 - w_i)``), and equal weights are kept exactly
    (each particle once). The half-open intervals mean a weight-0 particle is never taken
    (table 4.4's ``while U > c`` would take particle 0 when ``r = 0`` even if ``w_0 = 0``).

    Parameters
    ----------
    weights : array_like of float, shape (N,)
        Non-negative weights with a positive sum (normalised or not).
    rng : numpy.random.Generator
        Source of randomness: one ``rng.random()``.

    Returns
    -------
    ndarray of int64, shape (N,)
        Indices into the particle set, ascending.

    Raises
    ------
    ValueError
        If the weights are empty, not 1-D, non-finite, negative or all zero.

    Examples
    --------
    >>> low_variance_resample([0.1, 0.6, 0.3], np.random.default_rng(0)).tolist()
    [1, 1, 2]
    >>> low_variance_resample(np.full(5, 0.2), np.random.default_rng(0)).tolist()
    [0, 1, 2, 3, 4]
    """
    fn = "low_variance_resample"
    return _systematic(_weights(weights, fn), _rng(rng, fn))


def _systematic(w: FloatArray, gen: np.random.Generator) -> IntArray:
    """:func:`low_variance_resample` on validated input, in O(N).

    With the cumulative weights ``c`` in units of 1/N (``c_N = N``) and the pointers
    ``r + k``, particle ``i`` is taken once for each pointer in ``[c_(i-1), c_i)``, that is
    ``taken_i - taken_(i-1)`` times, with ``taken_i = ceil(c_i - r)`` the number of pointers
    below ``c_i``: no search needed. A difference of two ceilings of numbers ``N w_i`` apart is
    ``floor(N w_i)`` or ``ceil(N w_i)``, and 0 for ``w_i = 0``.

    The indices themselves: pointer ``k`` lands on the first particle with ``taken_i > k``,
    whose index is the number of particles with ``taken_i <= k`` (``taken`` never decreases),
    so the index array is the running total of a histogram of ``taken``: ``np.bincount`` and
    ``np.cumsum``, two passes (the same indices as ``np.repeat(np.arange(N), counts)``, at
    half its cost).
    """
    n = w.shape[0]
    c = _cumulative(w)  # in units of 1/N: pointer k sits at r + k
    c -= gen.random()  # in place (c is ours): c_i - r
    np.ceil(c, out=c)  # taken_i, the pointers below c_i, in [0, N]
    hits = np.bincount(c.astype(np.int64), minlength=n + 1)[:n]  # hits[k] = #{i: taken_i = k}
    return np.cumsum(hits, out=hits)  # in place: #{i: taken_i <= k}, the particle of pointer k


def estimate_pose(particles: ArrayLike, weights: ArrayLike) -> FloatArray:
    """The weighted mean pose of a particle set, with a circular mean for the yaw.

    ``x`` and ``y`` are weighted means; the yaw is the direction of the weighted mean of the
    unit vectors ``(cos theta_i, sin theta_i)``, ``atan2(sum w_i sin theta_i, sum w_i cos
    theta_i)``, so that particles at ``+3.1`` and ``-3.1`` rad average to ``pi``, not 0 (the
    seed lab never estimated the yaw at all). When the unit vectors cancel exactly (headings
    spread evenly round the circle) the mean direction is undefined and 0 is returned.

    Parameters
    ----------
    particles : array_like of float, shape (N, 3)
        Particle poses, metres and radians.
    weights : array_like of float, shape (N,)
        Non-negative weights with a positive sum (normalised or not).

    Returns
    -------
    ndarray of float64, shape (3,)
        ``(x, y, theta)``, theta in ``[-pi, pi)``.

    Raises
    ------
    ValueError
        On an empty or malformed particle set, weights of another length, or invalid weights
        (empty, non-finite, negative, all zero).

    Examples
    --------
    >>> p = np.array([[0.0, 0.0, 3.1], [2.0, 1.0, -3.1]])
    >>> estimate_pose(p, [0.5, 0.5]).round(4).tolist()
    [1.0, 0.5, -3.1416]
    """
    p, w = _particles_and_weights(particles, weights, "estimate_pose")
    w = w / w.sum()
    xy = w @ p[:, :2]
    yaw = math.atan2(float(w @ np.sin(p[:, 2])), float(w @ np.cos(p[:, 2])))
    return np.array([xy[0], xy[1], float(_wrap(yaw))], dtype=np.float64)


@dataclass(frozen=True)
class _StepInfo:
    ess: float  # effective sample size after weighting, before resampling
    resampled: bool
    log_evidence: float  # log of sum_i w_i p(z | x_i), the reading's predictive density; nan


def particle_filter_step(
    particles: ArrayLike,
    weights: ArrayLike,
    odom_prev: ArrayLike,
    odom_now: ArrayLike,
    ips_pose: ArrayLike | None,
    params: FilterParams,
    rng: np.random.Generator,
) -> tuple[FloatArray, FloatArray]:
    """One step of the IPS particle filter: predict, weight, resample when needed.

    1. **Predict**: move every particle by the odometry displacement from ``odom_prev`` to
       ``odom_now`` with :func:`~solutions.motion_models.sample_motion_odometry` and
       ``params.alphas``.
    2. **Weight** (when there is a reading): ``log w_i += log p(ips_pose | particle_i)``
       (:func:`ips_likelihood`, ``params.sigma_xy``, ``params.sigma_yaw``), normalised in log
       space (:func:`normalize_log_weights`). Weights are multiplied, not replaced: a filter
       that did not resample at the last step still remembers its evidence.
    3. **Resample** when the effective sample size is below ``params.resample_threshold * N``
       (:func:`effective_sample_size`), with ``params.resampler`` (``"low_variance"`` or
       ``"wheel"``); the weights then become ``1 / N``.

    Parameters
    ----------
    particles : array_like of float, shape (N, 3)
        Particle poses, world frame, metres and radians.
    weights : array_like of float, shape (N,)
        Their weights, non-negative with a positive sum (normalised on the way).
    odom_prev, odom_now : array_like of float, shape (3,)
        Odometry poses (odom frame) at the previous step and now.
    ips_pose : array_like of float, shape (3,), or None
        The IPS reading taken now, ``(x, y, yaw)``; ``None`` when there is none (prediction
        only: the weights come back normalised but otherwise unchanged and nothing is
        resampled).
    params : labkit.filtering.FilterParams
        Noise model and resampling policy.
    rng : numpy.random.Generator
        Source of randomness: the motion noise first (``3 N`` standard normals, the numbers of
        ``rng.standard_normal((3, N))``, see
        :func:`~solutions.motion_models.sample_motion_odometry`), then the resampler's draws
        when it resamples.

    Returns
    -------
    particles : ndarray of float64, shape (N, 3)
        New particle poses (a new array; the inputs are not modified).
    weights : ndarray of float64, shape (N,)
        New weights, summing to 1.

    Raises
    ------
    ValueError
        Naming the argument, on malformed or non-finite particles, odometry or reading,
        invalid weights, weights of another length than the particles, or ``params`` that is
        not a :class:`~labkit.filtering.FilterParams`.

    Examples
    --------
    >>> rng = np.random.default_rng(3)
    >>> p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [5.0, 5.0, 2.0]])
    >>> p2, w2 = particle_filter_step(p, np.full(3, 1 / 3), [0, 0, 0], [0.5, 0, 0],
    ...                               [0.5, 0.0, 0.0], FilterParams(alphas=(0, 0, 0, 0)), rng)
    >>> p2.round(3).tolist(), w2.round(3).tolist()  # ESS near 1 < 1.5: resampled
    ([[0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.0, 0.0]], [0.333, 0.333, 0.333])
    """
    moved, w, _ = _step(particles, weights, odom_prev, odom_now, ips_pose, params, rng)
    return moved, w


def _step(
    particles: ArrayLike,
    weights: ArrayLike,
    odom_prev: ArrayLike,
    odom_now: ArrayLike,
    ips_pose: ArrayLike | None,
    params: FilterParams,
    rng: np.random.Generator,
) -> tuple[FloatArray, FloatArray, _StepInfo]:
    """:func:`particle_filter_step`, also returning what happened (:class:`_StepInfo`)."""
    fn = "particle_filter_step"
    if not isinstance(params, FilterParams):
        raise ValueError(
            f"{fn}: params must be a labkit.filtering.FilterParams, found {type(params).__name__}"
        )
    p, w = _particles_and_weights(particles, weights, fn)
    prev = _odom_pose(odom_prev, fn, "odom_prev")
    now = _odom_pose(odom_now, fn, "odom_now")
    z = None if ips_pose is None else _odom_pose(ips_pose, fn, "ips_pose")
    gen = _rng(rng, fn)

    # sample_motion_odometry without validating again what was validated above
    moved = _sample_odometry(p, prev, now, params.alphas, gen)
    w = w / w.sum()  # a new array: the in-place operations below never touch the input
    if z is None:
        return moved, w, _StepInfo(effective_sample_size(w), False, math.nan)
    with np.errstate(divide="ignore"):  # a weight of 0 is a log-weight of -inf
        log_w = np.log(w, out=w)  # in place, as every step below: no temporaries of N floats
    log_w += _log_likelihood(moved, z, params.sigma_xy, params.sigma_yaw)
    top = float(log_w.max())  # finite: w has a positive entry, the likelihood is finite
    log_w -= top
    e = np.exp(log_w, out=log_w)  # normalised in log space: the largest term is exp(0) = 1
    total = float(e.sum())
    log_evidence = top + math.log(total)  # log sum_i w_i p(z | x_i)
    w = np.divide(e, total, out=e)
    n = w.shape[0]
    ess = float(1.0 / np.dot(w, w))
    if ess >= params.resample_threshold * n:
        return moved, w, _StepInfo(ess, False, log_evidence)
    resample = _wheel if params.resampler == "wheel" else _systematic
    idx = resample(w, gen)
    # np.take copies whole rows; moved[idx] goes through numpy's general fancy indexing,
    # 4x slower on (N, 3) rows
    return np.take(moved, idx, axis=0), np.full(n, 1.0 / n), _StepInfo(ess, True, log_evidence)
