"""The hidden tests of notebooks 01 and 02, proven on references, stubs and wrong answers.

References get full marks, stubs 0 with "not implemented yet", and each wrong answer (the seed
lab's bugs, written as a student would, and typical mistakes) fails exactly the tests it should.

Every grading here is of a minimal notebook built with nbformat (imports, the carry-over cell for
02, the reference cells, then the cells under test, last so that they win), graded in-process:
grading takes the functions by name from the final namespace, so this is faithful, and it keeps
the file fast (about 35 s of CPU). Wrong answers of different exercises share a grading (a
"round", :func:`rounds`): the tests of one exercise only call that exercise, so a round's failed
set is the union of its wrong answers' sets. Exercises that call one another share a slot
instead (``grid_traversal`` calls ``world_to_cell``; the integrate_scan and build_map variants
here inline their own increments and scan loop, so they depend on no other variant).

=====================================  ==================================================
wrong answer                           tests it fails
=====================================  ==================================================
world_to_cell: ``astype(int)``         world_to_cell_negative, grid_traversal_matches_ref,
                                       grid_traversal_contains_start_and_end
world_to_cell: ``np.round``            every world_to_cell test, the same two traversal
                                       tests and grid_traversal_corners_and_borders
world_to_cell: float cells             world_to_cell_shapes_and_dtype
world_to_cell: ``ceil(x) - 1``         world_to_cell_borders, traversal corners_and_borders
cell_to_world: the corner              cell_to_world_centres, cell_to_world_round_trip
bresenham: end cell missing            endpoints_and_length, reverse_same_cells,
                                       matches_ref, degenerate_and_type
bresenham: first octant only           every bresenham test
bresenham: ties by direction (the      matches_ref
error-term loop); ``np.round``
bresenham: float cells                 degenerate_and_type
bresenham: ``int()`` of any argument   arguments (1.5 and "3" accepted silently)
grid_traversal: y first at a corner    corners_and_borders
prob_to_logodds: ``np.log10``          prob_to_logodds_values
logodds_to_prob: ``e / (1 + e)``       logodds_to_prob_stable
ism: hit free; free and occupied;      ism_hit
``hit is True``
ism: last cell dropped without a hit   ism_no_hit_and_empty
scan: seed vectors never cleared;      every integrate_scan test but scan_new_array
seed y flip; flipud; hit free; also
free
scan: seed end clamp to the positive   scan_leaving_grid
edge; end clipped into the grid
scan: seed +-50 clamp; seed guarded    scan_clamp
add; clamp before summing; per beam
scan: max range makes a hit;           scan_no_return, scan_usable_range
no-return readings skipped
scan: range_min ignored                scan_invalid_readings
scan: usable range ignored; hit beyond scan_usable_range
it occupied (at it, at the reading);
beyond it skipped; ``r < usable``;
no-return to range_max, or to a usable
range past range_max
scan: map modified in place            scan_new_array
build_map: starts at 0                 build_map_prior
build_map: odometry poses              build_map_poses_and_order
build_map: stride, old geometry or     build_map_beam_stride
old increment
broken carry-over bresenham            every integrate_scan and build_map test of code
                                       that traces with it, each message naming it first
no input checks at all                 the exercise's bad_input (bresenham: arguments) test
=====================================  ==================================================

The bad-input tests (issue 14) ask for what each stub's docstring promises under "Raises". The
variants here are written as a student would, mostly without input checks: those lose their
exercise's bad-input test as well. The templates (``scan_variant``, ``build_variant``) and the
other correct answers check their input, as a careful student does, so that they keep full marks
and their wrong variants lose only the tests of their one mistake.

Why one file of some 800 lines: most of it is the table of wrong answers (student code as
text); notebook 02 grades with notebook 01's functions in its carry-over cell, and both share
the notebooks and the rounds built here.
"""

from __future__ import annotations

import inspect
import textwrap
from itertools import zip_longest
from pathlib import Path

import nbformat
import pytest
from submissions import assert_full_marks, assert_scores_zero, code_cell, failed, grade, stub

import solutions.grids_and_bresenham as ref01
import solutions.occupancy_mapping as ref02
from autograder.grade import GradeResult, hidden_points
from autograder.solve import solution_source
from labkit.exercises import exercises_in

