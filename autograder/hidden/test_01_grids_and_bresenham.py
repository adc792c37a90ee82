"""Hidden tests of notebook 01 (grids and Bresenham).

``world_to_cell`` (3 points: 1 for negative indices, 0.5 for each other test),
``cell_to_world`` (2: centres 1, round trip 0.5, bad input 0.5), ``bresenham`` (6: 1 per test,
0.5 for degenerate_and_type and for arguments) and the bonus ``grid_traversal`` (3: matches_ref
1, 0.5 for each other test). The tests of borders, corners and bad input came with issue 14
(every promise of a stub's docstring graded); their points were taken from tests that check
shapes and types, so that each exercise keeps its catalogue points.

Instructors only. Loaded by path by :func:`autograder.grade.grade_notebook` with the plugin
:mod:`autograder.plugin` (fixtures ``student`` and ``ref``). Unlike the public checks (small
fixed cases), these draw inputs from fixed seeds (numpy generators, no hypothesis: the examples
must not change with a library's version, and grading installs only the ``[grade]`` extra),
compare with known answers (the cells the points were drawn in) or with the reference solution
(:mod:`solutions.grids_and_bresenham`), and test properties.

Bresenham's properties are checked on 277 lines (:data:`LINES`: every end within 6 cells of a
start, random ones, a few long ones), shortest first so that a failure shows a small case; each
line crosses the jail once per grading, whatever the number of tests that look at it. The
contract fixes the tie-breaking (the ideal line exactly half-way between two cells: round half
up in the minor coordinate), so ``matches_ref`` asks for it; the symmetry of reversed lines is
asked only of tie-free lines (``m / gcd(m, n)`` odd, ``m`` and ``n`` the major and minor
lengths), and every other property holds whatever the tie rule: a textbook error-term loop
whose ties depend on the direction loses one point.

``grid_traversal`` is graded as it behaves in the submission, with whatever ``world_to_cell`` it
calls. A point exactly on a cell border, and a segment exactly through a cell corner, are tested
on grids whose origin and resolution are binary fractions, so that every coordinate is exact.
Each test checks one aspect, so that each plausible wrong answer loses the tests of what it gets
wrong (``tests/autograder/test_hidden_0102.py`` holds the matrix; a variant without any input
check also fails its exercise's bad_input or arguments test):

=====================================  ==================================================
wrong answer                           tests it fails
=====================================  ==================================================
world_to_cell: ``astype(int)``         world_to_cell_negative; grid_traversal_matches_ref
(truncation)                           and _contains_start_and_end (through it)
world_to_cell: ``np.round``            every world_to_cell test; the same two traversal
world_to_cell: float cells             world_to_cell_shapes_and_dtype
world_to_cell: ``ceil(x) - 1``         world_to_cell_borders, grid_traversal_corners_and_borders
cell_to_world: the corner, not the     cell_to_world_centres, cell_to_world_round_trip
centre
bresenham: end cell missing            endpoints_and_length, reverse_same_cells,
                                       matches_ref, degenerate_and_type
bresenham: first octant only           every bresenham test
bresenham: ties by direction of        matches_ref
travel (the error-term loop)
bresenham: ``np.round`` (half even)    matches_ref
bresenham: float cells                 degenerate_and_type
bresenham: ``int(x)`` of any argument  arguments (1.5 and "3" accepted silently)
grid_traversal: y first at a corner    corners_and_borders
=====================================  ==================================================

Failure messages show one offending case at most, never the inputs in bulk.

One file per notebook, whatever its length: the grader runs one hidden test file per notebook,
``autograder/hidden/test_<notebook>.py`` (:func:`autograder.grade.hidden_test_file`); the helpers
every notebook's tests share live in :mod:`autograder.hidden._common`.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest

from autograder.hidden._common import HINT, MISTAKE, Refusal, as_array, assert_refuses, show

W2C = pytest.mark.exercise("world_to_cell")
C2W = pytest.mark.exercise("cell_to_world")
BRES = pytest.mark.exercise("bresenham")
TRAV = pytest.mark.exercise("grid_traversal")


# ----------------------------------------------------------------------------- helpers
def _integral(value: Any, call: str) -> np.ndarray:
    """``value`` as int64 when every entry is a whole number; fail otherwise."""
    a = as_array(value, call)
    if not np.all(np.isfinite(a)) or not np.array_equal(a, np.round(a)):
        pytest.fail(f"{call} returned values that are not whole numbers: cell indices are integers")
    return a.astype(np.int64)


def _random_grid(rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """An origin (2,) within +-20 m and a resolution, metres per cell."""
    res = float(rng.choice([0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 15.0 / 101, rng.uniform(0.03, 2.0)]))
    return rng.uniform(-20.0, 20.0, 2), res


def _points_in_cells(
    rng: np.random.Generator, cells: np.ndarray, origin: np.ndarray, res: float
) -> np.ndarray:
    """One point inside each cell (..., 2), well away from its borders (floating point)."""
    return origin + (cells + rng.uniform(0.01, 0.99, cells.shape)) * res


def _world_to_cell(
    student: Any, points: Any, origin: np.ndarray, res: float, label: str
) -> np.ndarray:
    call = f"world_to_cell({label})"
    got = _integral(student.world_to_cell(points, origin.copy(), res), call)
    return got


def _check_cells(
    got: np.ndarray, want: np.ndarray, points: np.ndarray, origin: np.ndarray, res: float, what: str
) -> None:
    """Fail naming the first point whose cell differs."""
    if got.shape != want.shape:
        pytest.fail(
            f"world_to_cell of {what} returned shape {got.shape}, expected {want.shape}: "
            "one [ix, iy] pair per point"
        )
    bad = np.flatnonzero(np.any(got.reshape(-1, 2) != want.reshape(-1, 2), axis=1))
    if bad.size:
        i = int(bad[0])
        p = points.reshape(-1, 2)[i]
        pytest.fail(
            f"world_to_cell of {what}: point {show(p)} with origin {show(origin)} and "
            f"resolution {res:.6g} gave {got.reshape(-1, 2)[i].tolist()}, expected "
            f"{want.reshape(-1, 2)[i].tolist()} ({bad.size} of {len(want.reshape(-1, 2))} wrong)"
        )


def _check_random_cells(
    student: Any, rng: np.random.Generator, draw: Any, what: str, grids: int = 12
) -> None:
    """On ``grids`` random grids, one point inside each cell ``draw(rng, k)`` gives that cell."""
    for k in range(grids):
        origin, res = _random_grid(rng)
        cells = draw(rng, k)
        points = _points_in_cells(rng, cells, origin, res)
        got = _world_to_cell(student, points, origin, res, f"{len(points)} points")
        _check_cells(got, cells, points, origin, res, what)


# ----------------------------------------------------------------------------- world_to_cell
@W2C
@pytest.mark.points(0.5)
@MISTAKE("round() instead of floor(), or [iy, ix] for [ix, iy]")
@HINT("[ix, iy] = floor((point - origin) / resolution), x first.")
def test_world_to_cell_inside(student: Any) -> None:
    """Points right of and above the origin get the cell they lie in, x index first."""
    _check_random_cells(
        student,
        np.random.default_rng(544_201),
        lambda rng, _: rng.integers(0, 300, (40, 2)),
        "points inside a grid",
    )


def _negative_cells(rng: np.random.Generator, k: int) -> np.ndarray:
    """Cells around and left of / below the origin, some just across it (index -1)."""
    cells = rng.integers(-300, 300, (40, 2))
    cells[: 10 + k, rng.integers(0, 2)] = -1  # just left of / below the origin
    cells[20:30] = -rng.integers(1, 300, (10, 2))
    return cells


@W2C
@pytest.mark.points(1)
@MISTAKE("truncation (int() or astype(int)) instead of floor()")
@HINT("int() and astype(int) round towards zero; -0.3 cells must give -1, which is floor.")
def test_world_to_cell_negative(student: Any) -> None:
    """Points left of or below the origin get negative indices (floor, not truncation)."""
    _check_random_cells(
        student,
        np.random.default_rng(544_202),
        _negative_cells,
        "points left of or below the origin",
    )


BINARY_GRIDS = [
    ((-2.0, 1.5), 0.25),
    ((0.0, 0.0), 0.5),
    ((-3.0, -4.0), 1.0),
    ((0.375, -1.25), 0.125),
]
"""(origin, resolution) whose borders are exact in binary floating point."""


@W2C
@pytest.mark.points(0.5)
@MISTAKE("a point on a cell border put in the cell below or to the left")
@HINT("floor() of an exact border gives the cell above / to the right of it, as the contract says.")
def test_world_to_cell_borders(student: Any) -> None:
    """A point exactly on a cell border belongs to the cell above it or to the right of it."""
    rng = np.random.default_rng(544_204)
    for origin_t, res in BINARY_GRIDS:
        origin = np.array(origin_t)
        cells = rng.integers(0, 200, (30, 2))
        points = _points_in_cells(rng, cells, origin, res)
        on = np.arange(30) % 3  # 0: x on a border, 1: y on a border, 2: a corner (both)
        for axis in (0, 1):
            border = (on == axis) | (on == 2)
            points[border, axis] = origin[axis] + cells[border, axis] * res  # exact
        got = _world_to_cell(student, points, origin, res, f"{len(points)} points on borders")
        _check_cells(got, cells, points, origin, res, "points exactly on cell borders")


@W2C
@pytest.mark.points(0.5)
@MISTAKE("cells returned as floats, not integers")
@HINT("Cells are integer indices: np.floor(...).astype(np.int64), same shape as the points.")
def test_world_to_cell_shapes_and_dtype(student: Any) -> None:
    """Any shape (..., 2) in, the same shape of integer cells out; lists and tuples accepted."""
    rng = np.random.default_rng(544_203)
    origin, res = _random_grid(rng)
    for shape in [(2,), (1, 2), (7, 2), (3, 4, 2), (0, 2)]:
        cells = rng.integers(0, 100, shape)
        points = _points_in_cells(rng, cells, origin, res)
        inputs: list[Any] = [points]
        if shape == (2,):
            inputs += [tuple(points.tolist()), points.tolist()]
        elif shape == (7, 2):
            inputs.append(points.tolist())
        for value in inputs:
            kind = type(value).__name__
            call = f"world_to_cell(a {kind} of shape {shape})"
            got = student.world_to_cell(value, origin.copy(), res)
            arr = as_array(got, call, dtype=None)
            assert arr.shape == shape, f"{call} returned shape {arr.shape}, expected {shape}"
            assert np.issubdtype(arr.dtype, np.integer), (
                f"{call} returned dtype {arr.dtype}: cell indices are integers (e.g. "
                "np.floor(...).astype(np.int64))"
            )
            _check_cells(arr, cells, points, origin, res, f"a {kind} of shape {shape}")


def _grid_refusals(first: str, good: Any) -> list[Refusal]:
    """Bad calls of world_to_cell or cell_to_world (``first``: its first argument's name)."""
    o = np.zeros(2)
    return [
        ("resolution 0", (good, o, 0.0), "resolution"),
        ("resolution -0.5", (good, o, -0.5), "resolution"),
        ("resolution nan", (good, o, math.nan), "resolution"),
        ("resolution inf", (good, o, math.inf), "resolution"),
        (f"{first} with a nan", (np.array([[1.0, 2.0], [math.nan, 0.0]]), o, 0.5), first),
        (f"{first} of shape (3,)", (np.array([3.0, 4.0, 5.0]), o, 0.5), first),
        (f"{first} of shape (4, 3)", (np.ones((4, 3)), o, 0.5), first),
        ("an origin of shape (3,)", (good, np.zeros(3), 0.5), "origin"),
        ("an origin with inf", (good, np.array([math.inf, 0.0]), 0.5), "origin"),
    ]


@W2C
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check resolution, points and origin first; raise ValueError naming the bad argument.")
def test_world_to_cell_bad_input(student: Any) -> None:
    """A bad resolution, points or origin raises ValueError naming the argument."""
    good = np.array([[0.3, 0.7], [-1.2, 2.5]])
    cases = _grid_refusals("points", good)
    assert_refuses(student.world_to_cell, "world_to_cell", cases)


# ----------------------------------------------------------------------------- cell_to_world
@C2W
@pytest.mark.points(1)
@MISTAKE("the cell's lower-left corner instead of its centre")
@HINT("The centre is half a cell further than the corner: origin + (cell + 0.5) * resolution.")
def test_cell_to_world_centres(student: Any, ref: Any) -> None:
    """Each cell gives the world position of its centre, float64, in the cells' shape."""
    rng = np.random.default_rng(544_301)
    for shape in [(2,), (30, 2), (2, 3, 2), (30, 2), (30, 2)]:
        origin, res = _random_grid(rng)
        cells = rng.integers(-200, 200, shape)
        call = f"cell_to_world(cells of shape {shape}, origin {show(origin)}, {res:.6g})"
        value = student.cell_to_world(cells, origin.copy(), res)
        got = as_array(value, call)
        want = ref.cell_to_world(cells, origin, res)
        assert got.shape == want.shape, f"{call} returned shape {got.shape}, expected {shape}"
        assert np.asarray(value).dtype == np.float64, (
            f"{call} returned dtype {np.asarray(value).dtype}, expected float64 (metres)"
        )
        bad = np.flatnonzero(np.any(np.abs(got - want).reshape(-1, 2) > 1e-9, axis=1))
        if bad.size:
            i = int(bad[0])
            pytest.fail(
                f"{call}: cell {cells.reshape(-1, 2)[i].tolist()} gave "
                f"{show(got.reshape(-1, 2)[i])}, expected its centre "
                f"{show(want.reshape(-1, 2)[i])}"
            )


@C2W
@pytest.mark.points(0.5)
@MISTAKE("the cell's lower-left corner instead of its centre")
@HINT("world_to_cell of a cell's centre must give that cell back.")
def test_cell_to_world_round_trip(student: Any, ref: Any) -> None:
    """A point's cell's centre is within half a cell of it, and lies in that same cell."""
    rng = np.random.default_rng(544_302)
    for _ in range(10):
        origin, res = _random_grid(rng)
        points = origin + rng.uniform(-150.0, 150.0, (30, 2)) * res
        cells = ref.world_to_cell(points, origin, res)
        call = f"cell_to_world(resolution {res:.6g})"
        centres = as_array(student.cell_to_world(cells, origin.copy(), res), call)
        assert centres.shape == cells.shape, (
            f"{call} returned shape {centres.shape} for cells of shape {cells.shape}"
        )
        far = np.flatnonzero(np.any(np.abs(centres - points) > res / 2 * (1 + 1e-9), axis=1))
        back = ref.world_to_cell(centres, origin, res) if np.all(np.isfinite(centres)) else None
        moved = np.flatnonzero(np.any(back != cells, axis=1)) if back is not None else np.arange(30)
        bad = np.union1d(far, moved)
        if bad.size:
            i = int(bad[0])
            pytest.fail(
                f"{call}: the point {show(points[i])} lies in cell {cells[i].tolist()}, whose "
                f"centre you put at {show(centres[i])}: that is not the middle of the cell"
            )


@C2W
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check resolution, cells and origin first; raise ValueError naming the bad argument.")
def test_cell_to_world_bad_input(student: Any) -> None:
    """A bad resolution, cells or origin raises ValueError naming the argument."""
    cases = _grid_refusals("cells", np.array([[1, 2], [-3, 0]]))
    assert_refuses(student.cell_to_world, "cell_to_world", cases)


# ----------------------------------------------------------------------------- bresenham
def _bresenham_cases() -> list[tuple[int, int, int, int]]:
    """The lines (x0, y0, x1, y1) every Bresenham property is checked on, shortest first.

    Every end within 6 cells of a start (all octants, axes, diagonals, a single cell), random
    ones within +-60 and a few long ones; shortest first, so that the first failing case a test
    reports is one of the smallest.
    """
    rng = np.random.default_rng(544_250)
    cases = {(3, -2, 3 + dx, -2 + dy) for dx in range(-6, 7) for dy in range(-6, 7)}
    cases |= {tuple(int(v) for v in row) for row in rng.integers(-60, 61, (100, 4))}
    cases |= {tuple(int(v) for v in row) for row in rng.integers(-1000, 1001, (8, 4))}
    return sorted(cases, key=lambda c: (max(abs(c[2] - c[0]), abs(c[3] - c[1])), c))


LINES = _bresenham_cases()
"""The lines every Bresenham property is checked on (277)."""


def _tie_free(dx: int, dy: int) -> bool:
    """Whether the ideal line never passes exactly half-way between two cells."""
    m, n = max(abs(dx), abs(dy)), min(abs(dx), abs(dy))
    return m == 0 or (m // math.gcd(m, n)) % 2 == 1


def _is_tie(dx: int, dy: int, t: int) -> bool:
    """Whether the ideal minor coordinate at major step ``t`` lies exactly half-way."""
    m, n = max(abs(dx), abs(dy)), min(abs(dx), abs(dy))
    return m > 0 and 2 * ((t * n) % m) == m


_CALLS: dict[tuple[int, int, int, int, int], tuple[bool, Any]] = {}
"""Results of the student's bresenham by line, shared by the property tests: each line crosses
the jail once per grading, not once per test (this module is imported afresh per grading)."""


def _bresenham(student: Any, x0: int, y0: int, x1: int, y1: int) -> Any:
    """``student.bresenham(x0, y0, x1, y1)``, called once per submission and line."""
    key = (id(getattr(student, "_namespace", student)), x0, y0, x1, y1)
    if key not in _CALLS:
        try:
            _CALLS[key] = (True, student.bresenham(x0, y0, x1, y1))
        except Exception as exc:  # the student's error, raised again for every test that asks
            _CALLS[key] = (False, exc)
    ok, value = _CALLS[key]
    if not ok:
        raise value
    return copy.deepcopy(value)


def _line(student: Any, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    """The student's line as int64 (n, 2), or fail naming the shape or type problem."""
    call = f"bresenham({x0}, {y0}, {x1}, {y1})"
    got = as_array(_bresenham(student, x0, y0, x1, y1), call)
    if got.size == 0:  # no cells at all: shape (0,) is as good as (0, 2) here
        return np.zeros((0, 2), dtype=np.int64)
    if got.ndim != 2 or got.shape[1] != 2:
        rows = " (one row [ix, iy] per cell, not one row per coordinate)" if got.ndim == 2 else ""
        pytest.fail(f"{call} returned shape {got.shape}, expected (n, 2){rows}")
    return _integral(got, call)


@BRES
@pytest.mark.points(1)
@MISTAKE("the end cell left out (range(n) instead of range(n + 1))")
@HINT("A line of max(|dx|, |dy|) steps has max(|dx|, |dy|) + 1 cells: both ends count.")
def test_bresenham_endpoints_and_length(student: Any) -> None:
    """Both ends are included: the first row is the start, the last the end, one row per step."""
    for x0, y0, x1, y1 in LINES:
        cells = _line(student, x0, y0, x1, y1)
        call = f"bresenham({x0}, {y0}, {x1}, {y1})"
        n = max(abs(x1 - x0), abs(y1 - y0)) + 1
        assert len(cells) == n, (
            f"{call} returned {len(cells)} cells, expected max(|dx|, |dy|) + 1 = {n} (both "
            "ends included)"
        )
        assert cells[0].tolist() == [x0, y0], f"{call} starts at {cells[0].tolist()}"
        assert cells[-1].tolist() == [x1, y1], f"{call} ends at {cells[-1].tolist()}"


@BRES
@pytest.mark.points(1)
@MISTAKE("only the first octant handled (lines going left or steep lines)")
@HINT("Step the axis with the larger |d| by +-1 every row, whatever the line's direction.")
def test_bresenham_unit_steps(student: Any) -> None:
    """Consecutive cells are neighbours, and the major axis advances by one each row."""
    for x0, y0, x1, y1 in LINES:
        cells = _line(student, x0, y0, x1, y1)
        call = f"bresenham({x0}, {y0}, {x1}, {y1})"
        if len(cells) < 2:
            continue
        steps = np.diff(cells, axis=0)
        bad = np.flatnonzero(np.abs(steps).max(axis=1) != 1)
        if bad.size:
            i = int(bad[0])
            pytest.fail(
                f"{call}: from {cells[i].tolist()} to {cells[i + 1].tolist()} is not one step "
                "to a neighbouring cell (8-connected)"
            )
        dx, dy = x1 - x0, y1 - y0
        major = 0 if abs(dx) >= abs(dy) else 1
        sign = int(np.sign((dx, dy)[major]))
        wrong = np.flatnonzero(steps[:, major] != sign)
        if wrong.size:
            i = int(wrong[0])
            pytest.fail(
                f"{call}: {'xy'[major]} is the major axis and must change by {sign:+d} at every "
                f"step; from {cells[i].tolist()} to {cells[i + 1].tolist()} it does not"
            )


@BRES
@pytest.mark.points(1)
@MISTAKE("only the first octant handled (lines going left or steep lines)")
@HINT("The minor coordinate is the ideal line's at that step, rounded to the nearest integer.")
def test_bresenham_near_ideal_line(student: Any) -> None:
    """Each cell lies within half a cell of the ideal line, between the two ends."""
    for x0, y0, x1, y1 in LINES:
        cells = _line(student, x0, y0, x1, y1)
        call = f"bresenham({x0}, {y0}, {x1}, {y1})"
        dx, dy = x1 - x0, y1 - y0
        if dx == dy == 0:
            off = np.abs(cells - [x0, y0]).max(axis=1).astype(np.float64)
        else:
            major = 0 if abs(dx) >= abs(dy) else 1
            d = (dx, dy)
            start = (x0, y0)
            t = (cells[:, major] - start[major]) * np.sign(d[major])  # steps along the major axis
            ideal = start[1 - major] + t * (d[1 - major] / abs(d[major]))
            off = np.abs(cells[:, 1 - major] - ideal)
            off[(t < 0) | (t > abs(d[major]))] = np.inf  # before the start or past the end
        bad = np.flatnonzero(~(off <= 0.5 + 1e-9))
        if bad.size:
            i = int(bad[0])
            where = f"{off[i]:.3g} cells away from the ideal line along the minor axis"
            if np.isinf(off[i]):
                where = "beyond the ends of the line"
            pytest.fail(f"{call}: cell {cells[i].tolist()} is {where} (at most 0.5 allowed)")


@BRES
@pytest.mark.points(1)
@MISTAKE("the end cell left out (range(n) instead of range(n + 1))")
@HINT("A line traced backwards must visit the same cells.")
def test_bresenham_reverse_same_cells(student: Any) -> None:
    """The line from the end to the start visits the same cells (lines without a tie)."""
    for x0, y0, x1, y1 in LINES:
        if not _tie_free(x1 - x0, y1 - y0):
            continue
        a = {tuple(c) for c in _line(student, x0, y0, x1, y1).tolist()}
        b = {tuple(c) for c in _line(student, x1, y1, x0, y0).tolist()}
        if a != b:
            extra = sorted(a ^ b)[0]
            pytest.fail(
                f"bresenham({x0}, {y0}, {x1}, {y1}) and bresenham({x1}, {y1}, {x0}, {y0}) "
                f"visit different cells (e.g. {list(extra)} is in only one of them)"
            )


@BRES
@pytest.mark.points(1)
@MISTAKE("ties broken by the direction of travel (the error-term loop), or round half to even")
@HINT("Where the ideal line is exactly half-way between two cells, round up (towards +inf).")
def test_bresenham_matches_ref(student: Any, ref: Any) -> None:
    """The contract's cells in order, in both directions, ties included (ties round half up)."""
    for x0, y0, x1, y1 in LINES:
        got = _line(student, x0, y0, x1, y1)
        want = ref.bresenham(x0, y0, x1, y1)
        call = f"bresenham({x0}, {y0}, {x1}, {y1})"
        if got.shape != want.shape:
            pytest.fail(f"{call} returned {len(got)} cells, expected {len(want)}")
        bad = np.flatnonzero(np.any(got != want, axis=1))
        if bad.size:
            i = int(bad[0])
            tie = ""
            if _is_tie(x1 - x0, y1 - y0, i):
                tie = (
                    ": there the ideal line passes exactly half-way between two cells, and "
                    "ties round half up (towards +infinity in the minor coordinate)"
                )
            pytest.fail(f"{call}: row {i} is {got[i].tolist()}, expected {want[i].tolist()}{tie}")


@BRES
@pytest.mark.points(0.5)
@MISTAKE("cells returned as floats, not integers")
@HINT("Build the array with dtype=np.int64; numpy integers (from world_to_cell) must work too.")
def test_bresenham_degenerate_and_type(student: Any, ref: Any) -> None:
    """One cell, axis-parallel and diagonal lines: int64 (n, 2) arrays, numpy ints accepted."""
    cases = [
        (3, -2, 3, -2),
        (0, 0, 0, 0),
        (-4, 7, 5, 7),
        (5, 7, -4, 7),
        (2, -3, 2, 6),
        (2, 6, 2, -3),
        (0, 0, 6, 6),
        (0, 0, -6, 6),
        (0, 0, -6, -6),
        (0, 0, 6, -6),
        (-3, 1, 2, 3),
        (4, -1, -1, 2),
    ]
    kinds = {"": int, " (numpy int64 arguments)": np.int64}
    for case in cases:
        for label, kind in kinds.items():
            args = tuple(kind(v) for v in case)
            call = f"bresenham{case}{label}"
            arr = as_array(student.bresenham(*args), call, dtype=None)
            want = ref.bresenham(*case)
            assert arr.shape == want.shape, (
                f"{call} returned shape {arr.shape}, expected {want.shape}: one row [ix, iy] "
                "per cell, both ends included"
            )
            assert np.issubdtype(arr.dtype, np.integer), (
                f"{call} returned dtype {arr.dtype}: cells are integer indices (build the array "
                "with dtype=int, or .astype(np.int64))"
            )
            assert np.array_equal(arr, want), f"{call} = {arr.tolist()}, expected {want.tolist()}"


@BRES
@pytest.mark.points(0.5)
@MISTAKE('coordinates not checked: int() accepts 1.5 and "3" silently')
@HINT("Accept ints and integral floats such as 3.0; raise ValueError naming a bad coordinate.")
def test_bresenham_arguments(student: Any, ref: Any) -> None:
    """Integral floats such as 3.0 work; 1.5, nan, inf and "3" raise ValueError naming them."""
    for case in [(0, 0, 3.0, 2.0), (np.float64(-2.0), 1, 4, -3.0)]:
        call = f"bresenham{tuple(float(v) for v in case)}"
        got = as_array(student.bresenham(*case), call, dtype=None)
        want = ref.bresenham(*case)
        assert got.shape == want.shape and np.array_equal(got, want), (
            f"{call} = {got.tolist()}, expected {want.tolist()}: an integral float is a cell index"
        )
    cases: list[Refusal] = [
        ("x1 = 1.5", (0, 0, 1.5, 2), "x1"),
        ("y0 = nan", (0, math.nan, 3, 2), "y0"),
        ("x0 = inf", (math.inf, 0, 3, 2), "x0"),
        ('y1 = "3" (a string)', (0, 0, 3, "3"), "y1"),
    ]
    assert_refuses(student.bresenham, "bresenham", cases)


# ----------------------------------------------------------------------------- grid_traversal
def _crossings(p0: np.ndarray, p1: np.ndarray, origin: np.ndarray, res: float) -> list:
    """Parameters s in (0, 1) at which the segment crosses vertical / horizontal borders."""
    out = []
    for axis in (0, 1):
        a, b = sorted(((p0[axis] - origin[axis]) / res, (p1[axis] - origin[axis]) / res))
        k = np.arange(math.floor(a) + 1, math.floor(b) + 1, dtype=np.float64)
        d = p1[axis] - p0[axis]
        out.append((origin[axis] + k * res - p0[axis]) / d if d != 0 else np.zeros(0))
    return out


def _random_segments(seed: int, n: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, float]]:
    """Segments (start, end, origin, resolution), no near-corner pass, no end near a border.

    In every direction and around the origin.
    """
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, np.ndarray, np.ndarray, float]] = []
    while len(out) < n:
        origin, res = _random_grid(rng)
        length = res * rng.choice([0.3, 2.0, 8.0, 30.0])
        p0 = origin + rng.uniform(-20.0, 20.0, 2) * res
        angle = rng.uniform(-math.pi, math.pi)
        p1 = p0 + length * np.array([math.cos(angle), math.sin(angle)])
        if len(out) % 7 == 3:  # axis-parallel: one coordinate exactly constant
            p1 = p0.copy()
            p1[len(out) % 2] += length * rng.choice([-1.0, 1.0])
        rel = (np.concatenate([p0, p1]) - np.tile(origin, 2)) / res
        if np.any(np.abs(rel - np.round(rel)) < 1e-6):
            continue  # an end point (almost) on a border
        sx, sy = _crossings(p0, p1, origin, res)
        if sx.size and sy.size and np.min(np.abs(sx[:, None] - sy[None, :])) < 1e-7:
            continue  # (almost) through a corner
        out.append((p0, p1, origin, res))
    return out


