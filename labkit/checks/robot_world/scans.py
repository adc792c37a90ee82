"""Public checks of ``scan_to_points`` (notebook 00), and the stored cases they use.

The cases are hand-computed scans in ``labkit/data/fixtures/robot_world.json`` (:data:`FIXTURE`),
read into :class:`ScanCase`; each also lists what typical wrong answers give, by the keys of
:data:`MISTAKE_HINTS`, so that the feedback can name the mistake.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks import fixtures
from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import FIXTURES_DIR, stored_case, stored_floats
from labkit.checks.helpers import Fn, Text, angle_text, as_float_array, returned_none
from labkit.checks.recurring import expect_unchanged

__all__ = ["FIXTURE", "MISTAKE_HINTS", "ScanCase", "load_fixture", "scan_case"]

FIXTURE = FIXTURES_DIR / "robot_world.json"
"""The hand-computed cases of notebook 00's checks."""

PI = math.pi
ATOL = 1e-9
"""Absolute tolerance of every comparison here, in metres."""


SKIP_HINT = (
    "skip readings that are not finite or outside [range_min, range_max] (LaserScan "
    "semantics, see labkit.scan): they carry no hit and give no point"
)
INCLUSIVE_HINT = (
    "readings exactly at range_min or range_max are valid: the interval [range_min, range_max] "
    "includes both ends (use >= and <=, not > and <)"
)
TRANSPOSED_HINT = (
    "one row per hit point: return shape (k, 2), not (2, k), e.g. np.column_stack([xs, ys]) "
    "(or np.stack([xs, ys], axis=1))"
)
WORLD_FRAME_HINT = (
    "each hit is (x + d cos(theta + b), y + d sin(theta + b)), where (x, y, theta) is the pose, "
    "d the range and b = angle_min + i * angle_increment the beam's angle in the robot frame"
)
MISTAKE_HINTS = {
    "heading_forgotten": (
        "your points ignore the robot's heading: a beam's direction in the world is the pose's "
        "theta plus the beam's angle in the robot frame"
    ),
    "sin_cos_swapped": (
        "x and y have sin and cos swapped: x = x_robot + d cos(angle), y = y_robot + d "
        "sin(angle), with the angle measured counter-clockwise from the x axis. (The seed "
        "report's equations 2-3, x += d sin(theta), y += d cos(theta), make the same swap: "
        "they measure from the y axis, clockwise.)"
    ),
    "position_forgotten": (
        "your points are around (0, 0), not around the robot: add the pose's x and y to every hit"
    ),
    "angle_subtracted": (
        "the beam's angle is added to the heading, not subtracted: angles grow counter-"
        "clockwise in both frames, so the world angle is theta + (angle_min + i * "
        "angle_increment)"
    ),
}


def load_fixture(path: Path | None = None) -> dict[str, Any]:
    """The fixture cases of notebook 00 as stored (JSON), read once per path.

    Parameters
    ----------
    path : Path, optional
        The JSON file; :data:`FIXTURE` by default.

    Raises
    ------
    FixtureError
        When the file is missing or not valid JSON; the message says where it was looked for.
    """
    return fixtures.load_fixture(FIXTURE if path is None else path)


