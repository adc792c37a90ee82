"""Kit tests of the reference solutions of notebooks 01 and 02, against independent oracles.

Oracles (written here, sharing no code with ``solutions``):

* ``bresenham``: the classic integer error-term loop on lines without ties, and an exact
  rational per-step oracle (``fractions.Fraction``) of the documented rule "ties round half up
  in the minor coordinate" on every line;
* ``grid_traversal``: dense sampling of the segment (samples within 1e-9 m of a cell border
  skipped) plus an exact segment/cell clip (Liang-Barsky);
* ``integrate_scan``: a plain per-beam, per-cell Python loop, with the usable range
  (``MappingParams.usable_range``) applied per beam; on the Intel log, the distance of every
  touched cell to the nearest scan pose (``scipy.spatial.cKDTree``);
* map quality: the worlds' ground-truth rasters (``labkit.world.raster.occupancy_raster``) for
  the shipped simulated runs, and wall-shape statistics for the Intel Research Lab log.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from fractions import Fraction

import numpy as np
import pytest
from scipy import ndimage

from labkit.data import INTEL_LOG
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world import load_log, load_world
from labkit.world.log import RunLog
from labkit.world.make_logs import LOGS_DIR
from labkit.world.raster import occupancy_raster
from solutions.grids_and_bresenham import bresenham, cell_to_world, grid_traversal, world_to_cell
from solutions.occupancy_mapping import (
    build_map,
    integrate_scan,
    inverse_sensor_model,
    logodds_to_prob,
    prob_to_logodds,
)

SHIPPED_RUNS = sorted(p.stem for p in LOGS_DIR.glob("*.npz"))


# --------------------------------------------------------------------------- oracles
def classic_bresenham(x0: int, y0: int, x1: int, y1: int) -> list[tuple[int, int]]:
    """The textbook all-octant integer Bresenham (error term, one step per loop)."""
    dx, dy = abs(x1 - x0), -abs(y1 - y0)
    sx, sy = (1 if x0 < x1 else -1), (1 if y0 < y1 else -1)
    err = dx + dy
    x, y, out = x0, y0, []
    while True:
        out.append((x, y))
        if x == x1 and y == y1:
            return out
        e2 = 2 * err
        if e2 >= dy:
            err += dy
            x += sx
        if e2 <= dx:
            err += dx
            y += sy


def has_tie(x0: int, y0: int, x1: int, y1: int) -> bool:
    """Whether the ideal line passes exactly half-way between two cells at some step."""
    dx, dy = x1 - x0, y1 - y0
    m = max(abs(dx), abs(dy))
    return any((Fraction(t * d, m) % 1) == Fraction(1, 2) for t in range(m + 1) for d in (dx, dy))


def rational_line(x0: int, y0: int, x1: int, y1: int) -> list[tuple[int, int]]:
    """Exact oracle of the documented rule: the ideal point at each step, rounded half up."""
    dx, dy = x1 - x0, y1 - y0
    m = max(abs(dx), abs(dy))
    if m == 0:
        return [(x0, y0)]
    half = Fraction(1, 2)
    return [
        (x0 + math.floor(Fraction(t * dx, m) + half), y0 + math.floor(Fraction(t * dy, m) + half))
        for t in range(m + 1)
    ]


def naive_integrate_scan(logodds, grid, pose, ranges, geometry, params):
    """One beam at a time, one cell at a time: the plain reading of the exercise statement."""
    out = np.array(logodds, dtype=np.float64)
    x, y, theta = (float(v) for v in pose)
    angles = geometry.angles()
    res, ox, oy = grid.resolution, grid.origin_x, grid.origin_y
    c0 = (math.floor((x - ox) / res), math.floor((y - oy) / res))
    usable = params.usable_range
    for i, r in enumerate(float(v) for v in ranges):
        if math.isnan(r) or r == -math.inf or r < geometry.range_min:
            continue  # no information
        if r <= geometry.range_max:  # valid: a hit, unless beyond the usable range
            hit = r <= usable
            dist = r if hit else usable
        else:  # no return: nothing within range_max, trusted up to the usable range
            hit = False
            dist = min(geometry.range_max, usable)
        a = theta + angles[i]
        end = np.array([x + dist * np.cos(a), y + dist * np.sin(a)])
        c1 = (math.floor((end[0] - ox) / res), math.floor((end[1] - oy) / res))
        cells = rational_line(*c0, *c1)
        for j, (cx, cy) in enumerate(cells):
            if 0 <= cx < grid.width and 0 <= cy < grid.height:
                last = j == len(cells) - 1
                out[cy, cx] += params.l_occ if (hit and last) else params.l_free
    return np.clip(out, params.l_min, params.l_max)


def clip_length(p0, p1, cell, origin, res) -> float:
    """Length (m) of the part of segment p0-p1 inside the closed cell square (Liang-Barsky)."""
    lo = np.asarray(origin) + np.asarray(cell) * res
    hi = lo + res
    d = np.asarray(p1) - np.asarray(p0)
    t0, t1 = 0.0, 1.0
    for k in range(2):
        if d[k] == 0:
            if not lo[k] <= p0[k] <= hi[k]:
                return -1.0
            continue
        a, b = (lo[k] - p0[k]) / d[k], (hi[k] - p0[k]) / d[k]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return (t1 - t0) * float(np.hypot(*d)) if t1 >= t0 else -1.0


# --------------------------------------------------------------------------- grids
def test_world_to_cell_floor_semantics_at_negative_coordinates() -> None:
    points = np.array([[-0.01, -0.01], [-0.5, -0.49], [0.0, 0.0], [0.49, -1.0], [-1.0, 0.99]])
    cells = world_to_cell(points, (0.0, 0.0), 0.5)
    assert cells.dtype == np.int64
    expected = [[math.floor(px / 0.5), math.floor(py / 0.5)] for px, py in points]
    assert cells.tolist() == expected == [[-1, -1], [-1, -1], [0, 0], [0, -2], [-2, 1]]


def test_world_to_cell_shapes_and_no_clipping() -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform(-100, 100, size=(4, 5, 2))
    cells = world_to_cell(pts, (-3.0, 7.0), 0.25)
    assert cells.shape == (4, 5, 2)
    for p, c in zip(pts.reshape(-1, 2), cells.reshape(-1, 2), strict=True):
        assert c.tolist() == [math.floor((p[0] + 3.0) / 0.25), math.floor((p[1] - 7.0) / 0.25)]
    assert world_to_cell((1.0, 2.0), (0.0, 0.0), 0.1).shape == (2,)


def test_cell_to_world_world_to_cell_round_trip() -> None:
    rng = np.random.default_rng(1)
    origin, res = (-12.3, 4.56), 0.05
    cells = rng.integers(-1000, 1000, size=(500, 2))
    centres = cell_to_world(cells, origin, res)
    assert centres.dtype == np.float64
    np.testing.assert_allclose(centres, np.asarray(origin) + (cells + 0.5) * res)
    np.testing.assert_array_equal(world_to_cell(centres, origin, res), cells)
    # any point strictly inside a cell maps back to that cell
    inside = cell_to_world(cells, origin, res) + rng.uniform(-0.49, 0.49, size=(500, 2)) * res
    np.testing.assert_array_equal(world_to_cell(inside, origin, res), cells)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: world_to_cell([[0.0, 0.0]], (0.0, 0.0), 0.0), "resolution"),
        (lambda: world_to_cell([[0.0, 0.0]], (0.0, 0.0), -1.0), "resolution"),
        (lambda: world_to_cell([[0.0, 0.0]], (0.0, 0.0), np.nan), "resolution"),
        (lambda: world_to_cell([[np.nan, 0.0]], (0.0, 0.0), 0.1), "points"),
        (lambda: world_to_cell([[np.inf, 0.0]], (0.0, 0.0), 0.1), "points"),
        (lambda: world_to_cell([[0.0, 0.0]], (np.nan, 0.0), 0.1), "origin"),
        (lambda: world_to_cell([[0.0, 0.0, 0.0]], (0.0, 0.0), 0.1), "points"),
        (lambda: cell_to_world([[0, 0]], (0.0, 0.0), 0.0), "resolution"),
        (lambda: cell_to_world([[0, 0]], (0.0,), 0.1), "origin"),
    ],
)
def test_grid_conversions_validate_arguments(call, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        call()


# --------------------------------------------------------------------------- bresenham
def _random_lines(rng: np.random.Generator, n: int, span: int) -> list[tuple[int, int, int, int]]:
    return [tuple(int(v) for v in rng.integers(-span, span + 1, size=4)) for _ in range(n)]


def test_bresenham_matches_classic_loop_without_ties() -> None:
    rng = np.random.default_rng(2)
    compared = 0
    for line in _random_lines(rng, 1500, 40):
        if has_tie(*line):
            continue
        compared += 1
        assert bresenham(*line).tolist() == [list(c) for c in classic_bresenham(*line)], line
    assert compared > 500


def test_bresenham_matches_rational_oracle_including_ties() -> None:
    rng = np.random.default_rng(3)
    ties_by_hand = [(0, 0, 2, 1), (0, 0, -2, 1), (0, 0, 1, -2), (3, 3, -3, 0)]
    lines = [*_random_lines(rng, 800, 30), *ties_by_hand]
    ties = 0
    for line in lines:
        ties += has_tie(*line)
        assert bresenham(*line).tolist() == [list(c) for c in rational_line(*line)], line
    assert ties > 50
    assert bresenham(0, 0, 2, 1).tolist() == [[0, 0], [1, 1], [2, 1]]  # y = 0.5 rounds up
    assert bresenham(0, 0, 2, -1).tolist() == [[0, 0], [1, 0], [2, -1]]  # y = -0.5 rounds up


def test_bresenham_properties() -> None:
    rng = np.random.default_rng(4)
    for x0, y0, x1, y1 in [*_random_lines(rng, 1000, 60), (5, 5, 5, 5), (0, 0, 7, 7)]:
        cells = bresenham(x0, y0, x1, y1)
        assert cells.dtype == np.int64 and cells.ndim == 2 and cells.shape[1] == 2
        assert len(cells) == max(abs(x1 - x0), abs(y1 - y0)) + 1
        assert cells[0].tolist() == [x0, y0] and cells[-1].tolist() == [x1, y1]
        steps = np.diff(cells, axis=0)
        assert np.all(np.abs(steps).max(axis=1) == 1)  # 8-connected unit steps, no repeats
        sign = np.sign([x1 - x0, y1 - y0])
        assert np.all((steps == 0) | (steps == sign))  # monotone towards the end
        major = 0 if abs(x1 - x0) >= abs(y1 - y0) else 1
        assert np.all(steps[:, major] == sign[major])  # one cell per step along the major axis
        # symmetry: the documented tie rule does not depend on the direction of travel
        np.testing.assert_array_equal(bresenham(x1, y1, x0, y0), cells[::-1])


def test_bresenham_accepts_integral_numbers_and_rejects_others() -> None:
    expected = bresenham(0, 0, 3, 1).tolist()
    assert bresenham(np.int32(0), np.int64(0), 3.0, np.float64(1.0)).tolist() == expected
    for bad in (1.5, np.nan, np.inf, "3", None, True):
        with pytest.raises(ValueError, match="x1"):
            bresenham(0, 0, bad, 1)


# --------------------------------------------------------------------------- traversal
def _sampled_cells(p0, p1, origin, res, n=20000) -> list[tuple[int, int]]:
    s = np.linspace(0.0, 1.0, n)
    pts = np.asarray(p0) + s[:, None] * (np.asarray(p1) - np.asarray(p0))
    q = (pts - np.asarray(origin)) / res
    near_border = np.any(np.abs(q - np.round(q)) * res < 1e-9, axis=1)
    cells = np.floor(q[~near_border]).astype(int)
    out: list[tuple[int, int]] = []
    for c in map(tuple, cells.tolist()):
        if not out or out[-1] != c:
            out.append(c)
    return out


def _is_subsequence(short: list, long: list) -> bool:
    it = iter(long)
    return all(any(c == x for x in it) for c in short)


def test_grid_traversal_matches_dense_sampling_and_exact_clip() -> None:
    rng = np.random.default_rng(5)
    origin, res = np.array([-2.0, 1.0]), 0.3
    for _ in range(150):
        p0, p1 = rng.uniform(-6, 6, size=2), rng.uniform(-6, 6, size=2)
        if rng.uniform() < 0.2:
            p1 = p0 + rng.uniform(-0.4, 0.4, size=2)  # short segments too
        cells = grid_traversal(p0, p1, origin, res)
        assert cells.dtype == np.int64
        as_list = [tuple(c) for c in cells.tolist()]
        assert as_list[0] == tuple(world_to_cell(p0, origin, res).tolist())
        assert as_list[-1] == tuple(world_to_cell(p1, origin, res).tolist())
        assert np.all(np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1)  # 4-connected steps
        assert len(set(as_list)) == len(as_list)
        sampled = _sampled_cells(p0, p1, origin, res)
        assert _is_subsequence(sampled, as_list)
        step = float(np.hypot(*(p1 - p0))) / 20000
        for c in as_list:
            length = clip_length(p0, p1, c, origin, res)
            assert length >= -1e-12, (p0, p1, c)  # every cell listed is touched by the segment
            if length > 3 * step:
                assert c in sampled  # every cell crossed for real is listed


def test_grid_traversal_corner_steps_x_first() -> None:
    assert grid_traversal((0.5, 0.5), (1.5, 1.5), (0.0, 0.0), 1.0).tolist() == [
        [0, 0],
        [1, 0],
        [1, 1],
    ]
    assert grid_traversal((1.5, 1.5), (0.5, 0.5), (0.0, 0.0), 1.0).tolist() == [
        [1, 1],
        [0, 1],
        [0, 0],
    ]
    assert grid_traversal((0.5, 0.5), (0.5, 0.5), (0.0, 0.0), 1.0).tolist() == [[0, 0]]


# --------------------------------------------------------------------------- log-odds
def test_logodds_round_trip_and_values() -> None:
    rng = np.random.default_rng(6)
    p = rng.uniform(1e-9, 1 - 1e-9, size=(3, 4, 5))
    lo = prob_to_logodds(p)
    assert lo.shape == p.shape and lo.dtype == np.float64
    np.testing.assert_allclose(lo, np.log(p / (1 - p)), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(logodds_to_prob(lo), p, rtol=1e-9, atol=0)
    assert isinstance(prob_to_logodds(0.5), float) and prob_to_logodds(0.5) == 0.0
    assert isinstance(logodds_to_prob(0.0), float) and logodds_to_prob(0.0) == 0.5


def test_logodds_to_prob_is_stable() -> None:
    with warnings.catch_warnings(), np.errstate(over="raise", invalid="raise", divide="raise"):
        warnings.simplefilter("error")
        out = logodds_to_prob(np.array([-1000.0, -50.0, 0.0, 50.0, 1000.0]))
        assert logodds_to_prob(1000.0) == 1.0 and logodds_to_prob(-1000.0) == 0.0
    assert out[0] == 0.0 and out[-1] == 1.0 and np.all(np.diff(out) >= 0)
    np.testing.assert_allclose(out[1], math.exp(-50.0) / (1 + math.exp(-50.0)), rtol=1e-12)


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.1, 1.5, np.nan, np.inf])
def test_prob_to_logodds_rejects_non_probabilities(bad: float) -> None:
    with pytest.raises(ValueError, match="p must"):
        prob_to_logodds([0.5, bad])


def test_inverse_sensor_model() -> None:
    cells = np.array([[0, 0], [1, 0], [2, 1], [3, 1]])
    np.testing.assert_array_equal(inverse_sensor_model(cells, True, 2.0, -0.5), [-0.5] * 3 + [2.0])
    np.testing.assert_array_equal(inverse_sensor_model(cells, False, 2.0, -0.5), [-0.5] * 4)
    one = inverse_sensor_model(cells[:1], True, 2.0, -0.5)
    assert one.tolist() == [2.0]  # the hit cell is not also free
    empty = inverse_sensor_model(np.empty((0, 2), dtype=np.int64), True, 2.0, -0.5)
    assert empty.shape == (0,) and empty.dtype == np.float64


# --------------------------------------------------------------------------- integrate_scan
GEOMETRY = ScanGeometry(
    angle_min=-math.pi, angle_increment=2 * math.pi / 90, n_beams=90, range_min=0.2, range_max=3.0
)


def _random_ranges(rng: np.random.Generator, n: int) -> np.ndarray:
    r = rng.uniform(0.0, 3.6, size=n)  # some below range_min, some above range_max
    special = rng.uniform(size=n)
    r[special < 0.05] = np.nan
    r[(special >= 0.05) & (special < 0.1)] = np.inf
    r[(special >= 0.1) & (special < 0.13)] = -np.inf
    r[(special >= 0.13) & (special < 0.15)] = GEOMETRY.range_min  # exact limits are valid
    r[(special >= 0.15) & (special < 0.17)] = GEOMETRY.range_max
    return r


@pytest.mark.parametrize("case", ["inside", "border", "corner", "outside", "top-edge"])
def test_integrate_scan_matches_naive_loop(case: str) -> None:
    rng = np.random.default_rng(["inside", "border", "corner", "outside", "top-edge"].index(case))
    grid = GridSpec(resolution=0.1, width=37, height=23, origin_x=-1.3, origin_y=0.4)
    params = MappingParams(l_min=-3.0, l_max=4.0)
    left, right, bottom, top = grid.extent()
    for _ in range(20):
        logodds = rng.uniform(-3.0, 4.0, size=grid.shape)
        if case == "inside":
            xy = rng.uniform([left, bottom], [right, top])
        elif case == "border":
            xy = np.array([left, rng.uniform(bottom, top)])
        elif case == "corner":
            xy = np.array([left, bottom])
        elif case == "top-edge":  # exactly on the top edge: the robot's cell is outside
            xy = np.array([rng.uniform(left, right), top])
        else:
            xy = np.array([right + rng.uniform(0.1, 2.0), rng.uniform(bottom - 1, top + 1)])
        pose = np.array([*xy, rng.uniform(-math.pi, math.pi)])
        ranges = _random_ranges(rng, GEOMETRY.n_beams)
        before = logodds.copy()
        out = integrate_scan(logodds, grid, pose, ranges, GEOMETRY, params)
        np.testing.assert_array_equal(logodds, before)  # the input is not modified
        assert out is not logodds and out.shape == grid.shape and out.dtype == np.float64
        expected = naive_integrate_scan(logodds, grid, pose, ranges, GEOMETRY, params)
        np.testing.assert_allclose(out, expected, rtol=0, atol=1e-9)
        assert out.min() >= params.l_min and out.max() <= params.l_max


def test_integrate_scan_reading_kinds() -> None:
    grid = GridSpec(resolution=1.0, width=10, height=1)
    geo = ScanGeometry(angle_min=0.0, angle_increment=0.0, n_beams=1, range_min=0.5, range_max=4.0)
    p = MappingParams()
    zero = np.zeros(grid.shape)

    def scan(r: float, x: float = 0.5) -> list[float]:
        return integrate_scan(zero, grid, (x, 0.5, 0.0), [r], geo, p)[0].round(4).tolist()

    f, o = round(p.l_free, 4), round(p.l_occ, 4)
    assert scan(2.0) == [f, f, o] + [0.0] * 7  # a hit: free then occupied
    assert scan(np.inf) == [f] * 5 + [0.0] * 5  # no return: free up to range_max, no hit
    assert scan(6.0) == [f] * 5 + [0.0] * 5  # finite above range_max: the same
    assert scan(4.0) == [f] * 4 + [o] + [0.0] * 5  # range_max itself is a valid hit
    for nothing in (np.nan, -np.inf, 0.3, -1.0):
        assert scan(nothing) == [0.0] * 10
    # a hit in the robot's own cell: occupied, not also free
    assert scan(0.6, x=0.2)[:2] == [o, 0.0]


@pytest.mark.parametrize("usable", [0.1, 0.9, 1.7, 2.6, 3.0, 4.5])
def test_integrate_scan_usable_range_matches_naive_loop(usable: float) -> None:
    """Below range_min, between, exactly range_max, beyond it; readings exactly at it too."""
    rng = np.random.default_rng(round(usable * 10))
    grid = GridSpec(resolution=0.1, width=71, height=63, origin_x=-3.4, origin_y=-3.1)
    params = MappingParams(l_min=-3.0, l_max=4.0, usable_range=usable)
    left, right, bottom, top = grid.extent()
    for k in range(20):
        logodds = rng.uniform(-3.0, 4.0, size=grid.shape)
        xy = rng.uniform([left, bottom], [right, top]) if k % 4 else np.array([right + 0.5, 0.0])
        pose = np.array([*xy, rng.uniform(-math.pi, math.pi)])
        ranges = _random_ranges(rng, GEOMETRY.n_beams)
        ranges[rng.uniform(size=ranges.size) < 0.05] = usable  # exactly at it: a hit if valid
        out = integrate_scan(logodds, grid, pose, ranges, GEOMETRY, params)
        expected = naive_integrate_scan(logodds, grid, pose, ranges, GEOMETRY, params)
        np.testing.assert_allclose(out, expected, rtol=0, atol=1e-9)


def test_integrate_scan_usable_range_reading_kinds() -> None:
    grid = GridSpec(resolution=1.0, width=10, height=1)
    geo = ScanGeometry(angle_min=0.0, angle_increment=0.0, n_beams=1, range_min=0.5, range_max=6.0)
    zero = np.zeros(grid.shape)
    f, o = round(MappingParams().l_free, 4), round(MappingParams().l_occ, 4)

    def scan(r: float, usable: float) -> list[float]:
        p = MappingParams(usable_range=usable)
        return integrate_scan(zero, grid, (0.5, 0.5, 0.0), [r], geo, p)[0].round(4).tolist()

    assert scan(2.0, 3.0) == [f, f, o] + [0.0] * 7  # within the usable range: a hit
    assert scan(3.0, 3.0) == [f, f, f, o] + [0.0] * 6  # exactly at it: a hit
    assert scan(5.0, 3.0) == [f] * 4 + [0.0] * 6  # beyond it: free up to 3 m, last cell too
    assert scan(np.inf, 3.0) == [f] * 4 + [0.0] * 6  # no return: free up to 3 m
    assert scan(8.0, 3.0) == [f] * 4 + [0.0] * 6  # finite above range_max: the same
    assert scan(np.inf, 7.5) == [f] * 7 + [0.0] * 3  # beyond range_max: up to range_max only
    assert scan(5.0, 0.2) == [f] + [0.0] * 9  # shorter than range_min: the robot's cell
    for nothing in (np.nan, -np.inf, 0.3):
        assert scan(nothing, 3.0) == [0.0] * 10


def test_a_usable_range_beyond_every_reading_changes_nothing() -> None:
    """usable_range >= range_max gives the default's map bit for bit (build_map too)."""
    log = load_log(LOGS_DIR / "lab_room_lidar.npz")
    grid = GridSpec(resolution=0.05, width=180, height=150, origin_x=-3.0, origin_y=-2.0)
    rmax = log.scan_geometry.range_max
    default = build_map(log, grid, MappingParams())
    for usable in (rmax, rmax + 1e-9, 1e6, math.inf):
        params = MappingParams(usable_range=usable)
        np.testing.assert_array_equal(build_map(log, grid, params), default)
    assert MappingParams(usable_range=math.inf) == MappingParams()


