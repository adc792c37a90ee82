"""Reading a world file: JSON text, then every field checked, then a :class:`World`.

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

:func:`load_world` reads a file (or a shipped world by name, :mod:`labkit.world.catalogue`),
:func:`parse_world` checks an already-parsed document field by field and then the layout
(:func:`labkit.world.world_layout.check_layout`), and :func:`with_start_pose` moves the start of
a world, checked again.
"""

from __future__ import annotations

import difflib
import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from labkit.world.catalogue import world_path
from labkit.world.geometry import ensure_ccw, is_convex, polygon_area
from labkit.world.solids import (
    BoxObstacle,
    CircleObstacle,
    FloatArray,
    MovableBox,
    Obstacle,
    PolygonObstacle,
    Wall,
)
from labkit.world.world_layout import DEFAULT_ROBOT_RADIUS, check_layout
from labkit.world.world_model import FORMAT, World, WorldFormatError

__all__ = ["load_world", "parse_world", "with_start_pose"]


def load_world(name_or_path: str | Path, robot_radius: float = DEFAULT_ROBOT_RADIUS) -> World:
    """Load and validate a world file.

    Parameters
    ----------
    name_or_path : str or Path
        A shipped world's name (see :func:`~labkit.world.catalogue.available_worlds`) or a path
        to a JSON file.
    robot_radius : float
        Radius used to check that the start pose leaves the robot clear of every solid, metres.

    Returns
    -------
    World
        The checked world; its ``source`` is the file's path.

    Raises
    ------
    FileNotFoundError
        If no shipped world has that name and no such file exists.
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


def with_start_pose(
    world: World, start_pose: ArrayLike, robot_radius: float = DEFAULT_ROBOT_RADIUS
) -> World:
    """The same world with the robot starting at ``start_pose`` ``(x, y, theta)``, checked.

    Parameters
    ----------
    world : World
        The world to start elsewhere in.
    start_pose : array_like of float, shape (3,)
        The new start ``(x, y, theta)``, metres and radians (theta is wrapped to ``[-pi, pi)``).
    robot_radius : float
        Radius the start must leave clear of every solid, metres.

    Returns
    -------
    World
        A new world, checked like a loaded one, with the same ``source``.

    Raises
    ------
    ValueError
        If ``start_pose`` is not of shape (3,); a :class:`WorldFormatError` if the robot does
        not fit there.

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
    """Check a world given as already-parsed JSON (a dict) and build it; see :func:`load_world`.

    Parameters
    ----------
    data : object
        The parsed document, expected to be a dict following the schema above.
    source : str
        Where it came from, named in every error message.
    robot_radius : float
        Radius used to check that the start pose leaves the robot clear of every solid, metres.

    Returns
    -------
    World
        With the start heading wrapped to ``[-pi, pi)`` and polygons stored counter-clockwise.

    Raises
    ------
    WorldFormatError
        Naming ``source``, the field, what was expected and what was found.

    Examples
    --------
    >>> doc = {"format": FORMAT, "name": "empty", "origin": [0, 0], "size": [4, 3],
    ...        "start_pose": [2, 1.5, 4.0]}
    >>> parse_world(doc).start_pose.round(4).tolist()
    [2.0, 1.5, -2.2832]
    >>> parse_world({**doc, "size": [4, 0]})
    Traceback (most recent call last):
    ...
    labkit.world.world_model.WorldFormatError: <dict>: field 'size': expected a list of 2 ...
    """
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
    check_layout(world, robot_radius)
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
