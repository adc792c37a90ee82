"""Public checks of ``likelihood_field`` (notebook 05): distances to the nearest obstacle.

A hand-worked 4 x 3 map (``lidar_localization.json``) and the 12 x 8 room (its distances
stored by the fixture builder, with those of typical mistakes): Euclidean distances between
cell centres in metres, 0 on an obstacle, capped at ``max_dist``; obstacles are the cells above
``occupied_thresh``; rows are y. :func:`_field_mistake` names the mistake behind a wrong field:
distances in cells, a 4- or 8-connected step count instead of the Euclidean distance, the
distance transform of the obstacles instead of the free cells, no cap.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text, cell_differences
from labkit.checks.lidar_localization.common import (
    ROOM_GRID,
    ROOM_OBSTACLES,
    as_floats,
    grid_text,
    hand,
    quiet,
    room,
    rows_text,
    stored,
)
from labkit.checks.recurring import expect_refusals, expect_unchanged, refusal
from labkit.grid import GridSpec

FIELD_HINT = (
    "every cell gets the Euclidean distance, in metres, from its centre to the centre of the "
    "nearest obstacle cell (p > occupied_thresh): scipy.ndimage.distance_transform_edt(~obstacle) "
    "* grid.resolution, then np.minimum(..., max_dist)"
)
MISTAKE_HINTS = {
    "in_cells": (
        "your distances are in cells: multiply by grid.resolution to get metres (the scan model "
        "compares them with sigma_hit, in metres)"
    ),
    "manhattan": (
        "those are 4-connected step counts (|dx| + |dy|, a BFS over the four neighbours): the "
        "field holds the Euclidean distance, sqrt(dx^2 + dy^2)"
    ),
    "chessboard": (
        "those are 8-connected step counts (max(|dx|, |dy|)): a diagonal neighbour is sqrt(2) "
        "cells away, not 1; the field holds the Euclidean distance"
    ),
    "to_free": (
        "you measured the distance from the obstacles to the nearest free cell: "
        "distance_transform_edt measures the distance to the nearest zero, so give it the "
        "free cells as True and the obstacles as False (~obstacle)"
    ),
    "not_capped": "distances above max_dist must be stored as max_dist: np.minimum(d, max_dist)",
}
"""The hints of the stored mistakes' fields, tried in order."""
PROBABILITIES = np.array(
    [
        [0.1, 0.1, 0.5, 0.5, 0.1, 0.1],
        [0.1, 0.95, 0.1, 0.1, 0.6, 0.1],
        [0.1, 0.1, 0.1, 0.65, 0.1, 0.1],
        [0.7, 0.1, 0.1, 0.1, 0.1, 0.1],
        [0.1, 0.1, 0.1, 0.1, 0.1, 0.5],
    ]
)
"""The probability map of the threshold check: free 0.1, unknown 0.5, obstacles 0.95 and 0.7,
0.6 and 0.65 (exactly the default threshold: not an obstacle)."""
PROBABILITY_GRID = GridSpec(0.2, 6, 5, origin_x=0.5, origin_y=-0.5)


def _hand_case(name: str = "two_obstacles") -> tuple[FloatArray, GridSpec, float, dict[str, Any]]:
    case = hand("likelihood_field", name)
    ox, oy = case["origin"]
    grid = GridSpec(case["resolution"], case["width"], case["height"], ox, oy)
    return stored_floats(case["occupancy"]), grid, float(case["max_dist"]), case


def _field(fn: Fn, occupancy: Any, grid: GridSpec, max_dist: float, shown: Text) -> FloatArray:
    """The student's field as floats of the grid's shape, or a Mismatch naming the problem."""
    expected = Text(f"distances of shape {grid.shape} (height, width)")
    got = quiet(fn, np.array(occupancy), grid, max_dist)
    arr = as_floats(got, shown, expected, "a float array of distances, shape (height, width)")
    if arr.shape == grid.shape[::-1] and grid.width != grid.height:
        raise Mismatch(
            shown,
            expected,
            Text(f"shape {arr.shape}"),
            "arrays are (height, width), indexed [iy, ix]: rows are y. Your field is transposed",
        )
    if arr.shape != grid.shape:
        raise Mismatch(
            shown, expected, Text(f"shape {arr.shape}"), "return one distance per cell of the map"
        )
    return arr


