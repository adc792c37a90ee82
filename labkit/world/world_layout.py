"""Whether a world's solids fit together: inside the area, clear of one another, room to start.

:func:`check_layout` is the last step of reading a world file
(:func:`~labkit.world.world_file.parse_world`), after every field has been checked on its own:

1. every solid (wall pieces included) lies inside the world's area;
2. no two solids overlap, except wall pieces with one another (they overlap at joints by
   design); touching is allowed;
3. the robot, a disc of ``robot_radius`` at the start pose, is inside the area and clear of
   every solid.

The first problem found is raised as a :class:`~labkit.world.world_model.WorldFormatError`
naming the file and the fields involved. :func:`robot_overlap` is check 3 on its own, for any
place and any positions of the movable boxes (the simulator uses it to put a carried robot down).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from labkit.world.geometry import circle_polygon_overlap, circles_overlap, polygons_overlap
from labkit.world.robot import RobotConfig
from labkit.world.solids import CircleObstacle, FloatArray
from labkit.world.world_model import World, WorldFormatError

__all__ = ["DEFAULT_ROBOT_RADIUS", "OUTSIDE_AREA", "check_layout", "robot_overlap"]

#: Radius of the robot the start pose must leave room for, metres (the simulated TurtleBot's).
DEFAULT_ROBOT_RADIUS: float = RobotConfig.radius

#: A solid for the checks: ``(label, kind, geometry)``, where ``label`` is its field in the
#: file (``"obstacles[2]"``), ``kind`` is ``"circle"`` (geometry ``[cx, cy, r]``) or ``"poly"``
#: (geometry the vertices ``(k, 2)``).
Solid = tuple[str, str, Any]

#: What :func:`robot_overlap` reports for a robot not wholly inside the world's area.
OUTSIDE_AREA = "outside the area"


def check_layout(world: World, robot_radius: float = DEFAULT_ROBOT_RADIUS) -> None:
    """Reject overlapping solids, solids outside the area and a start pose inside a solid.

    Parameters
    ----------
    world : World
        The world, its fields already checked one by one.
    robot_radius : float
        Radius of the robot at the start pose, metres.

    Raises
    ------
    WorldFormatError
        Naming ``world.source``, the field(s) at fault, what was expected and what was found.

    Examples
    --------
    >>> from labkit.world.worlds import load_world
    >>> check_layout(load_world("lab_room"))  # fine: returns None
    >>> check_layout(load_world("lab_room"), robot_radius=5.0)
    Traceback (most recent call last):
    ...
    labkit.world.world_model.WorldFormatError: ...: field 'start_pose': expected the robot ...
    """
    solids = _solids(world)
    walls = _wall_pieces(world)
    _check_inside_area(world, solids + walls)
    _check_clear(world, solids, walls)
    _check_start(world, robot_radius)


def _solids(world: World) -> list[Solid]:
    """The obstacles, then the movable boxes (at their initial poses)."""
    solids: list[Solid] = []
    for i, ob in enumerate(world.obstacles):
        if isinstance(ob, CircleObstacle):
            solids.append((f"obstacles[{i}]", "circle", np.r_[ob.center, ob.radius]))
        else:
            solids.append((f"obstacles[{i}]", "poly", ob.polygon()))
    for i, mb in enumerate(world.movable_boxes):
        solids.append((f"movable_boxes[{i}]", "poly", mb.polygon()))
    return solids


def _wall_pieces(world: World) -> list[Solid]:
    """Every rectangle of every wall, labelled with its wall's field."""
    return [(f"walls[{i}]", "poly", p) for i, w in enumerate(world.walls) for p in w.polygons()]


def _extent(kind: str, geom: Any) -> tuple[FloatArray, FloatArray]:
    """Bounding box (lower, upper corners) of a circle (cx, cy, r) or a polygon (k, 2)."""
    if kind == "circle":
        return geom[:2] - geom[2], geom[:2] + geom[2]
    return geom.min(axis=0), geom.max(axis=0)


def _inside_area(world: World, kind: str, geom: Any) -> bool:
    """Whether a circle lies inside the area, or a polygon does to within 1e-9 m."""
    x0, y0, x1, y1 = world.bounds
    if kind == "circle":
        cx, cy, r = geom
        return x0 <= cx - r and cx + r <= x1 and y0 <= cy - r and cy + r <= y1
    lower = np.array([x0, y0]) - 1e-9
    upper = np.array([x1, y1]) + 1e-9
    return bool(np.all((geom >= lower) & (geom <= upper)))


