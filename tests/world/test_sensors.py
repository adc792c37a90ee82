"""labkit.world.sensors gathers the sensor models under the name they are imported by.

Notebooks, solutions, checks, demos and benchmarks import ``from labkit.world.sensors``; the
models live in their own modules (laser, laser_model, odometry, ips), each tested in its
test_<module>.py. Here: every name that was ever public in labkit.world.sensors is still there,
and is the very object of the module that now defines it.
"""

from __future__ import annotations

import importlib

import pytest

from labkit.world import sensors

# The public names of labkit.world.sensors before it was split, and where each now lives.
HOMES = {
    "IPSConfig": "labkit.world.ips",
    "sample_ips": "labkit.world.ips",
    "LaserConfig": "labkit.world.laser",
    "kinect_config": "labkit.world.laser",
    "lidar360_config": "labkit.world.laser",
    "simulate_scan": "labkit.world.laser_model",
    "Odometer": "labkit.world.odometry",
    "OdometryConfig": "labkit.world.odometry",
    "noisy_odometry_increment": "labkit.world.odometry",
}


def test_public_names_are_unchanged():
    assert sorted(sensors.__all__) == sorted(HOMES)


@pytest.mark.parametrize(("name", "home"), sorted(HOMES.items()))
def test_each_name_is_the_object_of_its_home_module(name, home):
    assert getattr(sensors, name) is getattr(importlib.import_module(home), name)
    assert getattr(sensors, name).__module__ == home