def _traversal(
    student: Any, p0: np.ndarray, p1: np.ndarray, origin: np.ndarray, res: float
) -> tuple[np.ndarray, str, np.dtype]:
    """The student's cells as int64 (n, 2), the call as shown, and the dtype it returned."""
    call = f"grid_traversal({show(p0)}, {show(p1)}, origin {show(origin)}, {res:.6g})"
    value = student.grid_traversal(p0.copy(), p1.copy(), origin.copy(), res)
    got = as_array(value, call)
    if got.ndim != 2 or got.shape[1] != 2:
        pytest.fail(f"{call} returned shape {got.shape}, expected (n, 2)")
    return _integral(got, call), call, np.asarray(value).dtype


@TRAV
@pytest.mark.points(1)
@MISTAKE("cells visited in the wrong order, or some missed")
@HINT(
    "Step to the next border the segment crosses: compare the distances to the next x and y border."
)
def test_grid_traversal_matches_ref(student: Any, ref: Any) -> None:
    """Every cell the segment passes through, in the order it visits them."""
    for p0, p1, origin, res in _random_segments(544_401, 60):
        got, call, _ = _traversal(student, p0, p1, origin, res)
        want = ref.grid_traversal(p0, p1, origin, res)
        if got.shape != want.shape:
            pytest.fail(f"{call} returned {len(got)} cells, expected {len(want)}")
        bad = np.flatnonzero(np.any(got != want, axis=1))
        if bad.size:
            i = int(bad[0])
            pytest.fail(f"{call}: row {i} is {got[i].tolist()}, expected {want[i].tolist()}")