def test_integrate_scan_sums_beams_and_clamps() -> None:
    grid = GridSpec(resolution=1.0, width=5, height=5)
    geo = ScanGeometry(angle_min=0.0, angle_increment=0.001, n_beams=3, range_min=0.1, range_max=9)
    p = MappingParams(l_min=-1.0, l_max=5.0)
    out = integrate_scan(np.zeros(grid.shape), grid, (0.5, 2.5, 0.0), [3.0] * 3, geo, p)
    assert out[2, 3] == pytest.approx(min(3 * p.l_occ, 5.0))
    assert out[2, 1] == pytest.approx(max(3 * p.l_free, -1.0))
    assert out[2, 4] == 0.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"ranges": np.ones(89)}, "n_beams = 90"),
        ({"pose": np.array([np.nan, 0.0, 0.0])}, "pose"),
        ({"pose": np.array([0.0, 0.0])}, "pose"),
        ({"logodds": np.zeros((23, 36))}, r"shape \(23, 37\)"),
    ],
)
def test_integrate_scan_errors(kwargs: dict, message: str) -> None:
    grid = GridSpec(resolution=0.1, width=37, height=23)
    args = {
        "logodds": np.zeros(grid.shape),
        "grid": grid,
        "pose": np.array([1.0, 1.0, 0.0]),
        "ranges": np.ones(90),
        "geometry": GEOMETRY,
        "params": MappingParams(),
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        integrate_scan(**args)


# --------------------------------------------------------------------------- build_map
def test_build_map_equals_sequential_integrate_scan() -> None:
    log = load_log(LOGS_DIR / "lab_room_lidar.npz")
    grid = GridSpec(resolution=0.1, width=60, height=70, origin_x=-3.0, origin_y=-2.0)
    params = MappingParams()
    short = RunLog(
        **{f.name: getattr(log, f.name) for f in dataclasses.fields(RunLog)}
    )  # a copy, then only its first 40 scans
    short = dataclasses.replace(
        short,
        scan_t=log.scan_t[:40],
        scan_ranges=log.scan_ranges[:40],
        scan_pose=log.scan_pose[:40],
        scan_odom_pose=log.scan_odom_pose[:40],
    )
    for stride in (1, 7):
        g = log.scan_geometry
        geometry = dataclasses.replace(
            g, angle_increment=g.angle_increment * stride, n_beams=len(range(0, g.n_beams, stride))
        )
        expected = np.full(grid.shape, params.l_prior)
        for pose, ranges in zip(short.scan_pose, short.scan_ranges, strict=True):
            expected = integrate_scan(expected, grid, pose, ranges[::stride], geometry, params)
        out = build_map(short, grid, params, beam_stride=stride)
        np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)


