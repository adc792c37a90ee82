"""Sensor models of the simulated TurtleBot: laser scanner, wheel odometry and IPS.

This module gathers the sensors under the one name that notebooks, solutions, checks and the
grader import them by (``from labkit.world.sensors import simulate_scan``); each sensor lives in
its own module:

=================================  ===========================================================
module                             what it holds
=================================  ===========================================================
:mod:`labkit.world.laser`          :class:`LaserConfig` (beam fan, valid interval, noise,
                                   dropouts, rate, mounting) and the presets
                                   :func:`lidar360_config` and :func:`kinect_config`
:mod:`labkit.world.laser_model`    :func:`simulate_scan`: one ``sensor_msgs/LaserScan``-style
                                   range array from a pose, with REP 117 invalid readings
:mod:`labkit.world.raycast`        :func:`~labkit.world.raycast.cast_rays`, the geometry under
                                   every scan
:mod:`labkit.world.odometry`       :class:`OdometryConfig`, :func:`noisy_odometry_increment`
                                   (the pure noise model) and :class:`Odometer` (integrates it
                                   into an ``odom``-frame pose and a twist)
:mod:`labkit.world.ips`            :class:`IPSConfig` and :func:`sample_ips`: a noisy absolute
                                   pose, optionally with the seed lab's yaw range
:mod:`labkit.world.validate`       the field and pose checks the configurations share
=================================  ===========================================================

Every stochastic function takes ``rng: np.random.Generator``; nothing here touches global random
state, so the same seed always gives the same readings. Each function draws a fixed number of
variates per call whatever the geometry (for example, one normal and one uniform per beam), so
the random stream does not depend on what a beam happens to hit.

Examples
--------
>>> from labkit.world import laser, laser_model
>>> simulate_scan is laser_model.simulate_scan and LaserConfig is laser.LaserConfig
True
"""

from __future__ import annotations

from labkit.world.ips import IPSConfig, sample_ips
from labkit.world.laser import LaserConfig, kinect_config, lidar360_config
from labkit.world.laser_model import simulate_scan
from labkit.world.odometry import Odometer, OdometryConfig, noisy_odometry_increment

__all__ = [
    "IPSConfig",
    "LaserConfig",
    "Odometer",
    "OdometryConfig",
    "kinect_config",
    "lidar360_config",
    "noisy_odometry_increment",
    "sample_ips",
    "simulate_scan",
]
