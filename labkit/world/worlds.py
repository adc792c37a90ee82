"""Worlds: the ``labkit-world/1`` files, their solids, and the :class:`World` they describe.

This module gathers the world under the one name that notebooks, demos, solutions and tests
import it by (``from labkit.world.worlds import load_world``); each part lives in its own module:

=================================  ===========================================================
module                             what it holds
=================================  ===========================================================
:mod:`labkit.world.world_file`     the file schema; :func:`load_world`, :func:`parse_world`
                                   (every field checked) and :func:`with_start_pose`
:mod:`labkit.world.world_layout`   :func:`~labkit.world.world_layout.check_layout`: solids
                                   inside the area, clear of one another, room to start
:mod:`labkit.world.world_model`    :class:`World`, :data:`FORMAT` and :class:`WorldFormatError`
:mod:`labkit.world.solids`         :class:`Wall`, :class:`BoxObstacle`,
                                   :class:`CircleObstacle`, :class:`PolygonObstacle`,
                                   :class:`MovableBox`
:mod:`labkit.world.catalogue`      the shipped worlds by name: :func:`available_worlds`,
                                   :func:`world_path`
:mod:`labkit.world.geometry`       the planar geometry under all of them (polygons, overlaps)
:mod:`labkit.world.raster`         ground-truth occupancy grids of a world
=================================  ===========================================================

Examples
--------
>>> from labkit.world import world_model
>>> w = load_world("lab_room")
>>> w.name, type(w) is world_model.World, parse_world(w.to_dict()) == w
('lab_room', True, True)
"""

from __future__ import annotations

from labkit.world.catalogue import available_worlds, world_path
from labkit.world.solids import (
    BoxObstacle,
    CircleObstacle,
    MovableBox,
    Obstacle,
    PolygonObstacle,
    Wall,
)
from labkit.world.world_file import load_world, parse_world, with_start_pose
from labkit.world.world_layout import DEFAULT_ROBOT_RADIUS
from labkit.world.world_model import FORMAT, World, WorldFormatError

__all__ = [
    "DEFAULT_ROBOT_RADIUS",
    "FORMAT",
    "BoxObstacle",
    "CircleObstacle",
    "MovableBox",
    "Obstacle",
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