NB01, NB02 = "01_grids_and_bresenham", "02_occupancy_mapping"
IMPORTS_01 = "import numpy as np"
IMPORTS_02 = """
import numpy as np

from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
"""
CARRY_OVER = ("world_to_cell", "bresenham")

W2C = {
    "test_world_to_cell_inside",
    "test_world_to_cell_negative",
    "test_world_to_cell_borders",
    "test_world_to_cell_shapes_and_dtype",
    "test_world_to_cell_bad_input",
}
C2W = {
    "test_cell_to_world_centres",
    "test_cell_to_world_round_trip",
    "test_cell_to_world_bad_input",
}
BRES = {
    "test_bresenham_endpoints_and_length",
    "test_bresenham_unit_steps",
    "test_bresenham_near_ideal_line",
    "test_bresenham_reverse_same_cells",
    "test_bresenham_matches_ref",
    "test_bresenham_degenerate_and_type",
    "test_bresenham_arguments",
}
TRAV = {
    "test_grid_traversal_matches_ref",
    "test_grid_traversal_4_connected",
    "test_grid_traversal_contains_start_and_end",
    "test_grid_traversal_corners_and_borders",
    "test_grid_traversal_bad_input",
}
P2L = {"test_prob_to_logodds_values", "test_prob_to_logodds_bad_input"}
L2P = {"test_logodds_to_prob_values", "test_logodds_to_prob_stable"}
ISM = {"test_ism_hit", "test_ism_no_hit_and_empty"}
SCAN = {
    "test_scan_valid_readings",
    "test_scan_invalid_readings",
    "test_scan_no_return",
    "test_scan_usable_range",
    "test_scan_leaving_grid",
    "test_scan_clamp",
    "test_scan_new_array",
    "test_scan_bad_input",
}
BUILD = {
    "test_build_map_matches_ref",
    "test_build_map_prior",
    "test_build_map_beam_stride",
    "test_build_map_poses_and_order",
    "test_build_map_bad_input",
}
TESTS = {NB01: W2C | C2W | BRES | TRAV, NB02: P2L | L2P | ISM | SCAN | BUILD}


# ----------------------------------------------------------------------------- notebooks
def minimal_notebook(
    notebook: str, overrides: dict[str, str] | None = None, *, carry_over: str | None = None
) -> nbformat.NotebookNode:
    """Imports, the carry-over cell (02), the reference exercise cells, then ``overrides``.

    ``overrides`` (exercise name -> source) come last, so that they replace the references'
    definitions.
    """
    module = ref01 if notebook == NB01 else ref02
    nb = nbformat.v4.new_notebook()
    nb.cells = [code_cell(IMPORTS_01 if notebook == NB01 else IMPORTS_02)]
    if notebook == NB02:
        if carry_over is None:
            carry_over = "\n\n\n".join(solution_source(ref01, n) for n in CARRY_OVER)
        nb.cells.append(code_cell(carry_over, carry_over=CARRY_OVER))
    overrides = overrides or {}
    for ex in exercises_in(notebook):
        if ex.name not in overrides:
            nb.cells.append(code_cell(solution_source(module, ex.name), ex.name))
    for name, source in overrides.items():
        nb.cells.append(code_cell(source, name))
    return nb


SOLUTION_LINES = [
    line.strip()
    for module in (ref01, ref02)
    for line in inspect.getsource(module).splitlines()
    if len(line.strip()) >= 25 and not line.strip().startswith(("#", '"""', ">>>"))
]
"""Code lines of the references, none of which may show in a failure message."""


def assert_messages_are_short(result: GradeResult) -> None:
    for t in result.tests:  # one case at most: never the inputs in bulk, never solution code
        assert len(t.message) <= 300 and "\n" not in t.message, (t.name, t.message)
        assert not [line for line in SOLUTION_LINES if line in t.message], (t.name, t.message)


# ----------------------------------------------------------------------------- ref, stubs, points
@pytest.mark.parametrize("isolation", ["jail", "inprocess"])
@pytest.mark.parametrize("notebook", [NB01, NB02])
def test_references_score_full_marks(notebook: str, tmp_path: Path, isolation: str) -> None:
    result = grade(minimal_notebook(notebook), tmp_path, isolation=isolation)
    assert_full_marks(result, notebook, TESTS[notebook])
    assert hidden_points(notebook) == {e.name: e.points for e in exercises_in(notebook)}


