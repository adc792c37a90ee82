"""Tests for labkit.world.geometry against independent oracles.

Oracles used here:
- areas: scipy.spatial.ConvexHull volume and fan triangulations from a kernel point;
- polygon overlap: the Minkowski difference A - B, built as the ConvexHull of every pairwise
  vertex difference. The polygons overlap by depth d > 0 exactly when the origin lies inside it
  at distance d from its boundary, and they are separated by distance d when the origin lies
  outside at distance d. Only cases with |d| > 1e-3 are asserted (no rounding ambiguity);
- circle/polygon overlap: matplotlib.path.Path.contains_point plus point-segment distances;
- wall pieces and boxes: plain vector arithmetic on the corners.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st
from matplotlib.path import Path
from scipy.spatial import ConvexHull, QhullError

from labkit.world.geometry import (
    box_corners,
    circle_polygon_overlap,
    circles_overlap,
    ensure_ccw,
    is_convex,
    polygon_area,
    polygon_edges,
    polygons_overlap,
    wall_pieces,
)

CLEAR = 1e-3  # only assert where the oracle is at least this far from the touching case
SETTINGS = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)


# ----------------------------------------------------------------------------- oracle helpers
def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    denom = float(ab @ ab)
    t = 0.0 if denom == 0.0 else min(max(float((p - a) @ ab) / denom, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def boundary_distance(p: np.ndarray, poly: np.ndarray) -> float:
    """Distance from a point to the boundary of any polygon (edge by edge)."""
    k = len(poly)
    return min(point_segment_distance(p, poly[i], poly[(i + 1) % k]) for i in range(k))


def minkowski_signed_depth(a: np.ndarray, b: np.ndarray) -> float:
    """> 0: penetration depth of two convex polygons; < 0: minus their separation distance."""
    diff = (a[:, None, :] - b[None, :, :]).reshape(-1, 2)
    hull = ConvexHull(diff)
    offsets = hull.equations[:, 2]  # unit normal . x + offset <= 0 inside
    if np.all(offsets < 0):
        return float(np.min(-offsets))
    return -boundary_distance(np.zeros(2), diff[hull.vertices])


def fan_area(poly: np.ndarray, kernel: np.ndarray) -> float:
    """Signed area as a fan of triangles from a point that sees every vertex."""
    total = 0.0
    k = len(poly)
    for i in range(k):
        u = poly[i] - kernel
        v = poly[(i + 1) % k] - kernel
        total += 0.5 * (u[0] * v[1] - u[1] * v[0])
    return total


# ----------------------------------------------------------------------------- strategies
unit = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)


@st.composite
def convex_polygons(draw, max_scale: float = 3.0) -> np.ndarray:
    """Counter-clockwise convex polygons: convex hulls of random points, scaled and moved."""
    pts = np.array(draw(st.lists(st.tuples(unit, unit), min_size=3, max_size=12)), dtype=float)
    try:
        hull = ConvexHull(pts)
    except QhullError:
        assume(False)
    v = pts[hull.vertices]  # 2-D hulls list their vertices counter-clockwise
    assume(hull.volume > 0.05)
    e1 = np.roll(v, -1, axis=0) - v
    e2 = np.roll(v, -2, axis=0) - np.roll(v, -1, axis=0)
    assume(np.min(np.hypot(*e1.T)) > 1e-2)
    assume(np.min(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) > 1e-4)  # no near-collinear vertex
    scale = draw(st.floats(0.05, max_scale))
    shift = np.array([draw(st.floats(-5, 5)), draw(st.floats(-5, 5))])
    return v * scale + shift


# ----------------------------------------------------------------------------- polygon_area
@SETTINGS
@given(poly=convex_polygons())
def test_polygon_area_matches_convex_hull_volume(poly):
    expected = ConvexHull(poly).volume
    assert polygon_area(poly) == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert polygon_area(poly[::-1]) == pytest.approx(-expected, rel=1e-9, abs=1e-12)
    # start vertex does not matter
    assert polygon_area(np.roll(poly, 2, axis=0)) == pytest.approx(expected, rel=1e-9)


@SETTINGS
@given(
    n=st.integers(3, 14),
    seed=st.integers(0, 2**32 - 1),
    center=st.tuples(st.floats(-10, 10), st.floats(-10, 10)),
)
def test_polygon_area_of_star_shaped_concave_polygons_matches_fan_triangulation(n, seed, center):
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    assume(np.min(np.diff(np.r_[angles, angles[0] + 2 * np.pi])) > 0.05)
    assume(np.max(np.diff(np.r_[angles, angles[0] + 2 * np.pi])) < np.pi - 0.05)
    radii = rng.uniform(0.2, 3.0, n)
    c = np.array(center)
    poly = c + np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    expected = fan_area(poly, c)  # every vertex is seen from c: fan from c
    assert expected > 0
    assert polygon_area(poly) == pytest.approx(expected, rel=1e-9)


def test_polygon_area_known_shapes():
    assert polygon_area([[0, 0], [3, 0], [3, 1], [0, 1]]) == pytest.approx(3.0)
    # L shape: 2x2 square minus a 1x1 corner
    assert polygon_area([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]) == pytest.approx(3.0)
    assert polygon_area([[0, 0], [1, 1], [0, 1]][::-1]) == pytest.approx(-0.5)
    assert polygon_area([[0, 0], [1, 1], [2, 2]]) == pytest.approx(0.0)


@SETTINGS
@given(poly=convex_polygons(), flip=st.booleans(), roll=st.integers(0, 11))
def test_ensure_ccw_keeps_the_polygon_and_makes_it_counter_clockwise(poly, flip, roll):
    given_poly = np.roll(poly[::-1] if flip else poly, roll % len(poly), axis=0)
    out = ensure_ccw(given_poly)
    assert out.shape == given_poly.shape
    assert polygon_area(out) > 0
    # the same cyclic sequence of vertices, possibly reversed
    expected = given_poly[::-1] if flip else given_poly
    np.testing.assert_array_equal(out, expected)
    assert out is not given_poly


# ----------------------------------------------------------------------------- is_convex
@SETTINGS
@given(poly=convex_polygons())
def test_is_convex_accepts_convex_hulls_in_both_windings(poly):
    assert is_convex(poly)
    assert is_convex(poly[::-1])


@SETTINGS
@given(poly=convex_polygons(), edge=st.integers(0, 11), push=st.floats(0.05, 0.9))
def test_is_convex_rejects_collinear_and_dented_vertices(poly, edge, push):
    k = len(poly)
    i = edge % k
    mid = 0.5 * (poly[i] + poly[(i + 1) % k])
    collinear = np.insert(poly, i + 1, mid, axis=0)
    assert not is_convex(collinear)
    # pull the midpoint towards the centroid: a reflex vertex, still a simple polygon
    centroid = poly.mean(axis=0)
    dented = np.insert(poly, i + 1, mid + push * (centroid - mid), axis=0)
    assert Path(poly).contains_point(dented[i + 1])  # the dent is inside, the polygon simple
    assert not is_convex(dented)
    assert not is_convex(dented[::-1])


@pytest.mark.parametrize(
    ("name", "points", "expected"),
    [
        ("square", [[0, 0], [1, 0], [1, 1], [0, 1]], True),
        ("square clockwise", [[0, 0], [0, 1], [1, 1], [1, 0]], True),
        ("triangle", [[0, 0], [4, 0], [1, 3]], True),
        ("tiny triangle", [[0, 0], [1e-3, 0], [0, 1e-3]], True),
        ("hexagon", [[math.cos(a), math.sin(a)] for a in np.arange(6) * np.pi / 3], True),
        ("dart", [[0, 0], [2, 0], [1, 0.2], [1, 1]], False),
        ("L shape", [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], False),
        (
            "pentagram",
            [[math.cos(a), math.sin(a)] for a in np.pi / 2 + np.arange(5) * 4 * np.pi / 5],
            False,
        ),
        ("pentagram traced twice", None, False),
        ("bowtie", [[0, 0], [1, 1], [1, 0], [0, 1]], False),
        ("collinear middle vertex", [[0, 0], [1, 0], [2, 0], [2, 1], [0, 1]], False),
        ("all collinear", [[0, 0], [1, 1], [2, 2]], False),
        ("duplicate vertex", [[0, 0], [1, 0], [1, 0], [1, 1], [0, 1]], False),
        ("closing point repeated", [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], False),
        ("square traced twice", [[0, 0], [1, 0], [1, 1], [0, 1]] * 2, False),
        ("two points", [[0, 0], [1, 0]], False),
        ("one point", [[0, 0]], False),
    ],
)
def test_is_convex_known_cases(name, points, expected):
    if points is None:
        star = [[math.cos(a), math.sin(a)] for a in np.pi / 2 + np.arange(5) * 4 * np.pi / 5]
        points = star * 2
    assert is_convex(points) is expected, name


# ----------------------------------------------------------------------------- box_corners
@SETTINGS
@given(
    center=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
    size=st.tuples(st.floats(0.01, 20), st.floats(0.01, 20)),
    angle=st.floats(-10, 10),
)
def test_box_corners_keep_centre_sides_and_rotation(center, size, angle):
    c = box_corners(center, size, angle)
    w, h = size
    assert c.shape == (4, 2)
    np.testing.assert_allclose(c.mean(axis=0), center, atol=1e-9)
    side_x = c[1] - c[0]
    side_y = c[3] - c[0]
    # the box's own x axis is rotated by angle, counter-clockwise
    np.testing.assert_allclose(side_x, w * np.array([math.cos(angle), math.sin(angle)]), atol=1e-9)
    np.testing.assert_allclose(side_y, h * np.array([-math.sin(angle), math.cos(angle)]), atol=1e-9)
    np.testing.assert_allclose(c[2] - c[1], side_y, atol=1e-9)
    np.testing.assert_allclose(c[3] - c[2], -side_x, atol=1e-9)
    assert polygon_area(c) == pytest.approx(w * h, rel=1e-9)  # counter-clockwise
    np.testing.assert_allclose(box_corners(center, size, angle + 2 * np.pi), c, atol=1e-9)


def test_box_corners_known_rotation():
    c = box_corners([1.0, -2.0], [2.0, 1.0], np.pi / 2)
    # a quarter turn swaps the extents: 1 m wide along x, 2 m tall along y
    np.testing.assert_allclose(c.min(axis=0), [0.5, -3.0], atol=1e-12)
    np.testing.assert_allclose(c.max(axis=0), [1.5, -1.0], atol=1e-12)
    np.testing.assert_allclose(c[0], [1.5, -3.0], atol=1e-12)


# ----------------------------------------------------------------------------- wall_pieces
@st.composite
def polylines(draw):
    n = draw(st.integers(2, 6))
    pts = np.array(
        [(draw(st.floats(-5, 5)), draw(st.floats(-5, 5))) for _ in range(n)], dtype=float
    )
    closed = draw(st.booleans()) and n >= 3
    loop = np.vstack([pts, pts[:1]]) if closed else pts
    assume(np.min(np.hypot(*np.diff(loop, axis=0).T)) > 1e-2)
    return pts, closed


@SETTINGS
@given(line=polylines(), thickness=st.floats(0.01, 0.5))
def test_wall_pieces_are_centred_rectangles_with_square_caps(line, thickness):
    pts, closed = line
    pieces = wall_pieces(pts, thickness, closed)
    loop = np.vstack([pts, pts[:1]]) if closed else pts
    assert len(pieces) == len(loop) - 1
    for piece, a, b in zip(pieces, loop[:-1], loop[1:], strict=True):
        length = float(np.linalg.norm(b - a))
        u = (b - a) / length
        n = np.array([-u[1], u[0]])
        assert piece.shape == (4, 2)
        np.testing.assert_allclose(piece.mean(axis=0), 0.5 * (a + b), atol=1e-9)
        sides = np.roll(piece, -1, axis=0) - piece
        lengths = np.hypot(*sides.T)
        np.testing.assert_allclose(
            lengths, [length + thickness, thickness, length + thickness, thickness], rtol=1e-9
        )
        # right angles, long side parallel to the segment
        assert abs(sides[0] @ sides[1]) < 1e-9 * (length + thickness)
        assert abs(sides[0][0] * u[1] - sides[0][1] * u[0]) < 1e-9 * (length + thickness)
        assert polygon_area(piece) == pytest.approx((length + thickness) * thickness, rel=1e-9)
        # projections on the segment axis and its normal: caps t/2 beyond a and b, half width t/2
        along = (piece - a) @ u
        across = (piece - a) @ n
        np.testing.assert_allclose(
            [along.min(), along.max()], [-thickness / 2, length + thickness / 2], atol=1e-9
        )
        np.testing.assert_allclose(
            [across.min(), across.max()], [-thickness / 2, thickness / 2], atol=1e-9
        )


def test_wall_pieces_known_segment_and_closed_square():
    (piece,) = wall_pieces([[0, 0], [2, 0]], 0.2)
    np.testing.assert_allclose(piece.min(axis=0), [-0.1, -0.1], atol=1e-12)
    np.testing.assert_allclose(piece.max(axis=0), [2.1, 0.1], atol=1e-12)
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    assert len(wall_pieces(square, 0.1)) == 3
    closed = wall_pieces(square, 0.1, closed=True)
    assert len(closed) == 4
    # the closing piece runs from (0, 1) back to (0, 0)
    np.testing.assert_allclose(closed[3].min(axis=0), [-0.05, -0.05], atol=1e-12)
    np.testing.assert_allclose(closed[3].max(axis=0), [0.05, 1.05], atol=1e-12)
    # corners close: each corner point of the square is inside both pieces that meet there
    for i in range(4):
        outer = np.array(square[i], dtype=float)
        corner = outer + 0.04 * np.sign(outer - 0.5)  # just outside the corner, diagonally
        assert Path(closed[i]).contains_point(corner)
        assert Path(closed[i - 1]).contains_point(corner)


# ----------------------------------------------------------------------------- polygon_edges
@SETTINGS
@given(polys=st.lists(convex_polygons(), min_size=0, max_size=4))
def test_polygon_edges_lists_every_edge_once(polys):
    edges = polygon_edges(polys)
    assert edges.shape == (sum(len(p) for p in polys), 4)
    row = 0
    for p in polys:
        for i in range(len(p)):
            np.testing.assert_array_equal(edges[row, :2], p[i])
            np.testing.assert_array_equal(edges[row, 2:], p[(i + 1) % len(p)])
            row += 1


# ----------------------------------------------------------------------------- polygons_overlap
@SETTINGS
@given(
    a=convex_polygons(),
    b=convex_polygons(),
    offset=st.tuples(st.floats(-4, 4), st.floats(-4, 4)),
    flip=st.booleans(),
)
def test_polygons_overlap_matches_minkowski_oracle(a, b, offset, flip):
    # bring b next to a so that both outcomes are common
    b = b - b.mean(axis=0) + a.mean(axis=0) + np.array(offset)
    if flip:
        b = b[::-1]
    depth = minkowski_signed_depth(a, b)
    note(f"signed depth {depth}")
    assume(abs(depth) > CLEAR)
    assert polygons_overlap(a, b) is (depth > 0)
    assert polygons_overlap(b, a) is (depth > 0)


@SETTINGS
@given(
    a=convex_polygons(),
    b=convex_polygons(),
    offset=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    tol=st.floats(0.0, 0.5),
)
def test_polygons_overlap_tolerance_is_a_depth_in_metres(a, b, offset, tol):
    b = b - b.mean(axis=0) + a.mean(axis=0) + np.array(offset)
    depth = minkowski_signed_depth(a, b)
    assume(abs(depth - tol) > CLEAR)
    assert polygons_overlap(a, b, tol=tol) is (depth > tol)


def test_minkowski_oracle_agrees_with_dense_sampling():
    """Sanity check of the oracle itself on clear cases: common sample points iff overlap."""
    rng = np.random.default_rng(7)
    xs = np.linspace(-3, 3, 301)
    grid = np.stack(np.meshgrid(xs, xs), axis=-1).reshape(-1, 2)
    checked = 0
    for _ in range(40):
        a = ConvexHull(rng.uniform(-1, 1, (6, 2)))
        b = ConvexHull(rng.uniform(-1, 1, (6, 2)))
        pa = a.points[a.vertices]
        pb = b.points[b.vertices] + rng.uniform(-1.5, 1.5, 2)
        depth = minkowski_signed_depth(pa, pb)
        if abs(depth) < 0.05:
            continue
        common = Path(pa).contains_points(grid) & Path(pb).contains_points(grid)
        assert bool(common.any()) is (depth > 0)
        checked += 1
    assert checked > 20


def test_polygons_overlap_touching_contained_and_tolerance():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert not polygons_overlap(sq, sq + np.array([1.0, 0.0]))  # shared edge
    assert not polygons_overlap(sq, sq + np.array([1.0, 1.0]))  # shared corner
    assert not polygons_overlap(sq, sq + np.array([1.5, 0.0]))
    assert polygons_overlap(sq, sq + np.array([0.99, 0.0]))
    assert polygons_overlap(sq, 0.25 + 0.5 * sq)  # contained
    assert polygons_overlap(0.25 + 0.5 * sq, sq)
    assert polygons_overlap(sq, sq)
    assert polygons_overlap(sq, sq + np.array([0.99, 0.0]), tol=0.005)
    assert not polygons_overlap(sq, sq + np.array([0.99, 0.0]), tol=0.02)
    # a triangle whose tip pokes 0.1 m into the square
    tri = np.array([[1.2, 0.5], [2.0, -0.5], [2.0, 1.5]])
    assert not polygons_overlap(sq, tri)
    assert polygons_overlap(sq, tri - [0.3, 0.0])
    # separated only along a diagonal axis (bounding boxes overlap)
    t1 = np.array([[0, 0], [2, 0], [0, 2]], dtype=float)
    t2 = np.array([[2, 2], [1.1, 2], [2, 1.1]], dtype=float)
    assert not polygons_overlap(t1, t2)
    assert polygons_overlap(t1, t2 - 0.6)


# ----------------------------------------------------------------------------- circles
def circle_polygon_signed_depth(center: np.ndarray, r: float, poly: np.ndarray) -> float:
    """R + d when the centre is inside (d its distance to the boundary), r - d outside."""
    d = boundary_distance(center, poly)
    inside = Path(poly).contains_point(center)
    return r + d if inside else r - d


@SETTINGS
@given(
    poly=convex_polygons(),
    offset=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    r=st.floats(0.01, 1.5),
    flip=st.booleans(),
)
def test_circle_polygon_overlap_matches_distance_oracle(poly, offset, r, flip):
    center = poly.mean(axis=0) + np.array(offset)
    depth = circle_polygon_signed_depth(center, r, poly)
    assume(abs(depth) > CLEAR)
    shape = poly[::-1] if flip else poly
    assert bool(circle_polygon_overlap([*center, r], shape)) is (depth > 0)


@SETTINGS
@given(
    poly=convex_polygons(),
    offset=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    r=st.floats(0.01, 1.5),
    tol=st.floats(0.0, 0.3),
)
def test_circle_polygon_overlap_tolerance_outside(poly, offset, r, tol):
    center = poly.mean(axis=0) + np.array(offset)
    assume(not Path(poly).contains_point(center))
    depth = circle_polygon_signed_depth(center, r, poly)
    assume(abs(depth - tol) > CLEAR)
    assert bool(circle_polygon_overlap([*center, r], poly, tol=tol)) is (depth > tol)


def test_circle_polygon_overlap_known_cases():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert circle_polygon_overlap([0.5, 0.5, 0.1], sq)  # inside
    assert circle_polygon_overlap([0.5, 0.5, 5.0], sq)  # polygon inside the circle
    assert not circle_polygon_overlap([1.5, 0.5, 0.5], sq)  # tangent to an edge
    assert not circle_polygon_overlap([2.0, 2.0, math.sqrt(2) - 1e-6], sq)  # near a corner
    assert circle_polygon_overlap([2.0, 2.0, math.sqrt(2) + 1e-3], sq)
    # in the corner region the distance is to the vertex, not to the edge lines
    assert not circle_polygon_overlap([1.3, 1.3, 0.35], sq)


def test_overlap_predicates_return_python_bool():
    """The predicates promise bool (circle_polygon_overlap once returned numpy.bool_)."""
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert type(polygons_overlap(sq, sq)) is bool
    assert type(circles_overlap([0, 0, 1], [0.5, 0, 1])) is bool
    assert type(circle_polygon_overlap([0.5, 0.5, 0.1], sq)) is bool
    assert type(circle_polygon_overlap([5.0, 5.0, 0.1], sq)) is bool


@SETTINGS
@given(
    a=st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(0.01, 3)),
    b=st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(0.01, 3)),
)
def test_circles_overlap_matches_centre_distance(a, b):
    depth = a[2] + b[2] - math.dist(a[:2], b[:2])
    assume(abs(depth) > CLEAR)
    assert circles_overlap(a, b) is (depth > 0)
    assert circles_overlap(b, a) is (depth > 0)
