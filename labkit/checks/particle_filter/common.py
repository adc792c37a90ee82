"""What the checks of every exercise of notebook 04 share: constants, calls, shapes, cases.

The expected values of the fixed cases (log-likelihoods, normalised weights, poses, the moved
particles of a filter step) and the values of typical mistakes are stored in
``particle_filter.derived.json`` by the kit's fixture builder: :func:`stored` reads one case,
checked against the inputs the check uses. No check computes an exercise's answer.
"""

from __future__ import annotations

import math
from typing import Any

from labkit.checks.core import Mismatch
from labkit.checks.fixtures import derived_case
from labkit.checks.helpers import FloatArray, Fn, as_float_array, quiet_call, returned_none

__all__ = [
    "ATOL",
    "PI",
    "P_MIN",
    "TAU",
    "as_floats",
    "expect_shape",
    "quiet",
    "stored",
]

PI = math.pi
TAU = 2.0 * math.pi
ATOL = 1e-9
"""Absolute tolerance of the exact comparisons, in the units of the values compared."""

P_MIN = 1e-4
"""A statistical check fails when its p-value is below this (fixed seeds: always the same)."""


def quiet(fn: Fn, *args: Any) -> Any:
    """``fn(*args)`` with numpy's floating-point warnings silenced: the check explains them."""
    return quiet_call(fn, *args, ignore=RuntimeWarning)


def stored(exercise: str, name: str, **inputs: Any) -> dict[str, Any]:
    """A case of ``particle_filter.derived.json``, built from these ``inputs``."""
    return derived_case("particle_filter", exercise, name, **inputs)


def as_floats(got: Any, shown: Any, expected: Any, what: str) -> FloatArray:
    """``got`` as a float array, or a Mismatch saying what came back instead."""
    returned_none(got, shown, expected)
    return as_float_array(got, shown, expected, f"return {what}")


def expect_shape(
    arr: FloatArray, shape: tuple[int, ...], shown: Any, expected: Any, got: Any, what: str
) -> None:
    """A Mismatch when ``arr`` does not have ``shape``; ``what`` says what to return."""
    if arr.shape != shape:
        raise Mismatch(
            shown, expected, got, f"return {what}, shape {shape}; yours has shape {arr.shape}"
        )
