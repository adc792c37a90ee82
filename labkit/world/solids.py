"""The solids a world is made of: walls, static obstacles and movable boxes.

Each solid is a small frozen record of the fields its world file gives (see
:mod:`labkit.world.world_file` for the schema) with its outline on demand: a wall as the convex
rectangles of a thick polyline, a box or polygon as one convex polygon ``(k, 2)``
counter-clockwise, a circle as its centre and radius. ``to_dict`` writes the solid back as it
stands in a world file.

Examples
--------
>>> box = BoxObstacle(np.array([1.0, 1.0]), np.array([2.0, 1.0]))
>>> box.polygon().tolist()
[[0.0, 0.5], [2.0, 0.5], [2.0, 1.5], [0.0, 1.5]]
>>> box.to_dict()
{'type': 'box', 'center': [1.0, 1.0], 'size': [2.0, 1.0], 'angle': 0.0}
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.world.geometry import box_corners, wall_pieces

__all__ = ["BoxObstacle", "CircleObstacle", "MovableBox", "Obstacle", "PolygonObstacle", "Wall"]

FloatArray = NDArray[np.float64]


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
    """A box the robot can push, at its initial pose.

    Attributes
    ----------
    center, size : ndarray, shape (2,)
        Initial centre and the box's width and height, metres.
    angle : float
        Initial rotation, radians counter-clockwise.
    mass : float
        Mass, kg.
    friction : float
        Floor friction coefficient, dimensionless.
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


#: A static obstacle, as listed under ``"obstacles"`` in a world file.
Obstacle = BoxObstacle | CircleObstacle | PolygonObstacle
