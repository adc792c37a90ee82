"""The modules that gather their parts under the names they are imported by keep every name.

labkit.world.sensors, labkit.world.worlds and labkit.world.log were split into parts (their
docstrings map them); notebooks, solutions, checks, demos, the grader and the benchmarks still
import from them. Every name that was public there before the split is still there, and is the
very object of the module that now defines it. Each part has its own test_<module>.py.
"""

from __future__ import annotations

import importlib

import pytest

# The public names of each module before the split, and the module each now lives in.
HOMES = {
    "labkit.world.sensors": {
        "IPSConfig": "labkit.world.ips",
        "sample_ips": "labkit.world.ips",
        "LaserConfig": "labkit.world.laser",
        "kinect_config": "labkit.world.laser",
        "lidar360_config": "labkit.world.laser",
        "simulate_scan": "labkit.world.laser_model",
        "Odometer": "labkit.world.odometry",
        "OdometryConfig": "labkit.world.odometry",
        "noisy_odometry_increment": "labkit.world.odometry",
    },
    "labkit.world.worlds": {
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
    },
    "labkit.world.log": {
        "RunLog": "labkit.world.log",
        "load_log": "labkit.world.log",
        "save_log": "labkit.world.log",
        "FORMAT_VERSION": "labkit.world.log_file",
        "LogFormatError": "labkit.world.log_file",
    },
}
# Public before the split but not listed in __all__: now listed too.
EXTRA = {
    "labkit.world.worlds": {
        "DEFAULT_ROBOT_RADIUS": "labkit.world.world_layout",
        "Obstacle": "labkit.world.solids",
    },
}
ROWS = [
    (facade, name, home)
    for facade in HOMES
    for name, home in (HOMES[facade] | EXTRA.get(facade, {})).items()
]


@pytest.mark.parametrize("facade", sorted(HOMES))
def test_public_names_are_kept(facade):
    listed = set(importlib.import_module(facade).__all__)
    assert set(HOMES[facade]) <= listed
    assert listed <= set(HOMES[facade]) | set(EXTRA.get(facade, {}))


@pytest.mark.parametrize(("facade", "name", "home"), ROWS)
def test_each_name_is_the_object_of_its_home_module(facade, name, home):
    obj = getattr(importlib.import_module(facade), name)
    assert obj is getattr(importlib.import_module(home), name)
    if callable(obj) and hasattr(obj, "__module__") and name != "Obstacle":
        assert obj.__module__ == home  # classes and functions say where they are defined


def test_constants_keep_their_values():
    worlds = importlib.import_module("labkit.world.worlds")
    assert worlds.DEFAULT_ROBOT_RADIUS == 0.177
    assert worlds.FORMAT == "labkit-world/1"
    assert importlib.import_module("labkit.world.log").FORMAT_VERSION == 1