@pytest.mark.parametrize("isolation", ["jail", "inprocess"])
@pytest.mark.parametrize("notebook", [NB01, NB02])
def test_stubs_score_zero_not_implemented(notebook: str, tmp_path: Path, isolation: str) -> None:
    stubs = {e.name: stub(e.name) for e in exercises_in(notebook)}
    carry = "\n\n\n".join(stub(n) for n in CARRY_OVER)
    result = grade(
        minimal_notebook(notebook, stubs, carry_over=carry), tmp_path, isolation=isolation
    )
    assert_scores_zero(result)
    assert result.max_total == sum(e.points for e in exercises_in(notebook) if not e.bonus)
    assert result.max_bonus == sum(e.points for e in exercises_in(notebook) if e.bonus)
    assert result.cell_errors == []


# ----------------------------------------------------------------------------- wrong answers, 01
# A wrong world_to_cell moves the traversal's first and last cells (its steps stay 4-connected;
# the reference traversal checks its own input); none of these world_to_cell checks its input.
TRAV_ENDS = {"test_grid_traversal_matches_ref", "test_grid_traversal_contains_start_and_end"}
TRAV_CORNERS = {"test_grid_traversal_corners_and_borders"}
W2C_BAD = {"test_world_to_cell_bad_input"}
WRONG_W2C = {  # world_to_cell and grid_traversal share a slot: the latter calls the former
    "truncation": (
        """
        def world_to_cell(points, origin, resolution):
            p = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
            return (p / resolution).astype(np.int64)
        """,
        {"test_world_to_cell_negative"} | TRAV_ENDS | W2C_BAD,
    ),
    "round": (
        """
        def world_to_cell(points, origin, resolution):
            p = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
            return np.round(p / resolution).astype(np.int64)
        """,
        W2C | TRAV_ENDS | TRAV_CORNERS,
    ),
    "float_cells": (
        """
        def world_to_cell(points, origin, resolution):
            p = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
            return np.floor(p / resolution)
        """,
        {"test_world_to_cell_shapes_and_dtype"} | W2C_BAD,
    ),
    "ceil_minus_one": (  # "cell k covers (k, k + 1]": right everywhere but on a border
        """
        def world_to_cell(points, origin, resolution):
            p = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
            return (np.ceil(p / resolution) - 1).astype(np.int64)
        """,
        {"test_world_to_cell_borders"} | TRAV_CORNERS | W2C_BAD,
    ),
}
WRONG_C2W = {
    "corner": (
        """
        def cell_to_world(cells, origin, resolution):
            return np.asarray(origin, dtype=float) + np.asarray(cells) * resolution
        """,
        C2W,
    ),
}
BRES_ARGS = {"test_bresenham_arguments"}
CELL_INDEX = """
        def _cell_index(name, v):  # the check a careful student writes
            if isinstance(v, str) or not np.isfinite(v) or v != int(v):
                raise ValueError(f"{name} must be an integer cell index, found {v!r}")
            return int(v)
"""
"""Used by the loops that would never end on 1.5 or nan (they are graded in-process)."""
_BRES_LOOP = """
        def bresenham(x0, y0, x1, y1):
            # the error-term loop on the major axis, rounding ties up in the minor coordinate
            {convert}
            dx, dy = x1 - x0, y1 - y0
            swap = abs(dy) > abs(dx)
            if swap:
                x0, y0, x1, y1, dx, dy = y0, x0, y1, x1, dy, dx
            m, sx = abs(dx), (1 if dx >= 0 else -1)
            cells = []
            for t in range(m + 1):
                num = 2 * t * dy + m  # minor = y0 + floor((2 t dy + m) / (2 m))
                minor = y0 + (num // (2 * m) if m else 0)
                cells.append((minor, x0 + sx * t) if swap else (x0 + sx * t, minor))
            return np.array(cells, dtype=np.int64)
"""
CHECKED = """x0, y0 = _cell_index("x0", x0), _cell_index("y0", y0)
            x1, y1 = _cell_index("x1", x1), _cell_index("y1", y1)"""
