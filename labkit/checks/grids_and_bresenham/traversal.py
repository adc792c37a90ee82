"""Public checks of ``grid_traversal`` (notebook 01's bonus): every cell a segment passes through.

Stored segments (rows, shallow lines, corners, borders) and properties on 100 random segments,
checked against an independent segment-square intersection test (:func:`_touches`). The random
segments and the cells of their ends are stored in the derived fixture. Bad input raises a
ValueError naming the argument, as the stub's docstring promises.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import derived_case, stored_floats
from labkit.checks.grids_and_bresenham.cases import fixture_case, int_cells, name_mistake
from labkit.checks.helpers import Fn, IntArray, Text, returned_none
from labkit.checks.recurring import expect_refusals, refusal

RANDOM_ORIGIN, RANDOM_RESOLUTION = np.array([-1.3, 0.4]), 0.37
"""The grid of the 100 random segments (drawn uniformly in [-4, 4]^2 with seed 104)."""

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
        shown = Text(
            f"start={tuple(start.tolist())}, end={tuple(end.tolist())}, "
            f"origin={tuple(origin.tolist())}, resolution={res}"
        )
        got = fn(start, end, origin.copy(), res)
        returned_none(got, shown, expected)
        if isinstance(got, list | tuple):
            raise Mismatch(
                shown, expected, Text(repr(got)[:300]), "return a numpy array of shape (n, 2)"
            )
        got = int_cells(got, shown, expected, None)
        if got.shape == expected.shape and np.array_equal(got, expected):
            continue
        one = {name: [v[k]] for name, v in mistakes.items()}
        hint = name_mistake(got[None], one, TRAV_HINTS, TRAVERSAL_RULE)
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
    origin, res = RANDOM_ORIGIN, RANDOM_RESOLUTION
    case = derived_case(
        "grids_and_bresenham", "grid_traversal", "random", origin=origin, resolution=res
    )
    ends = np.array(case["end_cells"], dtype=np.int64)
    for (p0, p1), (c0, c1) in zip(stored_floats(case["segments"]), ends, strict=True):
        n = int(np.abs(c1 - c0).sum()) + 1
        shown = Text(
            f"start=({p0[0]:.6g}, {p0[1]:.6g}), end=({p1[0]:.6g}, {p1[1]:.6g}), "
            f"origin=(-1.3, 0.4), resolution={res}"
        )
        want = Text(f"{n} cells from {c0.tolist()} to {c1.tolist()}")
        got = fn(p0.copy(), p1.copy(), origin.copy(), res)
        returned_none(got, shown, want)
        got = int_cells(np.asarray(got) if isinstance(got, list) else got, shown, want, None)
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


TRAV_RAISES = (
    "ValueError naming the argument, for non-finite or wrongly shaped points or a bad resolution"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "grid_traversal",
    "bad input raises ValueError naming the argument: resolution -0.25 or nan, a start of "
    "shape (1,), an end or an origin that is not finite",
)
def check_trav_bad_input(fn: Fn) -> None:
    """A bad resolution, a point of the wrong shape, non-finite points."""
    good = {
        "start": np.array([0.3, 1.2]),
        "end": np.array([-1.4, 2.6]),
        "origin": np.array([-2.0, 0.5]),
        "resolution": 0.5,
    }
    calls = [
        refusal("resolution", good, resolution=-0.25),
        refusal("resolution", good, resolution=math.nan),
        refusal("start", good, start=np.array([0.3])),
        refusal("end", good, end=np.array([-1.4, math.nan])),
        refusal("origin", good, origin=np.array([-math.inf, 0.5])),
    ]
    expect_refusals(fn, calls, TRAV_RAISES)