def test_build_map_errors() -> None:
    log = load_log(LOGS_DIR / "lab_room_lidar.npz")
    grid = GridSpec(resolution=0.5, width=10, height=10)
    for stride in (0, -1, 1.5, "2", True):
        with pytest.raises(ValueError, match="beam_stride"):
            build_map(log, grid, MappingParams(), beam_stride=stride)
    with pytest.raises(ValueError, match="no scans"):
        build_map(RunLog(name="empty", source="test"), grid, MappingParams())


# --------------------------------------------------------------------------- map quality
@pytest.mark.parametrize("run", SHIPPED_RUNS)
def test_map_quality_against_ground_truth(run: str) -> None:
    """The reference map agrees with the world's ground truth on >= 95 % of observed cells.

    Map: ``build_map`` of the whole run with ``MappingParams()`` (every beam) on a 0.05 m grid
    covering the world. Observed cells: log-odds moved from the prior. A cell agrees when it is
    thresholded occupied (p > 0.65) and truly occupied, or thresholded free (p < 0.35) and truly
    free; an uncertain observed cell counts as a disagreement. Truth: the strict
    ``occupancy_raster(world, grid)`` in its default ``"area"`` mode (a cell is occupied when a
    solid overlaps it at all), movable boxes at their final positions, **not** dilated and not in
    ``"center"`` mode. Measured when written (cells agreeing / observed): lab_room_fast 0.992,
    lab_room_kinect 0.986, lab_room_lidar 0.993, office_lidar 0.988, office_wall_follow 0.990,
    warehouse_lidar 0.973. Most disagreements are cells mapped occupied just beside a wall or
    box rather than on it (range noise: 0.01 m for the lidar, growing with range for the Kinect;
    moved boxes): counting a mapped-occupied cell as right when the truth dilated by one cell is
    occupied would lift every run to >= 0.99, but this test does not do that.
    """
    log = load_log(LOGS_DIR / f"{run}.npz")
    world = load_world(log.metadata["world"])
    grid = GridSpec.covering(*world.bounds, resolution=0.05)
    params = MappingParams()
    logodds = build_map(log, grid, params)
    prob = logodds_to_prob(logodds)
    observed = logodds != params.l_prior
    boxes = [np.asarray(b, dtype=np.float64) for b in log.metadata["final_box_polygons"]]
    truth = occupancy_raster(world, grid, movable_polygons=boxes)
    agree = ((prob > 0.65) & truth) | ((prob < 0.35) & ~truth)
    share = agree[observed].mean()
    assert observed.sum() > 5000, f"{run}: only {observed.sum()} cells observed"
    assert share >= 0.95, f"{run}: {share:.4f} of {observed.sum()} observed cells agree"
    # and the walls the robot saw are mapped occupied, not just the free space
    seen_walls = truth & observed
    assert (prob[seen_walls] > 0.65).mean() > 0.5, f"{run}: seen walls not occupied"


