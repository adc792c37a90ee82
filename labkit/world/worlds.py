"""World description files: schema, loading and validation.

A world is a JSON file (schema ``labkit-world/1``, documented in ``labkit/data/worlds/README.md``)::

    {
      "format": "labkit-world/1",
      "name": "lab_room",
      "description": "free text",
      "origin": [-7.5, -7.5],          # lower-left corner of the world's area, m
      "size": [15.0, 15.0],            # width and height of the area, m
      "walls": [{"points": [[x, y], ...], "thickness": 0.1, "closed": false}],
      "obstacles": [
        {"type": "box", "center": [x, y], "size": [w, h], "angle": 0.0},
        {"type": "circle", "center": [x, y], "radius": r},
        {"type": "polygon", "points": [[x, y], ...]}        # convex
      ],
      "movable_boxes": [{"center": [x, y], "size": [w, h], "angle": 0.0,
                         "mass": 4.0, "friction": 0.5}],
      "start_pose": [x, y, theta]      # m, m, rad
    }

Every field is checked; an error names the file, the field (``obstacles[2].radius``), what was
expected and what was found. Unknown fields are errors too, so a typo cannot be silently ignored.
"""

from __future__ import annotations

import difflib
import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.data import WORLDS_DIR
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

__all__ = [
    "FORMAT",
    "BoxObstacle",
    "CircleObstacle",
    "MovableBox",
    "PolygonObstacle",
    "Wall",
    "World",
    "WorldFormatError",
    "available_worlds",
    "load_world",
    "parse_world",
    "with_start_pose",
    "world_path",
]

FORMAT = "labkit-world/1"
DEFAULT_ROBOT_RADIUS = 0.177
FloatArray = NDArray[np.float64]


class WorldFormatError(ValueError):
    """A world file that does not follow the ``labkit-world/1`` schema."""


@dataclass(frozen=True, eq=False)
class Wall:
    """A thick polyline wall. ``points`` ``(n, 2)`` m, ``thickness`` m."""

    points: FloatArray
    thickness: float
    closed: bool = False

    def polygons(self) -> list[FloatArray]:
        """The wall's rectangles, see :func:`labkit.world.geometry.wall_pieces`."""
        return wall_pieces(self.points, self.thickness, self.closed)

    def to_dict(self) -> dict[str, Any]:
        """The wall as it is written in a world file."""
        return {"points": self.points.tolist(), "thickness": self.thickness, "closed": self.closed}


@dataclass(frozen=True, eq=False)
class BoxObstacle:
    """A static rectangle: ``center`` (2,) m, ``size`` (2,) m, ``angle`` rad."""

    center: FloatArray
    size: FloatArray
    angle: float = 0.0

    def polygon(self) -> FloatArray:
        """Corners ``(4, 2)``, counter-clockwise."""
        return box_corners(self.center, self.size, self.angle)

    def to_dict(self) -> dict[str, Any]:
        """The obstacle as it is written in a world file."""
        return {
            "type": "box",
            "center": self.center.tolist(),
            "size": self.size.tolist(),
            "angle": self.angle,
        }


@dataclass(frozen=True, eq=False)
class CircleObstacle:
    """A static round obstacle (a pillar, a bin): ``center`` (2,) m, ``radius`` m."""

    center: FloatArray
    radius: float

    def to_dict(self) -> dict[str, Any]:
        """The obstacle as it is written in a world file."""
        return {"type": "circle", "center": self.center.tolist(), "radius": self.radius}


@dataclass(frozen=True, eq=False)
class PolygonObstacle:
    """A static convex polygon, ``points`` ``(k, 2)`` m, stored counter-clockwise."""

    points: FloatArray

    def polygon(self) -> FloatArray:
        """Vertices ``(k, 2)``, counter-clockwise."""
        return self.points

    def to_dict(self) -> dict[str, Any]:
        """The obstacle as it is written in a world file."""
        return {"type": "polygon", "points": self.points.tolist()}