@TRAV
@pytest.mark.points(0.5)
@MISTAKE("diagonal steps (both coordinates at once)")
@HINT("Each step crosses one border: exactly one of ix, iy changes, by 1.")
def test_grid_traversal_4_connected(student: Any) -> None:
    """Each cell is a 4-neighbour of the previous one, none repeated, as integer cells."""
    for p0, p1, origin, res in _random_segments(544_402, 60):
        got, call, dtype = _traversal(student, p0, p1, origin, res)
        if len(got) == 0:
            pytest.fail(f"{call} returned no cells: the start cell at least is crossed")
        steps = np.abs(np.diff(got, axis=0)).sum(axis=1)
        bad = np.flatnonzero(steps != 1)
        if bad.size:
            i = int(bad[0])
            pytest.fail(
                f"{call}: from {got[i].tolist()} to {got[i + 1].tolist()} is not a step to a "
                "4-neighbour (one of x, y changes by exactly 1)"
            )
        if len({tuple(c) for c in got.tolist()}) != len(got):
            pytest.fail(f"{call} visits a cell twice")
        if not np.issubdtype(dtype, np.integer):
            pytest.fail(f"{call} returned dtype {dtype}: cells are integer indices (int64)")


@TRAV
@pytest.mark.points(0.5)
@MISTAKE("start or end cell computed without floor (world_to_cell wrong)")
@HINT("The first cell is world_to_cell(start), the last world_to_cell(end).")
def test_grid_traversal_contains_start_and_end(student: Any, ref: Any) -> None:
    """The first cell holds the start point, the last one the end point."""
    for p0, p1, origin, res in _random_segments(544_403, 60):
        got, call, _ = _traversal(student, p0, p1, origin, res)
        c0 = ref.world_to_cell(p0, origin, res).tolist()
        c1 = ref.world_to_cell(p1, origin, res).tolist()
        if len(got) == 0:
            pytest.fail(f"{call} returned no cells")
        assert got[0].tolist() == c0, (
            f"{call} starts at cell {got[0].tolist()}, but the start point is in cell {c0}"
        )
        assert got[-1].tolist() == c1, (
            f"{call} ends at cell {got[-1].tolist()}, but the end point is in cell {c1}"
        )