_AW_LOOP = """
        def grid_traversal(start, end, origin, resolution):
            # Amanatides and Woo's loop: step to the nearer of the next x and y borders
            p0, p1, o = (np.asarray(v, dtype=float) for v in (start, end, origin))
            for name, v in (("start", p0), ("end", p1), ("origin", o)):
                if v.shape != (2,) or not np.all(np.isfinite(v)):
                    raise ValueError(f"{{name}} must be a finite point (x, y), found {{v}}")
            if not (np.isfinite(resolution) and resolution > 0):
                raise ValueError(f"resolution must be a number > 0, found {{resolution}}")
            cell = world_to_cell(p0, o, resolution)
            left = np.abs(world_to_cell(p1, o, resolution) - cell)  # steps still to take
            d = p1 - p0
            step = np.sign(d).astype(int)
            t_max, t_delta = np.full(2, np.inf), np.full(2, np.inf)
            for a in (0, 1):
                if d[a] != 0:
                    border = o[a] + (cell[a] + (step[a] > 0)) * resolution
                    t_max[a], t_delta[a] = (border - p0[a]) / d[a], resolution / abs(d[a])
            cells = [cell.copy()]
            while left.any():
                a = 0 if left[1] == 0 or (left[0] and t_max[0] {tie} t_max[1]) else 1
                cell[a] += step[a]
                t_max[a] += t_delta[a]
                left[a] -= 1
                cells.append(cell.copy())
            return np.array(cells, dtype=np.int64)
"""

WRONG_TRAV = {
    "corner_y_first": (_AW_LOOP.format(tie="<"), {"test_grid_traversal_corners_and_borders"}),
}


WRONG_BRES = {
    "end_missing": (
        """
        def bresenham(x0, y0, x1, y1):
            dx, dy = x1 - x0, y1 - y0
            m = max(abs(dx), abs(dy))
            cells = []
            for t in range(m):  # stops one cell short
                cells.append((x0 + (2 * t * dx + m) // (2 * m), y0 + (2 * t * dy + m) // (2 * m)))
            return np.array(cells, dtype=np.int64)
        """,
        BRES - {"test_bresenham_unit_steps", "test_bresenham_near_ideal_line"},
    ),
    "first_octant": (
        """
        def bresenham(x0, y0, x1, y1):
            dx, dy = x1 - x0, y1 - y0
            d = 2 * dy - dx
            y = y0
            cells = []
            for x in range(x0, x1 + 1):
                cells.append((x, y))
                if d >= 0:
                    y += 1
                    d -= 2 * dx
                d += 2 * dy
            return np.array(cells, dtype=np.int64)
        """,
        BRES,
    ),
    "direction_dependent_ties": (
        CELL_INDEX
        + """
        def bresenham(x0, y0, x1, y1):
            x0, y0 = _cell_index("x0", x0), _cell_index("y0", y0)
            x1, y1 = _cell_index("x1", x1), _cell_index("y1", y1)
            dx, sx = abs(x1 - x0), (1 if x0 < x1 else -1)
            dy, sy = -abs(y1 - y0), (1 if y0 < y1 else -1)
            err = dx + dy
            cells = []
            while True:
                cells.append((x0, y0))
                if x0 == x1 and y0 == y1:
                    break
                e2 = 2 * err
                if e2 >= dy:
                    err += dy
                    x0 += sx
                if e2 <= dx:
                    err += dx
                    y0 += sy
            return np.array(cells, dtype=np.int64)
        """,
        {"test_bresenham_matches_ref"},
    ),
    "round_half_even": (
        """
        def bresenham(x0, y0, x1, y1):
            m = max(abs(x1 - x0), abs(y1 - y0))
            if m == 0:
                return np.array([[x0, y0]])
            t = np.arange(m + 1)
            x = np.round(x0 + t * (x1 - x0) / m)
            y = np.round(y0 + t * (y1 - y0) / m)
            return np.column_stack([x, y]).astype(np.int64)
        """,
        {"test_bresenham_matches_ref"} | BRES_ARGS,
    ),
    "float_cells": (
        """
        def bresenham(x0, y0, x1, y1):
            m = max(abs(x1 - x0), abs(y1 - y0))
            t = np.arange(m + 1)
            mm = max(m, 1)
            x = x0 + (2 * t * (x1 - x0) + mm) // (2 * mm)
            y = y0 + (2 * t * (y1 - y0) + mm) // (2 * mm)
            return np.column_stack([x, y]).astype(float)
        """,
        {"test_bresenham_degenerate_and_type"} | BRES_ARGS,
    ),
    "int_coordinates": (  # the careful loop below, with int() of whatever comes in
        _BRES_LOOP.format(convert="x0, y0, x1, y1 = int(x0), int(y0), int(x1), int(y1)"),
        BRES_ARGS,
    ),
}
SLOTS_01 = [("world_to_cell", WRONG_W2C), ("cell_to_world", WRONG_C2W), ("bresenham", WRONG_BRES)]


