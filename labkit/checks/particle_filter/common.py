"""What the checks of every exercise of notebook 04 share: constants, calls, shapes, models.

:func:`log_gauss` and :func:`softmax` are the two formulas that the checks of more than one
exercise compute expected values with (the IPS likelihood, normalised weights).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch
from labkit.checks.helpers import quiet_call, returned_none

__all__ = [
    "ATOL",
    "PI",
    "P_MIN",
    "TAU",
    "FloatArray",
    "Fn",
    "as_floats",
    "expect_shape",
    "log_gauss",
    "quiet",
    "softmax",
    "wrap_angles",
]

PI = math.pi
TAU = 2.0 * math.pi
ATOL = 1e-9
"""Absolute tolerance of the exact comparisons, in the units of the values compared."""

P_MIN = 1e-4
"""A statistical check fails when its p-value is below this (fixed seeds: always the same)."""

Fn = Callable[..., Any]
FloatArray = NDArray[np.float64]


def quiet(fn: Fn, *args: Any) -> Any:
    """``fn(*args)`` with numpy's floating-point warnings silenced: the check explains them."""
    return quiet_call(fn, *args, ignore=RuntimeWarning)


def wrap_angles(a: Any) -> FloatArray:
    """Angles wrapped to [-pi, pi)."""
    w = np.mod(np.asarray(a, dtype=np.float64) + PI, TAU) - PI
    return np.where(w >= PI, w - TAU, w)


def as_floats(got: Any, shown: Any, expected: Any, what: str) -> FloatArray:
    """``got`` as a float array, or a Mismatch saying what came back instead."""
    returned_none(got, shown, expected)
    try:
        return np.asarray(got, dtype=np.float64)
    except (TypeError, ValueError):
        raise Mismatch(shown, expected, got, f"return {what}") from None


def expect_shape(
    arr: FloatArray, shape: tuple[int, ...], shown: Any, expected: Any, got: Any, what: str
) -> None:
    """A Mismatch when ``arr`` does not have ``shape``; ``what`` says what to return."""
    if arr.shape != shape:
        raise Mismatch(
            shown, expected, got, f"return {what}, shape {shape}; yours has shape {arr.shape}"
        )


def log_gauss(d2: FloatArray, dyaw: FloatArray, sxy: float, syaw: float) -> FloatArray:
    """The log-likelihood without its constant, from squared distances and yaw differences."""
    return -d2 / (2 * sxy**2) - dyaw**2 / (2 * syaw**2)


def softmax(lw: FloatArray) -> FloatArray:
    """Log-weights to weights that sum to 1, computed in log space."""
    w = np.exp(lw - np.max(lw))
    return w / w.sum()
