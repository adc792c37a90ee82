"""The :class:`World` value type: a validated world's area, solids and start pose.

A :class:`World` is what :func:`~labkit.world.world_file.load_world` returns: the solids of
:mod:`labkit.world.solids` in their area, and the views the simulator, the ray caster and the
rasteriser read from them (static polygons, circles and segments, bounds, reachable floor).
It is built only by :mod:`labkit.world.world_file`, which checks every field first, and written
back to a ``labkit-world/1`` document by :meth:`World.to_dict`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from labkit.grid import GridSpec
from labkit.world.geometry import polygon_edges
from labkit.world.raster import occupancy_raster
from labkit.world.solids import CircleObstacle, FloatArray, MovableBox, Obstacle, Wall

__all__ = ["FORMAT", "World", "WorldFormatError"]

#: The format tag every world file carries in its ``"format"`` field.
FORMAT = "labkit-world/1"


class WorldFormatError(ValueError):
    """A world file that does not follow the ``labkit-world/1`` schema."""


@dataclass(frozen=True, eq=False)
class World:
    """A validated world: its area, solids and start pose.

    Build one with :func:`~labkit.world.world_file.load_world` or
    :func:`~labkit.world.world_file.parse_world`, which check every field first.

    Attributes
    ----------
    name, description : str
    origin, size : ndarray, shape (2,)
        Lower-left corner and extent of the world's area, metres.
    walls, obstacles, movable_boxes : tuple
        The solids (:mod:`labkit.world.solids`); the file format is described in
        :mod:`labkit.world.world_file`.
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
        >>> from labkit.world.world_file import load_world, parse_world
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
        """What is worth drawing: the box around the solids and the start, plus a margin.

        Parameters
        ----------
        margin : float, default 0.5
            Added on every side, metres.

        Returns
        -------
        tuple of float
            ``(xmin, ymin, xmax, ymax)``, metres, clipped to the world's area (:attr:`bounds`).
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
        >>> from labkit.world.world_file import load_world
        >>> load_world("lab_room").reachable_area(0.05) > 25  # the seed lab's minimum
        True
        """
        from scipy import ndimage  # imported here: scipy is slow to import and rarely needed

        x0, y0, x1, y1 = self.bounds
        grid = GridSpec.covering(x0, y0, x1, y1, resolution)
        free = ~occupancy_raster(self, grid, mode="center")
        labels, _ = ndimage.label(free)
        ix = int((self.start_pose[0] - x0) / resolution)
        iy = int((self.start_pose[1] - y0) / resolution)
        return float((labels == labels[iy, ix]).sum() * resolution**2)
