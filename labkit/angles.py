"""Angle helpers used inside the kit.

The kit wraps every angle it produces to ``[-pi, pi)``. Students write their own ``wrap_angle``
in notebook 00; this module is the kit's internal copy, used by the simulator and the readers:
:func:`normalize_angle` for arrays, :func:`normalize_angle_scalar` for one float (bit for bit the
same), and :func:`normalize_angle_stable` for data read from files, which leaves angles already in
range untouched.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["normalize_angle", "normalize_angle_scalar", "normalize_angle_stable"]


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


def normalize_angle_stable(angle: ArrayLike) -> NDArray[np.float64]:
    """:func:`normalize_angle`, leaving angles already in ``[-pi, pi)`` bit-for-bit unchanged.

    ``np.mod(a + pi, 2 pi) - pi`` can change the last bits of an angle that needed no wrapping;
    a reader that stores a recorded theta should keep it exactly as recorded when it is in range.

    Parameters
    ----------
    angle : array_like of float
        Recorded angles, radians, of any shape (a NaN stays NaN).

    Returns
    -------
    ndarray of float64
        The input itself where it was in ``[-pi, pi)`` already, else :func:`normalize_angle`
        of it; same shape as ``angle``.

    Examples
    --------
    >>> normalize_angle_stable([0.1, np.pi, -np.pi, 3 * np.pi / 2]).round(4).tolist()
    [0.1, -3.1416, -3.1416, -1.5708]
    >>> float(normalize_angle_stable(np.nextafter(-np.pi, -4.0))) < np.pi
    True
    >>> bool(normalize_angle_stable(0.3) == 0.3), bool(normalize_angle(0.3) == 0.3)
    (True, False)
    """
    a = np.asarray(angle, dtype=np.float64)
    inside = (a >= -np.pi) & (a < np.pi)
    return np.where(inside, a, normalize_angle(a))
