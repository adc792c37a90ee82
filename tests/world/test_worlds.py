"""labkit.world.worlds gathers the world's parts under the name they are imported by.

Notebooks, demos, solutions and tests import ``from labkit.world.worlds``; the parts live in
their own modules (world_file, world_layout, world_model, solids, catalogue), each tested in its
test_<module>.py. Here: every name that was ever public in labkit.world.worlds is still there,
and is the very object of the module that now defines it.
"""

from __future__ import annotations

import importlib

import pytest

from labkit.world import worlds

# The public names of labkit.world.worlds before it was split, and where each now lives.
HOMES = {
    "FORMAT": "labkit.world.world_model",
    "World": "labkit.world.world_model",
    "WorldFormatError": "labkit.world.world_model",
    "BoxObstacle": "labkit.world.solids",
    "CircleObstacle": "labkit.world.solids",
    "MovableBox": "labkit.world.solids",
    "PolygonObstacle": "labkit.world.solids",
    "Wall": "labkit.world.solids",
    "available_worlds": "labkit.world.catalogue",
    "world_path": "labkit.world.catalogue",
    "load_world": "labkit.world.world_file",
    "parse_world": "labkit.world.world_file",
    "with_start_pose": "labkit.world.world_file",
}
# Public but not in the old __all__: module constants and the obstacle type alias.
EXTRA = {"DEFAULT_ROBOT_RADIUS": "labkit.world.world_layout", "Obstacle": "labkit.world.solids"}


def test_public_names_are_kept():
    assert set(HOMES) <= set(worlds.__all__)
    assert set(worlds.__all__) <= set(HOMES) | set(EXTRA)


@pytest.mark.parametrize(("name", "home"), sorted((HOMES | EXTRA).items()))
def test_each_name_is_the_object_of_its_home_module(name, home):
    assert getattr(worlds, name) is getattr(importlib.import_module(home), name)


@pytest.mark.parametrize("name", sorted(n for n in HOMES if n[0].isupper() and n != "FORMAT"))
def test_classes_say_where_they_are_defined(name):
    assert getattr(worlds, name).__module__ == HOMES[name]


def test_default_robot_radius_and_format_keep_their_values():
    assert worlds.DEFAULT_ROBOT_RADIUS == 0.177
    assert worlds.FORMAT == "labkit-world/1"
