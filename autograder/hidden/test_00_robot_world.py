"""Hidden tests of notebook 00 (the robot world): ``wrap_angle`` (4 points), ``scan_to_points`` (6).

Instructors only. Loaded by path by :func:`autograder.grade.grade_notebook` with the plugin
:mod:`autograder.plugin` (fixtures ``student`` and ``ref``). Unlike the public checks (small
fixed cases), these draw random inputs from fixed seeds and compare with the reference solution,
plus properties. Each test checks one aspect, so that each plausible wrong answer loses exactly
the tests of what it gets wrong (``tests/autograder/test_grading_loop.py`` holds the matrix):

=============================  ===================================================
wrong answer                   tests it fails
=============================  ===================================================
degrees ``(a+180)%360-180``    range, equivalent, boundaries, shapes_and_ref (0/4)
``a % (2 pi)``, [0, 2 pi)      range, boundaries, shapes_and_ref (1/4)
``arctan2(sin a, cos a)``      boundaries: pi -> +pi (3/4)
no validity mask               skip_invalid, all_invalid (3/6)
pose heading ignored           frame, skip_invalid, range_limits_inclusive (1/6)
x = r sin, y = r cos           frame, skip_invalid, range_limits_inclusive (1/6)
exclusive range limits         range_limits_inclusive (5/6)
=============================  ===================================================

Failure messages show one offending case at most, never the inputs in bulk.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from autograder.hidden._common import HINT, MISTAKE, TWO_PI, as_array, as_scalar

WRAP = pytest.mark.exercise("wrap_angle")
SCAN = pytest.mark.exercise("scan_to_points")

# Scan geometries (angle_min, angle_increment, n_beams, range_min, range_max), rad and m.
KINECT_FOV = math.radians(57.0)
GEOMETRIES = {
    "lidar360": (-math.pi, TWO_PI / 360, 360, 0.12, 3.5),
    "kinect57": (-KINECT_FOV / 2, KINECT_FOV / 639, 640, 0.45, 4.0),
    "sick180": (-math.pi / 2, math.pi / 180, 181, 0.02, 50.0),
    "lidar720_from_0": (0.0, TWO_PI / 720, 720, 0.05, 12.0),
    "clockwise": (math.pi / 4, -math.pi / 360, 181, 0.1, 8.0),
}


# ----------------------------------------------------------------------------- helpers
def _random_pose(rng: np.random.Generator) -> np.ndarray:
    """A pose with a clearly non-zero heading, so that a forgotten theta always shows."""
    theta = rng.uniform(0.3, math.pi - 0.3) * rng.choice([-1.0, 1.0])
    return np.array([rng.uniform(-20, 20), rng.uniform(-20, 20), theta])


def _valid_ranges(rng: np.random.Generator, n: int, lo: float, hi: float) -> np.ndarray:
    """``n`` readings strictly inside ``(lo, hi)``."""
    return lo + (hi - lo) * rng.uniform(0.001, 0.999, n)


def _check_points(
    student: Any, ref: Any, ranges: np.ndarray, pose: np.ndarray, geometry: str
) -> None:
    """``student.scan_to_points`` equals ``ref``'s within 1e-9 m, shape included."""
    amin, inc, _, rmin, rmax = GEOMETRIES[geometry]
    want = ref.scan_to_points(ranges.copy(), pose.copy(), amin, inc, rmin, rmax)
    call = f"scan_to_points (a {geometry} scan of {ranges.size} readings)"
    got = as_array(student.scan_to_points(ranges, pose, amin, inc, rmin, rmax), call)
    assert got.shape == want.shape, (
        f"{call} returned shape {got.shape}, expected {want.shape}: one (x, y) row per valid "
        "reading, in beam order"
    )
    err = np.abs(got - want).max(axis=1, initial=0.0) if want.size else np.zeros(0)
    bad = np.flatnonzero(~(err <= 1e-9))
    if bad.size:
        i = int(bad[0])
        pytest.fail(
            f"{call}: point {i} is ({got[i, 0]:.6f}, {got[i, 1]:.6f}), expected "
            f"({want[i, 0]:.6f}, {want[i, 1]:.6f}) for a robot at theta = {pose[2]:.4f} rad"
        )


