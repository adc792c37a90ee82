"""Angle helpers used inside the kit.

The kit wraps every angle it produces to ``[-pi, pi)``. Students write their own ``wrap_angle``
in notebook 00; this module is the kit's internal copy, used by the simulator and the readers.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["normalize_angle", "normalize_angle_scalar"]


def normalize_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to the half-open interval ``[-pi, pi)``.

    Parameters
    ----------
    angle : array_like of float
        Angles in radians, any shape.

    Returns
    -------
    ndarray of float64
        Same shape as ``angle``, each value in ``[-pi, pi)`` and equal to the input modulo
        ``2 pi``.

    Examples
    --------
    >>> float(normalize_angle(np.pi))
    -3.141592653589793
    >>> normalize_angle([0.0, 3 * np.pi / 2, -np.pi / 2]).round(4).tolist()
    [0.0, -1.5708, -1.5708]
    """
    a = np.asarray(angle, dtype=np.float64)
    wrapped = np.mod(a + np.pi, 2.0 * np.pi) - np.pi
    # np.mod can round up to exactly 2 pi (e.g. just below -pi), which would give +pi.
    return np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)


def normalize_angle_scalar(angle: float) -> float:
    """:func:`normalize_angle` of one angle as a Python float, bit-for-bit the same value.

    Python's float ``%`` and ``np.mod`` follow the same rule (the result takes the sign of the
    divisor) from the same ``fmod``, so the two agree exactly; this one skips numpy's per-call
    overhead, which dominates for a single value (the simulator wraps one heading per tick).

    Parameters
    ----------
    angle : float
        Angle in radians, finite.

    Returns
    -------
    float
        The angle wrapped to ``[-pi, pi)``.

    Examples
    --------
    >>> normalize_angle_scalar(math.pi), normalize_angle_scalar(-math.pi)
    (-3.141592653589793, -3.141592653589793)
    >>> normalize_angle_scalar(7.0) == float(normalize_angle(7.0))
    True
    """
    angle = float(angle)  # a numpy float32 would otherwise be wrapped in float32
    wrapped = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return wrapped - 2.0 * math.pi if wrapped >= math.pi else wrapped
