"""Public checks of notebook 00 (the robot world): ``wrap_angle`` and ``scan_to_points``.

Each check runs the student's function on one small case and, when the answer is wrong, names
the likely mistake. ``wrap_angle`` is checked with known values and properties (range,
congruence modulo 2 pi, shapes, no side effects). ``scan_to_points`` is checked against small
hand-computed scans stored in ``labkit/data/fixtures/robot_world.json``, which also lists the points
that typical wrong answers give (heading forgotten, sin and cos swapped, ...), so that the
feedback can say which one it is. Nothing here uses the hidden solutions, and the hidden tests
use other cases.

Examples
--------
>>> from labkit.checks import run_checks
>>> def wrap_angle(angle):
...     return angle
>>> report = run_checks(wrap_angle)
>>> report.passed
False
>>> "returns its input unchanged" in str(report)
True
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import KitError, Mismatch, public_check
from labkit.data import FIXTURES_DIR

__all__ = ["FIXTURE", "FIXTURES_DIR", "ScanCase", "load_fixture", "scan_case"]


FIXTURE = FIXTURES_DIR / "robot_world.json"
"""The hand-computed cases of notebook 00's checks."""

PI = math.pi
TAU = 2.0 * math.pi
ATOL = 1e-9
"""Absolute tolerance of every comparison here, in radians or metres."""

Fn = Callable[..., Any]


class _Text:
    """A value shown verbatim in a report: its ``repr`` is the text itself."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _returned_none(got: Any, value: Any, expected: Any) -> None:
    if got is None:
        raise Mismatch(
            value, expected, None, "your function returned None: did you forget the `return`?"
        )


# --------------------------------------------------------------------------------- wrap_angle
NUMPY_HINT = (
    "wrap_angle must work on arrays of any shape: use numpy operations, which work element by "
    "element on a whole array, not math.* or `if`, which take one number at a time"
)
LIST_HINT = (
    "array_like includes plain lists: convert the input first, e.g. a = np.asarray(angle, "
    "dtype=float)"
)
IN_PLACE_HINT = (
    "do not change the caller's array in place (a[...] = ..., a -= ..., out=a): compute a new "
    "array, or work on a copy (np.array(angle, dtype=float) copies, np.asarray does not)"
)


def _wrap_hint(a: NDArray[np.float64], got: NDArray[np.float64]) -> str:
    """Name the likely mistake behind wrapped values ``got`` of the angles ``a``."""
    if not np.all(np.isfinite(got)):
        return "your function returned nan or inf for a finite angle"
    outside = (a < -PI) | (a >= PI)
    if np.any(outside) and np.allclose(got, a, rtol=0, atol=ATOL):
        return (
            "your function returns its input unchanged: an angle outside [-pi, pi) must be "
            "moved into it by adding or subtracting whole turns (2 pi)"
        )
    if np.allclose(got, np.mod(a + 180.0, 360.0) - 180.0, rtol=0, atol=ATOL):
        return (
            "your function treats radians as degrees: a full turn is 2 pi radians, not 360, "
            "and half a turn is pi, not 180"
        )
    in_range = (got >= -PI) & (got < PI)
    congruent = np.isclose(np.cos(got), np.cos(a), rtol=0, atol=ATOL) & np.isclose(
        np.sin(got), np.sin(a), rtol=0, atol=ATOL
    )
    if np.any(a < 0) and np.all(got >= 0) and np.all(congruent):
        return (
            "wrap to [-pi, pi), not [0, 2 pi): negative inputs gave non-negative outputs; "
            "shift by pi before taking the remainder, and back after"
        )
    at_pi = np.isclose(got, PI, rtol=0, atol=ATOL)
    if np.any(at_pi & congruent) and np.all(in_range | at_pi):
        return (
            "[-pi, pi) includes -pi but not pi: pi must map to -pi. (np.arctan2(np.sin(a), "
            "np.cos(a)) returns +pi at pi: it wraps to (-pi, pi].)"
        )
    if not np.all(in_range):
        i = int(np.flatnonzero(~in_range)[0])
        if np.all(np.abs(a[~in_range]) > 3 * PI - ATOL) and np.all(congruent):
            return (
                "one +-2 pi is not enough for an angle more than one turn away (here "
                f"{a[i]:.6g} gave {got[i]:.6g}): a remainder (modulo) removes any number of turns"
            )
        return f"every output must lie in [-pi, pi): {a[i]:.6g} gave {got[i]:.6g}"
    if not np.all(congruent):
        i = int(np.flatnonzero(~congruent)[0])
        return (
            "each output must equal its input plus or minus whole turns (2 pi), the same "
            f"direction: {a[i]:.6g} gave {got[i]:.6g}, which points elsewhere"
        )
    return ""


def _wrap_each(fn: Fn, angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Call ``fn`` on each angle as a Python float; the results as a float array."""
    out = []
    for a in angles:
        got = fn(float(a))
        _returned_none(got, float(a), _Text("a float"))
        try:
            out.append(float(np.asarray(got, dtype=np.float64).reshape(())))
        except (TypeError, ValueError):
            raise Mismatch(
                float(a), _Text("one float"), got, "for one angle, return one number (a float)"
            ) from None
    return np.array(out)