def rounds(slots: list[tuple[str, dict]]) -> list[dict[str, tuple[str, str, set[str]]]]:
    """Wrong answers grouped into gradings, at most one per slot in each."""
    columns = [[(name, v, *slot[v]) for v in sorted(slot)] for name, slot in slots]
    out = []
    for row in zip_longest(*columns):
        out.append({name: (variant, src, lost) for name, variant, src, lost in filter(None, row)})
    return out


ROUNDS_01 = rounds(SLOTS_01)


@pytest.mark.parametrize(
    "round_", ROUNDS_01, ids=["+".join(v for v, _, _ in r.values()) for r in ROUNDS_01]
)
def test_wrong_answers_01_lose_exactly_their_tests(round_: dict, tmp_path: Path) -> None:
    overrides = {name: src for name, (_, src, _) in round_.items()}
    result = grade(minimal_notebook(NB01, overrides), tmp_path)
    lost = set().union(*(lost for _, _, lost in round_.values()))
    assert failed(result) == lost, {t.name: t.message for t in result.tests if not t.passed}
    assert_messages_are_short(result)


@pytest.mark.parametrize("variant", sorted(WRONG_TRAV))
def test_wrong_traversals_lose_exactly_their_tests(variant: str, tmp_path: Path) -> None:
    """A traversal of the student's own (with the reference world_to_cell) on its own."""
    source, lost = WRONG_TRAV[variant]
    result = grade(minimal_notebook(NB01, {"grid_traversal": source}), tmp_path)
    assert failed(result) == lost, {t.name: t.message for t in result.tests if not t.passed}
    assert_messages_are_short(result)


# ----------------------------------------------------------------------------- wrong answers, 02
WRONG_P2L = {
    "log10": ("def prob_to_logodds(p):\n    return np.log10(np.divide(p, np.subtract(1, p)))", P2L),
}
WRONG_L2P = {
    "exp_ratio": (
        "def logodds_to_prob(logodds):\n    e = np.exp(logodds)\n    return e / (1 + e)",
        {"test_logodds_to_prob_stable"},
    ),
}
_ISM = """
def inverse_sensor_model(ray_cells, hit, l_occ, l_free):
    n = len(ray_cells)
    out = np.full(n, float(l_free))
    {body}
    return out
"""
WRONG_ISM = {
    "hit_free": (_ISM.format(body="pass"), {"test_ism_hit"}),
    "hit_free_and_occupied": (
        _ISM.format(body="if hit and n:\n        out[-1] += l_occ"),
        {"test_ism_hit"},
    ),
    "is_true": (
        _ISM.format(body="if hit is True and n:\n        out[-1] = l_occ"),
        {"test_ism_hit"},
    ),
    "last_dropped_without_hit": (
        _ISM.format(body="if hit:\n        out[-1] = l_occ\n    else:\n        out = out[:-1]"),
        {"test_ism_no_hit_and_empty"},
    ),
}

_SCAN = """
def integrate_scan(logodds, grid, pose, ranges, geometry, params):
    if np.shape(logodds) != grid.shape or len(ranges) != geometry.n_beams:
        raise ValueError(f"logodds must have shape {{grid.shape}} and ranges {{geometry.n_beams}}")
    if len(pose) != 3 or not np.all(np.isfinite(pose)):
        raise ValueError(f"pose must be 3 finite numbers, found {{pose}}")
    out = {copy}
    x, y, theta = pose
    origin = np.array([grid.origin_x, grid.origin_y])
    res = grid.resolution
    robot = world_to_cell(np.array([x, y]), origin, res)
    for r, a in zip(ranges, theta + geometry.angles()):
        if {skip}:
            continue
        hit = {hit}
        d = {dist}
        end = world_to_cell(np.array([x + d * np.cos(a), y + d * np.sin(a)]), origin, res)
        {end_fix}
        cells = bresenham(robot[0], robot[1], end[0], end[1])
        increments = np.full(len(cells), params.l_free)
        if hit:
            increments[-1] = params.l_occ
        {increments_fix}
        for (ix, iy), v in zip(cells, increments):
            if 0 <= ix < grid.width and 0 <= iy < grid.height:
                {update}
        {per_beam}
    return {result}
"""
_SCAN_DEFAULTS = {
    "copy": "np.array(logodds, dtype=float)",
    "skip": "not r >= geometry.range_min",  # nan, -inf, too short
    "hit": "r <= min(geometry.range_max, params.usable_range)",
    "dist": "r if hit else min(geometry.range_max, params.usable_range)",
    "end_fix": "pass",
    "increments_fix": "pass",
    "update": "out[iy, ix] += v",
    "per_beam": "pass",
    "result": "np.clip(out, params.l_min, params.l_max)",
}