def test_intel_map_has_thin_connected_walls() -> None:
    """The Intel Research Lab map at 0.05 m: thin walls in long connected runs.

    The log is mapped as read (``read_carmen`` defaults: range_max 80 m, so its 81.83 m "no
    return" readings trace free space for 80 m, through the windows). Measured when written:
    17243 occupied cells (p > 0.65); 98.0 % of them have an occupied 8-neighbour; the
    distance transform (distance to the nearest non-occupied cell) is 1 cell at the 90th
    percentile, at most 2 cells for 99.9 %; 8-connected components of at least 20 cells (1 m
    of wall) hold 88.9 % of the occupied cells. The *largest* single component holds only 7.9 %
    (1362 cells, about 68 m of wall): open doors and corridor junctions cut the building's
    walls into many pieces, so the test asks for a long largest run (>= 1000 cells) rather than
    a majority share.
    """
    from labkit.world.carmen import read_carmen

    log = read_carmen(INTEL_LOG)
    xy = log.scan_pose[:, :2]
    pad = 10.0
    grid = GridSpec.covering(*(xy.min(axis=0) - pad), *(xy.max(axis=0) + pad), resolution=0.05)
    occupied = logodds_to_prob(build_map(log, grid, MappingParams())) > 0.65
    n_occupied = int(occupied.sum())
    assert n_occupied > 10000
    neighbours = ndimage.convolve(occupied.astype(int), np.ones((3, 3), int), mode="constant")
    with_neighbour = ((neighbours - 1)[occupied] > 0).mean()
    assert with_neighbour >= 0.95, f"{with_neighbour:.3f} of occupied cells have a neighbour"
    depth = ndimage.distance_transform_edt(occupied)[occupied]
    assert np.percentile(depth, 90) <= 2.0, "walls thicker than about 2 cells"
    assert (depth <= 2.0).mean() >= 0.99
    labels, _ = ndimage.label(occupied, structure=np.ones((3, 3)))
    sizes = np.bincount(labels.ravel())[1:]
    long_runs = sizes[sizes >= 20].sum() / n_occupied
    assert long_runs >= 0.8, f"only {long_runs:.3f} of occupied cells in runs of >= 1 m"
    assert sizes.max() >= 1000, f"largest wall run only {sizes.max()} cells"