def _overlap(ka: str, a: Any, kb: str, b: Any) -> bool:
    """Whether two solids of kinds ``ka`` and ``kb`` overlap (touching does not count)."""
    if ka == "circle" and kb == "circle":
        return circles_overlap(a, b)
    if ka == "circle":
        return circle_polygon_overlap(a, b)
    if kb == "circle":
        return circle_polygon_overlap(b, a)
    return polygons_overlap(a, b)


def _check_inside_area(world: World, solids: list[Solid]) -> None:
    x0, y0, x1, y1 = world.bounds
    for label, kind, geom in solids:
        if not _inside_area(world, kind, geom):
            lo, hi = _extent(kind, geom)
            raise WorldFormatError(
                f"{world.source}: field '{label}': expected a solid inside the world's area "
                f"x in [{x0:g}, {x1:g}], y in [{y0:g}, {y1:g}] (origin + size), found one that "
                f"extends outside it, over x in [{lo[0]:.3g}, {hi[0]:.3g}], "
                f"y in [{lo[1]:.3g}, {hi[1]:.3g}]"
            )


def _check_clear(world: World, solids: list[Solid], walls: list[Solid]) -> None:
    """Each solid clear of the later solids, then of every wall piece."""
    for i, (la, ka, a) in enumerate(solids):
        for lb, kb, b in solids[i + 1 :]:
            if _overlap(ka, a, kb, b):
                raise WorldFormatError(
                    f"{world.source}: field '{lb}': expected a solid clear of '{la}', found the "
                    "two overlapping (move one or merge them into one shape)"
                )
        for lw, kw, wp in walls:
            if _overlap(ka, a, kw, wp):
                raise WorldFormatError(
                    f"{world.source}: field '{la}': expected a solid clear of the walls, found "
                    f"it overlapping '{lw}' (walls may overlap one another, nothing else)"
                )


def robot_overlap(
    world: World,
    xy: ArrayLike,
    robot_radius: float = DEFAULT_ROBOT_RADIUS,
    movable_polygons: Sequence[FloatArray] | None = None,
) -> str | None:
    """What a robot disc centred at ``xy`` overlaps, or None when it is clear of everything.

    Parameters
    ----------
    world : World
        The world.
    xy : array_like of float, shape (2,)
        Centre of the robot, metres.
    robot_radius : float
        Radius of the robot, metres.
    movable_polygons : sequence of ndarray (4, 2), optional
        Where the movable boxes are now; default where the world file puts them.

    Returns
    -------
    str or None
        :data:`OUTSIDE_AREA` when the disc is not inside the world's area, else the field of
        the first solid it overlaps (obstacles, then movable boxes, then walls, as
        ``"obstacles[2]"``), else None. Touching does not count.

    Examples
    --------
    >>> from labkit.world.worlds import load_world
    >>> w = load_world("office")
    >>> robot_overlap(w, [1.5, 6.0]), robot_overlap(w, [2.5, 1.0]), robot_overlap(w, [0.0, 6.0])
    (None, 'obstacles[0]', 'outside the area')
    """
    robot = np.r_[np.asarray(xy, dtype=np.float64), robot_radius]
    if not _inside_area(world, "circle", robot):
        return OUTSIDE_AREA
    solids = _solids(world)
    if movable_polygons is not None:
        n = len(world.obstacles)
        boxes = [
            (label, kind, np.asarray(p))
            for (label, kind, _), p in zip(solids[n:], movable_polygons, strict=True)
        ]
        solids = solids[:n] + boxes
    for label, kind, geom in solids + _wall_pieces(world):
        if _overlap("circle", robot, kind, geom):
            return label
    return None


def _check_start(world: World, robot_radius: float) -> None:
    found = robot_overlap(world, world.start_pose[:2], robot_radius)
    where = world.start_pose[:2].tolist()
    if found == OUTSIDE_AREA:
        raise WorldFormatError(
            f"{world.source}: field 'start_pose': expected the robot (radius {robot_radius} m) "
            f"inside the world's area, found it at {where}"
        )
    if found is not None:
        raise WorldFormatError(
            f"{world.source}: field 'start_pose': expected the robot (radius {robot_radius} "
            f"m) clear of every solid, found it overlapping '{found}' at {where}"
        )