# ----------------------------------------------------------------------------- wrap_angle
@WRAP
@pytest.mark.points(1)
@MISTAKE("wrapped to [0, 2 pi) instead of [-pi, pi)")
@HINT("Shift by pi, take the remainder modulo 2 pi, then shift back by pi.")
def test_wrap_range(student: Any) -> None:
    """Every wrapped angle lies in [-pi, pi)."""
    rng = np.random.default_rng(544_001)
    for a in rng.uniform(-50.0, 50.0, 300):
        a = float(a)
        got = as_scalar(student.wrap_angle(a), f"wrap_angle({a!r})")
        assert -math.pi <= got < math.pi, f"wrap_angle({a!r}) = {got!r}, outside [-pi, pi)"


@WRAP
@pytest.mark.points(1)
@MISTAKE("degrees (360) used for angles in radians")
@HINT("Angles are in radians: one turn is 2 pi, not 360.")
def test_wrap_equivalent(student: Any) -> None:
    """The wrapped angle is the same angle: it differs from the input by whole turns of 2 pi."""
    # floats over +-50 rad and +-1000 rad, within 1e-9 rad
    rng = np.random.default_rng(544_002)
    angles = np.concatenate([rng.uniform(-50.0, 50.0, 150), rng.uniform(-1000.0, 1000.0, 150)])
    for a in angles:
        a = float(a)
        got = as_scalar(student.wrap_angle(a), f"wrap_angle({a!r})")
        turns = (got - a) / TWO_PI
        off = abs(turns - round(turns)) * TWO_PI if math.isfinite(turns) else math.inf
        assert off <= 1e-9, (
            f"wrap_angle({a!r}) = {got!r} is not the same angle: they differ by "
            f"{got - a:.6g} rad, not a multiple of 2 pi"
        )


@WRAP
@pytest.mark.points(1)
@MISTAKE("pi wrapped to +pi, not -pi (atan2 of sin and cos)")
@HINT("The interval is half-open: -pi belongs to it, +pi does not.")
def test_wrap_boundaries(student: Any) -> None:
    """Odd multiples of pi wrap to -pi, and 0 stays 0: the interval is half-open."""
    cases = [
        ("pi", math.pi, -math.pi),
        ("-pi", -math.pi, -math.pi),
        ("3 pi", 3 * math.pi, -math.pi),
        ("-3 pi", -3 * math.pi, -math.pi),
        ("0", 0.0, 0.0),
    ]
    for label, a, want in cases:
        got = as_scalar(student.wrap_angle(a), f"wrap_angle({label})")
        assert abs(got - want) <= 1e-12, (
            f"wrap_angle({label}) = {got!r}, expected {want!r}: [-pi, pi) includes -pi, not pi"
        )


@WRAP
@pytest.mark.points(1)
@HINT("Use numpy operations on the whole array; return float(...) for a single number.")
def test_wrap_shapes_and_ref(student: Any, ref: Any) -> None:
    """A float gives a float, an array a float64 array of its shape; the input is not changed."""
    # values equal the reference's within 1e-12, shapes (7,) and (3, 4)
    rng = np.random.default_rng(544_004)
    a = float(rng.uniform(-50.0, 50.0))
    got = student.wrap_angle(a)
    assert np.ndim(got) == 0, f"wrap_angle({a!r}) returned shape {np.shape(got)}, expected a float"
    assert isinstance(got, float | np.floating | np.ndarray), (
        f"wrap_angle({a!r}) returned a {type(got).__name__}, expected a float"
    )
    assert abs(float(got) - ref.wrap_angle(a)) <= 1e-12, (
        f"wrap_angle({a!r}) = {float(got)!r}, expected {ref.wrap_angle(a)!r}"
    )
    for shape in [(7,), (3, 4)]:
        x = rng.uniform(-50.0, 50.0, shape)
        call = student.wrap_angle.call(x)
        assert np.array_equal(call.args[0], x), (
            f"wrap_angle changed its input array (shape {shape}); return a new array instead"
        )
        assert np.asarray(call.result).dtype == np.float64, (
            f"wrap_angle(array of shape {shape}) returned dtype {np.asarray(call.result).dtype}, "
            "expected float64"
        )
        got = as_array(call.result, f"wrap_angle(array of shape {shape})")
        assert got.shape == shape, (
            f"wrap_angle(array of shape {shape}) returned shape {got.shape}, expected {shape}"
        )
        want = ref.wrap_angle(x.copy())
        bad = np.flatnonzero(~(np.abs(got - want) <= 1e-12))
        if bad.size:
            i = np.unravel_index(int(bad[0]), shape)
            pytest.fail(
                f"wrap_angle(array of shape {shape}): element {tuple(map(int, i))} is "
                f"{float(got[i])!r} for input {float(x[i])!r}, expected {float(want[i])!r}"
            )