def _wrap_array(fn: Fn, a: Any, expected: NDArray[np.float64]) -> Any:
    """Call ``fn`` on an array (or list) ``a``, turning a scalar-only crash into a hint."""
    try:
        got = fn(a)
    except (TypeError, ValueError) as exc:
        hint = LIST_HINT if isinstance(a, list) else NUMPY_HINT
        raise Mismatch(a, expected, _Text(f"{type(exc).__name__}: {exc}"), hint) from None
    _returned_none(got, a, expected)
    return got


@public_check("wrap_angle", "angles already in [-pi, pi) come back unchanged")
def check_inside_unchanged(fn: Fn) -> None:
    """Values inside the interval, -pi included, are returned as they are."""
    a = np.array([0.0, 0.5, -0.5, 1.0, -2.0, 3.0, -3.0, 3.14159, -3.14159, -PI])
    got = _wrap_each(fn, a)
    if not np.allclose(got, a, rtol=0, atol=ATOL):
        raise Mismatch(a, a, got, _wrap_hint(a, got))


@public_check(
    "wrap_angle",
    "known values: 3 pi / 2 -> -pi / 2, -3 pi / 2 -> pi / 2, 7 -> 7 - 2 pi, 400 -> 400 - 128 pi",
)
def check_known_values(fn: Fn) -> None:
    """Angles one or many turns outside the interval."""
    cases = [
        (3 * PI / 2, -PI / 2),
        (-3 * PI / 2, PI / 2),
        (7.0, 7.0 - TAU),
        (-7.0, -7.0 + TAU),
        (20 * PI + 0.5, 0.5),  # ten turns and a half radian
        (400.0, 400.0 - 64 * TAU),  # 64 turns are 402.12 rad
    ]
    a = np.array([c[0] for c in cases])
    expected = np.array([c[1] for c in cases])
    got = _wrap_each(fn, a)
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        raise Mismatch(a, expected, got, _wrap_hint(a, got))


@public_check("wrap_angle", "the half-open interval: pi -> -pi (and -pi, 3 pi -> -pi)")
def check_half_open(fn: Fn) -> None:
    """The boundary belongs to the low end: [-pi, pi) contains -pi, not pi."""
    a = np.array([PI, -PI, 3 * PI])
    expected = np.full(3, -PI)
    got = _wrap_each(fn, a)
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        raise Mismatch(a, expected, got, _wrap_hint(a, got))


@public_check(
    "wrap_angle",
    "623 angles (-30 rad to 30 rad, multiples of pi, 400 rad): each output is in [-pi, pi) and "
    "equal to its input modulo 2 pi",
)
def check_range_and_congruence(fn: Fn) -> None:
    """The two defining properties, on many angles (one call per angle)."""
    a = np.concatenate(
        [np.linspace(-30.0, 30.0, 601), PI * np.arange(-9, 10), [400.0, -400.0, 1000.5]]
    )
    got = _wrap_each(fn, a)
    in_range = (got >= -PI) & (got < PI)
    congruent = np.isclose(np.cos(got), np.cos(a), rtol=0, atol=ATOL) & np.isclose(
        np.sin(got), np.sin(a), rtol=0, atol=ATOL
    )
    bad = ~(in_range & congruent)
    if np.any(bad):
        raise Mismatch(
            _Text(f"{int(bad.sum())} of {a.size} angles wrong, the first: {a[bad][:5]}"),
            _Text("values in [-pi, pi), each equal to its input modulo 2 pi"),
            got[bad][:5],
            _wrap_hint(a, got),
        )


@public_check("wrap_angle", "arrays of any shape (and lists) are wrapped element-wise, same shape")
def check_arrays(fn: Fn) -> None:
    """A (2, 3) array and a list, wrapped in one call each."""
    grid = np.array([[0.0, 3 * PI / 2, -3 * PI / 2], [7.0, PI, -7.0]])
    cases: list[tuple[Any, NDArray[np.float64]]] = [
        (grid, np.array([[0.0, -PI / 2, PI / 2], [7.0 - TAU, -PI, TAU - 7.0]])),
        ([3 * PI / 2, 0.5, -7.0], np.array([-PI / 2, 0.5, TAU - 7.0])),
    ]
    for a, expected in cases:
        got = _wrap_array(fn, a, expected)
        if not isinstance(got, np.ndarray):
            raise Mismatch(
                a,
                expected,
                got,
                f"for an array input, return a numpy array (your function returned a "
                f"{type(got).__name__})",
            )
        if got.shape != expected.shape:
            raise Mismatch(
                a,
                expected,
                got,
                f"return an array of the input's shape {expected.shape}, not {got.shape}: "
                "no flattening, no extra dimensions",
            )
        if not np.allclose(got, expected, rtol=0, atol=ATOL):
            flat = np.asarray(got, dtype=np.float64).ravel()
            raise Mismatch(a, expected, got, _wrap_hint(np.asarray(a).ravel(), flat))