def scan_variant(**changes: str) -> str:
    return _SCAN.format(**(_SCAN_DEFAULTS | changes))


SEED_NOT_CLEARED = """
def integrate_scan(logodds, grid, pose, ranges, geometry, params):
    out = np.array(logodds, dtype=float)
    x, y, theta = pose
    origin = np.array([grid.origin_x, grid.origin_y])
    robot = world_to_cell(np.array([x, y]), origin, grid.resolution)
    xs, ys = [], []  # the seed's Bresenham vectors, never cleared between beams
    for r, a in zip(ranges, theta + geometry.angles()):
        if not r >= geometry.range_min:
            continue
        hit = r <= geometry.range_max
        d = r if hit else geometry.range_max
        end_point = np.array([x + d * np.cos(a), y + d * np.sin(a)])
        end = world_to_cell(end_point, origin, grid.resolution)
        cells = bresenham(robot[0], robot[1], end[0], end[1])
        xs += cells[:, 0].tolist()
        ys += cells[:, 1].tolist()
        for j in range(len(xs)):
            v = params.l_occ if (j == len(xs) - 1 and hit) else params.l_free
            if 0 <= xs[j] < grid.width and 0 <= ys[j] < grid.height:
                out[ys[j], xs[j]] += v
    return np.clip(out, params.l_min, params.l_max)
"""
MAPS = SCAN - {"test_scan_new_array", "test_scan_bad_input"}
"""The tests that compare maps; a variant whose every map is wrong fails them all."""
ALL_BUT_NEW = MAPS | {"test_scan_bad_input"}  # the seed's loop checks nothing either
WRONG_SCAN = {
    "seed_vectors_not_cleared": (SEED_NOT_CLEARED, ALL_BUT_NEW),
    "seed_y_flipped": (scan_variant(update="out[-iy, ix] += v"), MAPS),
    "flipud": (
        scan_variant(result="np.flipud(np.clip(out, params.l_min, params.l_max))"),
        MAPS,
    ),
    "seed_end_to_positive_edge": (
        scan_variant(
            end_fix="end = np.where((end < 0) | (end >= (grid.width, grid.height)), "
            "(grid.width - 1, grid.height - 1), end)"
        ),
        {"test_scan_leaving_grid"},
    ),
    "end_clipped_into_grid": (
        scan_variant(end_fix="end = np.clip(end, 0, (grid.width - 1, grid.height - 1))"),
        {"test_scan_leaving_grid"},
    ),
    "seed_clamp_50": (scan_variant(result="np.clip(out, -50.0, 50.0)"), {"test_scan_clamp"}),
    "clamp_before_summing": (
        scan_variant(
            copy="np.clip(np.array(logodds, dtype=float), params.l_min, params.l_max)", result="out"
        ),
        {"test_scan_clamp"},
    ),
    "clamp_per_beam": (
        scan_variant(per_beam="out = np.clip(out, params.l_min, params.l_max)", result="out"),
        {"test_scan_clamp"},
    ),
    "seed_guarded_add": (
        scan_variant(
            update="if (v > 0 and out[iy, ix] < params.l_max) or (v < 0 and out[iy, ix] > "
            "params.l_min):\n                    out[iy, ix] += v",
            result="out",
        ),
        {"test_scan_clamp"},
    ),
    "hit_marked_free": (
        scan_variant(increments_fix="increments = np.full(len(cells), params.l_free)"),
        MAPS,
    ),
    "hit_also_free": (
        scan_variant(increments_fix="increments[-1] += params.l_free if hit else 0.0"),
        MAPS,
    ),
    "max_range_makes_a_hit": (
        scan_variant(hit="True", dist="min(r, geometry.range_max, params.usable_range)"),
        {"test_scan_no_return", "test_scan_usable_range"},
    ),
    "no_return_skipped": (
        scan_variant(skip="not geometry.range_min <= r <= geometry.range_max"),
        {"test_scan_no_return", "test_scan_usable_range"},
    ),
    "usable_range_ignored": (
        scan_variant(hit="r <= geometry.range_max", dist="r if hit else geometry.range_max"),
        {"test_scan_usable_range"},
    ),
    "beyond_usable_occupied_at_it": (
        scan_variant(
            hit="r <= geometry.range_max",
            dist="min(r, params.usable_range) if hit else "
            "min(geometry.range_max, params.usable_range)",
        ),
        {"test_scan_usable_range"},
    ),
    "beyond_usable_occupied_at_the_reading": (
        scan_variant(
            hit="r <= geometry.range_max",
            dist="r if hit else min(geometry.range_max, params.usable_range)",
        ),
        {"test_scan_usable_range"},
    ),
    "beyond_usable_skipped": (
        scan_variant(
            skip="not r >= geometry.range_min or params.usable_range < r <= geometry.range_max"
        ),
        {"test_scan_usable_range"},
    ),
    "usable_range_exclusive": (
        scan_variant(hit="r <= geometry.range_max and r < params.usable_range"),
        {"test_scan_usable_range"},
    ),
    "no_return_to_range_max": (
        scan_variant(
            dist="r if hit else (params.usable_range if r <= geometry.range_max "
            "else geometry.range_max)"
        ),
        {"test_scan_usable_range"},
    ),
    "no_return_to_a_usable_range_past_range_max": (
        scan_variant(
            dist="r if hit else (params.usable_range if np.isfinite(params.usable_range) "
            "else geometry.range_max)"
        ),
        {"test_scan_usable_range"},
    ),
    "range_min_ignored": (
        scan_variant(skip="np.isnan(r) or r == -np.inf"),
        {"test_scan_invalid_readings"},
    ),
    "modified_in_place": (
        scan_variant(copy="logodds", result="np.clip(out, params.l_min, params.l_max, out=out)"),
        {"test_scan_new_array"},
    ),
}