# ----------------------------------------------------------------------------- scan_to_points
def _random_scans(rng: np.random.Generator, per_geometry: int) -> Iterator[tuple[str, np.ndarray]]:
    """``(geometry, ranges)`` with every reading valid, ``per_geometry`` scans per laser."""
    for geometry, (_, _, n, rmin, rmax) in GEOMETRIES.items():
        for _ in range(per_geometry):
            yield geometry, _valid_ranges(rng, n, rmin, rmax)


@SCAN
@pytest.mark.points(2)
@MISTAKE("beams not turned into the world frame (heading ignored, or x and y swapped)")
@HINT("Beam i points at theta + angle_min + i * angle_increment in the world; x uses cos.")
def test_points_frame(student: Any, ref: Any) -> None:
    """Every valid reading gives its hit point in the world frame, in beam order."""
    # several lasers (one turning clockwise) and poses, all readings valid
    rng = np.random.default_rng(544_101)
    for geometry, ranges in _random_scans(rng, 3):
        _check_points(student, ref, ranges, _random_pose(rng), geometry)


@SCAN
@pytest.mark.points(2)
@MISTAKE("invalid readings (nan, inf, out of range) not skipped")
@HINT("Keep a reading only when it is finite and range_min <= r <= range_max.")
def test_points_skip_invalid(student: Any, ref: Any) -> None:
    """Invalid readings (nan, infinite, too short, too long, negative) give no point."""
    rng = np.random.default_rng(544_102)
    for geometry, ranges in _random_scans(rng, 2):
        _, _, n, rmin, rmax = GEOMETRIES[geometry]
        bad = rng.permutation(n)[: n // 3]
        kinds = np.arange(bad.size) % 6  # every kind of invalid reading in every scan
        ranges[bad[kinds == 0]] = np.nan
        ranges[bad[kinds == 1]] = np.inf
        ranges[bad[kinds == 2]] = -np.inf
        ranges[bad[kinds == 3]] = rmin * rng.uniform(0.0, 0.99, (kinds == 3).sum())
        ranges[bad[kinds == 4]] = rmax * rng.uniform(1.01, 3.0, (kinds == 4).sum())
        ranges[bad[kinds == 5]] = -rng.uniform(0.01, 1.0, (kinds == 5).sum())
        _check_points(student, ref, ranges, _random_pose(rng), geometry)


@SCAN
@pytest.mark.points(1)
@MISTAKE("range limits treated as exclusive")
@HINT("The valid interval is closed: range_min and range_max themselves are valid readings.")
def test_points_range_limits_inclusive(student: Any, ref: Any) -> None:
    """Readings exactly at range_min and at range_max are valid and give points."""
    rng = np.random.default_rng(544_103)
    for geometry, theta in [("kinect57", 0.8), ("lidar360", -2.3)]:
        _, _, n, rmin, rmax = GEOMETRIES[geometry]
        ranges = _valid_ranges(rng, n, rmin, rmax)
        ranges[rng.permutation(n)[:20]] = rmin
        ranges[rng.permutation(n)[:20]] = rmax
        pose = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), theta])
        _check_points(student, ref, ranges, pose, geometry)


@SCAN
@pytest.mark.points(1)
@MISTAKE("no valid reading: not an empty array of shape (0, 2)")
@HINT("Build the points with numpy from the valid readings: zero of them is shape (0, 2).")
def test_points_all_invalid(student: Any) -> None:
    """The points are a float64 array of shape (k, 2): shape (0, 2) when no reading is valid."""
    rng = np.random.default_rng(544_104)
    for geometry in ["kinect57", "lidar360"]:
        amin, inc, n, rmin, rmax = GEOMETRIES[geometry]
        ranges = rng.choice([np.nan, np.inf, -np.inf, rmin / 2, rmax * 2, 81.83], n)
        pose = _random_pose(rng)
        call = f"scan_to_points (a {geometry} scan with no valid reading)"
        empty = student.scan_to_points(ranges, pose, amin, inc, rmin, rmax)
        got = as_array(empty, call)
        assert got.shape == (0, 2), f"{call} returned shape {got.shape}, expected (0, 2)"
        valid = _valid_ranges(rng, n, rmin, rmax)
        full = student.scan_to_points(valid, pose, amin, inc, rmin, rmax)
        for what, value in [("no valid reading", empty), ("valid readings", full)]:
            dtype = np.asarray(value).dtype
            assert isinstance(value, np.ndarray) and dtype == np.float64, (
                f"scan_to_points (a {geometry} scan, {what}) returned "
                f"{type(value).__name__} of dtype {dtype}, expected a numpy array of float64"
            )
