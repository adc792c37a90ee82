"""Public checks of ``integrate_scan`` (notebook 02), and the hints that name its mistakes.

Each check compares the student's map with the ``expected_map`` of a stored case
(:mod:`~labkit.checks.occupancy_mapping.cases`); :func:`_map_hint` then tries the maps of the
case's own likely mistakes, the expected map transposed and flipped, and the stored maps of the
typical mistakes, so that the feedback can name the mistake.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import FloatArray, Fn, Text, crash, expect_array
from labkit.checks.occupancy_mapping.cases import (
    ATOL,
    MapCase,
    expected_map,
    map_case,
    mistake_maps,
)
from labkit.checks.recurring import expect_some_value_error, expect_unchanged

SEED_UNCLEARED_HINT = (
    "the cells of earlier beams are updated again: trace each beam into a new, empty list. "
    "(The seed lab never cleared its Bresenham vectors, so every beam re-freed all earlier "
    "beams' cells, their hits included: the edges faded as more beams were used.)"
)
MAP_HINTS = {
    "transposed": (
        "the map is indexed [iy, ix] (row = y, column = x): logodds[iy, ix], not logodds[ix, iy]"
    ),
    "y_flipped": (
        "y is flipped: row 0 is the bottom row (origin at the lower-left corner), so a cell's "
        "row is iy itself, not height - 1 - iy. (The seed's index origin + x - y * width made "
        "the same flip.)"
    ),
    "hit_free": "the hit cell (the last cell of a valid reading's beam) gets l_occ, not l_free",
    "hit_both": (
        "a beam counts each of its cells once: its hit cell gets l_occ only, not l_free as well"
    ),
    "no_return_hit": (
        "a no-return reading (+inf, or above range_max) hit nothing: trace it to range_max (or "
        "to params.usable_range, if shorter) and mark all its cells free, none occupied"
    ),
    "no_return_ignored": (
        "a no-return reading (+inf, or above range_max) still says the beam's cells up to "
        "range_max are free: trace it to min(range_max, params.usable_range), l_free for all "
        "its cells"
    ),
    "usable_range_ignored": (
        "use params.usable_range: a beam is trusted only up to it. A valid reading beyond it "
        "frees the cells up to usable_range and marks nothing occupied; a no-return reading "
        "frees the cells up to min(range_max, usable_range)"
    ),
    "beyond_usable_at_its_range": (
        "a hit beyond the usable range was marked occupied: a valid reading r > "
        "params.usable_range is not trusted as a hit; trace it free up to usable_range, "
        "nothing occupied"
    ),
    "beyond_usable_hit": (
        "a hit beyond the usable range was marked occupied (at the usable range): a reading "
        "r > params.usable_range is traced free up to usable_range, its last cell included"
    ),
    "beyond_usable_traced_to_its_range": (
        "a reading beyond params.usable_range is trusted only up to it: trace it free up to "
        "usable_range, not up to the reading"
    ),
    "beyond_usable_ignored": (
        "a valid reading beyond params.usable_range is not invalid: it still says the cells up "
        "to usable_range are free (trace it to usable_range, l_free for all its cells)"
    ),
    "no_return_to_range_max": (
        "the no-return beam was traced to range_max, not to the usable range: a no-return "
        "reading is free up to min(range_max, params.usable_range)"
    ),
    "no_return_to_usable": (
        "a no-return reading is free up to min(range_max, params.usable_range): a usable range "
        "beyond range_max changes nothing (the laser saw nothing within range_max, and says "
        "nothing about what lies further)"
    ),
    "usable_range_exclusive": (
        "a reading exactly at params.usable_range is a hit (r <= usable_range), as a reading "
        "exactly at range_max is"
    ),
    "range_max_exclusive": (
        "a reading exactly at range_max is valid, a hit: [range_min, range_max] includes both "
        "ends (the seed's `ranges[i] < range_max` dropped it)"
    ),
    "endpoint_excluded": (
        "each beam runs from the robot's cell to the end cell inclusive: is the last cell "
        "missing from your bresenham?"
    ),
    "robot_cell_skipped": "the robot's own cell is the first cell of every beam and is free too",
    "seed_uncleared": SEED_UNCLEARED_HINT,
    "duplicates_once": (
        "cells traced by several beams must get every beam's increment: logodds[iy, ix] += inc "
        "with repeated cells adds only once per cell; use np.add.at(out, (iy, ix), inc) or a loop"
    ),
    "wrap_around": (
        "negative cell indices wrap around in numpy (a[-1] is the last row): drop the cells "
        "outside the grid (ix < 0, iy < 0, ix >= width, iy >= height) before indexing"
    ),
    "per_beam_clamp": (
        "clamp once, after adding the increments of the whole scan, not after each beam"
    ),
    "no_clamp": (
        "clamp the result to [params.l_min, params.l_max]: np.clip(out, params.l_min, "
        "params.l_max), after adding the whole scan"
    ),
    "default_params": (
        "use params.l_occ, params.l_free, params.l_min and params.l_max, not fixed numbers"
    ),
    "seed_positive_edge": (
        "cells outside the grid are dropped, never moved to an edge: the seed lab set any "
        "out-of-map end coordinate to the positive edge, even a negative one"
    ),
    "clamped_to_edge": (
        "cells outside the grid are dropped, not clamped to the nearest edge: a beam that leaves "
        "the map marks nothing at the border"
    ),
    "heading_ignored": (
        "the beams ignore the robot's heading: beam i points at world angle "
        "theta + angle_min + i * angle_increment"
    ),
    "origin_forgotten": (
        "cells are counted from the grid's origin: ix = floor((x - origin_x) / resolution) "
        "(use your world_to_cell with (grid.origin_x, grid.origin_y))"
    ),
    "robot_outside_skipped": (
        "a robot outside the map still sees into it: trace the beam and keep the cells that "
        "fall inside the grid"
    ),
}
MAP_RULE = (
    "trace each beam with Bresenham from the robot's cell to its end cell: l_free for the cells "
    "before the end, l_occ for the hit cell (valid readings up to params.usable_range only); "
    "sum over the beams, drop cells outside the grid, then clamp"
)
OUTSIDE_HINT = (
    "cells outside the grid must be dropped (a beam may leave the map): keep only "
    "0 <= ix < width and 0 <= iy < height before indexing the array"
)


def _map_result(got: Any, case: MapCase, expected: FloatArray) -> FloatArray:
    result: FloatArray = expect_array(
        got,
        case.shown(),
        expected,
        shape=expected.shape,
        wrong_shape="return the whole map, shape (height, width) = {shape}, not {found}",
        kind=np.floating,
        wrong_kind="return float64 log-odds, not {dtype}",
        as_dtype=np.float64,
    )
    return result


def _map_hint(case: MapCase, got: FloatArray, expected: FloatArray) -> str:
    # the case's own stored mistakes first: a rotated robot's map can look transposed
    for name, alt in mistake_maps(case, "likely_mistakes").items():
        if np.allclose(got, alt, atol=ATOL):
            return MAP_HINTS[name]
    hints = []
    if expected.shape[0] == expected.shape[1] and np.allclose(got, expected.T, atol=ATOL):
        hints.append(MAP_HINTS["transposed"])
    if np.allclose(got, expected[::-1], atol=ATOL):
        hints.append(MAP_HINTS["y_flipped"])
    hints += [
        MAP_HINTS[name]
        for name, alt in mistake_maps(case, "variants").items()
        if np.allclose(got, alt, atol=ATOL)
    ]
    if len(hints) > 1:
        return "one of these: " + "; or ".join(hints)
    return hints[0] if hints else MAP_RULE


def compare_scan(fn: Fn, name: str) -> None:
    """Run ``integrate_scan`` on the stored case ``name``; a Mismatch naming the mistake."""
    case = map_case(name)
    expected = expected_map(case)
    try:
        got = fn(*case.args())
    except IndexError as exc:
        raise Mismatch(case.shown(), expected, crash(exc), OUTSIDE_HINT) from None
    except (ValueError, OverflowError) as exc:
        if np.any(~np.isfinite(case.ranges)):
            raise Mismatch(
                case.shown(),
                expected,
                crash(exc),
                "nan and -inf readings carry no hit and change nothing: skip them; +inf means no "
                "return, traced to min(range_max, params.usable_range) (check the reading before "
                "computing its end point)",
            ) from None
        raise
    got = _map_result(got, case, expected)
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        raise Mismatch(case.shown(), expected, got, _map_hint(case, got, expected))


@public_check(
    "integrate_scan", "one beam 3 cells ahead: the robot's cell and 2 more free, the hit occupied"
)
def check_scan_one_beam(fn: Fn) -> None:
    """The simplest scan: a transposed or y-flipped map shows here."""
    compare_scan(fn, "one_beam")


@public_check(
    "integrate_scan", "a turned robot (theta = pi/2), 0.5 m cells, origin (-1, -1): three beams"
)
def check_scan_turned(fn: Fn) -> None:
    """Heading, resolution and origin all matter."""
    compare_scan(fn, "turned_robot")


@public_check(
    "integrate_scan",
    "no-return readings (+inf, above range_max) free their cells up to range_max, no hit; nan, "
    "-inf and below range_min change nothing; range_max itself is a hit",
)
def check_scan_invalid(fn: Fn) -> None:
    """LaserScan semantics, one beam of each kind."""
    compare_scan(fn, "invalid_and_no_return")


@public_check(
    "integrate_scan",
    "params.usable_range (2 m, range_max 4 m): a hit beyond it is traced free up to it, nothing "
    "occupied; a no-return only up to it; a hit exactly at it is a hit; beyond range_max it "
    "changes nothing",
)
def check_scan_usable_range(fn: Fn) -> None:
    """GMapping's maxUrange: beams trusted only up to the usable range."""
    for name in ("usable_range", "usable_beyond_range_max"):
        compare_scan(fn, name)


