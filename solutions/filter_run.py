"""The whole particle filter of notebook 04 on a recorded run (not an exercise).

:func:`run_filter` starts from :func:`~solutions.particle_filter.init_particles` and takes one
:func:`~solutions.particle_filter.particle_filter_step` per IPS reading of a
:class:`labkit.world.RunLog`, with a sensor reset (:func:`_sensor_reset`) when a reading is too
surprising for the particles (a kidnapped robot, a filter that lost track); :class:`FilterTrack`
is what it returns, :func:`odometry_at` the odometry interpolated at the readings' times.

The exercises and the step itself live in :mod:`solutions.particle_filter`, which re-exports
this module's public names; this module imports it, so the re-export is made on first use there
(a module ``__getattr__``) rather than by a circular import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.filtering import FilterParams
from labkit.world import RunLog, load_world
from solutions.particle_filter import (
    _LOG_2PI,
    _step,
    _wrap,
    estimate_pose,
    init_particles,
    low_variance_resample,
)

__all__ = ["RESET_CHI2", "FilterTrack", "odometry_at", "run_filter"]

FloatArray = NDArray[np.float64]


RESET_CHI2: Final[float] = 16.27
"""Sensor-reset threshold: the 0.999 quantile of chi-square with 3 degrees of freedom."""


def _surprise(log_evidence: float, params: FilterParams) -> float:
    """``d2 = 2 log(L0 / L)``: how surprising a reading is to the particles.

    ``L = sum_i w_i p(z | x_i)`` is the reading's predictive density under the particles
    (``log_evidence``) and ``L0 = p(z | x = z)`` its largest possible value. For a filter that
    tracks, ``d2`` is close to a chi-square with 3 degrees of freedom (the squared Mahalanobis
    distance of the reading from the particles, plus a small term for the particles' spread).
    """
    sxy, syaw = params.sigma_xy, params.sigma_yaw
    log_l0 = -(_LOG_2PI + 2.0 * math.log(sxy)) - (0.5 * _LOG_2PI + math.log(syaw))
    return 2.0 * (log_l0 - log_evidence)


def _sensor_reset(
    particles: FloatArray,
    weights: FloatArray,
    ips_pose: FloatArray,
    d2: float,
    params: FilterParams,
    rng: np.random.Generator,
) -> tuple[FloatArray, FloatArray, float]:
    """Replace a fraction ``f = 1 - exp(-(d2 - RESET_CHI2) / 2)`` of the particles by the reading's.

    The particles replaced are chosen at random after resampling to equal weights; their new
    poses are drawn from the reading's own distribution ``N(z, diag(sigma_xy^2, sigma_xy^2,
    sigma_yaw^2))``. Returns the new particles, weights and ``f``.
    """
    frac = 1.0 - math.exp(-0.5 * (d2 - RESET_CHI2))
    n = particles.shape[0]
    m = int(rng.binomial(n, frac))
    if m == 0:
        return particles, weights, frac
    if not np.all(weights == weights[0]):
        particles = particles[low_variance_resample(weights, rng)]
    out = particles.copy()
    slots = rng.choice(n, size=m, replace=False)
    z = rng.standard_normal((m, 3))
    sxy, syaw = params.sigma_xy, params.sigma_yaw
    out[slots, 0] = ips_pose[0] + sxy * z[:, 0]
    out[slots, 1] = ips_pose[1] + sxy * z[:, 1]
    out[slots, 2] = _wrap(ips_pose[2] + syaw * z[:, 2])
    return out, np.full(n, 1.0 / n), frac


@dataclass(frozen=True)
class FilterTrack:
    """What :func:`run_filter` returns: one row per filter step (one per IPS reading).

    Attributes
    ----------
    t : ndarray of float64, shape (K,)
        Step times, seconds (the IPS reading times of the log).
    pose : ndarray of float64, shape (K, 3)
        Estimated poses ``(x, y, theta)`` after each step
        (:func:`~solutions.particle_filter.estimate_pose`), world frame, metres and radians,
        theta in ``[-pi, pi)``.
    ess : ndarray of float64, shape (K,)
        Effective sample size after weighting, before any resampling, particles.
    resampled : ndarray of bool, shape (K,)
        Whether the step resampled.
    reset : ndarray of float64, shape (K,)
        Fraction of the particles the sensor reset replaced at each step (0 when it did not).
    """

    t: FloatArray
    pose: FloatArray
    ess: FloatArray
    resampled: NDArray[np.bool_]
    reset: FloatArray


def odometry_at(log: RunLog, t: ArrayLike) -> FloatArray:
    """Odometry pose(s) of a log at time(s) ``t``, interpolated between odometry samples.

    ``x`` and ``y`` linearly, theta along the unwrapped heading (odometry at 20 Hz turns far
    less than pi between samples), then wrapped; times outside the odometry's span take the
    first or last sample (the robot has not moved yet, or the log has ended).

    Parameters
    ----------
    log : labkit.world.RunLog
        A run with at least one odometry sample.
    t : float or array_like of float, shape (K,)
        Times, seconds.

    Returns
    -------
    ndarray of float64, shape (3,) or (K, 3)
        Odometry poses, odom frame.

    Examples
    --------
    >>> log = RunLog(name="d", source="sim:test", odom_t=[0.0, 1.0], odom_twist=[[0, 0], [0, 0]],
    ...              odom_pose=[[0.0, 0.0, 3.0], [1.0, 0.0, -3.0]])
    >>> odometry_at(log, [0.5, 2.0]).round(4).tolist()
    [[0.5, 0.0, -3.1416], [1.0, 0.0, -3.0]]
    """
    if log.odom_t.shape[0] == 0:
        raise ValueError(f"odometry_at: the log {log.name!r} has no odometry (odom_t is empty)")
    tq = np.asarray(t, dtype=np.float64)
    ts, op = log.odom_t, log.odom_pose
    theta = np.unwrap(op[:, 2])
    out = np.stack(
        [np.interp(tq, ts, op[:, 0]), np.interp(tq, ts, op[:, 1]), np.interp(tq, ts, theta)],
        axis=-1,
    )
    out[..., 2] = _wrap(out[..., 2])
    return out


def _log_bounds(log: RunLog) -> tuple[float, float, float, float]:
    """The initial particles' box for a log: its world's, else its IPS readings' with a margin.

    The world's box for a simulated log (``source = "sim:<world>"``), else the box of the IPS
    readings with a 2 m margin.
    """
    if log.source.startswith("sim:"):
        try:
            return load_world(log.source[4:]).bounds
        except (FileNotFoundError, ValueError, KeyError):
            pass
    if log.ips_pose.shape[0] == 0:
        raise ValueError(f"run_filter: cannot choose bounds for {log.name!r}: no IPS readings")
    lo = log.ips_pose[:, :2].min(axis=0) - 2.0
    hi = log.ips_pose[:, :2].max(axis=0) + 2.0
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def run_filter(
    log: RunLog,
    n_particles: int,
    params: FilterParams,
    rng: np.random.Generator,
    bounds: tuple[float, float, float, float] | None = None,
    sensor_reset: bool = True,
) -> FilterTrack:
    """Run the IPS particle filter over a whole recorded run.

    The filter starts from :func:`~solutions.particle_filter.init_particles` (uniform over
    ``bounds`` and yaw, equal weights) and takes one
    :func:`~solutions.particle_filter.particle_filter_step` per IPS reading, at the reading's
    time: the prediction uses the odometry displacement since the previous reading
    (:func:`odometry_at`, interpolated to the readings' own timestamps), the correction the
    reading. Stepping at the reading rate rather than at the odometry rate is what AMCL does
    (it filters when the sensor and enough motion come in) and it matters: the variances of
    table 5.6 grow with the *square* of each step's motion, so cutting the same motion into
    ``k`` steps divides the predicted spread by ``sqrt(k)``, and the alphas only mean what they
    say for a fixed step.

    Parameters
    ----------
    log : labkit.world.RunLog
        A run with odometry (``odom_t``, ``odom_pose``) and IPS readings (``ips_t``,
        ``ips_pose``); its ground truth is not used.
    n_particles : int
        Number of particles, ``>= 1``.
    params : labkit.filtering.FilterParams
        Noise model and resampling policy.
    rng : numpy.random.Generator
        Source of randomness (initialisation, then every step's draws).
    bounds : tuple of 4 floats, optional
        ``(xmin, ymin, xmax, ymax)`` of the initial particles, metres. Default: the world's
        area for a simulated run (``log.source == "sim:<world>"``), else the box of the IPS
        readings with a 2 m margin.

    Returns
    -------
    FilterTrack
        Times, estimated poses, effective sample sizes and resampling flags, one per reading.

    Raises
    ------
    ValueError
        If the log has no IPS readings or no odometry, or on invalid arguments.

    Examples
    --------
    >>> from labkit.world import load_log
    >>> from labkit.world.make_logs import LOGS_DIR
    >>> log = load_log(LOGS_DIR / "lab_room_lidar.npz")
    >>> track = run_filter(log, 500, FilterParams(), np.random.default_rng(0))
    >>> track.pose.shape == (len(log.ips_t), 3)
    True
    >>> err = np.linalg.norm(track.pose[-20:, :2] - log.pose_at(track.t[-20:])[:, :2], axis=1)
    >>> bool(err.max() < 0.5)
    True
    """
    if not isinstance(log, RunLog):
        raise ValueError(f"run_filter: log must be a labkit RunLog, found {type(log).__name__}")
    if log.ips_t.shape[0] == 0:
        raise ValueError(f"run_filter: the log {log.name!r} has no IPS readings (ips_t is empty)")
    box = _log_bounds(log) if bounds is None else bounds
    particles = init_particles(n_particles, box, rng)
    n = particles.shape[0]
    weights = np.full(n, 1.0 / n)
    ts = log.ips_t
    odom = odometry_at(log, ts)
    k = ts.shape[0]
    poses = np.empty((k, 3), dtype=np.float64)
    ess = np.empty(k, dtype=np.float64)
    resampled = np.zeros(k, dtype=bool)
    reset = np.zeros(k, dtype=np.float64)
    surprised = True  # a uniform particle set has not found the robot yet
    for i in range(k):  # a loop over time steps; each step is vectorised over the particles
        prev = odom[i - 1] if i > 0 else odom[0]
        z = log.ips_pose[i]
        particles, weights, info = _step(particles, weights, prev, odom[i], z, params, rng)
        ess[i], resampled[i] = info.ess, info.resampled
        d2 = _surprise(info.log_evidence, params)
        if sensor_reset and d2 > RESET_CHI2 and surprised:
            particles, weights, reset[i] = _sensor_reset(particles, weights, z, d2, params, rng)
        surprised = d2 > RESET_CHI2
        poses[i] = estimate_pose(particles, weights)
    return FilterTrack(t=ts.copy(), pose=poses, ess=ess, resampled=resampled, reset=reset)
