"""Public checks of ``bresenham`` (notebook 01): stored lines in every octant, ties, properties.

The feedback names the seed lab's never-cleared cell vectors, a missing end, a reversed line, a
steep line stepped along x, and the tie rule (round half up, so that a reversed line gives the
same cells in reverse order).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.grids_and_bresenham.cases import fixture_case, int_cells, name_mistake
from labkit.checks.helpers import Fn, IntArray, Text, returned_none
from labkit.checks.recurring import expect_value_error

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
    shown = Text(f"bresenham{tuple(line)}")
    returned_none(got, shown, expected)
    if isinstance(got, list | tuple):
        raise Mismatch(
            shown,
            expected,
            Text(repr(got)[:300]),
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
    return int_cells(got, shown, expected, None)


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
    named = name_mistake(got[None], mistakes, BRES_HINTS, "")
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
        raise Mismatch(Text(f"bresenham{tuple(line)}"), expected, got, hint)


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
    """Dx = 0, dy = 0 and |dx| = |dy|."""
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
        want = Text(f"{n} rows [ix, iy] from ({x0}, {y0}) to ({x1}, {y1})")
        got = _bres_call(fn, line, want)
        shown = Text(f"bresenham{tuple(line)}")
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
        shown = Text(f"bresenham{tuple(line)}")
        raw = fn(*line)
        got = _bres_result(raw, line, expected)
        if got.shape != expected.shape or not np.array_equal(got, expected):
            raise Mismatch(shown, expected, got, ALL_OCTANTS_HINT)
        if raw.dtype != np.int64:
            raise Mismatch(
                shown, expected, raw, "return int64 cells: np.array(cells, dtype=np.int64)"
            )
    for line, argument in (([0, 0, 1.5, 2], "x1"), ([0, math.nan, 3, 1], "y0")):
        shown = Text(f"bresenham{tuple(line)}")
        expect_value_error(fn, tuple(line), shown, argument)