def _field_mistake(
    got: FloatArray, want: FloatArray, mistakes: dict[str, Any], resolution: float
) -> str:
    """The hint of the first mistake that ``got`` equals, else the general hint.

    Distances in cells are recognised from ``want`` (``got * resolution == want``), the others
    from the stored ``mistakes``.
    """
    if not np.all(np.isfinite(got)):
        return "some distances are nan or inf: " + FIELD_HINT
    if np.allclose(got * resolution, want, rtol=0, atol=1e-6):
        return MISTAKE_HINTS["in_cells"]
    for name, values in mistakes.items():
        if np.allclose(got, stored_floats(values), rtol=0, atol=1e-6):
            return MISTAKE_HINTS[name]
    return FIELD_HINT


def _compare(
    got: FloatArray, want: FloatArray, mistakes: dict[str, Any], grid: GridSpec, shown: Text
) -> None:
    if not np.allclose(got, want, rtol=0, atol=1e-9):
        expected, found = cell_differences(want, got, 1e-9)
        hint = _field_mistake(got, want, mistakes, grid.resolution)
        raise Mismatch(shown, expected, found, hint)


def _room_shown(max_dist: float) -> Text:
    return Text(
        f"the room (walls along the top and the left, a block, a pillar), a boolean raster on "
        f"{grid_text(ROOM_GRID)}, max_dist={max_dist}"
    )


@public_check(
    "likelihood_field",
    "a hand-worked 4 x 3 map: Euclidean distances between cell centres in metres, 0 on the "
    "obstacles",
)
def check_field_hand(fn: Fn) -> None:
    """Two obstacles in a map of 0.5 m cells; the hand-worked distances."""
    occupancy, grid, max_dist, case = _hand_case()
    shown = Text(f"occupancy={rows_text(occupancy)}, grid={grid_text(grid)}, max_dist={max_dist}")
    got = _field(fn, occupancy, grid, max_dist, shown)
    want = stored_floats(case["expected"])
    _compare(got, want, case["likely_mistakes"], grid, shown)


@public_check(
    "likelihood_field",
    "a 12 x 8 room of 0.25 m cells: the distance to the nearest obstacle, rows are y",
)
def check_field_room(fn: Fn) -> None:
    """The room without a cap (max_dist 10 m): the stored distances."""
    case = room_case()
    shown = _room_shown(10.0)
    got = _field(fn, room(), ROOM_GRID, 10.0, shown)
    _compare(got, stored_floats(case["expected"]), case["mistakes"], ROOM_GRID, shown)


def room_case() -> dict[str, Any]:
    """The stored distances of the room (``expected``, no cap) and of its mistakes."""
    return stored("likelihood_field", "room", obstacles=np.array(ROOM_OBSTACLES), max_dist=10.0)


@public_check(
    "likelihood_field",
    "distances above max_dist are stored as max_dist; a map without obstacles is max_dist "
    "everywhere",
)
def check_field_cap(fn: Fn) -> None:
    """The hand-worked map with max_dist 0.6 m; a map without obstacles (edt has no zero)."""
    occupancy, grid, max_dist, case = _hand_case("two_obstacles_capped")
    shown = Text(f"occupancy={rows_text(occupancy)}, grid={grid_text(grid)}, max_dist={max_dist}")
    got = _field(fn, occupancy, grid, max_dist, shown)
    _compare(got, stored_floats(case["expected"]), case["likely_mistakes"], grid, shown)
    empty = np.zeros(ROOM_GRID.shape, dtype=bool)
    shown = Text(f"a map without obstacles on {grid_text(ROOM_GRID)}, max_dist=0.4")
    got = _field(fn, empty, ROOM_GRID, 0.4, shown)
    if not np.allclose(got, 0.4, rtol=0, atol=1e-12):
        hint = (
            "with no obstacle every cell is at least max_dist from one: return "
            "np.full(grid.shape, max_dist) (distance_transform_edt of a map without a single "
            "zero does not give that)"
        )
        if np.all(np.isfinite(got)) and got.max() > 0.4:
            hint = MISTAKE_HINTS["not_capped"]
        raise Mismatch(shown, Text("0.4 in every cell"), rows_text(got, 3), hint)


