"""The kit's internal angle wrap: the scalar fast path equals the array version bit for bit."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from labkit.angles import normalize_angle, normalize_angle_scalar

EDGES = [
    0.0,
    -0.0,
    math.pi,
    -math.pi,
    3 * math.pi,
    -3 * math.pi,
    math.nextafter(math.pi, 0.0),
    math.nextafter(math.pi, 4.0),
    math.nextafter(-math.pi, 0.0),
    math.nextafter(-math.pi, -4.0),
    1e10,
    -1e10,
]


def _bits(x: float) -> int:
    return int(np.float64(x).view(np.int64))


@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_scalar_wrap_is_bit_identical_to_the_array_wrap(angle):
    assert _bits(normalize_angle_scalar(angle)) == _bits(float(normalize_angle(angle)))


def test_scalar_wrap_at_the_edges_and_in_range():
    for angle in EDGES:
        wrapped = normalize_angle_scalar(angle)
        assert _bits(wrapped) == _bits(float(normalize_angle(angle))), angle
        assert -math.pi <= wrapped < math.pi
        # same angle modulo 2 pi (independent check: the unit vector is unchanged)
        assert math.isclose(math.cos(wrapped), math.cos(angle), abs_tol=1e-6)
        assert math.isclose(math.sin(wrapped), math.sin(angle), abs_tol=1e-6)