@public_check("wrap_angle", "the input array is not modified in place")
def check_no_side_effect(fn: Fn) -> None:
    """The caller's array holds the same values after the call."""
    a = np.array([3 * PI / 2, -3 * PI / 2, 7.0, 0.5, PI])
    before = a.copy()
    expected = np.array([-PI / 2, PI / 2, 7.0 - TAU, 0.5, -PI])
    try:
        fn(a)
    except (TypeError, ValueError) as exc:
        raise Mismatch(
            before,
            expected,
            _Text(f"{type(exc).__name__}: {exc}"),
            "this check needs arrays to work: see the arrays check",
        ) from None
    if not np.array_equal(a, before):
        raise Mismatch(
            before, _Text("the input array left as it was"), _Text(f"it became {a}"), IN_PLACE_HINT
        )


@public_check("wrap_angle", "one number in (a float or an int) gives one float (or 0-d array) out")
def check_scalar_type(fn: Fn) -> None:
    """A scalar input gives a scalar output, with the right value."""
    a = [1.0, 7.0, 4, -2]
    expected = np.array([1.0, 7.0 - TAU, 4.0 - TAU, -2.0])
    values = []
    for x, want in zip(a, expected, strict=True):
        got = fn(x)
        _returned_none(got, x, want)
        scalar = isinstance(got, float | np.floating) or (
            isinstance(got, np.ndarray) and got.ndim == 0
        )
        if not scalar:
            if isinstance(got, np.ndarray):
                hint = (
                    f"for one number, return one number, not an array of shape {got.shape}: "
                    "np.asarray(angle) keeps a float 0-dimensional (np.array([angle]) does not), "
                    "and float(result) turns a 0-d result into a float"
                )
            else:
                hint = f"for one number, return a float, not a {type(got).__name__}"
            raise Mismatch(x, want, got, hint)
        values.append(float(got))
    got_values = np.array(values)
    if not np.allclose(got_values, expected, rtol=0, atol=ATOL):
        a_values = np.array(a, dtype=np.float64)
        raise Mismatch(a_values, expected, got_values, _wrap_hint(a_values, got_values))


# ----------------------------------------------------------------------------- scan_to_points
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


class FixtureError(KitError):
    """The committed fixture file of the public checks is missing or unreadable."""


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
    return _load(Path(FIXTURE if path is None else path))


@lru_cache(maxsize=4)
def _load(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FixtureError(
            f"the public checks' fixture file is missing: {path}. It is part of the kit "
            "(labkit/data/fixtures/); reinstall labkit or restore the file from the kit's "
            "repository."
        ) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FixtureError(f"the fixture file {path} is not valid JSON: {exc}") from None


def _float(value: float | str) -> float:
    """A stored number; the strings ``"nan"``, ``"inf"``, ``"-inf"`` stand for those floats."""
    return float(value)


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
        self.ranges = np.array([_float(v) for v in raw["ranges"]], dtype=np.float64)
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

    def shown(self) -> _Text:
        """The call's arguments, as a student reads them (angles in multiples of pi)."""
        ranges = ", ".join(_num(v) for v in self.ranges)
        x, y, theta = self.pose
        return _Text(
            f"ranges=[{ranges}], pose=({_num(x)}, {_num(y)}, {_angle(theta)}), "
            f"angle_min={_angle(self.angle_min)}, angle_increment={_angle(self.angle_increment)}, "
            f"range_min={_num(self.range_min)}, range_max={_num(self.range_max)}"
        )


def _num(v: float) -> str:
    return f"{v:g}"


def _angle(v: float) -> str:
    """``v`` as a multiple of pi when it is one (``-pi/2``, ``2pi/3``), else as a number."""
    for q in (1, 2, 3, 4, 6, 8, 12):
        k = round(v * q / PI)
        if k and abs(v - k * PI / q) < 1e-12:
            num = {1: "pi", -1: "-pi"}.get(k, f"{k}pi")
            return num if q == 1 else f"{num}/{q}"
    return _num(v)


def scan_case(name: str) -> ScanCase:
    """A stored ``scan_to_points`` case by name (``"origin"``, ``"turned_pose"``, ...)."""
    cases = load_fixture()["scan_to_points"]
    if name not in cases:
        raise KeyError(f"no scan_to_points case {name!r} in {FIXTURE} (known: {sorted(cases)})")
    return ScanCase(name, cases[name])


def _points(got: Any, case: ScanCase) -> NDArray[np.float64]:
    """The returned points as a float array of shape (m, 2), or a Mismatch naming the shape."""
    shown, expected = case.shown(), case.expected
    _returned_none(got, shown, expected)
    try:
        arr = np.asarray(got, dtype=np.float64)
    except (TypeError, ValueError):
        raise Mismatch(
            shown, expected, got, "return a numpy array of floats, shape (k, 2)"
        ) from None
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
    if not np.array_equal(args[0], case.ranges, equal_nan=True):
        raise Mismatch(
            case.shown(),
            _Text("ranges left as they were"),
            _Text(f"ranges became {args[0]}"),
            "your function changed the ranges array it was given: select the valid readings "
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
    _returned_none(got, case.shown(), case.expected)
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