@public_check(
    "integrate_scan",
    "two beams sharing cells: the increments add up, each beam traced on its own",
)
def check_scan_two_beams(fn: Fn) -> None:
    """Catches the seed's never-cleared vectors and fancy-index += with repeated cells."""
    compare_scan(fn, "two_beams")


@public_check(
    "integrate_scan",
    "beams leaving the map (left, bottom, right, top) and a robot outside it: cells outside "
    "the grid are dropped, never clamped to an edge",
)
def check_scan_outside(fn: Fn) -> None:
    """Negative indices, indices past the size, a robot left of the map."""
    for name in ("leaving_low", "leaving_high", "robot_outside"):
        compare_scan(fn, name)


@public_check(
    "integrate_scan",
    "clamping to [params.l_min, params.l_max] after the whole scan (here [-2, 2], p_occ 0.75, "
    "p_free 0.25)",
)
def check_scan_clamp(fn: Fn) -> None:
    """A start map near both bounds; a cell both hit and passed through."""
    compare_scan(fn, "clamp")


@public_check(
    "integrate_scan", "returns a new float64 (height, width) array; the input map is not modified"
)
def check_scan_new_array(fn: Fn) -> None:
    """The caller's map stays as it was."""
    case = map_case("clamp")
    args = case.args()
    got = fn(*args)
    expect_unchanged(
        case.start,
        args[0],
        case.shown(),
        "logodds",
        returned=got,
        expected="a new map; the input map left as it was",
        got="the input map was changed in place",
        hint="work on a copy: out = np.array(logodds, dtype=float) (np.asarray does not copy), "
        "then add to out and return it",
    )
    _map_result(got, case, case.start)


@public_check(
    "integrate_scan",
    "bad input raises ValueError: ranges of the wrong length, a nan pose, a map of the wrong shape",
)
def check_scan_bad_input(fn: Fn) -> None:
    """The three errors of the docstring."""
    case = map_case("two_beams")
    start, grid, pose, ranges, geometry, params = case.args()
    bad = [
        ("ranges", "ranges with 3 readings for geometry.n_beams = 2", 3, np.append(ranges, 1.0)),
        ("pose", "pose (nan, 2.5, 0)", 2, np.array([np.nan, 2.5, 0.0])),
        ("logodds", f"a map of shape (3, 3) for grid.shape {grid.shape}", 0, np.zeros((3, 3))),
    ]
    for argument, what, index, value in bad:
        args = [start.copy(), grid, pose.copy(), ranges.copy(), geometry, params]
        args[index] = value
        expect_some_value_error(
            fn,
            tuple(args),
            Text(what),
            f"check {argument} first and raise ValueError with a message that names it",
        )