@public_check(
    "likelihood_field",
    "obstacles are the cells above occupied_thresh (0.65 by default): unknown cells (0.5) and "
    "0.65 itself are not",
)
def check_field_threshold(fn: Fn) -> None:
    """A probability map; obstacles are where the distance is 0, for thresholds 0.65 and 0.55."""
    grid = PROBABILITY_GRID
    for thresh in (0.65, 0.55):
        shown = Text(
            f"occupancy={rows_text(PROBABILITIES, 2)}, grid={grid_text(grid)}, max_dist=2.0, "
            f"occupied_thresh={thresh}"
        )
        expected = Text(f"distance 0 exactly where occupancy > {thresh}")
        got = quiet(fn, PROBABILITIES.copy(), grid, 2.0, thresh)
        arr = as_floats(got, shown, expected, "a float array of distances")
        if arr.shape != grid.shape:
            raise Mismatch(shown, expected, Text(f"shape {arr.shape}"), "one distance per cell")
        zero = np.abs(arr) < 1e-12
        want = PROBABILITIES > thresh
        if np.array_equal(zero, want):
            continue
        found = Text(f"distance 0 in cells with occupancy {sorted(set(PROBABILITIES[zero]))}")
        if np.array_equal(zero, PROBABILITIES >= thresh):
            hint = (
                f"a cell is an obstacle when occupancy > occupied_thresh, strictly: {thresh} is not"
            )
        elif np.array_equal(zero, PROBABILITIES >= 0.5):
            hint = (
                "unknown cells (0.5: never observed) are not obstacles: only occupancy > "
                "occupied_thresh is"
            )
        elif thresh != 0.65 and np.array_equal(zero, PROBABILITIES > 0.65):
            hint = "use the occupied_thresh argument, not a fixed 0.65"
        else:
            hint = "obstacles are the cells with occupancy > occupied_thresh, with distance 0"
        raise Mismatch(shown, expected, found, hint)


@public_check(
    "likelihood_field", "a boolean raster (True: occupied) works too; the inputs are unchanged"
)
def check_field_raster_and_inputs(fn: Fn) -> None:
    """The hand-worked map as booleans gives the same distances; the map is not modified."""
    occupancy, grid, max_dist, case = _hand_case()
    raster = occupancy > 0.5
    shown = Text(f"occupancy={raster.tolist()} (booleans), grid={grid_text(grid)}")
    got = _field(fn, raster, grid, max_dist, shown)
    _compare(got, stored_floats(case["expected"]), case["likely_mistakes"], grid, shown)
    before = occupancy.copy()
    given = occupancy.copy()
    quiet(fn, given, grid, max_dist)
    expect_unchanged(before, given, shown, "occupancy")


FIELD_RAISES = (
    "ValueError naming the argument: a map whose shape is not grid.shape, non-finite values or "
    "values outside [0, 1] (a log-odds map), a max_dist that is not a number > 0, a threshold "
    "outside [0, 1)"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "likelihood_field",
    "bad input raises ValueError naming the argument: a map of shape (width, height), a log-odds "
    "map, nan, max_dist = 0, occupied_thresh = 1",
)
def check_field_bad_input(fn: Fn) -> None:
    """The errors of the docstring, on the hand-worked map; the message names the argument."""
    occupancy, grid, _, _ = _hand_case()
    with_nan = occupancy.copy()
    with_nan[1, 2] = math.nan
    good = {"occupancy": occupancy, "grid": grid, "max_dist": 2.0, "occupied_thresh": 0.65}
    calls = [
        refusal("occupancy", good, occupancy=occupancy.T.copy()),
        refusal("occupancy", good, occupancy=4.0 * occupancy - 2.0),
        refusal("occupancy", good, occupancy=with_nan),
        refusal("max_dist", good, max_dist=0.0),
        refusal("occupied_thresh", good, occupied_thresh=1.0),
    ]
    expect_refusals(fn, calls, FIELD_RAISES)