CORNER_CASES = [
    ((0.5, 0.5), (3.5, 3.5), "a diagonal through cell corners"),
    ((3.5, 0.5), (0.5, 3.5), "a diagonal through corners, going left"),
    ((2.5, 3.5), (0.5, 1.5), "a diagonal through corners, going left and down"),
    ((1.0, 0.25), (3.75, 0.625), "a start exactly on a vertical border"),
    ((2.0, 2.0), (4.25, 3.125), "a start exactly on a cell corner"),
    ((0.25, 0.125), (0.75, 2.0), "an end exactly on a horizontal border"),
    ((3.0, 0.5), (0.5, 0.5), "a start on a border, going left"),
    ((0.5, 3.0), (0.5, 0.25), "a start on a border, going down"),
]
"""(start, end) in cells from the origin, binary fractions: exact in any of BINARY_GRIDS."""


@TRAV
@pytest.mark.points(0.5)
@MISTAKE("at a cell corner, the y step taken before the x step")
@HINT("Through a corner, take the x step first, then the y step; a border point is above/right.")
def test_grid_traversal_corners_and_borders(student: Any, ref: Any) -> None:
    """Through a cell corner the x step comes first; a point on a border is above/right of it."""
    for origin_t, res in BINARY_GRIDS[:3]:
        origin = np.array(origin_t)
        for start, end, what in CORNER_CASES:
            p0 = origin + np.array(start) * res  # exact: binary fractions
            p1 = origin + np.array(end) * res
            got, call, _ = _traversal(student, p0, p1, origin, res)
            want = ref.grid_traversal(p0, p1, origin, res)
            if got.shape != want.shape or not np.array_equal(got, want):
                pytest.fail(
                    f"{call} ({what}) = {got.tolist()}, expected {want.tolist()}: x first at a "
                    "corner, and a point on a border belongs to the cell above / right of it"
                )


@TRAV
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check start, end, origin and resolution first; raise ValueError naming the argument.")
def test_grid_traversal_bad_input(student: Any) -> None:
    """Non-finite or wrongly shaped points, or a bad resolution, raise ValueError naming them."""
    a, b, o = np.array([0.5, 0.5]), np.array([2.5, 1.5]), np.zeros(2)
    cases: list[Refusal] = [
        ("resolution 0", (a, b, o, 0.0), "resolution"),
        ("resolution -1", (a, b, o, -1.0), "resolution"),
        ("a start with nan", (np.array([math.nan, 0.5]), b, o, 1.0), "start"),
        ("an end with inf", (a, np.array([2.5, math.inf]), o, 1.0), "end"),
        ("an end of shape (3,)", (a, np.array([2.5, 1.5, 0.0]), o, 1.0), "end"),
        ("an origin of shape (3,)", (a, b, np.zeros(3), 1.0), "origin"),
    ]
    assert_refuses(student.grid_traversal, "grid_traversal", cases)
