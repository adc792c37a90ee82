"""Public checks of notebook 01 (grids and Bresenham).

``world_to_cell``, ``cell_to_world``, ``bresenham`` and the bonus ``grid_traversal`` are each
checked on small hand-computed cases stored in ``labkit/data/fixtures/grids_and_bresenham.json``
(which also lists what typical wrong answers give, so that the feedback can name the mistake) and on
properties over many fixed random inputs (every point lies in its cell, every Bresenham row is a
unit step within half a cell of the ideal line, every traversed cell touches the segment).
Nothing here uses the hidden solutions, and the hidden tests use other cases.

Examples
--------
>>> import numpy as np
>>> from labkit.checks import run_checks
>>> def world_to_cell(points, origin, resolution):
...     p = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
...     return np.round(p / resolution).astype(np.int64)
>>> report = run_checks(world_to_cell)
>>> report.passed
False
>>> "use floor, not round" in str(report)
True
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch, public_check
from labkit.checks.robot_world import FIXTURES_DIR, _returned_none, _Text, load_fixture

__all__ = ["FIXTURE", "fixture_case"]

FIXTURE = FIXTURES_DIR / "grids_and_bresenham.json"
"""The hand-computed cases of notebook 01's checks."""

ATOL = 1e-9
"""Absolute tolerance of every comparison of metres here."""

Fn = Callable[..., Any]
IntArray = NDArray[np.int64]


def fixture_case(exercise: str, name: str) -> dict[str, Any]:
    """A stored case of notebook 01 by exercise and name (``"world_to_cell"``, ``"inside"``)."""
    cases = load_fixture(FIXTURE)[exercise]
    if name not in cases:
        raise KeyError(f"no {exercise} case {name!r} in {FIXTURE} (known: {sorted(cases)})")
    return cases[name]


def _crash(exc: BaseException) -> _Text:
    return _Text(f"{type(exc).__name__}: {exc}")


