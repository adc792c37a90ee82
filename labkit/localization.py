"""Lidar Monte Carlo localization on a known map (notebook 05): parameters, state and helpers.

What the filter of notebook 05 (ROS AMCL's algorithm) is configured with and carries from step
to step, and the small pure helpers that students' code, demos and grading share:

* :class:`MCLParams` -- every number of the filter, with AMCL's defaults (and their ROS names);
* :class:`MCLState` -- what one MCL step hands to the next (particles, weights, the odometry
  pose of the last update, the resampling counter, augmented MCL's ``w_slow`` / ``w_fast``);
* :class:`MCLMap` -- the known map as the filter uses it: the likelihood field (distances to
  the nearest obstacle) and the free cells where random particles may be drawn;
* :func:`beam_indices` -- which beams of a scan the likelihood uses (evenly spaced);
* :func:`as_occupancy`, :func:`free_cells` -- reading an occupancy map (probabilities or a
  world's ground-truth raster) and its free cells (``map_server``'s ``free_thresh``);
* :func:`laser_mount` -- where the laser sits on the robot, from a recorded run;
* :func:`gaussian_poses` -- particles around a known start (AMCL's initial pose and covariance);
* :func:`cloud_spread`, :func:`is_compact`, :func:`tempering_power` -- how spread a cloud is
  and adaptive tempering, from :mod:`labkit.tempering` (re-exported here for notebook 05).

One module of some 650 lines, most of them docstrings: the types and helpers of one notebook's
filter, which its exercises, demos and grading import together.

Conventions as everywhere in the kit: SI units, poses ``(x, y, theta)`` with theta in
``[-pi, pi)``, grids indexed ``[iy, ix]`` (:class:`labkit.grid.GridSpec`), scans with
``sensor_msgs/LaserScan`` semantics (:class:`labkit.scan.ScanGeometry`).

Examples
--------
>>> p = MCLParams()
>>> p.z_hit, p.z_rand, p.sigma_hit, p.max_dist, p.max_beams
(0.95, 0.05, 0.2, 2.0, 30)
>>> beam_indices(360, 30)[:4].tolist()  # one beam in 12: every 12 degrees of a 360-beam lidar
[0, 12, 24, 36]
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.angles import normalize_angle
from labkit.grid import GridSpec
from labkit.tempering import COMPACT_SPREAD, cloud_spread, is_compact, tempering_power

__all__ = [
    "COMPACT_SPREAD",
    "FREE_THRESH",
    "OCCUPIED_THRESH",
    "MCLMap",
    "MCLParams",
    "MCLState",
    "as_occupancy",
    "beam_indices",
    "cloud_spread",
    "free_cells",
    "gaussian_poses",
    "is_compact",
    "laser_mount",
    "tempering_power",
]

FloatArray = NDArray[np.float64]

OCCUPIED_THRESH: Final[float] = 0.65
"""A cell whose occupancy probability is above this is an obstacle (``map_server``'s
``occupied_thresh``)."""

FREE_THRESH: Final[float] = 0.196
"""A cell whose occupancy probability is below this is free (``map_server``'s ``free_thresh``);
cells in between are unknown."""


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _check(ok: bool | np.bool_, name: str, expected: str, value: object) -> None:
    if not ok:
        raise ValueError(f"MCLParams.{name} must be {expected}, found {value!r}")


@dataclass(frozen=True)
class MCLParams:
    """Every number of the lidar Monte Carlo localization, with ROS AMCL's defaults.

    Parameters
    ----------
    alphas : tuple of 4 floats
        Odometry motion-model noise (``odom_alpha1..4``, default 0.2 each), as in
        :class:`labkit.filtering.FilterParams`: rotation from rotation, rotation from
        translation, translation from translation, translation from rotation; ``>= 0``.
    z_hit : float
        Weight of the Gaussian "hit" part of a beam's likelihood (``laser_z_hit``, 0.95), ``> 0``.
    z_rand : float
        Weight of the uniform "random reading" part (``laser_z_rand``, 0.05), ``>= 0``; its
        density is ``z_rand / z_max`` with ``z_max`` the laser's ``range_max``.
    sigma_hit : float
        Standard deviation of the hit part, metres (``laser_sigma_hit``, 0.2 m), ``> 0``.
    max_dist : float
        Largest obstacle distance the likelihood field stores, metres
        (``laser_likelihood_max_dist``, 2.0 m), ``> 0``; also the distance of a beam end point
        outside the map.
    max_beams : int
        How many beams of each scan the likelihood uses (``laser_max_beams``: AMCL 30, Nav2
        60), ``>= 1``; chosen evenly spaced by :func:`beam_indices`.
    likelihood_power : float
        Tempering exponent in ``(0, 1]`` (1: none): a particle's scan log-likelihood is
        multiplied by it, i.e. the product of the beams' likelihoods is raised to this power.
        Beams are not independent (neighbouring beams see the same wall, and the map's errors
        are shared by all of them), so the product over beams is overconfident; a power below
        1 (or fewer beams) flattens it.
    update_min_d : float
        Update only after the odometry moved this far since the last update, metres
        (``update_min_d``, 0.2 m), ``>= 0``.
    update_min_a : float
        ... or turned this much, radians (``update_min_a``, pi / 6), ``>= 0``.
    resample_interval : int
        At most one resampling every this many updates (``resample_interval``, 2), ``>= 1``.
    resample_threshold : float
        Resample (when the interval allows) only if the effective sample size is below this
        fraction of the particle count, in ``(0, 1]`` (1: whenever the interval allows, as
        AMCL does).
    augmented : bool
        Augmented MCL (Probabilistic Robotics table 8.3): inject random particles when the
        short-term average likelihood ``w_fast`` drops below the long-term one ``w_slow``.
    alpha_slow, alpha_fast : float
        Their smoothing rates (``recovery_alpha_slow`` 0.001, ``recovery_alpha_fast`` 0.1),
        ``0 < alpha_slow < alpha_fast <= 1``.
    kld : bool
        KLD-sampling (Fox 2003; table 8.4): the particle count adapts to the spread of the
        particles, between ``min_particles`` and ``max_particles``.
    kld_err : float
        Largest Kullback-Leibler error of the sample-based estimate (``kld_err``, 0.01), ``> 0``.
    kld_z : float
        Probability ``1 - delta`` that the error stays below ``kld_err`` (``kld_z``, 0.99), in
        ``(0.5, 1)``. The bound uses the upper ``1 - delta`` quantile of the standard normal,
        ``scipy.stats.norm.ppf(kld_z)`` (2.326 for 0.99); AMCL's code puts 0.99 itself where
        the quantile goes.
    min_particles, max_particles : int
        KLD's limits (``min_particles`` 500, ``max_particles`` 5000), ``1 <= min <= max``.
    kld_bin : tuple of 3 floats
        KLD's histogram bin: x and y in metres, yaw in radians (0.5 m, 0.5 m, 10 degrees:
        AMCL's kd-tree cells), each ``> 0``.

    Raises
    ------
    ValueError
        If a field is out of its range: the message names the field, its range and the value.

    Examples
    --------
    >>> p = MCLParams(max_beams=60, augmented=True)
    >>> p.alphas, p.alpha_slow, p.alpha_fast, round(p.update_min_a, 4)
    ((0.2, 0.2, 0.2, 0.2), 0.001, 0.1, 0.5236)
    >>> MCLParams(sigma_hit=0.0)
    Traceback (most recent call last):
    ...
    ValueError: MCLParams.sigma_hit must be a finite number > 0 (metres), found 0.0
    """

    alphas: tuple[float, float, float, float] = (0.2, 0.2, 0.2, 0.2)
    z_hit: float = 0.95
    z_rand: float = 0.05
    sigma_hit: float = 0.2
    max_dist: float = 2.0
    max_beams: int = 30
    likelihood_power: float = 1.0
    update_min_d: float = 0.2
    update_min_a: float = math.pi / 6
    resample_interval: int = 2
    resample_threshold: float = 0.5
    augmented: bool = False
    alpha_slow: float = 0.001
    alpha_fast: float = 0.1
    kld: bool = False
    kld_err: float = 0.01
    kld_z: float = 0.99
    min_particles: int = 500
    max_particles: int = 5000
    kld_bin: tuple[float, float, float] = (0.5, 0.5, math.radians(10.0))

    def __post_init__(self) -> None:
        try:
            alphas = tuple(float(a) for a in self.alphas)
        except (TypeError, ValueError):
            alphas = ()
        _check(
            len(alphas) == 4 and all(math.isfinite(a) and a >= 0 for a in alphas),
            "alphas",
            "4 finite numbers >= 0",
            self.alphas,
        )
        object.__setattr__(self, "alphas", alphas)
        positive = {
            "z_hit": "",
            "sigma_hit": " (metres)",
            "max_dist": " (metres)",
            "kld_err": "",
        }
        for name, unit in positive.items():
            v = getattr(self, name)
            _check(
                _is_real(v) and math.isfinite(v) and v > 0, name, f"a finite number > 0{unit}", v
            )
        for name, unit in {
            "z_rand": "",
            "update_min_d": " (metres)",
            "update_min_a": " (radians)",
        }.items():
            v = getattr(self, name)
            _check(
                _is_real(v) and math.isfinite(v) and v >= 0, name, f"a finite number >= 0{unit}", v
            )
        for name in ("max_beams", "resample_interval", "min_particles", "max_particles"):
            v = getattr(self, name)
            _check(
                isinstance(v, int | np.integer) and not isinstance(v, bool) and bool(v >= 1),
                name,
                "an integer >= 1",
                v,
            )
        _check(
            self.min_particles <= self.max_particles,
            "min_particles",
            f"<= max_particles = {self.max_particles!r}",
            self.min_particles,
        )
        for name in ("likelihood_power", "resample_threshold"):
            v = getattr(self, name)
            _check(_is_real(v) and 0 < v <= 1, name, "in (0, 1]", v)
        for name in ("augmented", "kld"):
            v = getattr(self, name)
            _check(isinstance(v, bool), name, "True or False", v)
        _check(
            _is_real(self.alpha_slow)
            and _is_real(self.alpha_fast)
            and 0 < self.alpha_slow < self.alpha_fast <= 1,
            "alpha_slow",
            f"in (0, alpha_fast) with alpha_fast = {self.alpha_fast!r} <= 1",
            self.alpha_slow,
        )
        _check(_is_real(self.kld_z) and 0.5 < self.kld_z < 1, "kld_z", "in (0.5, 1)", self.kld_z)
        try:
            bins = tuple(float(b) for b in self.kld_bin)
        except (TypeError, ValueError):
            bins = ()
        _check(
            len(bins) == 3 and all(math.isfinite(b) and b > 0 for b in bins),
            "kld_bin",
            "3 finite numbers > 0 (metres, metres, radians)",
            self.kld_bin,
        )
        object.__setattr__(self, "kld_bin", bins)


def _readonly(a: ArrayLike, dtype: type, name: str, what: str) -> NDArray[Any]:
    try:
        out: NDArray[Any] = np.array(a, dtype=dtype)  # a copy: the state owns its arrays
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, found {a!r}") from None
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class MCLState:
    """What one MCL step hands to the next.

    Arrays are stored as read-only float64 copies, so a step can never change its input.

    Parameters
    ----------
    particles : array_like of float, shape (N, 3)
        Particle poses, world frame, metres and radians, finite, ``N >= 1``.
    weights : array_like of float, shape (N,)
        Their weights, finite, ``>= 0``, summing to 1 (within 1e-9).
    odom : array_like of float, shape (3,)
        The odometry pose (odom frame) at the last update, or at the start: the motion since
        this pose is what the next update applies, and what ``update_min_d`` / ``update_min_a``
        are compared with.
    force_update : bool, default False
        Update at the next step even if the robot has not moved (AMCL does so on its first
        scan, so that a fresh particle set meets the map at once).
    updates_since_resample : int, default 0
        Sensor updates since the last resampling (``>= 0``), for ``resample_interval``.
    w_slow, w_fast : float, default 0.0
        Augmented MCL's long- and short-term averages of the scan likelihood (``>= 0``; 0: not
        started yet, the first average sets both, as AMCL does).

    Raises
    ------
    ValueError
        Naming the field, what it must be and what was found.

    Examples
    --------
    >>> s = MCLState.start(np.zeros((4, 3)), odom=[1.0, 2.0, 0.0])
    >>> s.weights.tolist(), s.force_update, s.w_slow
    ([0.25, 0.25, 0.25, 0.25], True, 0.0)
    >>> s.n_particles
    4
    """

    particles: FloatArray
    weights: FloatArray
    odom: FloatArray
    force_update: bool = False
    updates_since_resample: int = 0
    w_slow: float = 0.0
    w_fast: float = 0.0

    def __post_init__(self) -> None:
        c = "MCLState"
        p = _readonly(self.particles, np.float64, f"{c}.particles", "an (N, 3) array of poses")
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0:
            raise ValueError(f"{c}.particles must have shape (N, 3) with N >= 1, found {p.shape}")
        if not np.isfinite(p).all():
            raise ValueError(f"{c}.particles must be finite, found non-finite values")
        w = _readonly(self.weights, np.float64, f"{c}.weights", "an (N,) array of weights")
        if w.shape != (p.shape[0],):
            raise ValueError(
                f"{c}.weights must have shape ({p.shape[0]},), one per particle, found {w.shape}"
            )
        if not (np.isfinite(w).all() and w.min() >= 0 and abs(float(w.sum()) - 1.0) < 1e-9):
            raise ValueError(
                f"{c}.weights must be finite, >= 0 and sum to 1, found sum {float(w.sum())!r} "
                f"and minimum {float(w.min())!r}"
            )
        o = _readonly(self.odom, np.float64, f"{c}.odom", "a pose (x, y, theta)")
        if o.shape != (3,) or not np.isfinite(o).all():
            raise ValueError(f"{c}.odom must be one finite pose of shape (3,), found {o.tolist()}")
        if not isinstance(self.force_update, bool | np.bool_):
            raise ValueError(f"{c}.force_update must be True or False, found {self.force_update!r}")
        n = self.updates_since_resample
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 0:
            raise ValueError(f"{c}.updates_since_resample must be an integer >= 0, found {n!r}")
        for name in ("w_slow", "w_fast"):
            v = getattr(self, name)
            if not (_is_real(v) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{c}.{name} must be a finite number >= 0, found {v!r}")
            object.__setattr__(self, name, float(v))
        object.__setattr__(self, "particles", p)
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "odom", o)
        object.__setattr__(self, "force_update", bool(self.force_update))
        object.__setattr__(self, "updates_since_resample", int(n))

    @classmethod
    def start(cls, particles: ArrayLike, odom: ArrayLike) -> MCLState:
        """A fresh filter: equal weights, an update forced at the first step, averages unset.

        Parameters
        ----------
        particles : array_like of float, shape (N, 3)
            The initial particle set (for instance :func:`gaussian_poses` around a known start,
            or poses uniform over the free cells for global localization).
        odom : array_like of float, shape (3,)
            The odometry pose now.

        Returns
        -------
        MCLState
        """
        p = _readonly(particles, np.float64, "MCLState.particles", "an (N, 3) array of poses")
        o = _readonly(odom, np.float64, "MCLState.odom", "a pose (x, y, theta)")
        n = p.shape[0] if p.ndim == 2 else 0
        return cls(p, np.full(n, 1.0 / max(n, 1)), o, force_update=True)

    @property
    def n_particles(self) -> int:
        """The number of particles ``N``."""
        return int(self.particles.shape[0])


def as_occupancy(occupancy: ArrayLike, grid: GridSpec, name: str = "occupancy") -> FloatArray:
    """An occupancy map as float64 probabilities, checked against its grid.

    Parameters
    ----------
    occupancy : array_like, shape (height, width)
        Occupancy probabilities in ``[0, 1]`` (notebook 02's ``logodds_to_prob(map)``), or a
        boolean raster, ``True`` where occupied (:func:`labkit.world.occupancy_raster`).
        Indexed ``[iy, ix]``.
    grid : labkit.grid.GridSpec
        The map's grid: ``occupancy.shape`` must be ``grid.shape``.
    name : str
        The argument's name in error messages.

    Returns
    -------
    ndarray of float64, shape (height, width)
        Probabilities (a boolean raster becomes 1.0 and 0.0).

    Raises
    ------
    ValueError
        If the shape is not ``grid.shape`` (a transposed map, ``(width, height)``, included),
        a value is not finite, or a value lies outside ``[0, 1]`` (a log-odds map: convert it
        with ``logodds_to_prob`` first).

    Examples
    --------
    >>> g = GridSpec(1.0, 3, 2)
    >>> as_occupancy([[True, False, False], [False, False, True]], g).tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    >>> as_occupancy(np.full((2, 3), -5.0), g)
    Traceback (most recent call last):
    ...
    ValueError: occupancy must be probabilities in [0, 1], found -5.0: a log-odds map? ...
    """
    if not isinstance(grid, GridSpec):
        raise ValueError(f"grid must be a labkit.grid.GridSpec, found {type(grid).__name__}")
    try:
        p = np.asarray(occupancy, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be an array of probabilities, found {type(occupancy).__name__}"
        ) from None
    if p.shape != grid.shape:
        hint = " (transposed? arrays are (height, width))" if p.shape == grid.shape[::-1] else ""
        raise ValueError(
            f"{name} must have the grid's shape (height, width) = {grid.shape}, found "
            f"{p.shape}{hint}"
        )
    if not np.isfinite(p).all():
        raise ValueError(f"{name} must be finite, found {int((~np.isfinite(p)).sum())} bad values")
    lo, hi = float(p.min()), float(p.max())
    if lo < 0.0 or hi > 1.0:
        bad = lo if lo < 0.0 else hi
        raise ValueError(
            f"{name} must be probabilities in [0, 1], found {bad!r}: a log-odds map? Convert it "
            "with logodds_to_prob first"
        )
    return p


def free_cells(
    occupancy: ArrayLike, grid: GridSpec, free_thresh: float = FREE_THRESH
) -> NDArray[np.bool_]:
    """Mask of the map's free cells: occupancy probability below ``free_thresh``.

    Unknown cells (probabilities between ``free_thresh`` and the occupied threshold, such as
    notebook 02's prior 0.5) are not free: random particles are drawn where the map *knows*
    there is floor.

    Parameters
    ----------
    occupancy : array_like, shape (height, width)
        Probabilities or a boolean raster (see :func:`as_occupancy`).
    grid : labkit.grid.GridSpec
        The map's grid.
    free_thresh : float
        In ``(0, 1]``; default ``map_server``'s 0.196 (:data:`FREE_THRESH`).

    Returns
    -------
    ndarray of bool, shape (height, width)
        ``True`` for free cells, indexed ``[iy, ix]``.

    Examples
    --------
    >>> free_cells([[0.1, 0.5, 0.9]], GridSpec(1.0, 3, 1)).tolist()
    [[True, False, False]]
    """
    if not (_is_real(free_thresh) and 0.0 < free_thresh <= 1.0):
        raise ValueError(f"free_cells: free_thresh must be in (0, 1], found {free_thresh!r}")
    return as_occupancy(occupancy, grid) < free_thresh


@dataclass(frozen=True, eq=False)
class MCLMap:
    """The known map as the filter uses it: the likelihood field and the free cells.

    Parameters
    ----------
    grid : labkit.grid.GridSpec
        Placement and size of both arrays.
    distance : array_like of float, shape (height, width)
        The likelihood field: distance from each cell's centre to the nearest obstacle cell's
        centre, metres, ``>= 0``, capped at ``max_dist``; indexed ``[iy, ix]``.
    free : array_like of bool, shape (height, width)
        Where random particles may be drawn (global localization, augmented MCL's
        injection); at least one cell.

    Raises
    ------
    ValueError
        Naming the field, on shapes other than ``grid.shape``, negative or non-finite
        distances, or no free cell.

    Examples
    --------
    >>> m = MCLMap(GridSpec(0.5, 2, 1), [[0.0, 0.5]], [[False, True]])
    >>> m.distance.dtype, m.free.sum()
    (dtype('float64'), np.int64(1))
    """

    grid: GridSpec
    distance: FloatArray
    free: NDArray[np.bool_] = field(repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.grid, GridSpec):
            raise ValueError(
                f"MCLMap.grid must be a labkit.grid.GridSpec, found {type(self.grid).__name__}"
            )
        d = _readonly(self.distance, np.float64, "MCLMap.distance", "an array of distances")
        f = _readonly(self.free, np.bool_, "MCLMap.free", "a boolean array")
        for name, a in (("distance", d), ("free", f)):
            if a.shape != self.grid.shape:
                raise ValueError(
                    f"MCLMap.{name} must have the grid's shape {self.grid.shape}, found {a.shape}"
                )
        if not (np.isfinite(d).all() and d.min() >= 0):
            raise ValueError("MCLMap.distance must be finite and >= 0 metres")
        if not f.any():
            raise ValueError("MCLMap.free has no free cell: random particles need one")
        object.__setattr__(self, "distance", d)
        object.__setattr__(self, "free", f)


def beam_indices(n_beams: int, max_beams: int) -> NDArray[np.int64]:
    """The beams of a scan the likelihood uses: ``min(n_beams, max_beams)`` evenly spaced.

    Beam ``floor(k n_beams / m)`` for ``k = 0 .. m - 1``, ``m = min(n_beams, max_beams)``:
    beam 0 first, then one every ``n_beams / m`` beams, so that a full-circle scan is sampled
    evenly all round (AMCL takes every ``(n_beams - 1) // (max_beams - 1)``-th beam, which for
    360 beams gives the same 30 or 60 beams).

    Parameters
    ----------
    n_beams : int
        Beams in the scan, ``>= 1``.
    max_beams : int
        How many to use at most, ``>= 1``.

    Returns
    -------
    ndarray of int64, shape (m,)
        Strictly increasing beam indices in ``[0, n_beams)``.

    Examples
    --------
    >>> beam_indices(360, 60)[:3].tolist(), len(beam_indices(360, 60))
    ([0, 6, 12], 60)
    >>> beam_indices(180, 30)[-1], beam_indices(5, 30).tolist()
    (np.int64(174), [0, 1, 2, 3, 4])
    """
    for name, v in (("n_beams", n_beams), ("max_beams", max_beams)):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 1:
            raise ValueError(f"beam_indices: {name} must be an integer >= 1, found {v!r}")
    n = int(n_beams)
    m = min(n, int(max_beams))
    return (np.arange(m, dtype=np.int64) * n) // m


def laser_mount(log: Any) -> FloatArray:
    """Where a recorded run's laser sits on the robot: ``(x, y, yaw)`` in the robot frame.

    The scan's origin is this point and beam angles are measured from this yaw; the filter
    must place each beam's end point from it, not from the robot's centre. Read from the log's
    metadata: a simulated run's ``metadata["laser"]["mount_x"]`` (the simulated laser sits
    ``mount_x`` metres ahead of the centre, facing forward), a CARMEN log's
    ``robot_frontlaser_offset`` parameter (ahead, facing forward); ``(0, 0, 0)`` when the log
    says nothing. Every shipped run has its laser at the centre (``mount_x`` 0, and 0.0 in the
    Intel log).

    Parameters
    ----------
    log : labkit.world.RunLog
        A recorded run.

    Returns
    -------
    ndarray of float64, shape (3,)
        Metres, metres, radians.

    Examples
    --------
    >>> from labkit.world import RunLog
    >>> laser_mount(RunLog(name="a", source="sim:x", metadata={"laser": {"mount_x": -0.03}}))
    array([-0.03,  0.  ,  0.  ])
    """
    meta = getattr(log, "metadata", None)
    if not isinstance(meta, dict):
        raise ValueError(f"laser_mount: log must be a labkit RunLog, found {type(log).__name__}")
    x = 0.0
    laser = meta.get("laser")
    params = meta.get("carmen_params")
    try:
        if isinstance(laser, dict) and "mount_x" in laser:
            x = float(laser["mount_x"])
        elif isinstance(params, dict) and "robot_frontlaser_offset" in params:
            x = float(str(params["robot_frontlaser_offset"]).split()[0])
    except (TypeError, ValueError, IndexError):
        raise ValueError(
            f"laser_mount: the log {log.name!r} has an unreadable laser offset in its metadata"
        ) from None
    if not math.isfinite(x):
        raise ValueError(f"laser_mount: the log {log.name!r} has a non-finite laser offset {x!r}")
    return np.array([x, 0.0, 0.0], dtype=np.float64)


def gaussian_poses(pose: ArrayLike, std: ArrayLike, n: int, rng: np.random.Generator) -> FloatArray:
    """``n`` poses drawn around a known pose: independent normal errors in x, y and yaw.

    AMCL's initial pose with its diagonal covariance (``initial_cov_xx``, ``_yy``, ``_aa``:
    defaults 0.5 m, 0.5 m and pi / 12 rad standard deviations).

    Parameters
    ----------
    pose : array_like of float, shape (3,)
        The mean pose, metres and radians.
    std : array_like of float, shape (3,)
        Standard deviations in x, y (metres) and yaw (radians), ``>= 0``.
    n : int
        Number of poses, ``>= 1``.
    rng : numpy.random.Generator
        One call ``rng.standard_normal((n, 3))``.

    Returns
    -------
    ndarray of float64, shape (n, 3)
        Yaw wrapped to ``[-pi, pi)``.

    Examples
    --------
    >>> p = gaussian_poses([1.0, 2.0, 3.1], [0.0, 0.0, 0.1], 1000, np.random.default_rng(0))
    >>> p.shape, bool(np.all(p[:, :2] == [1.0, 2.0])), bool(np.all(np.abs(p[:, 2]) < np.pi))
    ((1000, 3), True, True)
    """
    fn = "gaussian_poses"
    m = np.asarray(pose, dtype=np.float64)
    s = np.asarray(std, dtype=np.float64)
    if m.shape != (3,) or not np.isfinite(m).all():
        raise ValueError(f"{fn}: pose must be one finite pose (x, y, theta), found {pose!r}")
    if s.shape != (3,) or not (np.isfinite(s).all() and s.min() >= 0):
        raise ValueError(f"{fn}: std must be 3 finite numbers >= 0, found {std!r}")
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise ValueError(f"{fn}: n must be an integer >= 1, found {n!r}")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"{fn}: rng must be a numpy.random.Generator, found {type(rng).__name__}")
    out = m + s * rng.standard_normal((int(n), 3))
    out[:, 2] = normalize_angle(out[:, 2])
    return out
