"""Public checks of ``world_to_cell`` and ``cell_to_world`` (notebook 01), each other's inverse.

Stored cases with their likely mistakes (swapped axes, round or truncation instead of floor, the
origin forgotten, a corner instead of the centre, ...), the defining property on 500 random
points or cells, shapes and types, side effects and bad input.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch, public_check
from labkit.checks.grids_and_bresenham.cases import ATOL, fixture_case, int_cells, name_mistake
from labkit.checks.helpers import Fn, IntArray, Text, call_or_hint, expect_array
from labkit.checks.recurring import expect_unchanged, expect_value_error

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
LAYOUT_ERRORS = (TypeError, ValueError, IndexError)
"""What a function that handles only (n, 2) arrays raises on another layout."""


def _w2c_compare(fn: Fn, case_name: str) -> None:
    case = fixture_case("world_to_cell", case_name)
    points = np.array(case["points"], dtype=np.float64)
    origin = np.array(case["origin"], dtype=np.float64)
    expected = np.array(case["expected"], dtype=np.int64)
    shown = Text(
        f"points={points.tolist()}, origin={tuple(origin.tolist())}, "
        f"resolution={case['resolution']}"
    )
    got = int_cells(fn(points, origin, case["resolution"]), shown, expected, expected.shape)
    if not np.array_equal(got, expected):
        hint = name_mistake(got, case.get("likely_mistakes", {}), W2C_HINTS, W2C_RULE)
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
    shown = Text(f"500 random points in [-20, 20]^2, origin=(-3.7, 2.2), resolution={res}")
    want = Text("int64 array of shape (500, 2)")
    got = int_cells(fn(points.copy(), origin.copy(), res), shown, want, (500, 2))
    low = origin + got * res
    inside = np.all((low <= points + ATOL) & (points < low + res + ATOL), axis=1)
    if not np.all(inside):
        i = int(np.flatnonzero(~inside)[0])
        x, y = points[i]
        c = got[i].tolist()
        raise Mismatch(
            Text(f"point ({x:.6g}, {y:.6g}), origin=(-3.7, 2.2), resolution={res}"),
            Text("the cell [ix, iy] whose square contains the point"),
            Text(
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
        shown = Text(f"{what}: points={np.asarray(points).tolist()}, origin={o}, resolution={r}")
        before = np.array(points, copy=True)
        got = call_or_hint(
            fn,
            (points, np.array(o), r),
            shown,
            expected,
            "points may have any shape (..., 2) and may be a list: convert with "
            "np.asarray(points, dtype=float) and work on the last axis (p[..., 0], p[..., 1]) "
            "or on whole arrays",
            LAYOUT_ERRORS,
        )
        got = int_cells(got, shown, expected, None)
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
        if isinstance(points, np.ndarray):
            expect_unchanged(
                before,
                points,
                shown,
                "points",
                expected="points left as they were",
                got=f"points became {points.tolist()}",
                hint="do not change the caller's array in place (p -= origin on the input): "
                "compute a new array, p = np.asarray(points, dtype=float) - origin",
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
        shown = Text(f"points=[[0.3, 0.4]], origin=(0, 0), resolution={res}")
        expect_value_error(fn, (pts.copy(), np.zeros(2), res), shown, "resolution")
    shown = Text("points=[0.3, 0.4, 0.5] (shape (3,)), origin=(0, 0), resolution=0.1")
    expect_value_error(fn, (np.array([0.3, 0.4, 0.5]), np.zeros(2), 0.1), shown, "points")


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
    points: NDArray[np.float64] = expect_array(
        got,
        shown,
        expected,
        shape=np.shape(expected) if shape is None else shape,
        wrong_shape="keep the input's shape: cells of shape {shape} give points of the same "
        "shape, not {found}",
        kind=np.floating,
        wrong_kind="return float coordinates (float64), not {dtype}: a centre is half a cell "
        "from the corner, so it is not a whole number of metres",
        kind_first=True,
        as_dtype=np.float64,
    )
    return points


def _c2w_compare(fn: Fn, case_name: str) -> None:
    case = fixture_case("cell_to_world", case_name)
    cells = np.array(case["cells"], dtype=np.int64)
    origin = np.array(case["origin"], dtype=np.float64)
    expected = np.array(case["expected"], dtype=np.float64)
    shown = Text(
        f"cells={cells.tolist()}, origin={tuple(origin.tolist())}, resolution={case['resolution']}"
    )
    got = _float_points(fn(cells, origin, case["resolution"]), shown, expected)
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        hint = name_mistake(got, case.get("likely_mistakes", {}), C2W_HINTS, C2W_RULE)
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
    shown = Text(f"500 random cells in [-60, 60), origin=(-3.7, 2.2), resolution={res}")
    got = _float_points(
        fn(cells.copy(), origin.copy(), res), shown, Text("shape (500, 2)"), (500, 2)
    )
    offset = got - (origin + cells * res)  # from each cell's lower-left corner
    good = np.all(np.abs(offset - res / 2) <= ATOL, axis=1)
    if not np.all(good):
        i = int(np.flatnonzero(~good)[0])
        corner = origin + cells[i] * res
        raise Mismatch(
            Text(f"cell {cells[i].tolist()}, origin=(-3.7, 2.2), resolution={res}"),
            Text(f"its centre {(corner + res / 2).round(9).tolist()}"),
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
        shown = Text(f"{what}: cells={np.asarray(c).tolist()}, origin={origin}, resolution={res}")
        got = call_or_hint(
            fn,
            (c, origin, res),
            shown,
            expected,
            "cells may have any shape (..., 2) and may be a list, origin a tuple: convert "
            "with np.asarray(..., dtype=float) and compute on whole arrays",
            LAYOUT_ERRORS,
        )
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
    shown = Text("cells=[[1., 2.], [-3., 0.]] (a float array), origin=(0, 0), resolution=0.5")
    fn(cells, np.zeros(2), 0.5)
    expect_unchanged(
        before,
        cells,
        shown,
        "cells",
        expected="cells left as they were",
        got=f"cells became {cells.tolist()}",
        hint="do not change the caller's array in place (cells += 0.5): compute a new array",
    )
    for res in (0.0, -1.0, math.inf):
        shown = Text(f"cells=[[1, 2]], origin=(0, 0), resolution={res}")
        expect_value_error(fn, (np.array([[1, 2]]), np.zeros(2), res), shown, "resolution")
    shown = Text("cells=[1, 2, 3] (shape (3,)), origin=(0, 0), resolution=0.5")
    expect_value_error(fn, (np.array([1, 2, 3]), np.zeros(2), 0.5), shown, "cells")