@dataclass(frozen=True, eq=False)
class MovableBox:
    """A box the robot can push: initial ``center`` (2,) m, ``size`` (2,) m, ``angle`` rad,
    ``mass`` kg and ``friction`` (floor friction coefficient, dimensionless).
    """

    center: FloatArray
    size: FloatArray
    angle: float = 0.0
    mass: float = 4.0
    friction: float = 0.5

    def polygon(self) -> FloatArray:
        """Corners ``(4, 2)`` at the initial pose, counter-clockwise."""
        return box_corners(self.center, self.size, self.angle)

    def to_dict(self) -> dict[str, Any]:
        """The box as it is written in a world file."""
        return {
            "center": self.center.tolist(),
            "size": self.size.tolist(),
            "angle": self.angle,
            "mass": self.mass,
            "friction": self.friction,
        }


Obstacle = BoxObstacle | CircleObstacle | PolygonObstacle


@dataclass(frozen=True, eq=False)
class World:
    """A validated world. Build one with :func:`load_world` or :func:`parse_world`.

    Attributes
    ----------
    name, description : str
    origin, size : ndarray, shape (2,)
        Lower-left corner and extent of the world's area, metres.
    walls, obstacles, movable_boxes : tuple
        The solids; see the module docstring.
    start_pose : ndarray, shape (3,)
        Robot start ``(x, y, theta)``, metres and radians.
    source : str
        Where the world came from (a path or ``"<dict>"``), used in error messages.
    """

    name: str
    description: str
    origin: FloatArray
    size: FloatArray
    walls: tuple[Wall, ...]
    obstacles: tuple[Obstacle, ...]
    movable_boxes: tuple[MovableBox, ...]
    start_pose: FloatArray
    source: str = field(default="<dict>", compare=False)

    def to_dict(self) -> dict[str, Any]:
        """The world as a ``labkit-world/1`` document; ``parse_world(w.to_dict())`` equals ``w``.

        Examples
        --------
        >>> w = load_world("office")
        >>> parse_world(w.to_dict()) == w
        True
        """
        return {
            "format": FORMAT,
            "name": self.name,
            "description": self.description,
            "origin": self.origin.tolist(),
            "size": self.size.tolist(),
            "walls": [w.to_dict() for w in self.walls],
            "obstacles": [o.to_dict() for o in self.obstacles],
            "movable_boxes": [b.to_dict() for b in self.movable_boxes],
            "start_pose": self.start_pose.tolist(),
        }

    def __eq__(self, other: object) -> bool:
        """Worlds are equal when they describe the same solids (wherever they were loaded from)."""
        if not isinstance(other, World):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]  # mutable arrays inside: not hashable

    def content_bounds(self, margin: float = 0.5) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` around the solids and the start, plus ``margin`` m,
        clipped to the world's area: what is worth drawing.
        """
        pts = [p for p in self.static_polygons] + list(self.movable_polygons())
        pts.append(self.start_pose[None, :2])
        if len(self.static_circles):
            c = self.static_circles
            pts += [c[:, :2] - c[:, 2:], c[:, :2] + c[:, 2:]]
        allp = np.vstack(pts)
        x0, y0, x1, y1 = self.bounds
        lo = np.maximum(allp.min(axis=0) - margin, [x0, y0])
        hi = np.minimum(allp.max(axis=0) + margin, [x1, y1])
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the world's area, metres."""
        x0, y0 = self.origin
        return (float(x0), float(y0), float(x0 + self.size[0]), float(y0 + self.size[1]))

    @cached_property
    def static_polygons(self) -> tuple[FloatArray, ...]:
        """Every static convex polygon (wall pieces, boxes, polygons), each ``(k, 2)``."""
        polys: list[FloatArray] = []
        for wall in self.walls:
            polys.extend(wall.polygons())
        for ob in self.obstacles:
            if not isinstance(ob, CircleObstacle):
                polys.append(ob.polygon())
        return tuple(polys)

    @cached_property
    def static_circles(self) -> FloatArray:
        """Static circles ``(C, 3)``: ``[cx, cy, r]``, metres."""
        rows = [
            [ob.center[0], ob.center[1], ob.radius]
            for ob in self.obstacles
            if isinstance(ob, CircleObstacle)
        ]
        return np.array(rows, dtype=np.float64).reshape(-1, 3)

    @cached_property
    def static_segments(self) -> FloatArray:
        """Edges of every static polygon ``(E, 4)``: ``[x0, y0, x1, y1]``, metres."""
        return polygon_edges(list(self.static_polygons))

    def movable_polygons(self) -> tuple[FloatArray, ...]:
        """Movable boxes at their initial poses, each ``(4, 2)``."""
        return tuple(b.polygon() for b in self.movable_boxes)

    def reachable_area(self, resolution: float = 0.02) -> float:
        """Free floor area connected to the start pose, m^2 (on a grid of ``resolution`` m).

        Examples
        --------
        >>> load_world("lab_room").reachable_area(0.05) > 25  # the seed lab's minimum
        True
        """
        from scipy import ndimage

        from labkit.grid import GridSpec
        from labkit.world.raster import occupancy_raster

        x0, y0, x1, y1 = self.bounds
        grid = GridSpec.covering(x0, y0, x1, y1, resolution)
        free = ~occupancy_raster(self, grid, mode="center")
        labels, _ = ndimage.label(free)
        ix = int((self.start_pose[0] - x0) / resolution)
        iy = int((self.start_pose[1] - y0) / resolution)
        return float((labels == labels[iy, ix]).sum() * resolution**2)


def with_start_pose(
    world: World, start_pose: ArrayLike, robot_radius: float = DEFAULT_ROBOT_RADIUS
) -> World:
    """The same world with the robot starting at ``start_pose`` ``(x, y, theta)``, checked.

    Examples
    --------
    >>> w = with_start_pose(load_world("lab_room"), [0.0, 0.0, 0.0])
    >>> w.start_pose.tolist()
    [0.0, 0.0, 0.0]
    """
    doc = world.to_dict()
    pose = np.asarray(start_pose, dtype=np.float64)
    if pose.shape != (3,):
        raise ValueError(f"start_pose must be (x, y, theta), found shape {pose.shape}")
    doc["start_pose"] = pose.tolist()
    return parse_world(doc, source=world.source, robot_radius=robot_radius)


def available_worlds() -> list[str]:
    """Names of the worlds shipped in ``labkit/data/worlds/``.

    Examples
    --------
    >>> {"lab_room", "office", "warehouse"} <= set(available_worlds())
    True
    """
    return sorted(p.stem for p in WORLDS_DIR.glob("*.json"))


def world_path(name: str) -> Path:
    """Path of a shipped world file by name (``"lab_room"``) or the name itself if it is a path."""
    candidate = Path(name)
    if candidate.suffix == ".json" or candidate.exists():
        return candidate
    path = WORLDS_DIR / f"{name}.json"
    if not path.exists():
        raise FileNotFoundError(
            f"no world named {name!r}: expected {path}; shipped worlds are {available_worlds()}"
        )
    return path


def load_world(name_or_path: str | Path, robot_radius: float = DEFAULT_ROBOT_RADIUS) -> World:
    """Load and validate a world file.

    Parameters
    ----------
    name_or_path : str or Path
        A shipped world's name (see :func:`available_worlds`) or a path to a JSON file.
    robot_radius : float
        Radius used to check that the start pose leaves the robot clear of every solid, metres.

    Raises
    ------
    WorldFormatError
        Naming the file, the field, what was expected and what was found.

    Examples
    --------
    >>> w = load_world("lab_room")
    >>> w.name, w.size.tolist()
    ('lab_room', [15.0, 15.0])
    """
    path = world_path(str(name_or_path))
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise WorldFormatError(
            f"{path}: expected UTF-8 JSON text, found undecodable bytes"
        ) from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise WorldFormatError(
            f"{path}: line {exc.lineno}, column {exc.colno}: expected valid JSON, found a "
            f"syntax error ({exc.msg})"
        ) from exc
    return parse_world(data, source=str(path), robot_radius=robot_radius)


# --------------------------------------------------------------------------------- parsing
class _Fields:
    """Typed access to one JSON object, raising errors that name the file and the field."""

    def __init__(self, source: str, obj: Any, where: str, known: dict[str, bool]) -> None:
        self.source = source
        self.where = where
        if not isinstance(obj, dict):
            self.fail(where or "(top level)", "a JSON object", obj)
        self.obj = obj
        for key in obj:
            if key not in known:
                close = difflib.get_close_matches(key, known, n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                self.fail(
                    self.path(key),
                    f"one of the fields {sorted(known)}",
                    "unknown field" + hint,
                    literal=True,
                )
        for key, required in known.items():
            if required and key not in obj:
                self.fail(self.path(key), "a value", "nothing (the field is missing)", literal=True)

    def path(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def fail(self, fieldname: str, expected: str, found: Any, literal: bool = False) -> None:
        shown = found if literal else _short(found)
        raise WorldFormatError(
            f"{self.source}: field '{fieldname}': expected {expected}, found {shown}"
        )

    def has(self, key: str) -> bool:
        return key in self.obj

    def string(self, key: str, default: str = "") -> str:
        value = self.obj.get(key, default)
        if not isinstance(value, str):
            self.fail(self.path(key), "a string", value)
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.obj.get(key, default)
        if not isinstance(value, bool):
            self.fail(self.path(key), "true or false", value)
        return value

    def number(self, key: str, default: float | None = None, positive: bool = False) -> float:
        value = self.obj.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(self.path(key), "a number", value)
        value = _to_float(value)
        if not np.isfinite(value):
            self.fail(self.path(key), "a finite number", value)
        if positive and value <= 0:
            self.fail(self.path(key), "a number > 0", value)
        return value

    def vector(self, key: str, n: int, default: Any = None, positive: bool = False) -> FloatArray:
        value = self.obj.get(key, default)
        what = f"a list of {n} finite numbers" + (" > 0" if positive else "")
        if (
            not isinstance(value, list)
            or len(value) != n
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            self.fail(self.path(key), what, value)
        arr = _to_array(value)
        if not np.all(np.isfinite(arr)) or (positive and np.any(arr <= 0)):
            self.fail(self.path(key), what, value)
        return arr

    def points(self, key: str, minimum: int) -> FloatArray:
        value = self.obj.get(key)
        what = f"a list of at least {minimum} [x, y] points"
        ok = isinstance(value, list) and len(value) >= minimum
        if ok:
            for p in value:
                if not (
                    isinstance(p, list)
                    and len(p) == 2
                    and all(isinstance(v, int | float) and not isinstance(v, bool) for v in p)
                ):
                    ok = False
                    break
        if not ok:
            self.fail(self.path(key), what, value)
        arr = _to_array(value)
        if not np.all(np.isfinite(arr)):
            self.fail(self.path(key), what + " with finite coordinates", value)
        return arr

    def items(self, key: str) -> list[Any]:
        value = self.obj.get(key, [])
        if not isinstance(value, list):
            self.fail(self.path(key), "a list", value)
        return value


def _to_float(value: float) -> float:
    """float(), with integers too large for a float mapped to inf (then rejected as such)."""
    try:
        return float(value)
    except OverflowError:
        return float("inf")


def _to_array(values: list[Any]) -> FloatArray:
    return np.array(
        [_to_float(v) if not isinstance(v, list) else [_to_float(u) for u in v] for v in values],
        dtype=np.float64,
    )


def _short(value: Any, limit: int = 80) -> str:
    text = json.dumps(value) if not isinstance(value, float) else repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


_TOP = {
    "format": True,
    "name": True,
    "description": False,
    "origin": True,
    "size": True,
    "walls": False,
    "obstacles": False,
    "movable_boxes": False,
    "start_pose": True,
}
_WALL = {"points": True, "thickness": True, "closed": False}
_OBSTACLE = {
    "box": {"type": True, "center": True, "size": True, "angle": False},
    "circle": {"type": True, "center": True, "radius": True},
    "polygon": {"type": True, "points": True},
}
_MOVABLE = {"center": True, "size": True, "angle": False, "mass": False, "friction": False}


def parse_world(
    data: Any, source: str = "<dict>", robot_radius: float = DEFAULT_ROBOT_RADIUS
) -> World:
    """Validate a world given as already-parsed JSON (a dict); see :func:`load_world`."""
    top = _Fields(source, data, "", _TOP)
    fmt = top.string("format")
    if fmt != FORMAT:
        top.fail("format", f"'{FORMAT}'", fmt)
    name = top.string("name")
    if not name:
        top.fail("name", "a non-empty string", name)
    origin = top.vector("origin", 2)
    size = top.vector("size", 2, positive=True)
    walls = tuple(_parse_wall(source, w, f"walls[{i}]") for i, w in enumerate(top.items("walls")))
    obstacles = tuple(
        _parse_obstacle(source, o, f"obstacles[{i}]") for i, o in enumerate(top.items("obstacles"))
    )
    movable = tuple(
        _parse_movable(source, m, f"movable_boxes[{i}]")
        for i, m in enumerate(top.items("movable_boxes"))
    )
    start = top.vector("start_pose", 3)
    start[2] = np.mod(start[2] + np.pi, 2 * np.pi) - np.pi
    world = World(
        name=name,
        description=top.string("description"),
        origin=origin,
        size=size,
        walls=walls,
        obstacles=obstacles,
        movable_boxes=movable,
        start_pose=start,
        source=source,
    )
    _check_layout(world, robot_radius)
    return world


def _parse_wall(source: str, obj: Any, where: str) -> Wall:
    f = _Fields(source, obj, where, _WALL)
    points = f.points("points", 2)
    thickness = f.number("thickness", positive=True)
    closed = f.boolean("closed", False)
    loop = np.vstack([points, points[:1]]) if closed else points
    lengths = np.hypot(*np.diff(loop, axis=0).T)
    if np.any(lengths < 1e-6):
        i = int(np.argmax(lengths < 1e-6))
        f.fail(
            f"{where}.points[{i}]",
            "a point distinct from the next one (a segment of non-zero length)",
            f"a zero-length segment at {loop[i].tolist()}",
            literal=True,
        )
    if closed and len(points) < 3:
        f.fail(f"{where}.points", "at least 3 points for a closed wall", points.tolist())
    return Wall(points, thickness, closed)


def _parse_obstacle(source: str, obj: Any, where: str) -> Obstacle:
    if not isinstance(obj, dict):
        raise WorldFormatError(
            f"{source}: field '{where}': expected a JSON object, found {_short(obj)}"
        )
    if "type" not in obj:
        raise WorldFormatError(
            f"{source}: field '{where}.type': expected one of {sorted(_OBSTACLE)}, found nothing "
            "(the field is missing)"
        )
    kind = obj["type"]
    if not isinstance(kind, str) or kind not in _OBSTACLE:
        close = difflib.get_close_matches(str(kind).lower(), _OBSTACLE, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise WorldFormatError(
            f"{source}: field '{where}.type': expected one of {sorted(_OBSTACLE)}, found "
            f"{_short(kind)}{hint}"
        )
    f = _Fields(source, obj, where, _OBSTACLE[kind])
    if kind == "box":
        return BoxObstacle(
            f.vector("center", 2), f.vector("size", 2, positive=True), f.number("angle", 0.0)
        )
    if kind == "circle":
        return CircleObstacle(f.vector("center", 2), f.number("radius", positive=True))
    points = f.points("points", 3)
    if abs(polygon_area(points)) < 1e-6 or not is_convex(points):
        f.fail(
            f"{where}.points",
            "a convex polygon with non-zero area (split a concave shape into convex ones)",
            points.tolist(),
        )
    return PolygonObstacle(ensure_ccw(points))


def _parse_movable(source: str, obj: Any, where: str) -> MovableBox:
    f = _Fields(source, obj, where, _MOVABLE)
    friction = f.number("friction", 0.5)
    if friction < 0:
        f.fail(f"{where}.friction", "a number >= 0", friction)
    return MovableBox(
        f.vector("center", 2),
        f.vector("size", 2, positive=True),
        f.number("angle", 0.0),
        f.number("mass", 4.0, positive=True),
        friction,
    )


def _extent(kind: str, geom: Any) -> tuple[FloatArray, FloatArray]:
    """Bounding box (lower, upper corners) of a circle (cx, cy, r) or a polygon (k, 2)."""
    if kind == "circle":
        return geom[:2] - geom[2], geom[:2] + geom[2]
    return geom.min(axis=0), geom.max(axis=0)


def _check_layout(world: World, robot_radius: float) -> None:
    """Reject overlapping solids, solids outside the area and a start pose inside a solid."""
    src = world.source
    x0, y0, x1, y1 = world.bounds
    area = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])

    solids: list[tuple[str, str, Any]] = []  # (label, kind, geometry)
    for i, ob in enumerate(world.obstacles):
        if isinstance(ob, CircleObstacle):
            solids.append((f"obstacles[{i}]", "circle", np.r_[ob.center, ob.radius]))
        else:
            solids.append((f"obstacles[{i}]", "poly", ob.polygon()))
    for i, mb in enumerate(world.movable_boxes):
        solids.append((f"movable_boxes[{i}]", "poly", mb.polygon()))
    wall_polys = [(f"walls[{i}]", p) for i, w in enumerate(world.walls) for p in w.polygons()]

    def inside_area(kind: str, geom: Any) -> bool:
        if kind == "circle":
            cx, cy, r = geom
            return x0 <= cx - r and cx + r <= x1 and y0 <= cy - r and cy + r <= y1
        return bool(np.all((geom >= area[0] - 1e-9) & (geom <= area[2] + 1e-9)))

    for label, kind, geom in solids + [(lab, "poly", p) for lab, p in wall_polys]:
        if not inside_area(kind, geom):
            lo, hi = _extent(kind, geom)
            raise WorldFormatError(
                f"{src}: field '{label}': expected a solid inside the world's area "
                f"x in [{x0:g}, {x1:g}], y in [{y0:g}, {y1:g}] (origin + size), found one that "
                f"extends outside it, over x in [{lo[0]:.3g}, {hi[0]:.3g}], "
                f"y in [{lo[1]:.3g}, {hi[1]:.3g}]"
            )

    def overlap(ka: str, a: Any, kb: str, b: Any) -> bool:
        if ka == "circle" and kb == "circle":
            return circles_overlap(a, b)
        if ka == "circle":
            return circle_polygon_overlap(a, b)
        if kb == "circle":
            return circle_polygon_overlap(b, a)
        return polygons_overlap(a, b)

    for i, (la, ka, a) in enumerate(solids):
        for lb, kb, b in solids[i + 1 :]:
            if overlap(ka, a, kb, b):
                raise WorldFormatError(
                    f"{src}: field '{lb}': expected a solid clear of '{la}', found the two "
                    "overlapping (move one or merge them into one shape)"
                )
        for lw, wp in wall_polys:
            if overlap(ka, a, "poly", wp):
                raise WorldFormatError(
                    f"{src}: field '{la}': expected a solid clear of the walls, found it "
                    f"overlapping '{lw}' (walls may overlap one another, nothing else)"
                )

    robot = np.r_[world.start_pose[:2], robot_radius]
    if not inside_area("circle", robot):
        raise WorldFormatError(
            f"{src}: field 'start_pose': expected the robot (radius {robot_radius} m) inside the "
            f"world's area, found it at {world.start_pose[:2].tolist()}"
        )
    for label, kind, geom in solids + [(lab, "poly", p) for lab, p in wall_polys]:
        if overlap("circle", robot, kind, geom):
            raise WorldFormatError(
                f"{src}: field 'start_pose': expected the robot (radius {robot_radius} m) clear "
                f"of every solid, found it overlapping '{label}' at "
                f"{world.start_pose[:2].tolist()}"
            )
