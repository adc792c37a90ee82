"""The robot world: worlds, a pymunk TurtleBot, its sensors, recorded runs and real logs.

Typical use::

    import numpy as np
    from labkit.world import Simulator, WallFollower, load_world

    sim = Simulator("office", rng=np.random.default_rng(0))
    log = sim.run(WallFollower("left"), duration=30.0)   # a RunLog

Modules, one part each; three of them gather their parts under the name they are imported by:

* worlds (:mod:`~labkit.world.worlds` gathers them): :mod:`~labkit.world.world_file` (the file
  schema, loading and checking), :mod:`~labkit.world.world_layout` (solids that fit together),
  :mod:`~labkit.world.world_model` (the :class:`World` type), :mod:`~labkit.world.solids`,
  :mod:`~labkit.world.catalogue` (shipped worlds by name), :mod:`~labkit.world.geometry`,
  :mod:`~labkit.world.raster` (ground-truth grids);
* sensors (:mod:`~labkit.world.sensors` gathers them): :mod:`~labkit.world.laser` (the laser's
  configuration and presets), :mod:`~labkit.world.laser_model` (one simulated scan),
  :mod:`~labkit.world.raycast`, :mod:`~labkit.world.odometry`, :mod:`~labkit.world.ips`,
  :mod:`~labkit.world.validate` (their shared checks);
* recorded runs: :mod:`~labkit.world.log` (the :class:`RunLog` type, save and load),
  :mod:`~labkit.world.log_streams` (its streams and checks), :mod:`~labkit.world.log_file`
  (the ``.npz`` layout), :mod:`~labkit.world.carmen` (real CARMEN logs),
  :mod:`~labkit.world.make_logs` (the shipped simulated runs);
* driving: :mod:`~labkit.world.robot` (limits), :mod:`~labkit.world.sim` (physics, sensor
  schedules, carrying the robot), :mod:`~labkit.world.recorder` (the streams it records),
  :mod:`~labkit.world.controllers`.
"""

from labkit.world.carmen import CarmenFormatError, read_carmen
from labkit.world.controllers import Explorer, Scripted, Switch, WallFollower, WaypointFollower
from labkit.world.log import LogFormatError, RunLog, load_log, save_log
from labkit.world.raster import occupancy_raster
from labkit.world.robot import RobotConfig
from labkit.world.sensors import (
    IPSConfig,
    LaserConfig,
    OdometryConfig,
    kinect_config,
    lidar360_config,
)
from labkit.world.sim import Observation, Simulator
from labkit.world.worlds import World, WorldFormatError, available_worlds, load_world

__all__ = [
    "CarmenFormatError",
    "Explorer",
    "IPSConfig",
    "LaserConfig",
    "LogFormatError",
    "Observation",
    "OdometryConfig",
    "RobotConfig",
    "RunLog",
    "Scripted",
    "Simulator",
    "Switch",
    "WallFollower",
    "WaypointFollower",
    "World",
    "WorldFormatError",
    "available_worlds",
    "kinect_config",
    "lidar360_config",
    "load_log",
    "load_world",
    "occupancy_raster",
    "read_carmen",
    "save_log",
]