class ScanCase:
    """One stored ``scan_to_points`` case, with fresh arrays on every construction.

    Attributes
    ----------
    name, comment : str
        The case's key in the fixture, and how its values were worked out.
    ranges : ndarray of float64, shape (n,)
    pose : ndarray of float64, shape (3,)
    angle_min, angle_increment, range_min, range_max : float
    expected : ndarray of float64, shape (k, 2)
        The world-frame hit points, in beam order.
    mistakes : dict of str to ndarray, shape (k, 2)
        What typical wrong answers give, by the keys of ``MISTAKE_HINTS``.
    valid_beams, boundary_beams : list of int
        Which beams are valid; which of them lie exactly on a limit (may be empty).
    """

    def __init__(self, name: str, raw: dict[str, Any]) -> None:
        self.name = name
        self.comment: str = raw["comment"]
        self.ranges = stored_floats(raw["ranges"])
        self.pose = np.array(raw["pose"], dtype=np.float64)
        self.angle_min = float(raw["angle_min"])
        self.angle_increment = float(raw["angle_increment"])
        self.range_min = float(raw["range_min"])
        self.range_max = float(raw["range_max"])
        self.expected = np.array(raw["expected"], dtype=np.float64).reshape(-1, 2)
        self.mistakes = {
            k: np.array(v, dtype=np.float64).reshape(-1, 2)
            for k, v in raw.get("likely_mistakes", {}).items()
        }
        self.valid_beams: list[int] = list(raw.get("valid_beams", []))
        self.boundary_beams: list[int] = list(raw.get("boundary_beams", []))

    def args(self) -> tuple[Any, ...]:
        """The arguments of ``scan_to_points``, copies the student may not harm."""
        return (
            self.ranges.copy(),
            self.pose.copy(),
            self.angle_min,
            self.angle_increment,
            self.range_min,
            self.range_max,
        )

    def shown(self) -> Text:
        """The call's arguments, as a student reads them (angles in multiples of pi)."""
        ranges = ", ".join(_num(v) for v in self.ranges)
        x, y, theta = self.pose
        return Text(
            f"ranges=[{ranges}], pose=({_num(x)}, {_num(y)}, {angle_text(theta)}), "
            f"angle_min={angle_text(self.angle_min)}, "
            f"angle_increment={angle_text(self.angle_increment)}, "
            f"range_min={_num(self.range_min)}, range_max={_num(self.range_max)}"
        )


def _num(v: float) -> str:
    return f"{v:g}"


def scan_case(name: str) -> ScanCase:
    """A stored ``scan_to_points`` case by name (``"origin"``, ``"turned_pose"``, ...)."""
    return ScanCase(name, stored_case(FIXTURE, "scan_to_points", name))


def _points(got: Any, case: ScanCase) -> NDArray[np.float64]:
    """The returned points as a float array of shape (m, 2), or a Mismatch naming the shape."""
    shown, expected = case.shown(), case.expected
    returned_none(got, shown, expected)
    arr = as_float_array(got, shown, expected, "return a numpy array of floats, shape (k, 2)")
    k = expected.shape[0]
    if arr.ndim == 2 and arr.shape[1] == 2:
        if arr.shape[0] == 2 and k == 2 and not np.allclose(arr, expected, atol=ATOL):
            if np.allclose(arr.T, expected, rtol=0, atol=ATOL):
                raise Mismatch(shown, expected, got, TRANSPOSED_HINT)
        return arr
    if arr.ndim == 2 and arr.shape[0] == 2:
        raise Mismatch(shown, expected, got, TRANSPOSED_HINT)
    if arr.ndim == 1 and arr.size == 0:
        raise Mismatch(
            shown,
            expected,
            got,
            "no valid reading still means an array of shape (0, 2), not (0,): e.g. "
            "np.column_stack of two empty arrays, or np.empty((0, 2))",
        )
    raise Mismatch(
        shown,
        expected,
        got,
        f"return one (x, y) row per valid reading, shape (k, 2); yours has shape {arr.shape}",
    )


