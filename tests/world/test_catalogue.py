"""Tests for labkit.world.catalogue and the worlds it ships: names, files and promises.

The shipped worlds are checked against what labkit/data/worlds/README.md and the issue promise,
using independent oracles: scipy.spatial.ConvexHull half-planes for "deep inside a polygon", plain
distances for circles, and occupancy_raster + scipy.ndimage.label for connectivity.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial import ConvexHull
from world_shapes import (
    bbox,
    deep_inside_circle,
    deep_inside_polygon,
    point_polygon_distance,
    solids_of,
)

from labkit.data import WORLDS_DIR
from labkit.grid import GridSpec, seed_lab_grid
from labkit.world.catalogue import available_worlds, world_path
from labkit.world.raster import occupancy_raster
from labkit.world.worlds import (
    BoxObstacle,
    CircleObstacle,
    PolygonObstacle,
    World,
    load_world,
)

ROBOT_RADIUS = 0.177  # the robot radius documented in labkit/data/worlds/README.md


SHIPPED = ["lab_room", "office", "warehouse"]


# ----------------------------------------------------------------------------- oracle helpers
def start_component(world: World, resolution: float, inflate: float = 0.0):
    """Free cells connected to the start (4-connectivity), optionally inflated obstacles."""
    grid = GridSpec.covering(*world.bounds, resolution=resolution)
    occ = occupancy_raster(world, grid, mode="area")
    if inflate > 0:
        n = math.ceil(inflate / resolution)
        yy, xx = np.mgrid[-n : n + 1, -n : n + 1]
        disk = (xx * xx + yy * yy) * resolution**2 <= inflate**2 + 1e-12
        occ = ndimage.binary_dilation(occ, structure=disk)
    labels, _ = ndimage.label(~occ)
    ix = math.floor((world.start_pose[0] - grid.origin_x) / resolution)
    iy = math.floor((world.start_pose[1] - grid.origin_y) / resolution)
    assert labels[iy, ix] != 0, "the start cell itself is occupied"
    return grid, occ, labels, labels == labels[iy, ix]


# ----------------------------------------------------------------------------- shipped worlds
def test_available_worlds_lists_the_shipped_files():
    names = available_worlds()
    assert set(SHIPPED) <= set(names)
    assert names == sorted(names)
    readme = (WORLDS_DIR / "README.md").read_text()
    for name in names:
        assert f"`{name}`" in readme, (
            f"world {name} is not documented in labkit/data/worlds/README.md"
        )


@pytest.mark.parametrize("name", available_worlds())
def test_every_shipped_world_loads_and_is_consistent(name):
    w = load_world(name)
    assert isinstance(w, World)
    assert w.name == name
    assert w.description
    assert w.origin.shape == (2,) and w.size.shape == (2,) and np.all(w.size > 0)
    assert w.start_pose.shape == (3,)
    assert -math.pi <= w.start_pose[2] < math.pi
    x0, y0, x1, y1 = w.bounds
    assert (x1 - x0, y1 - y0) == pytest.approx(tuple(w.size))
    for label, kind, geom in solids_of(w):
        bx0, by0, bx1, by1 = bbox(kind, geom)
        assert x0 - 1e-9 <= bx0 and bx1 <= x1 + 1e-9, label
        assert y0 - 1e-9 <= by0 and by1 <= y1 + 1e-9, label
        if kind == "poly":
            hull = ConvexHull(geom)
            assert len(hull.vertices) == len(geom), f"{label} is not strictly convex"
            x, y = geom[:, 0], geom[:, 1]
            signed = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
            assert signed == pytest.approx(hull.volume), f"{label} is not counter-clockwise"
    # the robot at its start pose is clear of every solid
    p = w.start_pose[:2]
    assert x0 + ROBOT_RADIUS <= p[0] <= x1 - ROBOT_RADIUS
    assert y0 + ROBOT_RADIUS <= p[1] <= y1 - ROBOT_RADIUS
    for label, kind, geom in solids_of(w):
        if kind == "circle":
            clearance = math.dist(p, geom[:2]) - geom[2]
        else:
            clearance = point_polygon_distance(p, geom)
        assert clearance >= ROBOT_RADIUS, f"start pose within the robot radius of {label}"
    # the derived views agree with the parsed fields
    n_polys = sum(len(wall.polygons()) for wall in w.walls) + sum(
        not isinstance(o, CircleObstacle) for o in w.obstacles
    )
    assert len(w.static_polygons) == n_polys
    assert w.static_circles.shape == (sum(isinstance(o, CircleObstacle) for o in w.obstacles), 3)
    assert w.static_segments.shape == (sum(len(q) for q in w.static_polygons), 4)
    assert len(w.movable_polygons()) == len(w.movable_boxes)


def _overlapping_pairs(world: World, margin: float = 1e-3, step: float = 0.01) -> list[str]:
    """Pairs of solids (except wall piece with wall piece) sharing a point deep inside both."""
    solids = solids_of(world)
    found = []
    for i, (la, ka, a) in enumerate(solids):
        for lb, kb, b in solids[i + 1 :]:
            if la.startswith("walls") and lb.startswith("walls"):
                continue  # wall pieces overlap one another at joints, by design
            ax0, ay0, ax1, ay1 = bbox(ka, a)
            bx0, by0, bx1, by1 = bbox(kb, b)
            lo = (max(ax0, bx0), max(ay0, by0))
            hi = (min(ax1, bx1), min(ay1, by1))
            if lo[0] >= hi[0] or lo[1] >= hi[1]:
                continue
            xs = np.arange(lo[0] + step / 3, hi[0], step)
            ys = np.arange(lo[1] + step / 3, hi[1], step)
            pts = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
            if len(pts) == 0:
                continue
            ina = (deep_inside_circle if ka == "circle" else deep_inside_polygon)(pts, a, margin)
            inb = (deep_inside_circle if kb == "circle" else deep_inside_polygon)(pts, b, margin)
            if np.any(ina & inb):
                found.append(f"{la} / {lb}")
    return found


@pytest.mark.parametrize("name", available_worlds())
def test_shipped_world_solids_do_not_overlap(name):
    """README: 'Wall pieces may overlap one another ... but no other solid'."""
    assert _overlapping_pairs(load_world(name)) == []


def test_lab_room_meets_the_issue_requirements():
    w = load_world("lab_room")
    # 15 m x 15 m area around the origin, the seed lab's map
    assert tuple(w.size) == pytest.approx((15.0, 15.0))
    assert w.bounds == pytest.approx((-7.5, -7.5, 7.5, 7.5))
    left, right, bottom, top = seed_lab_grid().extent()
    assert (left, bottom, right, top) == pytest.approx(w.bounds)
    # reachable free floor: at least 25 m^2, at most the 8 m x 6.5 m room (the room is closed)
    _, _, _, comp = start_component(w, 0.05)
    mine = comp.sum() * 0.05**2
    assert 25.0 <= mine <= 8.0 * 6.5
    theirs = w.reachable_area(0.05)
    assert 25.0 <= theirs <= 8.0 * 6.5
    # area-mode free cells are a subset of centre-mode free cells; the difference is a rim
    assert mine <= theirs + 1e-9
    assert theirs - mine < 3.0
    # README: "about 47 m^2 reachable"
    assert theirs == pytest.approx(47.0, abs=2.0)
    assert len(w.movable_boxes) >= 1


def _office_rooms() -> dict[str, tuple[float, float, float, float]]:
    """The eight rooms of the worlds' README's office: corridor 5 < y < 7, walls at x=5,10,15."""
    xs = [0.2, 5.0, 10.0, 15.0, 19.8]
    rooms = {}
    for row, (ylo, yhi) in {"south": (0.2, 5.0), "north": (7.0, 11.8)}.items():
        for k in range(4):
            rooms[f"{row}{k}"] = (xs[k] + 0.3, ylo + 0.3, xs[k + 1] - 0.3, yhi - 0.3)
    return rooms


def test_office_rooms_are_reached_through_a_corridor_and_doors():
    w = load_world("office")
    res = 0.05
    grid, _, _, comp = start_component(w, res, inflate=ROBOT_RADIUS)
    xc, yc = grid.cell_centers()

    def in_box(b):
        return (xc > b[0]) & (xc < b[2]) & (yc > b[1]) & (yc < b[3])

    reached = {}
    for room, box in _office_rooms().items():
        reached[room] = float((comp & in_box(box)).sum() * res**2)
    assert sum(a >= 1.0 for a in reached.values()) >= 6, reached
    assert all(a >= 1.0 for a in reached.values()), reached  # README: all eight rooms
    corridor = in_box((0.5, 5.3, 19.5, 6.7))
    assert (comp & corridor).sum() >= 0.9 * corridor.sum()

    # the rooms are separate: with the corridor blocked, no two rooms share a free component
    free = ~occupancy_raster(w, grid, mode="area")
    free &= ~in_box((0.0, 5.1, 20.0, 6.9))
    labels, _ = ndimage.label(free)
    room_labels = []
    for box in _office_rooms().values():
        cells = np.argwhere(comp & in_box(box))
        iy, ix = cells[0]
        room_labels.append(labels[iy, ix])
    assert 0 not in room_labels
    assert len(set(room_labels)) == 8


@pytest.mark.parametrize("y", [5.0, 7.0])
def test_office_corridor_walls_have_four_one_metre_doors(y):
    w = load_world("office")
    xs = np.arange(0.35, 19.65, 0.005)
    pts = np.column_stack([xs, np.full_like(xs, y)])
    blocked = np.zeros(len(xs), dtype=bool)
    for _, kind, geom in solids_of(w):
        inside = deep_inside_circle if kind == "circle" else deep_inside_polygon
        blocked |= inside(pts, geom, -1e-9)
    # the corridor walls run along these lines from the outer wall to the outer wall
    assert blocked[0] and blocked[-1]
    runs, n = ndimage.label(~blocked)
    widths = [float(np.sum(runs == k) * 0.005) for k in range(1, n + 1)]
    # a 1 m gap between wall ends, minus the two half-thickness square caps
    assert len(widths) == 4, widths
    assert all(0.75 <= d <= 1.0 for d in widths), widths


def _reachable_boxes(world: World) -> list[bool]:
    res = 0.05
    grid, _, _, comp = start_component(world, res, inflate=ROBOT_RADIUS)
    xc, yc = grid.cell_centers()
    cells = np.column_stack([xc[comp], yc[comp]])
    out = []
    for box in world.movable_boxes:
        near = np.zeros(len(cells), dtype=bool)
        poly = box.polygon()
        lo, hi = poly.min(axis=0) - 0.5, poly.max(axis=0) + 0.5
        cand = np.flatnonzero(np.all((cells > lo) & (cells < hi), axis=1))
        for k in cand:
            near[k] = point_polygon_distance(cells[k], poly) <= ROBOT_RADIUS + 0.15
        out.append(bool(near.any()))
    return out


def test_warehouse_has_movable_boxes_circles_and_polygons():
    w = load_world("warehouse")
    assert len(w.movable_boxes) == 4  # README: four pushable crates
    assert sum(isinstance(o, CircleObstacle) for o in w.obstacles) >= 2  # pillars
    assert sum(isinstance(o, PolygonObstacle) for o in w.obstacles) >= 1
    assert sum(isinstance(o, BoxObstacle) for o in w.obstacles) >= 6  # six shelving rows
    for box in w.movable_boxes:
        assert box.mass > 0 and box.friction >= 0
    assert all(_reachable_boxes(w))  # the robot can drive up to every crate


def test_office_pushable_boxes_can_be_reached():
    w = load_world("office")
    assert len(w.movable_boxes) == 2  # README: two pushable boxes
    assert all(_reachable_boxes(w))


def test_load_by_name_and_by_path_agree():
    by_name = load_world("office")
    path = WORLDS_DIR / "office.json"
    for arg in (path, str(path)):
        w = load_world(arg)
        assert w.name == by_name.name
        np.testing.assert_array_equal(w.start_pose, by_name.start_pose)
        assert len(w.static_polygons) == len(by_name.static_polygons)
        for a, b in zip(w.static_polygons, by_name.static_polygons, strict=True):
            np.testing.assert_array_equal(a, b)


def test_unknown_world_name_lists_the_shipped_worlds():
    with pytest.raises(FileNotFoundError) as info:
        load_world("no_such_world")
    assert "no_such_world" in str(info.value)
    assert "lab_room" in str(info.value)


def test_world_path_of_a_name_a_json_path_and_an_unknown_name(tmp_path):
    assert world_path("office") == WORLDS_DIR / "office.json"
    assert world_path("elsewhere/mine.json") == Path("elsewhere/mine.json")  # taken as a path
    existing = tmp_path / "no_suffix"
    existing.write_text("{}")
    assert world_path(str(existing)) == existing  # an existing file, whatever its name
    with pytest.raises(FileNotFoundError, match="shipped worlds are"):
        world_path("no_such_world")