# build_map variants carry their own scan integration (a correct loop, as a helper), so that
# they do not depend on whichever integrate_scan shares their round.
_BUILD = (
    scan_variant()
    .replace("def integrate_scan(", "def _my_scan(")
    .replace("{", "{{")  # formatted once more, by build_variant
    .replace("}", "}}")
    + """

def build_map(log, grid, params, beam_stride=1):
    if not isinstance(beam_stride, int) or beam_stride < 1 or log.n_scans == 0:
        raise ValueError(f"beam_stride must be an integer >= 1, found {{beam_stride!r}}")
    logodds = {init}
    g = log.scan_geometry
    geometry = {geometry}
    for pose, ranges in zip({poses}, log.scan_ranges):
        logodds = _my_scan(logodds, grid, pose, ranges[::beam_stride], geometry, params)
    return logodds
"""
)
_BUILD_DEFAULTS = {
    "init": "np.full(grid.shape, params.l_prior)",
    "geometry": "ScanGeometry(g.angle_min, g.angle_increment * beam_stride, "
    "len(range(0, g.n_beams, beam_stride)), g.range_min, g.range_max)",
    "poses": "log.scan_pose",
}


def build_variant(**changes: str) -> str:
    return _BUILD.format(**(_BUILD_DEFAULTS | changes))


WRONG_BUILD = {
    "starts_at_zero": (build_variant(init="np.zeros(grid.shape)"), {"test_build_map_prior"}),
    "odometry_poses": (
        build_variant(poses="log.scan_odom_pose"),
        {"test_build_map_poses_and_order"},
    ),
    "stride_keeps_geometry": (build_variant(geometry="g"), {"test_build_map_beam_stride"}),
    "stride_keeps_increment": (
        build_variant(
            geometry="ScanGeometry(g.angle_min, g.angle_increment, "
            "len(range(0, g.n_beams, beam_stride)), g.range_min, g.range_max)"
        ),
        {"test_build_map_beam_stride"},
    ),
}
SLOTS_02 = [
    ("prob_to_logodds", WRONG_P2L),
    ("logodds_to_prob", WRONG_L2P),
    ("inverse_sensor_model", WRONG_ISM),
    ("integrate_scan", WRONG_SCAN),
    ("build_map", WRONG_BUILD),
]
ROUNDS_02 = rounds(SLOTS_02)