def test_intel_map_with_a_usable_range_touches_nothing_beyond_it() -> None:
    """On the Intel log, a usable range of 15 m leaves every cell beyond it unchanged.

    No cell farther than 15 m from every scan pose changes (plus two cells: a Bresenham cell lies
    within half a cell of the beam, and the beam starts from the robot's cell, not its position);
    without it, thousands do (the no-return readings traced to 80 m).
    """
    from scipy.spatial import cKDTree

    from labkit.world.carmen import read_carmen

    log = read_carmen(INTEL_LOG)
    xy = log.scan_pose[:, :2]
    grid = GridSpec.covering(*(xy.min(axis=0) - 20), *(xy.max(axis=0) + 20), resolution=0.05)
    tree = cKDTree(xy)
    iy, ix = np.indices(grid.shape)
    centres = np.column_stack(
        [grid.origin_x + (ix.ravel() + 0.5) * 0.05, grid.origin_y + (iy.ravel() + 0.5) * 0.05]
    )
    distance = tree.query(centres)[0].reshape(grid.shape)
    usable = 15.0
    limit = usable + 2 * grid.resolution
    touched = build_map(log, grid, MappingParams(usable_range=usable)) != 0.0
    assert touched.sum() > 100_000
    assert distance[touched].max() <= limit, f"a cell {distance[touched].max():.2f} m away"
    touched_default = build_map(log, grid, MappingParams()) != 0.0
    assert (distance[touched_default] > limit).sum() > 10_000
