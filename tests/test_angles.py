"""The kit's internal angle wraps, checked bit for bit.

The scalar fast path equals the array version, and the stable wrap leaves in-range angles as
they are.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from labkit.angles import normalize_angle, normalize_angle_scalar, normalize_angle_stable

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


# ------------------------------------------------------------------ normalize_angle_stable
@given(st.floats(min_value=-math.pi, max_value=math.pi, exclude_max=True))
def test_stable_wrap_keeps_every_in_range_angle_bit_for_bit(angle):
    assert _bits(float(normalize_angle_stable(angle))) == _bits(angle)


@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_stable_wrap_of_an_out_of_range_angle_is_the_plain_wrap(angle):
    got = float(normalize_angle_stable(angle))
    assert -math.pi <= got < math.pi
    if not -math.pi <= angle < math.pi:
        assert _bits(got) == _bits(float(normalize_angle(angle)))


def test_stable_wrap_at_the_edges_keeps_shape_and_nan():
    got = normalize_angle_stable(np.array([EDGES, EDGES]))
    assert got.shape == (2, len(EDGES)) and got.dtype == np.float64
    for angle, wrapped in zip(EDGES, got[0], strict=True):
        assert -math.pi <= wrapped < math.pi, angle
        # same angle modulo 2 pi (independent check: the unit vector is unchanged)
        assert math.isclose(math.cos(wrapped), math.cos(angle), abs_tol=1e-6)
        assert math.isclose(math.sin(wrapped), math.sin(angle), abs_tol=1e-6)
    assert math.isnan(float(normalize_angle_stable(math.nan)))
