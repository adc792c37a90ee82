"""How spread a particle cloud is, and adaptive tempering (notebook 05's global localization).

* :func:`cloud_spread` -- a weighted cloud's spread in position (metres) and heading (radians);
* :func:`is_compact` -- whether it has collapsed onto one place (:data:`COMPACT_SPREAD`): the
  rule by which global localization stops tempering (the reference driver, the lecturer's demo
  and notebook 05 share it);
* :func:`tempering_power` -- the largest power on a scan's likelihood that keeps a given share
  of the particles effective.

Re-exported by :mod:`labkit.localization`, where notebook 05 imports them.

Examples
--------
>>> is_compact([[0.0, 0.0, 0.0], [0.2, 0.0, 0.1]], [1.0, 1.0])
True
"""

from __future__ import annotations

import math
import numbers
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize

__all__ = ["COMPACT_SPREAD", "cloud_spread", "is_compact", "tempering_power"]

FloatArray = NDArray[np.float64]

COMPACT_SPREAD: Final[tuple[float, float]] = (0.5, 0.3)
"""A cloud is compact below this spread: 0.5 m in position and 0.3 rad (17 degrees) in heading
(:func:`cloud_spread`). Two rooms' twin clusters 7 m apart are 3.5 m wide together."""


def _floats(value: ArrayLike, fn: str, name: str) -> FloatArray:
    """``value`` as a float64 array, or a ``ValueError`` naming the argument."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"{fn}: {name} must be an array of numbers, found {type(value).__name__}"
        ) from None


def cloud_spread(particles: ArrayLike, weights: ArrayLike) -> tuple[float, float]:
    """How widely a weighted particle set is spread: in position and in heading.

    The position spread is the weighted root-mean-square distance of the particles from their
    weighted mean position; the heading spread is the circular standard deviation
    ``sqrt(-2 ln R)`` of their yaws, where ``R`` is the length of the weighted mean of the unit
    vectors ``(cos theta, sin theta)`` (0 when every particle has the same heading, infinite when
    the headings cancel out). A filter whose cloud has collapsed onto one place has both small;
    a cloud split between two tight clusters ``D`` apart, with shares ``s`` and ``1 - s`` of
    the weight, has a position spread of ``D sqrt(s (1 - s))``: half their distance when they
    share it equally, little when one of them is faint.

    Parameters
    ----------
    particles : array_like of float, shape (N, 3)
        Poses ``(x, y, theta)``, metres and radians.
    weights : array_like of float, shape (N,)
        Non-negative weights with a positive sum (normalised here).

    Returns
    -------
    position : float
        Metres.
    heading : float
        Radians, ``>= 0`` (``inf`` when ``R`` is 0).

    Raises
    ------
    ValueError
        If the shapes do not match, a value is not finite, or the weights are negative or sum
        to 0.

    Examples
    --------
    >>> two = [[0.0, 0.0, 0.1], [2.0, 0.0, 0.1]]  # 2 m apart, same heading
    >>> position, heading = cloud_spread(two, [1.0, 1.0])
    >>> float(position), round(float(heading), 12)
    (1.0, 0.0)
    """
    fn = "cloud_spread"
    p = _floats(particles, fn, "particles")
    w = _floats(weights, fn, "weights")
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0 or not np.isfinite(p).all():
        raise ValueError(
            f"{fn}: particles must be a non-empty (N, 3) array of finite poses, found shape "
            f"{p.shape}"
        )
    if w.shape != (p.shape[0],) or not np.isfinite(w).all() or w.min() < 0 or w.sum() <= 0:
        raise ValueError(
            f"{fn}: weights must be {p.shape[0]} finite numbers >= 0 with a positive sum, found "
            f"shape {w.shape}"
        )
    w = w / w.sum()
    mean = w @ p[:, :2]
    position = math.sqrt(max(float(w @ np.sum((p[:, :2] - mean) ** 2, axis=1)), 0.0))
    resultant = min(math.hypot(float(w @ np.cos(p[:, 2])), float(w @ np.sin(p[:, 2]))), 1.0)
    heading = math.sqrt(-2.0 * math.log(resultant)) if resultant > 0 else math.inf
    return position, heading


def is_compact(
    particles: ArrayLike, weights: ArrayLike, bounds: tuple[float, float] = COMPACT_SPREAD
) -> bool:
    """Whether a weighted cloud is below ``bounds`` in both of :func:`cloud_spread`'s spreads.

    Parameters
    ----------
    particles : array_like of float, shape (N, 3)
        Poses ``(x, y, theta)``, metres and radians.
    weights : array_like of float, shape (N,)
        Non-negative weights with a positive sum.
    bounds : (float, float), optional
        Position spread (metres) and heading spread (radians); default :data:`COMPACT_SPREAD`.

    Returns
    -------
    bool

    Examples
    --------
    >>> twins = [[0.0, 0.0, 0.0], [7.0, 0.0, 0.0]]  # one place, and its twin 7 m away
    >>> is_compact(twins, [1.0, 1.0]), is_compact(twins, [1.0, 0.0])
    (False, True)
    """
    position, heading = cloud_spread(particles, weights)
    return position < bounds[0] and heading < bounds[1]


def _ess_with_power(log_lik: FloatArray, log_w: FloatArray, power: float) -> float:
    """Effective sample size of the weights ``w_i * p_i^power`` (``1 / sum of squares``)."""
    x = log_w + power * log_lik
    x = x - x.max()
    w = np.exp(x)
    return float(w.sum() ** 2 / np.dot(w, w))


def tempering_power(
    log_likelihood: ArrayLike,
    weights: ArrayLike,
    min_ess: float,
    most: float = 1.0,
    least: float = 1e-3,
) -> float:
    """The largest tempering power that keeps ``min_ess`` of the particles effective.

    Adaptive tempering (as in sequential Monte Carlo samplers): the power ``alpha`` on the
    scan's likelihood is the largest in ``[least, most]`` for which the updated weights
    ``w_i * p(z | x_i)^alpha`` keep an effective sample size of at least ``min_ess * N``.
    A scan that barely tells the particles apart is taken whole (``most``); one that would leave
    a handful of lucky particles is flattened just enough. The root is found with
    :func:`scipy.optimize.brentq` on the effective sample size, computed in log space.

    Parameters
    ----------
    log_likelihood : array_like of float, shape (N,)
        ``log p(z | x_i)`` of each particle, untempered (``-inf`` allowed, not ``+inf`` or NaN).
    weights : array_like of float, shape (N,)
        The particles' weights before the update, ``>= 0`` with a positive sum.
    min_ess : float
        The effective sample size to keep, as a fraction of ``N``, in ``(0, 1]``.
    most, least : float, optional
        The largest and the smallest power returned, ``0 < least <= most <= 1``; ``least`` is
        returned when even it leaves fewer effective particles (``0`` would ignore the scan).

    Returns
    -------
    float
        The power, in ``[least, most]``.

    Raises
    ------
    ValueError
        If a shape or value is out of range, naming the argument.

    Examples
    --------
    >>> flat = np.zeros(100)  # a scan that fits every particle alike
    >>> tempering_power(flat, np.ones(100), 0.5)
    1.0
    >>> sharp = np.r_[0.0, np.full(99, -50.0)]  # one particle fits by e^50
    >>> alpha = tempering_power(sharp, np.ones(100), 0.5)
    >>> r = float(np.exp(-50 * alpha))  # each other particle's weight, the best one's being 1
    >>> round(alpha, 4), round(r, 4), round((1 + 99 * r) ** 2 / (1 + 99 * r**2), 3)
    (0.05, 0.0822, 50.0)
    """
    fn = "tempering_power"
    ll = _floats(log_likelihood, fn, "log_likelihood")
    w = _floats(weights, fn, "weights")
    if ll.ndim != 1 or ll.size == 0 or np.isnan(ll).any() or (ll == np.inf).any():
        raise ValueError(
            f"{fn}: log_likelihood must be a non-empty 1-d array without NaN or +inf, found "
            f"shape {ll.shape}"
        )
    if not np.isfinite(ll).any():
        raise ValueError(f"{fn}: log_likelihood is -inf for every particle")
    if w.shape != ll.shape or not np.isfinite(w).all() or w.min() < 0 or w.sum() <= 0:
        raise ValueError(
            f"{fn}: weights must be {ll.size} finite numbers >= 0 with a positive sum, found "
            f"shape {w.shape}"
        )
    for name, value in (("min_ess", min_ess), ("most", most), ("least", least)):
        real = isinstance(value, numbers.Real) and not isinstance(value, bool)
        if not real or not 0 < float(value) <= 1:  # type: ignore[arg-type]
            raise ValueError(f"{fn}: {name} must be a number in (0, 1], found {value!r}")
    if least > most:
        raise ValueError(f"{fn}: least must be <= most, found least={least!r}, most={most!r}")
    with np.errstate(divide="ignore"):
        log_w = np.log(w)
    need = float(min_ess) * ll.size
    if _ess_with_power(ll, log_w, float(most)) >= need:
        return float(most)
    if _ess_with_power(ll, log_w, float(least)) <= need:
        return float(least)
    root = optimize.brentq(
        lambda a: _ess_with_power(ll, log_w, a) - need, float(least), float(most), xtol=1e-6
    )
    return float(root)
