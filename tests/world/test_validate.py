"""Tests for labkit.world.validate: the checks the sensor configurations share."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labkit.world.validate import as_pose, check_field, is_finite_real, is_real

FINITE = [0, -3, 2.5, np.int32(4), np.float32(0.5), np.float64(-1.0)]
REALS = [*FINITE, math.inf, -math.inf, math.nan]
NOT_REALS = [True, np.bool_(False), "1", None, [1.0], np.array([1.0]), 1 + 2j]


@pytest.mark.parametrize("value", REALS)
def test_reals_are_python_and_numpy_ints_and_floats(value):
    assert is_real(value)
    assert is_finite_real(value) == any(value is f for f in FINITE)


@pytest.mark.parametrize("value", NOT_REALS, ids=repr)
def test_bools_strings_arrays_and_complex_are_not_reals(value):
    assert not is_real(value) and not is_finite_real(value)


def test_check_field_passes_or_names_class_field_expectation_and_value():
    check_field(True, "C", "f", "anything", object())  # no error
    with pytest.raises(ValueError) as info:
        check_field(False, "LaserConfig", "fov", "in (0, 2 pi] radians", 7.0)
    assert str(info.value) == "LaserConfig.fov must be in (0, 2 pi] radians, found 7.0"


def test_as_pose_converts_or_names_the_argument():
    p = as_pose((1, 2, 3), "f: pose")
    assert p.dtype == np.float64 and p.tolist() == [1.0, 2.0, 3.0]
    for bad in ([1.0, 2.0], [[1.0, 2.0, 3.0]], 5.0):
        with pytest.raises(ValueError, match=r"^f: pose must be a pose \(x, y, theta\)"):
            as_pose(bad, "f: pose")