def _compare(got: Any, case: ScanCase) -> None:
    """Raise a Mismatch with the likely mistake unless ``got`` are ``case``'s hit points."""
    shown, expected = case.shown(), case.expected
    arr = _points(got, case)
    k, m = expected.shape[0], arr.shape[0]
    which = f"; here the valid beams are {case.valid_beams}" if case.valid_beams else ""
    if not np.all(np.isfinite(arr)):
        raise Mismatch(shown, expected, got, f"some of your points are nan or inf: {SKIP_HINT}")
    if m > k:
        raise Mismatch(
            shown, expected, got, f"{m} points for {k} valid readings: {SKIP_HINT}{which}"
        )
    if m < k:
        if case.boundary_beams and m >= k - len(case.boundary_beams):
            raise Mismatch(shown, expected, got, INCLUSIVE_HINT)
        raise Mismatch(
            shown,
            expected,
            got,
            f"{m} points for {k} valid readings: keep every finite reading in "
            f"[range_min, range_max]{which}",
        )
    if np.allclose(arr, expected, rtol=0, atol=ATOL):
        return
    hints = [
        MISTAKE_HINTS[mistake]
        for mistake, points in case.mistakes.items()
        if np.allclose(arr, points, rtol=0, atol=ATOL)
    ]
    if k > 1 and np.allclose(arr[::-1], expected, rtol=0, atol=ATOL):
        hints.append("the right points in the wrong order: keep the beam order")
    if len(hints) > 1:  # this case cannot tell them apart: name every candidate
        raise Mismatch(shown, expected, got, "one of these: " + "; or ".join(hints))
    raise Mismatch(shown, expected, got, hints[0] if hints else WORLD_FRAME_HINT)


@public_check(
    "scan_to_points",
    "3 beams from the origin facing +x: ranges 1, 2, 1 at -pi/2, 0, pi/2 hit (0, -1), (2, 0), "
    "(0, 1)",
)
def check_scan_at_origin(fn: Fn) -> None:
    """The robot frame is the world frame: only the beam angles matter."""
    case = scan_case("origin")
    _compare(fn(*case.args()), case)


@public_check(
    "scan_to_points", "a turned and shifted robot: hits rotate by theta and move with (x, y)"
)
def check_scan_from_pose(fn: Fn) -> None:
    """Poses (1, 2, pi/2) and (0.5, -1, -2pi/3)."""
    for name in ("turned_pose", "negative_heading"):
        case = scan_case(name)
        _compare(fn(*case.args()), case)


@public_check(
    "scan_to_points",
    "invalid readings (nan, +inf, -inf, below range_min, above range_max) give no point",
)
def check_invalid_readings(fn: Fn) -> None:
    """Only finite readings within [range_min, range_max] give points; ranges is not changed."""
    case = scan_case("invalid_readings")
    args = case.args()
    got = fn(*args)
    expect_unchanged(
        case.ranges,
        args[0],
        case.shown(),
        "ranges",
        expected="ranges left as they were",
        got=f"ranges became {args[0]}",
        hint="your function changed the ranges array it was given: select the valid readings "
        "with a mask (ranges[valid]) instead of overwriting the invalid ones",
    )
    _compare(got, case)


@public_check("scan_to_points", "readings exactly at range_min and range_max are valid")
def check_inclusive_limits(fn: Fn) -> None:
    """Readings equal to either limit give points."""
    case = scan_case("inclusive_limits")
    _compare(fn(*case.args()), case)


@public_check("scan_to_points", "returns a float numpy array of shape (k, 2), one row per hit")
def check_scan_output_type(fn: Fn) -> None:
    """Type, dtype and shape (the values are checked above)."""
    case = scan_case("turned_pose")
    got = fn(*case.args())
    returned_none(got, case.shown(), case.expected)
    if not isinstance(got, np.ndarray):
        raise Mismatch(
            case.shown(),
            case.expected,
            got,
            f"return a numpy array, not a {type(got).__name__}: e.g. np.column_stack([xs, ys])",
        )
    if not np.issubdtype(got.dtype, np.floating):
        raise Mismatch(
            case.shown(), case.expected, got, f"return floats (float64), not {got.dtype}"
        )
    _points(got, case)
    if got.shape != case.expected.shape:
        raise Mismatch(
            case.shown(),
            case.expected,
            got,
            f"shape (k, 2) with k = {case.expected.shape[0]} valid readings, not {got.shape}",
        )


@public_check("scan_to_points", "no valid reading, or no beams at all: shape (0, 2)")
def check_no_hits(fn: Fn) -> None:
    """An all-invalid scan and an empty scan give an empty (0, 2) array."""
    for name in ("all_invalid", "empty_scan"):
        case = scan_case(name)
        _compare(fn(*case.args()), case)
