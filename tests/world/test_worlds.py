"""Tests for labkit.world.worlds: the shipped worlds and the validation of world files.

The shipped worlds are checked against what labkit/data/worlds/README.md and the issue promise,
using independent oracles: scipy.spatial.ConvexHull half-planes for "deep inside a polygon", plain
distances for circles, and occupancy_raster + scipy.ndimage.label for connectivity.

The bad-input tests write JSON files derived from a small valid world into tmp_path and check that
the error names the file, the field and what was found.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial import ConvexHull

from labkit.data import WORLDS_DIR
from labkit.grid import GridSpec, seed_lab_grid
from labkit.world.raster import occupancy_raster
from labkit.world.worlds import (
    BoxObstacle,
    CircleObstacle,
    PolygonObstacle,
    World,
    WorldFormatError,
    available_worlds,
    load_world,
    parse_world,
)

ROBOT_RADIUS = 0.177  # the robot radius documented in labkit/data/worlds/README.md
SHIPPED = ["lab_room", "office", "warehouse"]


# ----------------------------------------------------------------------------- oracle helpers
def deep_inside_polygon(points: np.ndarray, poly: np.ndarray, margin: float) -> np.ndarray:
    """Points at least ``margin`` inside a convex polygon (half-planes from scipy's hull)."""
    eq = ConvexHull(poly).equations  # normal . x + offset <= 0 inside, unit normals
    return np.all(points @ eq[:, :2].T + eq[:, 2] < -margin, axis=1)


def deep_inside_circle(points: np.ndarray, circle: np.ndarray, margin: float) -> np.ndarray:
    cx, cy, r = circle
    return np.hypot(points[:, 0] - cx, points[:, 1] - cy) < r - margin


def point_polygon_distance(p: np.ndarray, poly: np.ndarray) -> float:
    """Distance from a point to a convex polygon, 0 inside."""
    if deep_inside_polygon(p[None, :], poly, 0.0)[0]:
        return 0.0
    best = math.inf
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ab = b - a
        t = min(max(float((p - a) @ ab) / float(ab @ ab), 0.0), 1.0)
        best = min(best, float(np.linalg.norm(p - (a + t * ab))))
    return best


def solids_of(world: World) -> list[tuple[str, str, np.ndarray]]:
    """(label, kind, geometry) for every solid, rebuilt from the parsed fields."""
    out: list[tuple[str, str, np.ndarray]] = []
    for i, wall in enumerate(world.walls):
        out += [(f"walls[{i}]", "poly", p) for p in wall.polygons()]
    for i, ob in enumerate(world.obstacles):
        if isinstance(ob, CircleObstacle):
            out.append((f"obstacles[{i}]", "circle", np.r_[ob.center, ob.radius]))
        else:
            out.append((f"obstacles[{i}]", "poly", np.asarray(ob.polygon())))
    for i, box in enumerate(world.movable_boxes):
        out.append((f"movable_boxes[{i}]", "poly", box.polygon()))
    return out


def bbox(kind: str, geom: np.ndarray) -> tuple[float, float, float, float]:
    if kind == "circle":
        cx, cy, r = geom
        return cx - r, cy - r, cx + r, cy + r
    return (*geom.min(axis=0), *geom.max(axis=0))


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


# ----------------------------------------------------------------------------- a small world
def mini_world() -> dict:
    """A valid 6 m x 4 m world: a closed room, a box, a polygon, a circle and a movable box."""
    return {
        "format": "labkit-world/1",
        "name": "mini",
        "description": "a small test world",
        "origin": [0.0, 0.0],
        "size": [6.0, 4.0],
        "walls": [
            {
                "points": [[0.5, 0.5], [5.5, 0.5], [5.5, 3.5], [0.5, 3.5]],
                "thickness": 0.1,
                "closed": True,
            }
        ],
        "obstacles": [
            {"type": "box", "center": [2.0, 2.0], "size": [0.5, 0.5], "angle": 0.3},
            {"type": "polygon", "points": [[3.0, 1.0], [3.6, 1.0], [3.3, 1.5]]},
            {"type": "circle", "center": [4.0, 2.5], "radius": 0.3},
        ],
        "movable_boxes": [
            {"center": [4.5, 1.2], "size": [0.4, 0.4], "angle": 0.0, "mass": 2.0, "friction": 0.4}
        ],
        "start_pose": [1.2, 1.2, 0.0],
    }


def write(tmp_path: Path, content: dict | str | bytes, name: str = "world.json") -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        text = content if isinstance(content, str) else json.dumps(content, indent=1)
        path.write_text(text, encoding="utf-8")
    return path


def load_error(tmp_path: Path, content: dict | str | bytes) -> tuple[Path, str]:
    path = write(tmp_path, content)
    with pytest.raises(WorldFormatError) as info:
        load_world(path)
    return path, str(info.value)


def test_mini_world_is_valid(tmp_path):
    w = load_world(write(tmp_path, mini_world()))
    assert w.name == "mini"
    assert w.source == str(tmp_path / "world.json")
    assert len(w.obstacles) == 3 and len(w.movable_boxes) == 1
    assert isinstance(w.obstacles[2], CircleObstacle)
    assert w.obstacles[2].radius == 0.3


def _set(path: str, value):
    """A mutation that sets d[path] (dotted, with [i] indices), or deletes it for DELETE."""

    def mutate(d: dict) -> None:
        keys: list = []
        for part in path.split("."):
            name, *idx = part.replace("]", "").split("[")
            keys.append(name)
            keys += [int(i) for i in idx]
        target = d
        for k in keys[:-1]:
            target = target[k]
        if value is DELETE:
            del target[keys[-1]]
        else:
            target[keys[-1]] = value

    return mutate


def _rename(path: str, new_key: str):
    def mutate(d: dict) -> None:
        *parent, key = path.split(".")
        target = d
        for part in parent:
            name, *idx = part.replace("]", "").split("[")
            target = target[name]
            for i in idx:
                target = target[int(i)]
        target[new_key] = target.pop(key)

    return mutate


def _append(key: str, item):
    def mutate(d: dict) -> None:
        d.setdefault(key, []).append(item)

    return mutate


DELETE = object()

# (id, mutation, field named in the message, what the message must show as found)
BAD_FIELDS = [
    ("missing start_pose", _set("start_pose", DELETE), "start_pose", "missing"),
    ("missing format", _set("format", DELETE), "format", "missing"),
    ("missing wall thickness", _set("walls[0].thickness", DELETE), "walls[0].thickness", "missing"),
    ("missing radius", _set("obstacles[2].radius", DELETE), "obstacles[2].radius", "missing"),
    ("missing box size", _set("movable_boxes[0].size", DELETE), "movable_boxes[0].size", "missing"),
    ("typo thicknes", _rename("walls[0].thickness", "thicknes"), "walls[0].thicknes", "thickness"),
    ("typo radus", _rename("obstacles[2].radius", "radus"), "obstacles[2].radus", "radius"),
    ("typo start_pos", _rename("start_pose", "start_pos"), "start_pos", "start_pose"),
    ("radius as string", _set("obstacles[2].radius", "0.3"), "obstacles[2].radius", '"0.3"'),
    ("thickness as bool", _set("walls[0].thickness", True), "walls[0].thickness", "true"),
    ("mass as bool", _set("movable_boxes[0].mass", False), "movable_boxes[0].mass", "false"),
    ("center with bool", _set("obstacles[0].center", [2.0, True]), "obstacles[0].center", "true"),
    ("origin as string", _set("origin", "0, 0"), "origin", '"0, 0"'),
    ("closed as string", _set("walls[0].closed", "yes"), "walls[0].closed", '"yes"'),
    ("name as number", _set("name", 7), "name", "7"),
    ("empty name", _set("name", ""), "name", '""'),
    ("start pose too short", _set("start_pose", [1.2, 1.2]), "start_pose", "[1.2, 1.2]"),
    ("walls not a list", _set("walls", {"points": []}), "walls", '{"points": []}'),
    ("obstacle not an object", _set("obstacles[1]", 5), "obstacles[1]", "5"),
    (
        "unknown obstacle type",
        _set("obstacles[0].type", "triangle"),
        "obstacles[0].type",
        '"triangle"',
    ),
    (
        "3-d point",
        _set("obstacles[1].points", [[3.0, 1.0, 0.0], [3.6, 1.0], [3.3, 1.5]]),
        "obstacles[1].points",
        "[3.0, 1.0, 0.0]",
    ),
    ("radius NaN", _set("obstacles[2].radius", math.nan), "obstacles[2].radius", "nan"),
    ("origin NaN", _set("origin", [math.nan, 0.0]), "origin", "nan"),
    ("angle infinite", _set("obstacles[0].angle", math.inf), "obstacles[0].angle", "inf"),
    ("theta infinite", _set("start_pose", [1.2, 1.2, -math.inf]), "start_pose", "inf"),
    ("point NaN", _set("walls[0].points", [[0.5, 0.5], [math.nan, 0.5]]), "walls[0].points", "nan"),
    ("zero box size", _set("obstacles[0].size", [0, 0.5]), "obstacles[0].size", "[0, 0.5]"),
    ("negative radius", _set("obstacles[2].radius", -0.3), "obstacles[2].radius", "-0.3"),
    ("zero thickness", _set("walls[0].thickness", 0), "walls[0].thickness", "found 0"),
    ("negative world size", _set("size", [6.0, -4.0]), "size", "[6.0, -4.0]"),
    ("zero mass", _set("movable_boxes[0].mass", 0.0), "movable_boxes[0].mass", "found 0"),
    (
        "negative friction",
        _set("movable_boxes[0].friction", -0.1),
        "movable_boxes[0].friction",
        "-0.1",
    ),
    (
        "negative movable size",
        _set("movable_boxes[0].size", [0.4, -0.4]),
        "movable_boxes[0].size",
        "[0.4, -0.4]",
    ),
    (
        "zero-length segment",
        _append("walls", {"points": [[1, 1], [2, 1], [2, 1]], "thickness": 0.1}),
        "walls[1].points[1]",
        "[2.0, 1.0]",
    ),
    (
        "closed wall of two points",
        _append("walls", {"points": [[1, 1], [2, 1]], "thickness": 0.1, "closed": True}),
        "walls[1].points",
        "[[1.0, 1.0], [2.0, 1.0]]",
    ),
    (
        "one-point wall",
        _append("walls", {"points": [[1, 1]], "thickness": 0.1}),
        "walls[1].points",
        "[[1, 1]]",
    ),
    (
        "concave polygon",
        _set("obstacles[1].points", [[3.0, 1.0], [3.6, 1.0], [3.3, 1.1], [3.3, 1.5]]),
        "obstacles[1].points",
        "[3.3, 1.1]",
    ),
    (
        "collinear polygon",
        _set("obstacles[1].points", [[3.0, 1.0], [3.3, 1.0], [3.6, 1.0]]),
        "obstacles[1].points",
        "[3.3, 1.0]",
    ),
    (
        "pentagram polygon",
        _set(
            "obstacles[1].points",
            [
                [3.3 + 0.3 * math.cos(a), 1.3 + 0.3 * math.sin(a)]
                for a in math.pi / 2 + np.arange(5) * 4 * math.pi / 5
            ],
        ),
        "obstacles[1].points",
        "3.3",
    ),
    ("wrong format", _set("format", "labkit-world/2"), "format", '"labkit-world/2"'),
    ("format as number", _set("format", 1), "format", "1"),
]


@pytest.mark.parametrize(
    ("mutate", "field", "found"),
    [pytest.param(m, f, x, id=i) for i, m, f, x in BAD_FIELDS],
)
def test_bad_field_is_reported_with_file_field_and_value(tmp_path, mutate, field, found):
    d = copy.deepcopy(mini_world())
    mutate(d)
    path, msg = load_error(tmp_path, json.dumps(d, indent=1))  # NaN/Infinity become literals
    assert str(path) in msg
    assert f"'{field}'" in msg
    assert "expected" in msg
    assert found.lower() in msg.lower(), msg


@pytest.mark.parametrize(
    ("old", "new", "hint"),
    [("thickness", "thicknes", "thickness"), ("closed", "closd", "closed")],
)
def test_misspelled_field_gets_a_did_you_mean_hint(tmp_path, old, new, hint):
    d = mini_world()
    d["walls"][0][new] = d["walls"][0].pop(old)
    _, msg = load_error(tmp_path, d)
    assert f"did you mean '{hint}'" in msg
    assert "unknown field" in msg


def test_unrelated_unknown_field_gets_no_hint(tmp_path):
    d = mini_world()
    d["colour"] = "red"
    path, msg = load_error(tmp_path, d)
    assert str(path) in msg and "'colour'" in msg and "unknown field" in msg
    assert "did you mean" not in msg


# (id, mutation, fields the message must name, words it must contain)
BAD_LAYOUTS = [
    (
        "overlapping obstacles",
        _set("obstacles[2].center", [2.2, 2.1]),
        ["obstacles[2]", "obstacles[0]"],
        ["overlap"],
    ),
    (
        "overlapping circle and polygon",
        _set("obstacles[2].center", [3.3, 1.3]),
        ["obstacles[2]", "obstacles[1]"],
        ["overlap"],
    ),
    (
        "movable box on an obstacle",
        _set("movable_boxes[0].center", [3.3, 1.2]),
        ["movable_boxes[0]", "obstacles[1]"],
        ["overlap"],
    ),
    (
        "movable box in a wall",
        _set("movable_boxes[0].center", [5.45, 1.2]),
        ["movable_boxes[0]", "walls[0]"],
        ["overlap"],
    ),
    (
        "circle outside the area",
        _set("obstacles[2].center", [5.9, 2.5]),
        ["obstacles[2]"],
        ["outside", "x in [0, 6]", "y in [0, 4]"],
    ),
    (
        "box outside the area",
        _set("obstacles[0].center", [-0.5, 2.0]),
        ["obstacles[0]"],
        ["outside"],
    ),
    (
        "wall outside the area",
        _append("walls", {"points": [[1.0, 3.98], [3.0, 3.98]], "thickness": 0.1}),
        ["walls[1]"],
        ["outside"],
    ),
    (
        "start inside a wall",
        _set("start_pose", [0.5, 2.0, 0.0]),
        ["start_pose", "walls[0]"],
        ["[0.5, 2.0]"],
    ),
    (
        "start inside an obstacle",
        _set("start_pose", [2.0, 2.0, 0.0]),
        ["start_pose", "obstacles[0]"],
        ["[2.0, 2.0]"],
    ),
    (
        "start within robot radius of a movable box",
        _set("start_pose", [4.5, 1.5, 0.0]),
        ["start_pose", "movable_boxes[0]"],
        ["0.177"],
    ),
    (
        "start within robot radius of a circle",
        _set("start_pose", [4.0, 2.05, 0.0]),
        ["start_pose", "obstacles[2]"],
        ["0.177"],
    ),
    (
        "start outside the area",
        _set("start_pose", [7.0, 2.0, 0.0]),
        ["start_pose"],
        ["[7.0, 2.0]", "area"],
    ),
    (
        "robot sticking out of the area",
        _set("start_pose", [0.1, 2.0, 0.0]),
        ["start_pose"],
        ["[0.1, 2.0]", "area"],
    ),
]


@pytest.mark.parametrize(
    ("mutate", "fields", "words"),
    [pytest.param(m, f, x, id=i) for i, m, f, x in BAD_LAYOUTS],
)
def test_bad_layout_is_reported_with_file_and_fields(tmp_path, mutate, fields, words):
    d = copy.deepcopy(mini_world())
    mutate(d)
    path, msg = load_error(tmp_path, d)
    assert str(path) in msg
    for f in fields:
        assert f"'{f}'" in msg, msg
    for word in words:
        assert word in msg, msg


def test_invalid_json_reports_line_and_column(tmp_path):
    lines = json.dumps(mini_world(), indent=1).splitlines()
    i = next(k for k, line in enumerate(lines) if line.strip().startswith('"name"'))
    assert lines[i].endswith(",")
    lines[i] = lines[i][:-1]  # drop the comma: the next member is where parsing stops
    nxt = lines[i + 1]
    line_no, col_no = i + 2, len(nxt) - len(nxt.lstrip()) + 1
    path, msg = load_error(tmp_path, "\n".join(lines))
    assert str(path) in msg
    assert f"line {line_no}" in msg and f"column {col_no}" in msg, msg


def test_truncated_json_is_a_world_format_error(tmp_path):
    text = json.dumps(mini_world(), indent=1)
    path, msg = load_error(tmp_path, text[: len(text) // 2])
    assert str(path) in msg and "line" in msg and "column" in msg


def test_non_utf8_bytes_are_reported(tmp_path):
    d = mini_world()
    d["description"] = "caf\u00e9 lab"
    raw = json.dumps(d, ensure_ascii=False).encode("latin-1")  # 0xe9: not valid UTF-8
    path, msg = load_error(tmp_path, raw)
    assert str(path) in msg
    assert "UTF-8" in msg


def test_top_level_must_be_an_object(tmp_path):
    path, msg = load_error(tmp_path, "[1, 2, 3]")
    assert str(path) in msg and "JSON object" in msg and "[1, 2, 3]" in msg


def test_parse_world_names_the_source_given(tmp_path):
    d = mini_world()
    d["obstacles"][2]["radius"] = -1
    with pytest.raises(WorldFormatError) as info:
        parse_world(d)
    assert str(info.value).startswith("<dict>:")
    with pytest.raises(WorldFormatError) as info:
        parse_world(d, source="my/world.json")
    assert "my/world.json" in str(info.value) and "'obstacles[2].radius'" in str(info.value)


def test_robot_radius_is_used_for_the_start_check():
    d = mini_world()
    d["start_pose"] = [1.2, 1.2, 0.0]  # 0.65 m from the wall's inner faces
    parse_world(d, robot_radius=0.6)
    with pytest.raises(WorldFormatError, match="start_pose"):
        parse_world(d, robot_radius=0.7)


@pytest.mark.parametrize("kind", [["box"], {"box": 1}])
def test_unhashable_obstacle_type_is_a_world_format_error(tmp_path, kind):
    """A list or object as the obstacle type (once a TypeError: unhashable type)."""
    d = mini_world()
    d["obstacles"][0]["type"] = kind
    path, msg = load_error(tmp_path, d)
    assert str(path) in msg and "'obstacles[0].type'" in msg


@pytest.mark.parametrize(
    ("where", "field"),
    [("radius", "obstacles[2].radius"), ("center", "obstacles[2].center")],
)
def test_huge_integer_is_a_world_format_error(tmp_path, where, field):
    """A JSON integer too large for a float (once an OverflowError from float())."""
    d = mini_world()
    d["obstacles"][2][where] = 10**400 if where == "radius" else [10**400, 2.5]
    path, msg = load_error(tmp_path, json.dumps(d))
    assert str(path) in msg and f"'{field}'" in msg


@pytest.mark.parametrize(
    "obstacle",
    [
        {"type": "box", "center": [5.5, 2.0], "size": [0.6, 0.6]},
        {"type": "circle", "center": [3.0, 0.5], "radius": 0.2},
    ],
)
def test_static_obstacle_overlapping_a_wall_is_rejected(tmp_path, obstacle):
    """README: walls may overlap one another 'but no other solid' (once not checked)."""
    d = mini_world()
    d["obstacles"].append(obstacle)
    path, msg = load_error(tmp_path, d)
    assert str(path) in msg and "'obstacles[3]'" in msg and "'walls[0]'" in msg


# ----------------------------------------------------------------------------- valid edge cases
def test_touching_solids_are_allowed():
    d = mini_world()
    d["obstacles"][0] = {"type": "box", "center": [2.0, 2.0], "size": [0.5, 0.5]}
    d["obstacles"].append({"type": "box", "center": [2.5, 2.0], "size": [0.5, 0.5]})  # shared edge
    d["obstacles"].append({"type": "circle", "center": [2.0, 2.55], "radius": 0.3 - 1e-12})
    d["movable_boxes"][0]["center"] = [5.25, 1.2]  # touches the wall's inner face at x = 5.45
    w = parse_world(d)
    assert len(w.obstacles) == 5


def test_polygon_winding_is_normalised_and_defaults_apply():
    d = mini_world()
    d["obstacles"][1]["points"] = [[3.0, 1.0], [3.3, 1.5], [3.6, 1.0]]  # clockwise
    d["movable_boxes"] = [{"center": [4.5, 1.2], "size": [0.4, 0.4]}]
    d["walls"] = [{"points": [[0.5, 3.5], [5.5, 3.5]], "thickness": 0.1}]
    del d["description"]
    w = parse_world(d)
    pts = w.obstacles[1].points
    x, y = pts[:, 0], pts[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(0.15)
    assert sorted(map(tuple, pts.tolist())) == [(3.0, 1.0), (3.3, 1.5), (3.6, 1.0)]
    box = w.movable_boxes[0]
    assert (box.angle, box.mass, box.friction) == (0.0, 4.0, 0.5)  # README defaults
    assert w.walls[0].closed is False
    assert w.description == ""


def test_optional_lists_may_be_left_out():
    d = mini_world()
    for key in ("walls", "obstacles", "movable_boxes"):
        del d[key]
    w = parse_world(d)
    assert w.walls == () and w.obstacles == () and w.movable_boxes == ()
    assert w.static_polygons == ()
    assert w.static_circles.shape == (0, 3)
    assert w.static_segments.shape == (0, 4)


@pytest.mark.parametrize(
    ("theta", "wrapped"),
    [
        (0.4, 0.4),
        (3 * math.pi / 2, -math.pi / 2),
        (math.pi, -math.pi),
        (-math.pi, -math.pi),
        (7.0, 7.0 - 2 * math.pi),
        (-20.0, -20.0 + 6 * math.pi),
    ],
)
def test_start_heading_is_wrapped_to_minus_pi_pi(theta, wrapped):
    d = mini_world()
    d["start_pose"] = [1.2, 1.2, theta]
    w = parse_world(d)
    assert -math.pi <= w.start_pose[2] < math.pi
    assert w.start_pose[2] == pytest.approx(wrapped, abs=1e-12)
    assert w.start_pose[:2].tolist() == [1.2, 1.2]


def test_worlds_loaded_twice_compare_equal():
    a = load_world("office")
    b = load_world("office")
    assert a == b
    c = parse_world(mini_world())
    assert c != a