@pytest.mark.parametrize(
    "round_", ROUNDS_02, ids=["+".join(v for v, _, _ in r.values()) for r in ROUNDS_02]
)
def test_wrong_answers_02_lose_exactly_their_tests(round_: dict, tmp_path: Path) -> None:
    overrides = {name: src for name, (_, src, _) in round_.items()}
    result = grade(minimal_notebook(NB02, overrides), tmp_path)
    lost = set().union(*(lost for _, _, lost in round_.values()))
    assert failed(result) == lost, {t.name: t.message for t in result.tests if not t.passed}
    assert_messages_are_short(result)


# ----------------------------------------------------------------------------- other answers
CORRECT_01 = {
    "world_to_cell": """
        def world_to_cell(points, origin, resolution):
            p = np.asarray(points, dtype=float)
            o = np.asarray(origin, dtype=float)
            if not (np.isfinite(resolution) and resolution > 0):
                raise ValueError(f"resolution must be a number > 0, found {resolution}")
            if p.ndim == 0 or p.shape[-1] != 2 or not np.all(np.isfinite(p)):
                raise ValueError(f"points must be finite, of shape (..., 2), found {p.shape}")
            if o.shape != (2,) or not np.all(np.isfinite(o)):
                raise ValueError(f"origin must be a finite point (x, y), found {o}")
            return np.floor((p - o) / resolution).astype(int)
        """,
    "bresenham": CELL_INDEX + _BRES_LOOP.format(convert=CHECKED),
    "grid_traversal": _AW_LOOP.format(tie="<="),
}
CORRECT_02 = {
    # values are right; its overflow warning for very negative l cannot be seen from the
    # grader's side of the jail, so it is not graded
    "logodds_to_prob": """
        def logodds_to_prob(logodds):
            return 1.0 / (1.0 + np.exp(-np.asarray(logodds, dtype=float)))
        """,
    "integrate_scan": scan_variant(),
    "build_map": build_variant(),
}


@pytest.mark.parametrize("notebook", [NB01, NB02])
def test_other_correct_answers_score_full_marks(notebook: str, tmp_path: Path) -> None:
    """Plain loops, other roundings of the same formulas: what a careful student writes."""
    overrides = CORRECT_01 if notebook == NB01 else CORRECT_02
    result = grade(minimal_notebook(notebook, overrides), tmp_path)
    assert failed(result) == set(), {t.name: t.message for t in result.tests if not t.passed}


# ----------------------------------------------------------------------------- carry-over
def test_a_broken_carry_over_is_named_in_the_failures_of_what_uses_it(tmp_path: Path) -> None:
    """A correct integrate_scan tracing with a broken bresenham loses its maps, told why.

    02 awards no points for the carry-over functions; the failure messages say where to look.
    """
    first_octant = textwrap.dedent(WRONG_BRES["first_octant"][0])
    carry = solution_source(ref01, "world_to_cell") + "\n\n\n" + first_octant
    overrides = {"integrate_scan": scan_variant(), "build_map": build_variant()}
    result = grade(minimal_notebook(NB02, overrides, carry_over=carry), tmp_path)
    assert {t.exercise for t in result.tests} == {e.name for e in exercises_in(NB02)}
    # new_array too (an empty line breaks the loop); the input checks come before any tracing
    assert failed(result) == (SCAN | BUILD) - {"test_scan_bad_input", "test_build_map_bad_input"}
    for t in result.tests:
        if not t.passed:
            assert t.message.startswith("the carry-over cell's bresenham is wrong"), t.message
    assert_messages_are_short(result)
    # and with the reference build_map (which traces beams itself), only integrate_scan loses
    result = grade(
        minimal_notebook(NB02, {"integrate_scan": scan_variant()}, carry_over=carry),
        tmp_path,
        "ref_build",
    )
    assert failed(result) == SCAN - {"test_scan_bad_input"}
