"""The laser's measurement model: from a pose in a world to one scan of noisy ranges.

:func:`simulate_scan` casts the beams of a :class:`~labkit.world.laser.LaserConfig` with
:func:`labkit.world.raycast.cast_rays`, then perturbs, censors and drops readings with REP 117
invalid-reading semantics (see :mod:`labkit.scan`). Every call draws the same number of variates
(one normal and one uniform per beam) whatever the beams hit, so the random stream does not
depend on the geometry.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.world.laser import LaserConfig
from labkit.world.raycast import cast_rays
from labkit.world.validate import as_pose

__all__ = ["simulate_scan"]


def simulate_scan(
    config: LaserConfig,
    pose: ArrayLike,
    segments: ArrayLike,
    circles: ArrayLike,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Simulate one laser scan from the robot at ``pose``.

    The sensor sits ``config.mount_x`` metres ahead of the robot centre along its heading;
    beam ``i`` points at world angle ``theta + config.geometry().angles()[i]``. Each beam's
    reading is produced as follows:

    1. The true range ``r`` is the distance to the first segment or circle hit within
       ``range_max`` (:func:`labkit.world.raycast.cast_rays`). A beam with no such hit reports
       ``config.no_return_value``; surfaces beyond ``range_max`` are never seen, even if noise
       could have pulled them inside.
    2. A hit is perturbed: ``z = r + N(0, sigma**2)`` with ``sigma = range_noise_std +
       range_noise_quadratic * r**2``.
    3. A noisy reading below ``range_min`` (whether the object was really that close or noise
       pushed it there) reports ``-inf``; one above ``range_max`` reports
       ``config.no_return_value``. Readings are never clipped into the valid interval, so a
       finite reading inside ``[range_min, range_max]`` is always a noisy hit and anything else
       is invalid (REP 117, :mod:`labkit.scan`). Near the interval edges this censoring slightly
       biases the valid readings (for example, of hits just inside ``range_max`` only those with
       negative noise remain valid).
    4. Independently, each beam drops out with probability ``dropout_prob`` and reports NaN,
       overriding the above.

    The robot's own body must not be among ``segments``/``circles`` (the caller excludes it).

    Parameters
    ----------
    config : LaserConfig
        The sensor.
    pose : array_like of float, shape (3,)
        Robot pose ``(x, y, theta)`` in the world frame, metres and radians.
    segments : array_like of float, shape (E, 4)
        World polygon edges ``[x0, y0, x1, y1]``, metres (may be empty).
    circles : array_like of float, shape (C, 3)
        Round obstacles ``[cx, cy, r]``, metres (may be empty).
    rng : numpy.random.Generator
        Source of noise; exactly ``n_beams`` standard normals then ``n_beams`` uniforms are
        drawn per call.

    Returns
    -------
    ndarray of float64, shape (n_beams,)
        Ranges in metres, with ``-inf``, NaN and ``no_return_value`` as described above.

    Examples
    --------
    A noiseless 360 degree lidar in the middle of a 4 m x 4 m room, 1.5 m from a pillar:

    >>> from labkit.world.laser import lidar360_config
    >>> room = np.array([[-2, -2, 2, -2], [2, -2, 2, 2], [2, 2, -2, 2], [-2, 2, -2, -2]])
    >>> cfg = lidar360_config(n_beams=4, range_noise_std=0.0, dropout_prob=0.0)
    >>> simulate_scan(cfg, [0, 0, 0], room, [[0, 1.5, 0.25]], np.random.default_rng(0))
    array([2.  , 2.  , 2.  , 1.25])

    The beam order is ``-pi`` (behind), ``-pi/2`` (right), ``0`` (ahead), ``pi/2`` (left).
    """
    p = as_pose(pose, "simulate_scan: pose")
    geometry = config.geometry()
    n = geometry.n_beams
    x, y, theta = p
    origin = np.array(
        [x + config.mount_x * math.cos(theta), y + config.mount_x * math.sin(theta)],
        dtype=np.float64,
    )
    true_r = cast_rays(origin, theta + geometry.angles(), segments, circles, config.range_max)

    gauss = rng.standard_normal(n)
    uniform = rng.random(n)

    hit = np.isfinite(true_r)
    ranges = np.full(n, config.no_return_value, dtype=np.float64)
    r = true_r[hit]
    sigma = config.range_noise_std + config.range_noise_quadratic * r * r
    noisy = r + sigma * gauss[hit]
    noisy = np.where(noisy < config.range_min, -np.inf, noisy)
    noisy = np.where(noisy > config.range_max, config.no_return_value, noisy)
    ranges[hit] = noisy
    ranges[uniform < config.dropout_prob] = np.nan
    return ranges
