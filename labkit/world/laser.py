"""The laser scanner's description: :class:`LaserConfig` and the two sensors the kit simulates.

A :class:`LaserConfig` fixes a planar range sensor's beam fan, valid interval, noise, dropout
rate, scan rate and mounting; :meth:`LaserConfig.geometry` gives the fixed
``sensor_msgs/LaserScan`` fields of its scans (:class:`labkit.scan.ScanGeometry`). The presets
are a TurtleBot3-style 360 degree lidar (:func:`lidar360_config`) and the seed lab's Kinect
"fake laser" (:func:`kinect_config`). How a scan is produced from a configuration is
:func:`labkit.world.laser_model.simulate_scan`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from labkit.scan import ScanGeometry
from labkit.world.validate import check_field, is_finite_real, is_real

__all__ = ["LaserConfig", "kinect_config", "lidar360_config"]

_FULL_CIRCLE_TOL = 1e-9


@dataclass(frozen=True)
class LaserConfig:
    """A planar range sensor: beam fan, valid interval, noise, dropouts and rate.

    Parameters
    ----------
    n_beams : int
        Number of beams, ``>= 1``.
    fov : float
        Field of view, radians, in ``(0, 2 pi]``. A partial fan is spread symmetrically about
        the sensor's x axis: ``angle_min = -fov / 2`` and ``angle_increment = fov / (n_beams -
        1)``, so the first and last beams lie on the edges of the fan. A full circle
        (``fov >= 2 pi - 1e-9``) uses ``angle_min = -pi`` and ``angle_increment = 2 pi /
        n_beams`` so that no direction is measured twice. A single beam (``n_beams == 1``)
        points straight ahead with ``angle_increment = 0``.
    range_min, range_max : float
        Valid readings lie in ``[range_min, range_max]``, metres, ``0 <= range_min <
        range_max < inf``.
    range_noise_std : float, default 0
        Constant part of the range noise standard deviation, metres, ``>= 0``.
    range_noise_quadratic : float, default 0
        Range-dependent part, 1/m, ``>= 0``: the noise std at true range ``r`` is
        ``range_noise_std + range_noise_quadratic * r**2`` metres (depth cameras such as the
        Kinect have an error growing with the square of the distance).
    dropout_prob : float, default 0
        Probability that a reading fails and reports NaN, in ``[0, 1]``.
    rate_hz : float, default 10
        Scan rate, Hz, ``> 0`` (used by the recorder, not by :func:`simulate_scan`).
    mount_x : float, default 0
        Sensor position forward of the robot centre along its heading, metres (negative:
        behind the centre). The scan's origin is this point, not the robot centre.
    no_return_value : float, default inf
        What a beam reports when nothing is hit within ``range_max``: ``+inf`` per REP 117
        (TurtleBot3 lidar driver), NaN for the Kinect fake laser (``depthimage_to_laserscan``),
        or a finite value above ``range_max`` as some drivers use. It must be an invalid
        reading: NaN, ``+inf`` or a finite value ``> range_max``.

    Raises
    ------
    ValueError
        Naming the field, the expected values and the value found.

    Examples
    --------
    >>> cfg = LaserConfig(n_beams=5, fov=np.pi, range_min=0.1, range_max=4.0)
    >>> cfg.geometry().angles().round(4).tolist()
    [-1.5708, -0.7854, 0.0, 0.7854, 1.5708]
    >>> LaserConfig(n_beams=4, fov=2 * np.pi, range_min=0.1, range_max=4.0).geometry().angles()
    array([-3.14159265, -1.57079633,  0.        ,  1.57079633])
    >>> LaserConfig(n_beams=5, fov=np.pi, range_min=0.1, range_max=4.0, dropout_prob=1.5)
    Traceback (most recent call last):
    ...
    ValueError: LaserConfig.dropout_prob must be a probability in [0, 1], found 1.5
    """

    n_beams: int
    fov: float
    range_min: float
    range_max: float
    range_noise_std: float = 0.0
    range_noise_quadratic: float = 0.0
    dropout_prob: float = 0.0
    rate_hz: float = 10.0
    mount_x: float = 0.0
    no_return_value: float = math.inf

    def __post_init__(self) -> None:
        c = "LaserConfig"
        n = self.n_beams
        check_field(
            isinstance(n, int | np.integer) and not isinstance(n, bool) and n >= 1,
            c,
            "n_beams",
            "an integer >= 1",
            n,
        )
        check_field(
            is_finite_real(self.fov) and 0.0 < self.fov <= math.tau + _FULL_CIRCLE_TOL,
            c,
            "fov",
            "in (0, 2 pi] radians",
            self.fov,
        )
        check_field(
            is_finite_real(self.range_min) and self.range_min >= 0.0,
            c,
            "range_min",
            "finite and >= 0 metres",
            self.range_min,
        )
        check_field(
            is_finite_real(self.range_max) and self.range_max > self.range_min,
            c,
            "range_max",
            f"finite and > range_min = {self.range_min!r} metres",
            self.range_max,
        )
        for name in ("range_noise_std", "range_noise_quadratic"):
            value = getattr(self, name)
            check_field(is_finite_real(value) and value >= 0.0, c, name, "finite and >= 0", value)
        check_field(
            is_finite_real(self.dropout_prob) and 0.0 <= self.dropout_prob <= 1.0,
            c,
            "dropout_prob",
            "a probability in [0, 1]",
            self.dropout_prob,
        )
        check_field(
            is_finite_real(self.rate_hz) and self.rate_hz > 0.0,
            c,
            "rate_hz",
            "finite and > 0 Hz",
            self.rate_hz,
        )
        check_field(is_finite_real(self.mount_x), c, "mount_x", "finite metres", self.mount_x)
        v = self.no_return_value
        check_field(
            is_real(v) and (math.isnan(v) or v > self.range_max),
            c,
            "no_return_value",
            f"an invalid reading: nan, +inf or a value > range_max = {self.range_max!r}",
            v,
        )

    @property
    def full_circle(self) -> bool:
        """Whether the fan covers the full circle (``fov >= 2 pi - 1e-9``)."""
        return self.fov >= math.tau - _FULL_CIRCLE_TOL

    def geometry(self) -> ScanGeometry:
        """The scan's fixed ``LaserScan`` fields (beam directions in the sensor frame, range).

        Returns
        -------
        ScanGeometry
            ``angle_min``, ``angle_increment`` (radians), ``n_beams``, ``range_min`` and
            ``range_max`` (metres) as described in the class docstring.
        """
        n = int(self.n_beams)
        if n == 1:
            angle_min, inc = 0.0, 0.0
        elif self.full_circle:
            angle_min, inc = -math.pi, math.tau / n
        else:
            angle_min, inc = -0.5 * self.fov, self.fov / (n - 1)
        return ScanGeometry(
            angle_min=angle_min,
            angle_increment=inc,
            n_beams=n,
            range_min=float(self.range_min),
            range_max=float(self.range_max),
        )


#: The Kinect fake laser of the seed lab; the fields not given keep LaserConfig's defaults.
_KINECT = LaserConfig(
    n_beams=640,
    fov=math.radians(57.0),
    range_min=0.45,
    range_max=4.0,
    range_noise_std=0.002,
    range_noise_quadratic=0.0028,
    dropout_prob=0.01,
    no_return_value=math.nan,
)

#: A TurtleBot3 LDS-01-like lidar: a full circle, constant noise, ``+inf`` for no return.
_LIDAR360 = LaserConfig(
    n_beams=360,
    fov=math.tau,
    range_min=0.12,
    range_max=3.5,
    range_noise_std=0.01,
    dropout_prob=0.005,
)


def kinect_config(**overrides: Any) -> LaserConfig:
    """The seed lab's Kinect "fake laser" (``depthimage_to_laserscan``), TurtleBot 2 style.

    640 beams over 57 degrees, valid from 0.45 m to 4.0 m, sampled at 10 Hz for data collection
    (the camera itself runs at 30 Hz). Noise std ``0.002 + 0.0028 r**2`` metres (about 3 mm at
    0.5 m, 2.7 cm at 3 m, 4.7 cm at 4 m, in line with published Kinect depth-error studies),
    1 % dropouts, and NaN for "no return" as the fake laser reports it.

    Parameters
    ----------
    **overrides
        Any :class:`LaserConfig` field, replacing the preset value (``n_beams=10`` gives the
        seed lab's downsampled scan).

    Returns
    -------
    LaserConfig
        The preset with the overrides applied, checked like any configuration.

    Examples
    --------
    >>> cfg = kinect_config(dropout_prob=0.0)
    >>> cfg.n_beams, round(float(np.degrees(cfg.fov)), 1), cfg.range_min, cfg.range_max
    (640, 57.0, 0.45, 4.0)
    >>> float(cfg.no_return_value), cfg.rate_hz, cfg.mount_x
    (nan, 10.0, 0.0)
    """
    return replace(_KINECT, **overrides)


def lidar360_config(**overrides: Any) -> LaserConfig:
    """A TurtleBot3 LDS-01-like 360 degree lidar.

    360 beams (1 degree apart, ``angle_min = -pi``), valid from 0.12 m to 3.5 m, 10 Hz,
    constant noise std 0.01 m, 0.5 % dropouts, ``+inf`` for "no return" (REP 117).

    Parameters
    ----------
    **overrides
        :class:`LaserConfig` fields to change, for example ``mount_x=-0.03`` for a lidar
        mounted 3 cm behind the robot centre.

    Returns
    -------
    LaserConfig
        A full-circle fan (``full_circle`` is true) unless ``fov`` is among the overrides.

    Examples
    --------
    >>> g = lidar360_config().geometry()
    >>> g.n_beams, g.angle_min, round(float(np.degrees(g.angle_increment)), 6), g.range_max
    (360, -3.141592653589793, 1.0, 3.5)
    >>> cfg = lidar360_config()
    >>> cfg.rate_hz, cfg.range_noise_quadratic, cfg.no_return_value
    (10.0, 0.0, inf)
    """
    return replace(_LIDAR360, **overrides)
