"""Argument checks shared by the sensor models: real numbers, poses, one error format.

The sensor configurations (:mod:`~labkit.world.laser`, :mod:`~labkit.world.odometry`,
:mod:`~labkit.world.ips`) check every field when they are built and raise
``ValueError("<Class>.<field> must be <expected>, found <value>")``; the sensor functions check
their pose arguments. These helpers are those checks, written once.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["as_pose", "check_field", "is_finite_real", "is_real"]


def check_field(ok: bool, cls: str, field: str, expected: str, value: object) -> None:
    """Raise ``ValueError("<cls>.<field> must be <expected>, found <value>")`` unless ``ok``.

    Parameters
    ----------
    ok : bool
        Whether the value passed the check.
    cls, field : str
        Class and field names, for the message.
    expected : str
        What the field must be, e.g. ``"finite and >= 0"``.
    value : object
        The value found (shown with ``repr``).

    Raises
    ------
    ValueError
        When ``ok`` is false.

    Examples
    --------
    >>> check_field(False, "IPSConfig", "yaw_std", "finite and >= 0", -1.0)
    Traceback (most recent call last):
    ...
    ValueError: IPSConfig.yaw_std must be finite and >= 0, found -1.0
    """
    if not ok:
        raise ValueError(f"{cls}.{field} must be {expected}, found {value!r}")


def is_real(value: object) -> bool:
    """Whether ``value`` is a real number: a Python or numpy int or float, not a bool.

    Examples
    --------
    >>> is_real(2), is_real(np.float32(0.5)), is_real(True), is_real("1")
    (True, True, False, False)
    """
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def is_finite_real(value: object) -> bool:
    """Whether ``value`` is a real number (see :func:`is_real`) and finite.

    Examples
    --------
    >>> is_finite_real(0.1), is_finite_real(float("nan")), is_finite_real(None)
    (True, False, False)
    """
    return is_real(value) and math.isfinite(float(value))  # type: ignore[arg-type]


def as_pose(pose: ArrayLike, name: str) -> NDArray[np.float64]:
    """``pose`` as a float64 array of shape (3,), or a ``ValueError`` naming ``name``.

    Parameters
    ----------
    pose : array_like of float, shape (3,)
        A pose ``(x, y, theta)``, metres and radians.
    name : str
        How the error calls the argument, e.g. ``"simulate_scan: pose"``.

    Returns
    -------
    ndarray of float64, shape (3,)

    Examples
    --------
    >>> as_pose([1, 2, 0], "pose").tolist()
    [1.0, 2.0, 0.0]
    >>> as_pose([1, 2], "f: pose")
    Traceback (most recent call last):
    ...
    ValueError: f: pose must be a pose (x, y, theta) of shape (3,), found (2,)
    """
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (3,):
        raise ValueError(f"{name} must be a pose (x, y, theta) of shape (3,), found {p.shape}")
    return p