def _quiet_call(fn: Fn, *args: Any) -> Any:
    """Call ``fn`` with numpy's warnings silenced (bad-input checks divide by zero on purpose)."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return fn(*args)


def _expect_value_error(fn: Fn, args: tuple[Any, ...], shown: Any, argument: str) -> None:
    """A Mismatch unless ``fn(*args)`` raises a ValueError whose message names ``argument``."""
    expected = _Text(f"ValueError naming {argument!r}")
    try:
        got = _quiet_call(fn, *args)
    except ValueError as exc:
        if argument not in str(exc):
            raise Mismatch(
                shown,
                expected,
                _crash(exc),
                f"say which argument is wrong: the message should name {argument!r}, e.g. "
                f'raise ValueError(f"{argument} must be ..., found {{{argument}!r}}")',
            ) from None
        return
    except Exception as exc:  # the student's code crashed on its own
        raise Mismatch(
            shown,
            expected,
            _crash(exc),
            f"check {argument} first and raise ValueError with a clear message (found "
            f"{type(exc).__name__}, which tells the caller nothing about {argument})",
        ) from None
    raise Mismatch(
        shown,
        expected,
        _Text(f"no error, it returned {got!r}"[:200]),
        f"bad input must not give an answer: check {argument} and raise ValueError naming it",
    )


def _int_cells(got: Any, shown: Any, expected: Any, shape: tuple[int, ...] | None) -> IntArray:
    """The returned cells as an int array, or a Mismatch naming what is wrong with the type."""
    _returned_none(got, shown, expected)
    if not isinstance(got, np.ndarray):
        raise Mismatch(
            shown,
            expected,
            got,
            f"return a numpy array, not a {type(got).__name__}: e.g. np.array(cells, "
            "dtype=np.int64)",
        )
    if shape is not None and got.shape != shape:
        if got.ndim == 2 and got.shape[::-1] == shape and shape[1] == 2:
            raise Mismatch(
                shown, expected, got, f"one row per cell: shape {shape}, not {got.shape}"
            )
        raise Mismatch(
            shown,
            expected,
            got,
            f"the result must have shape {shape}, yours has {got.shape}",
        )
    if not np.issubdtype(got.dtype, np.integer):
        raise Mismatch(
            shown,
            expected,
            got,
            f"return integer cell indices (int64), not {got.dtype}: np.floor and np.round "
            "give floats, convert with .astype(np.int64)",
        )
    return got.astype(np.int64)


def _name_mistake(got: Any, mistakes: dict[str, Any], hints: dict[str, str], default: str) -> str:
    """The hint of the first stored wrong answer ``got`` equals, else ``default``."""
    arr = np.asarray(got)
    for name, value in mistakes.items():
        want = np.asarray(value)
        if name in hints and arr.shape == want.shape and np.allclose(arr, want, atol=ATOL):
            return hints[name]
    return default


# ------------------------------------------------------------------------------ world_to_cell
W2C_HINTS = {
    "swapped": (
        "x and y are swapped: each cell is [ix, iy], x first (it is arrays over a grid that are "
        "indexed [iy, ix])"
    ),
    "rounded": (
        "use floor, not round: a point belongs to the cell whose lower-left corner is at or "
        "below it, so (p - origin) / resolution = 1.8 is in cell 1, not 2"
    ),
    "truncated": (
        "int() and .astype(int) truncate towards zero, so -0.4 becomes cell 0 instead of -1: "
        "take np.floor first, then convert, np.floor(q).astype(np.int64)"
    ),
    "clipped": (
        "no clipping: points left of or below the origin get negative indices (whether a cell "
        "lies inside a map is the caller's business)"
    ),
    "origin_forgotten": "subtract the origin first: floor((p - origin) / resolution)",
    "origin_added": "subtract the origin, do not add it: floor((p - origin) / resolution)",
    "times_resolution": (
        "divide by the resolution (metres per cell), do not multiply: (p - origin) / resolution "
        "counts cells"
    ),
    "ceil_minus_one": (
        "a point exactly on a cell border belongs to the cell above it / to the right of it: "
        "floor(q), not ceil(q) - 1"
    ),
}
W2C_RULE = "[ix, iy] = floor((p - origin) / resolution), x first, one row per point"


def _w2c_compare(fn: Fn, case_name: str) -> None:
    case = fixture_case("world_to_cell", case_name)
    points = np.array(case["points"], dtype=np.float64)
    origin = np.array(case["origin"], dtype=np.float64)
    expected = np.array(case["expected"], dtype=np.int64)
    shown = _Text(
        f"points={points.tolist()}, origin={tuple(origin.tolist())}, "
        f"resolution={case['resolution']}"
    )
    got = _int_cells(fn(points, origin, case["resolution"]), shown, expected, expected.shape)
    if not np.array_equal(got, expected):
        hint = _name_mistake(got, case.get("likely_mistakes", {}), W2C_HINTS, W2C_RULE)
        raise Mismatch(shown, expected, got, hint)


@public_check(
    "world_to_cell",
    "points in a grid with origin (1, -2) and 0.5 m cells: (1.2, -1.1) -> [0, 1], ...",
)
def check_w2c_inside(fn: Fn) -> None:
    """Three points, each in a different row and column (an x/y swap shows)."""
    _w2c_compare(fn, "inside")


@public_check(
    "world_to_cell",
    "points left of, below and far beyond the origin: negative and large indices, no clipping",
)
def check_w2c_outside(fn: Fn) -> None:
    """Floor, not truncation; no clipping to 0."""
    _w2c_compare(fn, "outside")


@public_check(
    "world_to_cell", "a point exactly on a cell border belongs to the cell above / to the right"
)
def check_w2c_borders(fn: Fn) -> None:
    """Points on borders, exact in binary."""
    _w2c_compare(fn, "borders")


@public_check(
    "world_to_cell",
    "500 random points: each lies in its cell, origin + [ix, iy] * resolution <= p < ... + "
    "resolution",
)
def check_w2c_property(fn: Fn) -> None:
    """The defining property, on many points (one call)."""
    rng = np.random.default_rng(101)
    points = rng.uniform(-20.0, 20.0, size=(500, 2))
    origin, res = np.array([-3.7, 2.2]), 0.3
    shown = _Text(f"500 random points in [-20, 20]^2, origin=(-3.7, 2.2), resolution={res}")
    want = _Text("int64 array of shape (500, 2)")
    got = _int_cells(fn(points.copy(), origin.copy(), res), shown, want, (500, 2))
    low = origin + got * res
    inside = np.all((low <= points + ATOL) & (points < low + res + ATOL), axis=1)
    if not np.all(inside):
        i = int(np.flatnonzero(~inside)[0])
        x, y = points[i]
        c = got[i].tolist()
        raise Mismatch(
            _Text(f"point ({x:.6g}, {y:.6g}), origin=(-3.7, 2.2), resolution={res}"),
            _Text("the cell [ix, iy] whose square contains the point"),
            _Text(
                f"{c}, the square x in [{low[i, 0]:.6g}, {low[i, 0] + res:.6g}), "
                f"y in [{low[i, 1]:.6g}, {low[i, 1] + res:.6g})"
            ),
            f"{int((~inside).sum())} of 500 points are not in their cell: {W2C_RULE}",
        )


@public_check(
    "world_to_cell",
    "shapes: one point (2,) -> (2,), (n, 2) -> (n, 2), (2, 3, 2) -> (2, 3, 2); lists work; int64",
)
def check_w2c_shapes(fn: Fn) -> None:
    """The same points in several layouts, and the input left unchanged."""
    case = fixture_case("world_to_cell", "inside")
    pts = np.array(case["points"], dtype=np.float64)
    exp = np.array(case["expected"], dtype=np.int64)
    o, r = case["origin"], case["resolution"]
    layouts: list[tuple[Any, IntArray, str]] = [
        (pts[1].copy(), exp[1], "one point, shape (2,)"),
        (np.stack([pts, pts[::-1]]), np.stack([exp, exp[::-1]]), "shape (2, 3, 2)"),
        (pts.tolist(), exp, "a list of lists"),
        (pts[:0].copy(), exp[:0], "no points, shape (0, 2)"),
    ]
    for points, expected, what in layouts:
        shown = _Text(f"{what}: points={np.asarray(points).tolist()}, origin={o}, resolution={r}")
        before = np.array(points, copy=True)
        try:
            got = fn(points, np.array(o), r)
        except (TypeError, ValueError, IndexError) as exc:
            raise Mismatch(
                shown,
                expected,
                _crash(exc),
                "points may have any shape (..., 2) and may be a list: convert with "
                "np.asarray(points, dtype=float) and work on the last axis (p[..., 0], p[..., 1]) "
                "or on whole arrays",
            ) from None
        got = _int_cells(got, shown, expected, None)
        if got.shape != expected.shape:
            raise Mismatch(
                shown,
                expected,
                got,
                f"keep the input's shape: points of shape {np.shape(points)} give cells of "
                f"shape {expected.shape}, not {got.shape} (no flattening, no extra axis)",
            )
        if not np.array_equal(got, expected):
            raise Mismatch(shown, expected, got, W2C_RULE)
        if isinstance(points, np.ndarray) and not np.array_equal(points, before):
            raise Mismatch(
                shown,
                _Text("points left as they were"),
                _Text(f"points became {points.tolist()}"),
                "do not change the caller's array in place (p -= origin on the input): compute "
                "a new array, p = np.asarray(points, dtype=float) - origin",
            )
        if got.dtype != np.int64:
            raise Mismatch(shown, expected, got, f"return int64 cells, not {got.dtype}")


@public_check(
    "world_to_cell",
    "bad input raises ValueError naming the argument: resolution 0, -0.5 or nan; points (3,)",
)
def check_w2c_bad_input(fn: Fn) -> None:
    """A non-positive or non-finite resolution, and points whose last axis is not 2."""
    pts = np.array([[0.3, 0.4]])
    for res in (0.0, -0.5, math.nan):
        shown = _Text(f"points=[[0.3, 0.4]], origin=(0, 0), resolution={res}")
        _expect_value_error(fn, (pts.copy(), np.zeros(2), res), shown, "resolution")
    shown = _Text("points=[0.3, 0.4, 0.5] (shape (3,)), origin=(0, 0), resolution=0.1")
    _expect_value_error(fn, (np.array([0.3, 0.4, 0.5]), np.zeros(2), 0.1), shown, "points")


# ------------------------------------------------------------------------------ cell_to_world
C2W_HINTS = {
    "corner": (
        "that is the cell's lower-left corner: its centre is half a cell further, "
        "origin + (cells + 0.5) * resolution"
    ),
    "upper_corner": (
        "that is the cell's upper-right corner: the centre is origin + (cells + 0.5) * resolution"
    ),
    "swapped": "each cell is [ix, iy], x first: its centre is (x, y), x first",
    "origin_forgotten": "add the origin: origin + (cells + 0.5) * resolution",
    "divided_by_resolution": (
        "multiply by the resolution (metres per cell), do not divide: cells * resolution is metres"
    ),
}
C2W_RULE = "the centre of [ix, iy] is origin + ([ix, iy] + 0.5) * resolution, (x, y) per row"


def _float_points(
    got: Any, shown: Any, expected: Any, shape: tuple[int, ...] | None = None
) -> NDArray[np.float64]:
    """The returned points as a float array of ``shape`` (``expected``'s by default)."""
    shape = np.shape(expected) if shape is None else shape
    _returned_none(got, shown, expected)
    if not isinstance(got, np.ndarray):
        raise Mismatch(
            shown,
            expected,
            got,
            f"return a numpy array, not a {type(got).__name__}",
        )
    if not np.issubdtype(got.dtype, np.floating):
        raise Mismatch(
            shown,
            expected,
            got,
            f"return float coordinates (float64), not {got.dtype}: a centre is half a cell "
            "from the corner, so it is not a whole number of metres",
        )
    if got.shape != shape:
        raise Mismatch(
            shown,
            expected,
            got,
            f"keep the input's shape: cells of shape {shape} give points of the "
            f"same shape, not {got.shape}",
        )
    return got.astype(np.float64)


def _c2w_compare(fn: Fn, case_name: str) -> None:
    case = fixture_case("cell_to_world", case_name)
    cells = np.array(case["cells"], dtype=np.int64)
    origin = np.array(case["origin"], dtype=np.float64)
    expected = np.array(case["expected"], dtype=np.float64)
    shown = _Text(
        f"cells={cells.tolist()}, origin={tuple(origin.tolist())}, resolution={case['resolution']}"
    )
    got = _float_points(fn(cells, origin, case["resolution"]), shown, expected)
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        hint = _name_mistake(got, case.get("likely_mistakes", {}), C2W_HINTS, C2W_RULE)
        raise Mismatch(shown, expected, got, hint)


@public_check(
    "cell_to_world",
    "cell centres with origin (1, -2) and 0.5 m cells: [0, 1] -> (1.25, -1.25), ...",
)
def check_c2w_centres(fn: Fn) -> None:
    """Three cells, each in a different row and column."""
    _c2w_compare(fn, "centres")


@public_check("cell_to_world", "cells left of and below the origin (negative indices)")
def check_c2w_outside(fn: Fn) -> None:
    """Negative indices are cells like any other."""
    _c2w_compare(fn, "outside")


@public_check(
    "cell_to_world",
    "500 random cells: each result is the middle of its cell (half a cell from each border)",
)
def check_c2w_property(fn: Fn) -> None:
    """The centre property on many cells (one call)."""
    rng = np.random.default_rng(102)
    cells = rng.integers(-60, 60, size=(500, 2))
    origin, res = np.array([-3.7, 2.2]), 0.3
    shown = _Text(f"500 random cells in [-60, 60), origin=(-3.7, 2.2), resolution={res}")
    got = _float_points(
        fn(cells.copy(), origin.copy(), res), shown, _Text("shape (500, 2)"), (500, 2)
    )
    offset = got - (origin + cells * res)  # from each cell's lower-left corner
    good = np.all(np.abs(offset - res / 2) <= ATOL, axis=1)
    if not np.all(good):
        i = int(np.flatnonzero(~good)[0])
        corner = origin + cells[i] * res
        raise Mismatch(
            _Text(f"cell {cells[i].tolist()}, origin=(-3.7, 2.2), resolution={res}"),
            _Text(f"its centre {(corner + res / 2).round(9).tolist()}"),
            got[i],
            f"{int((~good).sum())} of 500 results are not their cell's centre: {C2W_RULE}",
        )


@public_check(
    "cell_to_world",
    "shapes: one cell (2,) -> (2,), (2, 3, 2) -> (2, 3, 2); lists and ints work; float64 out",
)
def check_c2w_shapes(fn: Fn) -> None:
    """Several layouts; integer origin and resolution still give float centres."""
    case = fixture_case("cell_to_world", "centres")
    cells = np.array(case["cells"], dtype=np.int64)
    exp = np.array(case["expected"], dtype=np.float64)
    o, r = case["origin"], case["resolution"]
    layouts: list[tuple[Any, Any, Any, NDArray[np.float64], str]] = [
        (cells[1].copy(), o, r, exp[1], "one cell, shape (2,)"),
        (np.stack([cells, cells[::-1]]), o, r, np.stack([exp, exp[::-1]]), "shape (2, 3, 2)"),
        (cells.tolist(), o, r, exp, "a list of lists"),
        ([[0, 0], [2, 1]], (0, 0), 1, np.array([[0.5, 0.5], [2.5, 1.5]]), "all ints"),
    ]
    for c, origin, res, expected, what in layouts:
        shown = _Text(f"{what}: cells={np.asarray(c).tolist()}, origin={origin}, resolution={res}")
        try:
            got = fn(c, origin, res)
        except (TypeError, ValueError, IndexError) as exc:
            raise Mismatch(
                shown,
                expected,
                _crash(exc),
                "cells may have any shape (..., 2) and may be a list, origin a tuple: convert "
                "with np.asarray(..., dtype=float) and compute on whole arrays",
            ) from None
        got = _float_points(got, shown, expected)
        if not np.allclose(got, expected, rtol=0, atol=ATOL):
            raise Mismatch(shown, expected, got, C2W_RULE)


@public_check(
    "cell_to_world",
    "the input is not changed in place; bad input raises ValueError (resolution 0, cells (3,))",
)
def check_c2w_side_effects_and_bad_input(fn: Fn) -> None:
    """A float cells array stays as it was; bad input is refused."""
    cells = np.array([[1.0, 2.0], [-3.0, 0.0]])
    before = cells.copy()
    shown = _Text("cells=[[1., 2.], [-3., 0.]] (a float array), origin=(0, 0), resolution=0.5")
    fn(cells, np.zeros(2), 0.5)
    if not np.array_equal(cells, before):
        raise Mismatch(
            shown,
            _Text("cells left as they were"),
            _Text(f"cells became {cells.tolist()}"),
            "do not change the caller's array in place (cells += 0.5): compute a new array",
        )
    for res in (0.0, -1.0, math.inf):
        shown = _Text(f"cells=[[1, 2]], origin=(0, 0), resolution={res}")
        _expect_value_error(fn, (np.array([[1, 2]]), np.zeros(2), res), shown, "resolution")
    shown = _Text("cells=[1, 2, 3] (shape (3,)), origin=(0, 0), resolution=0.5")
    _expect_value_error(fn, (np.array([1, 2, 3]), np.zeros(2), 0.5), shown, "cells")


# ---------------------------------------------------------------------------------- bresenham
ALL_OCTANTS_HINT = (
    "every octant: let the axis with the larger |d| be the major one (y when |dy| > |dx|, "
    "else the line has gaps), step by -1 along an axis whose end is smaller than its start, "
    "and round the ideal minor coordinate to the nearest integer at each major step"
)
EARLIER_CALLS_HINT = (
    "your function returns the cells of earlier calls too: start a new, empty list inside the "
    "function on every call. (The seed lab's bresenham appended to vectors that were never "
    "cleared between beams, so every beam re-updated all earlier beams' cells.)"
)
TIE_HINT = (
    "ties (the ideal line exactly half-way between two cells) round half up, towards +inf in "
    "the minor coordinate whatever the direction, so that the reversed line gives the same "
    "cells in reverse order. The classic error-term loop breaks a tie towards the end of the "
    "line: when the minor coordinate decreases, do not take the minor step on a tie (a strict "
    "comparison there), or compute the minor coordinate as floor(ideal + 1/2)"
)
BRES_HINTS = {
    "truncated": (
        "round the ideal minor coordinate to the nearest integer, not down: at x = 2 the ideal "
        "y is 0.8, which is cell 1 (int() and floor give 0)"
    ),
}


def _bres_call(fn: Fn, line: list[Any], expected: Any) -> IntArray:
    return _bres_result(fn(*line), line, expected)


def _bres_result(got: Any, line: list[Any], expected: Any) -> IntArray:
    """The returned cells as an int array (n, 2), or a Mismatch naming the type or shape."""
    shown = _Text(f"bresenham{tuple(line)}")
    _returned_none(got, shown, expected)
    if isinstance(got, list | tuple):
        raise Mismatch(
            shown,
            expected,
            _Text(repr(got)[:300]),
            f"return a numpy array of shape (n, 2), not a {type(got).__name__}: e.g. "
            "np.array(cells, dtype=np.int64)",
        )
    arr = np.asarray(got)
    if arr.ndim == 2 and arr.shape[0] == 2 and arr.shape[1] != 2:
        raise Mismatch(shown, expected, got, f"one row per cell: shape (n, 2), not {arr.shape}")
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise Mismatch(
            shown, expected, got, f"return one [ix, iy] row per cell, shape (n, 2), not {arr.shape}"
        )
    return _int_cells(got, shown, expected, None)


def _bres_hint(line: list[int], expected: IntArray, got: IntArray, mistakes: dict[str, Any]) -> str:
    x0, y0, x1, y1 = line
    n = expected.shape[0]
    m = got.shape[0]
    if m > n and np.array_equal(got[-n:], expected):
        return EARLIER_CALLS_HINT
    if m == n - 1 and np.array_equal(got, expected[:-1]):
        return (
            "both ends are included: the last row must be the end cell (x1, y1), so "
            "n = max(|dx|, |dy|) + 1 rows (an off-by-one: loop over range(m + 1), not range(m))"
        )
    if m == n - 1 and np.array_equal(got, expected[1:]):
        return "both ends are included: the first row must be the start cell (x0, y0)"
    if m == n and np.array_equal(got, expected[::-1]):
        return "from the start to the end: the first row is (x0, y0), the last (x1, y1)"
    named = _name_mistake(got[None], mistakes, BRES_HINTS, "")
    if named:
        return named
    if m == 0:
        return "no cells at all: " + ALL_OCTANTS_HINT
    if abs(y1 - y0) > abs(x1 - x0) and m == abs(x1 - x0) + 1:
        return (
            f"{m} rows for a steep line: when |dy| > |dx|, y is the major axis (one row per y "
            "step), otherwise the line has gaps. " + ALL_OCTANTS_HINT
        )
    return ALL_OCTANTS_HINT


def _bres_compare_case(fn: Fn, case_name: str, tie_case: bool = False) -> None:
    case = fixture_case("bresenham", case_name)
    mistakes = case.get("likely_mistakes", {})
    for k, (line, exp) in enumerate(zip(case["lines"], case["expected"], strict=True)):
        expected = np.array(exp, dtype=np.int64).reshape(-1, 2)
        got = _bres_call(fn, line, expected)
        if got.shape == expected.shape and np.array_equal(got, expected):
            continue
        one = {name: [v[k]] for name, v in mistakes.items()}
        hint = _bres_hint(line, expected, got, one)
        if tie_case and got.shape == expected.shape and hint == ALL_OCTANTS_HINT:
            hint = TIE_HINT
        raise Mismatch(_Text(f"bresenham{tuple(line)}"), expected, got, hint)


@public_check("bresenham", "a shallow line: (0, 0) -> (5, 2) gives [0, 0], [1, 0], [2, 1], ...")
def check_bres_shallow(fn: Fn) -> None:
    """The first octant: one row per x step, y rounded to the nearest cell."""
    _bres_compare_case(fn, "shallow")


@public_check("bresenham", "all eight octants, from (2, -1) by (+-5, +-2) and (+-2, +-5)")
def check_bres_octants(fn: Fn) -> None:
    """Steep and shallow, every combination of signs; no ties on these lines."""
    _bres_compare_case(fn, "octants")


@public_check("bresenham", "vertical, horizontal and diagonal lines")
def check_bres_axes(fn: Fn) -> None:
    """dx = 0, dy = 0 and |dx| = |dy|."""
    _bres_compare_case(fn, "axes_and_diagonals")


@public_check("bresenham", "a single cell: (3, -2) -> (3, -2) gives [[3, -2]]")
def check_bres_single(fn: Fn) -> None:
    """Start equal to end (no division by zero, one row)."""
    _bres_compare_case(fn, "single")


@public_check(
    "bresenham", "ties round half up: (0, 0) -> (4, 2) and back give the same cells, reversed"
)
def check_bres_ties(fn: Fn) -> None:
    """Three lines with ties, each both ways."""
    _bres_compare_case(fn, "ties", tie_case=True)


@public_check(
    "bresenham",
    "300 random lines: both ends, n = max(|dx|, |dy|) + 1, unit steps, within half a cell of the "
    "ideal line",
)
def check_bres_properties(fn: Fn) -> None:
    """Properties that hold whatever the tie rule, on lines up to 40 cells long."""
    rng = np.random.default_rng(103)
    for x0, y0, x1, y1 in rng.integers(-20, 21, size=(300, 4)).tolist():
        line = [x0, y0, x1, y1]
        dx, dy = x1 - x0, y1 - y0
        n = max(abs(dx), abs(dy)) + 1
        want = _Text(f"{n} rows [ix, iy] from ({x0}, {y0}) to ({x1}, {y1})")
        got = _bres_call(fn, line, want)
        shown = _Text(f"bresenham{tuple(line)}")
        if got.shape[0] == 0 or not (
            np.array_equal(got[0], [x0, y0]) and np.array_equal(got[-1], [x1, y1])
        ):
            raise Mismatch(
                shown,
                want,
                got,
                "the first row must be the start cell and the last the end cell. "
                + ALL_OCTANTS_HINT,
            )
        if got.shape[0] != n:
            raise Mismatch(
                shown,
                want,
                got,
                f"{got.shape[0]} rows instead of max(|dx|, |dy|) + 1 = {n}: one row per step "
                "of the major axis, both ends included",
            )
        major = 0 if abs(dx) >= abs(dy) else 1
        d = np.array([dx, dy])
        steps = np.diff(got, axis=0)
        s_major = np.sign(d[major])
        s_minor = np.sign(d[1 - major])
        good = (steps[:, major] == s_major) & np.isin(steps[:, 1 - major], [0, s_minor])
        if not np.all(good):
            i = int(np.flatnonzero(~good)[0])
            raise Mismatch(
                shown,
                want,
                got,
                f"rows {i} and {i + 1} ({got[i].tolist()} -> {got[i + 1].tolist()}) are not one "
                "unit step: the major axis advances by exactly 1 every row and the minor one "
                "by 0 or 1 towards the end (8-connected cells)",
            )
        t = np.abs(got[:, major] - got[0, major])
        ideal = got[0, 1 - major] + t * d[1 - major] / abs(d[major])
        off = np.abs(got[:, 1 - major] - ideal)
        if np.any(off > 0.5 + 1e-12):
            i = int(np.argmax(off))
            raise Mismatch(
                shown,
                want,
                got,
                f"row {i} ({got[i].tolist()}) is {off[i]:.3g} cells from the ideal line: round "
                "the ideal minor coordinate to the nearest integer (at most half a cell off)",
            )


@public_check(
    "bresenham",
    "int64 (n, 2) out; integral floats such as 3.0 are accepted, 1.5 and nan raise ValueError",
)
def check_bres_types(fn: Fn) -> None:
    """The dtype, floats that are whole numbers, and coordinates that are not integers."""
    expected = np.array([[0, 0], [1, 0], [2, 1], [3, 1]], dtype=np.int64)
    for line in ([0, 0, 3, 1], [np.int64(0), np.int32(0), np.int64(3), 1], [0.0, 0.0, 3.0, 1.0]):
        shown = _Text(f"bresenham{tuple(line)}")
        raw = fn(*line)
        got = _bres_result(raw, line, expected)
        if got.shape != expected.shape or not np.array_equal(got, expected):
            raise Mismatch(shown, expected, got, ALL_OCTANTS_HINT)
        if raw.dtype != np.int64:
            raise Mismatch(
                shown, expected, raw, "return int64 cells: np.array(cells, dtype=np.int64)"
            )
    for line, argument in (([0, 0, 1.5, 2], "x1"), ([0, math.nan, 3, 1], "y0")):
        shown = _Text(f"bresenham{tuple(line)}")
        _expect_value_error(fn, tuple(line), shown, argument)


# ----------------------------------------------------------------------------- grid_traversal
TRAVERSAL_RULE = (
    "visit every cell the segment passes through, in order: from the start cell, step into the "
    "neighbour across whichever border (vertical or horizontal) the segment reaches first, "
    "until the end cell; n = |ix_end - ix_start| + |iy_end - iy_start| + 1"
)
TRAV_HINTS = {
    "bresenham": (
        "those are Bresenham's cells between the end cells (8-connected): the exact traversal "
        "visits every cell the segment touches, one 4-connected step at a time"
    ),
    "y_first": (
        "through a cell corner (both borders at the same distance) take the step in x first, "
        "then the step in y"
    ),
    "diagonal": (
        "through a cell corner, do not jump diagonally: take the step in x, then the step in y "
        "(consecutive cells share a side)"
    ),
}


def _trav_compare(fn: Fn, case_name: str) -> None:
    case = fixture_case("grid_traversal", case_name)
    origin, res = np.array(case["origin"], dtype=np.float64), case["resolution"]
    mistakes = case.get("likely_mistakes", {})
    for k, (segment, exp) in enumerate(zip(case["segments"], case["expected"], strict=True)):
        start, end = (np.array(p, dtype=np.float64) for p in segment)
        expected = np.array(exp, dtype=np.int64).reshape(-1, 2)
        shown = _Text(
            f"start={tuple(start.tolist())}, end={tuple(end.tolist())}, "
            f"origin={tuple(origin.tolist())}, resolution={res}"
        )
        got = fn(start, end, origin.copy(), res)
        _returned_none(got, shown, expected)
        if isinstance(got, list | tuple):
            raise Mismatch(
                shown, expected, _Text(repr(got)[:300]), "return a numpy array of shape (n, 2)"
            )
        got = _int_cells(got, shown, expected, None)
        if got.shape == expected.shape and np.array_equal(got, expected):
            continue
        one = {name: [v[k]] for name, v in mistakes.items()}
        hint = _name_mistake(got[None], one, TRAV_HINTS, TRAVERSAL_RULE)
        raise Mismatch(shown, expected, got, hint)


@public_check("grid_traversal", "a horizontal segment inside one row: 4 cells")
def check_trav_row(fn: Fn) -> None:
    """(0.5, 0.5) -> (3.5, 0.5) with 1 m cells."""
    _trav_compare(fn, "row")


@public_check(
    "grid_traversal",
    "a shallow segment: every cell it passes through (4-connected), not Bresenham's cells",
)
def check_trav_shallow(fn: Fn) -> None:
    """(0.2, 0.3) -> (2.7, 1.1): x, x, y."""
    _trav_compare(fn, "shallow")


@public_check("grid_traversal", "going left and down, with origin (-1, 2) and 0.5 m cells")
def check_trav_left_down(fn: Fn) -> None:
    """Negative steps on both axes, alternating x and y."""
    _trav_compare(fn, "left_and_down")


@public_check("grid_traversal", "through cell corners: the x step first, then the y step")
def check_trav_corners(fn: Fn) -> None:
    """(1.5, 1.5) -> (-0.5, -0.5) passes exactly through two corners."""
    _trav_compare(fn, "corners")


@public_check(
    "grid_traversal",
    "a segment inside one cell; a start exactly on a border (the cell to its right)",
)
def check_trav_short_and_border(fn: Fn) -> None:
    """One row for one cell; border semantics as world_to_cell."""
    _trav_compare(fn, "short")
    _trav_compare(fn, "border_start")


def _touches(cell: IntArray, p0: NDArray, p1: NDArray, origin: NDArray, res: float) -> bool:
    """Whether the segment p0 -> p1 meets the (slightly grown) square of ``cell``."""
    lo = origin + cell * res - 1e-9
    hi = lo + res + 2e-9
    s0, s1 = 0.0, 1.0
    d = p1 - p0
    for a in (0, 1):
        if d[a] == 0.0:
            if not lo[a] <= p0[a] <= hi[a]:
                return False
            continue
        t0, t1 = sorted(((lo[a] - p0[a]) / d[a], (hi[a] - p0[a]) / d[a]))
        s0, s1 = max(s0, t0), min(s1, t1)
    return s0 <= s1


@public_check(
    "grid_traversal",
    "100 random segments: first and last cells, 4-connected unit steps, n = |dix| + |diy| + 1, "
    "every cell touches the segment",
)
def check_trav_properties(fn: Fn) -> None:
    """Properties against an independent segment-square intersection test."""
    rng = np.random.default_rng(104)
    origin, res = np.array([-1.3, 0.4]), 0.37
    for p0, p1 in rng.uniform(-4.0, 4.0, size=(100, 2, 2)):
        c0 = np.floor((p0 - origin) / res).astype(np.int64)
        c1 = np.floor((p1 - origin) / res).astype(np.int64)
        n = int(np.abs(c1 - c0).sum()) + 1
        shown = _Text(
            f"start=({p0[0]:.6g}, {p0[1]:.6g}), end=({p1[0]:.6g}, {p1[1]:.6g}), "
            f"origin=(-1.3, 0.4), resolution={res}"
        )
        want = _Text(f"{n} cells from {c0.tolist()} to {c1.tolist()}")
        got = fn(p0.copy(), p1.copy(), origin.copy(), res)
        _returned_none(got, shown, want)
        got = _int_cells(np.asarray(got) if isinstance(got, list) else got, shown, want, None)
        if got.ndim != 2 or got.shape[1:] != (2,) or got.shape[0] == 0:
            raise Mismatch(shown, want, got, "return one [ix, iy] row per cell, shape (n, 2)")
        if not (np.array_equal(got[0], c0) and np.array_equal(got[-1], c1)):
            raise Mismatch(
                shown,
                want,
                got,
                "the first row is the start point's cell and the last the end point's cell "
                "(as world_to_cell gives them)",
            )
        steps = np.abs(np.diff(got, axis=0)).sum(axis=1)
        if got.shape[0] != n or np.any(steps != 1):
            raise Mismatch(
                shown,
                want,
                got,
                f"{got.shape[0]} cells, expected {n}; consecutive cells must share a side "
                "(exactly one coordinate changes, by 1). " + TRAVERSAL_RULE,
            )
        for cell in got:
            if not _touches(cell, p0, p1, origin, res):
                raise Mismatch(
                    shown,
                    want,
                    got,
                    f"cell {cell.tolist()} does not touch the segment. " + TRAVERSAL_RULE,
                )
