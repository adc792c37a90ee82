"""Reference solutions of notebook 05 (lidar Monte Carlo localization on a known map, as AMCL).

The robot localizes with its own laser against a map it is given (notebook 02's map, or a
world's ground-truth raster), the way ROS AMCL does:

* :func:`likelihood_field` -- the map as distances to the nearest obstacle (Probabilistic
  Robotics 6.4);
* :func:`scan_log_likelihood` -- the likelihood-field scan model (table 6.3) for N particles at
  once, in log space, with the laser's mounting offset and optional tempering;
* :func:`augmented_mcl_update` and :func:`sample_free_poses` -- augmented MCL (table 8.3): the
  short- and long-term likelihood averages, how many random particles to inject, and random
  poses uniform over the free cells;
* :func:`kld_sample_size` and :func:`kld_bin_count` -- KLD-sampling (Fox 2003, table 8.4): how
  many particles the spread of the set needs;
* :func:`mcl_step` -- one filter step: motion (notebook 03), scan weights, selective resampling
  (notebook 04) with injection and adaptive size;
* :func:`run_mcl` and :class:`MCLTrack` -- the filter over a recorded
  :class:`labkit.world.RunLog` (for global localization: tempered adaptively while the cloud is
  spread, untempered once it is compact); :func:`world_map` and :func:`occupancy_map` build the
  :class:`labkit.localization.MCLMap` it localizes in.

Parameters, the step's state and the shared helpers are :mod:`labkit.localization`. Every
stochastic function takes an explicit ``rng: numpy.random.Generator`` (same seed, same result);
every function is vectorised over the particles; bad input raises ``ValueError`` naming the
argument, what was expected and what was found.

Why one file of this length: :mod:`autograder.solve` writes each exercise of the solved
notebook from this module's own source, the function with the module-level helpers it uses;
helpers imported from other ``solutions`` modules are replaced by the notebook's carry-over
cells (``sample_motion_odometry``, ``low_variance_resample``, ``estimate_pose``). So the
exercises and their private helpers stay together here. The whole-run driver (:func:`run_mcl`,
:class:`MCLTrack`, the map builders, some 370 lines at the end) is not an exercise; it stays
because it is what imports ``estimate_pose``, and the hidden-test wrappers
(``tests/autograder/test_hidden_05.py``) read notebook 05's carry-over functions from this
module's imports: moving it out means listing them there instead.

Examples
--------
A robot in a 4 m x 3 m room, its 8-beam scan seen from the truth and from a pose 0.3 m off:

>>> from labkit.grid import GridSpec
>>> from labkit.localization import MCLParams
>>> from labkit.scan import ScanGeometry
>>> grid = GridSpec(0.05, 80, 60)
>>> room = np.zeros(grid.shape, dtype=bool)
>>> room[[0, -1], :] = room[:, [0, -1]] = True  # the walls, one cell thick
>>> field = likelihood_field(room, grid, max_dist=2.0)
>>> geometry = ScanGeometry(-np.pi, np.pi / 4, 8, 0.1, 3.5)
>>> ranges = np.array([0.975, 1.344, 0.975, 1.344, 2.975, 2.107, 1.975, 1.406])
>>> ll = scan_log_likelihood([[1.0, 1.0, 0.0], [1.3, 1.0, 0.0]], ranges, geometry,
...                          [0.0, 0.0, 0.0], field, grid, MCLParams())
>>> bool(ll[0] > ll[1] + 5)
True
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage, stats

from labkit.grid import GridSpec
from labkit.localization import (
    COMPACT_SPREAD,
    OCCUPIED_THRESH,
    MCLMap,
    MCLParams,
    MCLState,
    as_occupancy,
    beam_indices,
    free_cells,
    is_compact,
    laser_mount,
    tempering_power,
)
from labkit.scan import ScanGeometry
from labkit.world import RunLog, World, load_world, occupancy_raster
from solutions.motion_models import sample_motion_odometry
from solutions.particle_filter import estimate_pose, low_variance_resample

__all__ = [
    "MCLTrack",
    "augmented_mcl_update",
    "kld_bin_count",
    "kld_sample_size",
    "likelihood_field",
    "mcl_step",
    "occupancy_map",
    "run_mcl",
    "sample_free_poses",
    "scan_log_likelihood",
    "world_map",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_TWO_PI: Final[float] = 2.0 * math.pi
_SQRT_2PI: Final[float] = math.sqrt(2.0 * math.pi)


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------


def _wrap(angle: ArrayLike) -> FloatArray:
    """Wrap angles to ``[-pi, pi)`` (the kit's convention)."""
    a = np.asarray(angle, dtype=np.float64)
    wrapped = a - _TWO_PI * np.floor((a + np.pi) / _TWO_PI)
    return np.where(wrapped >= np.pi, wrapped - _TWO_PI, wrapped)


def _array(value: ArrayLike, fn: str, name: str, what: str) -> FloatArray:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{fn}: {name} must be {what}, found {value!r}") from None


def _pose(value: ArrayLike, fn: str, name: str) -> FloatArray:
    p = _array(value, fn, name, "a pose (x, y, theta)")
    if p.shape != (3,) or not np.isfinite(p).all():
        raise ValueError(
            f"{fn}: {name} must be one finite pose (x, y, theta) of shape (3,), found "
            f"{p.tolist() if p.size <= 6 else p.shape}"
        )
    return p


def _particles(value: ArrayLike, fn: str) -> FloatArray:
    p = _array(value, fn, "particles", "an (N, 3) array of poses")
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0:
        raise ValueError(f"{fn}: particles must have shape (N, 3) with N >= 1, found {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError(f"{fn}: particles must be finite, found non-finite values")
    return p


def _count(value: object, fn: str, name: str, least: int) -> int:
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{fn}: {name} must be an integer >= {least}, found {value!r}")
    if value < least:
        raise ValueError(f"{fn}: {name} must be an integer >= {least}, found {value!r}")
    return int(value)


def _positive(value: object, fn: str, name: str, unit: str) -> float:
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)
    if not (ok and math.isfinite(float(value)) and float(value) > 0):  # type: ignore[arg-type]
        raise ValueError(f"{fn}: {name} must be a finite number > 0 ({unit}), found {value!r}")
    return float(value)  # type: ignore[arg-type]


_GENERATOR: Final[str] = "numpy.random.Generator (np.random.default_rng(seed))"


def _of_type(value: object, kind: type, fn: str, name: str, what: str) -> None:
    if not isinstance(value, kind):
        raise ValueError(f"{fn}: {name} must be a {what}, found {type(value).__name__}")


def _ranges(value: ArrayLike, geometry: ScanGeometry, fn: str) -> FloatArray:
    r = _array(value, fn, "ranges", "a 1-D array of readings in metres")
    if r.shape != (geometry.n_beams,):
        raise ValueError(
            f"{fn}: ranges must have shape ({geometry.n_beams},), one reading per beam of the "
            f"geometry, found {r.shape}"
        )
    return r


def _field(value: ArrayLike, grid: GridSpec, fn: str) -> FloatArray:
    f = _array(value, fn, "field", "an array of distances in metres")
    if f.shape != grid.shape:
        hint = " (transposed? arrays are (height, width))" if f.shape == grid.shape[::-1] else ""
        raise ValueError(
            f"{fn}: field must have the grid's shape (height, width) = {grid.shape}, found "
            f"{f.shape}{hint}"
        )
    if not (np.isfinite(f).all() and f.min() >= 0):
        raise ValueError(f"{fn}: field must hold finite distances >= 0 metres")
    return f


# --------------------------------------------------------------------------------------------
# 1. the likelihood field
# --------------------------------------------------------------------------------------------


def likelihood_field(
    occupancy: ArrayLike,
    grid: GridSpec,
    max_dist: float = 2.0,
    occupied_thresh: float = OCCUPIED_THRESH,
) -> FloatArray:
    """Distance from every cell of a map to the nearest obstacle, capped at ``max_dist``.

    Probabilistic Robotics 6.4: the likelihood-field model needs, for a beam's end point, the
    distance to the nearest obstacle of the map; computed once for every cell, the scan model
    becomes a table look-up. A cell is an obstacle when its occupancy probability is above
    ``occupied_thresh`` (``map_server``'s 0.65; unknown cells, such as notebook 02's prior 0.5,
    are not obstacles). The distance is the Euclidean distance between cell centres, in metres
    (:func:`scipy.ndimage.distance_transform_edt` of the non-obstacle cells, times the
    resolution): 0 on an obstacle, one resolution next to it. Distances above ``max_dist``
    (AMCL's ``laser_likelihood_max_dist``) are stored as ``max_dist``: so far from any
    obstacle, the beam's likelihood has reached its floor anyway. A map without obstacles is
    ``max_dist`` everywhere.

    Parameters
    ----------
    occupancy : array_like, shape (height, width)
        Occupancy probabilities in ``[0, 1]`` (a log-odds map: ``logodds_to_prob(map)``
        first), or a boolean raster, ``True`` where occupied
        (:func:`labkit.world.occupancy_raster`); indexed ``[iy, ix]``.
    grid : labkit.grid.GridSpec
        The map's grid (its resolution converts cells to metres).
    max_dist : float
        The cap, metres, ``> 0`` (default 2.0 m).
    occupied_thresh : float
        Probability above which a cell is an obstacle, in ``[0, 1)``.

    Returns
    -------
    ndarray of float64, shape (height, width)
        Distances in metres, in ``[0, max_dist]``, indexed ``[iy, ix]``.

    Raises
    ------
    ValueError
        Naming the argument: a map whose shape is not ``grid.shape``, non-finite values or
        values outside ``[0, 1]`` (a log-odds map), a ``max_dist`` that is not a number
        ``> 0``, a threshold outside ``[0, 1)``.

    Examples
    --------
    >>> from labkit.grid import GridSpec
    >>> grid = GridSpec(0.5, 5, 2)
    >>> likelihood_field([[0.9, 0.5, 0.1, 0.1, 0.1], [0.1] * 5], grid, max_dist=1.2).tolist()
    [[0.0, 0.5, 1.0, 1.2, 1.2], [0.5, 0.7071067811865476, 1.118033988749895, 1.2, 1.2]]
    """
    fn = "likelihood_field"
    _of_type(grid, GridSpec, fn, "grid", "labkit.grid.GridSpec")
    p = as_occupancy(occupancy, grid, name=f"{fn}: occupancy")
    cap = _positive(max_dist, fn, "max_dist", "metres")
    ok = isinstance(occupied_thresh, numbers.Real) and not isinstance(occupied_thresh, bool)
    if not (ok and 0.0 <= occupied_thresh < 1.0):
        raise ValueError(f"{fn}: occupied_thresh must be in [0, 1), found {occupied_thresh!r}")
    obstacle = p > occupied_thresh
    if not obstacle.any():
        return np.full(grid.shape, cap, dtype=np.float64)
    cells = ndimage.distance_transform_edt(~obstacle)  # to the nearest obstacle, in cells
    return np.minimum(np.asarray(cells, dtype=np.float64) * grid.resolution, cap)


# --------------------------------------------------------------------------------------------
# 2. the scan log-likelihood
# --------------------------------------------------------------------------------------------


def _hits(
    ranges: FloatArray, geometry: ScanGeometry, max_beams: int
) -> tuple[FloatArray, FloatArray]:
    """Readings and angles (laser frame) of the used beams that carry a hit, shape (M,) each.

    The beams of :func:`labkit.localization.beam_indices` whose reading is finite and in
    ``[range_min, range_max)``: a reading at ``range_max`` is a max-range reading (AMCL's
    ``>=``), and nan, infinities and readings below ``range_min`` carry no hit either.
    """
    idx = beam_indices(geometry.n_beams, max_beams)
    r = ranges[idx]
    with np.errstate(invalid="ignore"):
        hit = np.isfinite(r) & (r >= geometry.range_min) & (r < geometry.range_max)
    return r[hit], geometry.angles()[idx][hit]


def _beam_ends(
    ranges: FloatArray, geometry: ScanGeometry, mount: FloatArray, max_beams: int
) -> tuple[FloatArray, FloatArray]:
    """End points of the used beams (:func:`_hits`) in the robot frame, metres: ``(bx, by)``.

    A beam leaves the laser at ``mount[:2]`` in the direction ``mount[2] + angle``.
    """
    r, angle = _hits(ranges, geometry, max_beams)
    direction = mount[2] + angle
    return mount[0] + r * np.cos(direction), mount[1] + r * np.sin(direction)


def _log_p_hit(d: FloatArray, params: MCLParams, z_max: float) -> FloatArray:
    """``log(z_hit N(d; 0, sigma_hit) + z_rand / z_max)`` of distances ``d`` (a new array).

    Computed as ``log(exp(d^2 (-1 / (2 sigma^2))) (z_hit / (sigma sqrt(2 pi))) + z_rand /
    z_max)``, in that order. Without a random term (``z_rand = 0``) the logarithm is taken
    analytically, ``log(z_hit / (sigma sqrt(2 pi))) - d^2 / (2 sigma^2)``: the ``exp`` would
    underflow to 0 beyond ``d^2 / (2 sigma^2)`` of about 745, and the value must stay finite.
    """
    sigma = params.sigma_hit
    out = np.multiply(d, d)
    out *= -0.5 / (sigma * sigma)
    if params.z_rand == 0:
        out += math.log(params.z_hit / (sigma * _SQRT_2PI))
        return out
    np.exp(out, out=out)
    out *= params.z_hit / (sigma * _SQRT_2PI)
    out += params.z_rand / z_max
    return np.log(out, out=out)


_BLOCK: Final[int] = 1024
"""Particles per block in :func:`_scan_sums`: ``(1024, M)`` arrays that stay in the cache."""


def _scan_sums(
    p: FloatArray,
    bx: FloatArray,
    by: FloatArray,
    field: FloatArray,
    grid: GridSpec,
    params: MCLParams,
    z_max: float,
) -> FloatArray:
    """``sum_j log p`` over the beams ``(bx_j, by_j)`` (robot frame) for every particle, (N,).

    Particle ``i`` puts beam ``j``'s end point at ``(x + c bx - s by, y + s bx + c by)``
    (``c, s``: cosine and sine of its heading), that is in cell coordinates
    ``[c, -s, (x - origin_x) / res] . [bx / res, by / res, 1]`` (likewise y): for a block of
    particles, one ``(block, 3) @ (3, M)`` matrix product per coordinate (BLAS, far faster than
    the same sums as separate array operations), then the cells by truncation of the
    clipped coordinates, the look-up and the sum over the beams (a matrix-vector product with
    ones). Blocks of :data:`_BLOCK` particles, into arrays reused from block to block, so
    that everything stays in the cache.

    Two ways to the same numbers, whichever is cheaper: when the map has fewer cells than there
    are end points, :func:`_log_p_hit` of the whole field once (with a border of ``max_dist``
    cells for end points off the map: coordinates are clipped onto the border) and a look-up
    of log-likelihoods; else a look-up of distances (``max_dist`` off the map) and
    :func:`_log_p_hit` of those. Either way each beam scores ``_log_p_hit`` of the field's
    value in its end point's cell (of ``max_dist`` off the map), to rounding.
    """
    n, m = p.shape[0], bx.shape[0]
    res = grid.resolution
    h, w = grid.shape
    tabulate = h * w <= m * n
    if tabulate:
        table = np.full((h + 2, w + 2), params.max_dist)
        table[1:-1, 1:-1] = field
        values = _log_p_hit(table, params, z_max).ravel()
        shift, width = 1.0, w + 2  # cell ix of the map is column ix + 1 of the table
    else:
        values, shift, width = field.ravel(), 0.0, w
    beams = np.stack([bx / res, by / res, np.ones(m)])  # (3, M)
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    to_x = np.column_stack([c, -s, (p[:, 0] - grid.origin_x) / res + shift])  # (N, 3)
    to_y = np.column_stack([s, c, (p[:, 1] - grid.origin_y) / res + shift])
    out = np.empty(n)
    size = min(n, _BLOCK)
    fx, fy, scores = (np.empty((size, m)) for _ in range(3))
    ix, iy = (np.empty((size, m), dtype=np.intp) for _ in range(2))
    ones = np.ones(m)
    for lo in range(0, n, size):
        k = min(size, n - lo)
        block = slice(lo, lo + k)
        x, y, z, jx, jy = fx[:k], fy[:k], scores[:k], ix[:k], iy[:k]
        np.matmul(to_x[block], beams, out=x)  # cell coordinates of the end points
        np.matmul(to_y[block], beams, out=y)
        if tabulate:  # off the map: onto the border
            np.clip(x, 0.0, w + 1.0, out=x)
            np.clip(y, 0.0, h + 1.0, out=y)
        else:
            inside = (x >= 0.0) & (x < w) & (y >= 0.0) & (y < h)
            x *= inside  # off the map: cell (0, 0), replaced below
            y *= inside
        np.copyto(jx, x, casting="unsafe")  # >= 0 here: truncation is floor
        np.copyto(jy, y, casting="unsafe")
        jy *= width
        jy += jx
        values.take(jy, out=z)
        if not tabulate:
            np.copyto(z, params.max_dist, where=~inside)
            z[...] = _log_p_hit(z, params, z_max)
        np.matmul(z, ones, out=out[block])
    return out


def scan_log_likelihood(
    particles: ArrayLike,
    ranges: ArrayLike,
    geometry: ScanGeometry,
    laser_pose: ArrayLike,
    field: ArrayLike,
    grid: GridSpec,
    params: MCLParams,
) -> FloatArray:
    """Log-likelihood of one scan for every particle: the likelihood-field model, vectorised.

    Probabilistic Robotics table 6.3, as AMCL's ``likelihood_field`` model, for N particles at
    once (no Python loop over particles or beams):

    1. **Beams**: ``params.max_beams`` evenly spaced beams of the scan
       (:func:`labkit.localization.beam_indices`: beam 0, then one every ``n_beams /
       max_beams``); of those, a reading that carries no hit is skipped (not counted as a
       miss): ``nan``, ``+-inf``, below ``range_min``, and max-range readings ``r >=
       range_max`` (nothing was hit, so there is no end point to score).
    2. **End points**: the laser sits at ``laser_pose = (lx, ly, lyaw)`` in the robot frame; beam
       ``k`` (angle ``a_k``, reading ``r_k``) ends at ``(lx + r_k cos(lyaw + a_k), ly + r_k
       sin(lyaw + a_k))`` in the robot frame, and a particle ``(x, y, theta)`` puts that point
       at ``(x + c bx - s by, y + s bx + c by)`` in the world (``c, s = cos theta, sin theta``).
    3. **Field look-up**: the end point's cell ``ix = floor((ex - origin_x) / res)``, ``iy =
       floor((ey - origin_y) / res)``, and its distance ``d = field[iy, ix]`` (rows are y). An
       end point outside the map gets ``d = params.max_dist``.
    4. **Beam likelihood**: ``p = z_hit N(d; 0, sigma_hit) + z_rand / z_max``, the normal
       *density* ``exp(-d^2 / (2 sigma^2)) / (sigma sqrt(2 pi))`` (sigma, not sigma squared,
       under the square root) and ``z_max = geometry.range_max`` (AMCL leaves out the
       density's ``1 / (sigma sqrt(2 pi))``: its hits weigh 2x less against ``z_rand`` at
       sigma 0.2 m).
    5. **Sum in log space**: ``log p(z | x) = params.likelihood_power * sum_k log p_k``. The
       product of 30 to 60 beam likelihoods of a few units or a few hundredths each leaves
       float64's range after some hundreds of beams and, worse, makes every weight but one
       round to 0 once the filter exponentiates *differences*: keep logs. The sum treats the
       beams as independent, which they are not (neighbouring beams see the same wall, and
       every beam sees the same map errors), so the product is overconfident: a tempering
       power below 1 (or fewer beams) flattens it.

    A scan without any usable beam carries no information: all zeros.

    Parameters
    ----------
    particles : array_like of float, shape (N, 3)
        Particle poses, world frame, metres and radians.
    ranges : array_like of float, shape (B,)
        The scan's readings, metres, ``B = geometry.n_beams``; invalid readings allowed.
    geometry : labkit.scan.ScanGeometry
        Beam angles (laser frame) and valid range.
    laser_pose : array_like of float, shape (3,)
        The laser's pose in the robot frame, metres and radians
        (:func:`labkit.localization.laser_mount`).
    field : array_like of float, shape (height, width)
        The likelihood field (:func:`likelihood_field`), metres, indexed ``[iy, ix]``.
    grid : labkit.grid.GridSpec
        The field's grid.
    params : labkit.localization.MCLParams
        ``z_hit``, ``z_rand``, ``sigma_hit``, ``max_dist``, ``max_beams``,
        ``likelihood_power``.

    Returns
    -------
    ndarray of float64, shape (N,)
        Log-likelihoods (finite).

    Raises
    ------
    ValueError
        Naming the argument: malformed or non-finite particles or laser pose, ranges of
        another length than the geometry's beams, a field not of the grid's shape or with
        negative or non-finite distances, arguments of the wrong type.

    Examples
    --------
    One beam straight ahead that reads 1 m, from two particles, the map a wall at x = 2 m:

    >>> from labkit.localization import MCLParams
    >>> from labkit.scan import ScanGeometry
    >>> grid = GridSpec(0.5, 6, 2)  # cells 0.5 m wide, x from 0 to 3 m
    >>> field = likelihood_field([[0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 1, 0]], grid)
    >>> ll = scan_log_likelihood([[1.25, 0.25, 0.0], [0.25, 0.25, 0.0]], [1.0],
    ...                          ScanGeometry(0.0, 0.0, 1, 0.1, 3.5), [0, 0, 0], field, grid,
    ...                          MCLParams())
    >>> ll.round(4).tolist()  # d = 0 (the end in the wall's cell), d = 1 m
    [0.6467, -4.248]
    """
    fn = "scan_log_likelihood"
    p = _particles(particles, fn)
    _of_type(geometry, ScanGeometry, fn, "geometry", "labkit.scan.ScanGeometry")
    _of_type(grid, GridSpec, fn, "grid", "labkit.grid.GridSpec")
    _of_type(params, MCLParams, fn, "params", "labkit.localization.MCLParams")
    r = _ranges(ranges, geometry, fn)
    mount = _pose(laser_pose, fn, "laser_pose")
    f = _field(field, grid, fn)
    bx, by = _beam_ends(r, geometry, mount, params.max_beams)
    if bx.size == 0:
        return np.zeros(p.shape[0], dtype=np.float64)
    ll = _scan_sums(p, bx, by, f, grid, params, geometry.range_max)
    if params.likelihood_power != 1.0:
        ll *= params.likelihood_power
    return ll


# --------------------------------------------------------------------------------------------
# 3. augmented MCL
# --------------------------------------------------------------------------------------------


def augmented_mcl_update(
    w_slow: float, w_fast: float, w_avg: float, alpha_slow: float, alpha_fast: float
) -> tuple[float, float, float]:
    """Augmented MCL's averages and the probability of a random particle (table 8.3).

    The long- and short-term averages of the measurement likelihood follow the new average
    ``w_avg`` with rates ``alpha_slow << alpha_fast``::

        w_slow += alpha_slow (w_avg - w_slow)
        w_fast += alpha_fast (w_avg - w_fast)
        p_random = max(0, 1 - w_fast / w_slow)

    When the scans suddenly fit the particles much worse than they used to (the robot was
    carried away, or the filter converged on the wrong place), ``w_fast`` falls below
    ``w_slow`` and each resampled particle is replaced by a random pose with probability
    ``p_random``. An average that is still 0 (not started) is set to ``w_avg`` (AMCL's rule;
    table 8.3 leaves the start open, and starting at 0 would make ``w_slow`` take some
    ``1 / alpha_slow`` = 1000 updates to reach the likelihood's scale). ``p_random`` is 0
    while ``w_slow`` is 0.

    Parameters
    ----------
    w_slow, w_fast : float
        The averages so far, ``>= 0`` (0: not started).
    w_avg : float
        This update's average likelihood ``sum_i w_i p(z | x_i)`` over the particles (weights
        before this update, normalised), ``>= 0``.
    alpha_slow, alpha_fast : float
        Rates, ``0 < alpha_slow < alpha_fast <= 1`` (AMCL's recommended 0.001 and 0.1).

    Returns
    -------
    w_slow, w_fast, p_random : float
        The new averages and the probability, in ``[0, 1]``, that a resampled particle is
        replaced by a random one.

    Raises
    ------
    ValueError
        Naming the argument, for negative or non-finite values or rates out of order.

    Examples
    --------
    >>> augmented_mcl_update(0.0, 0.0, 2.0, 0.001, 0.1)  # the first update sets both
    (2.0, 2.0, 0.0)
    >>> w_slow, w_fast, p = augmented_mcl_update(2.0, 2.0, 0.0, 0.001, 0.1)  # a bad scan
    >>> round(w_slow, 4), round(w_fast, 4), round(p, 4)
    (1.998, 1.8, 0.0991)
    """
    fn = "augmented_mcl_update"
    values = {"w_slow": w_slow, "w_fast": w_fast, "w_avg": w_avg}
    for name, v in values.items():
        real = isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)
        if not (real and math.isfinite(float(v)) and float(v) >= 0):
            raise ValueError(f"{fn}: {name} must be a finite number >= 0, found {v!r}")
    a_slow = _positive(alpha_slow, fn, "alpha_slow", "a rate")
    a_fast = _positive(alpha_fast, fn, "alpha_fast", "a rate")
    if not a_slow < a_fast <= 1.0:
        raise ValueError(
            f"{fn}: need 0 < alpha_slow < alpha_fast <= 1, found alpha_slow={alpha_slow!r}, "
            f"alpha_fast={alpha_fast!r}"
        )
    slow, fast, avg = float(w_slow), float(w_fast), float(w_avg)
    slow = avg if slow == 0.0 else slow + a_slow * (avg - slow)
    fast = avg if fast == 0.0 else fast + a_fast * (avg - fast)
    p_random = max(0.0, 1.0 - fast / slow) if slow > 0.0 else 0.0
    return slow, fast, p_random


def sample_free_poses(
    n: int, free: ArrayLike, grid: GridSpec, rng: np.random.Generator
) -> FloatArray:
    """``n`` poses uniform over the free cells of a map and over all headings.

    Global localization starts from these, and augmented MCL injects them: a random particle
    inside a wall (or outside the building, or in an unexplored part of the map) only wastes a
    slot. Each pose is drawn in two steps, with equal probability for every free *area*: a free
    cell chosen uniformly (``rng.integers(n_free, size=n)``, the cells in ``np.flatnonzero``
    order), then a point uniform inside that cell and a heading uniform in ``[-pi, pi)``
    (``rng.random((n, 3))``: columns x, y, heading).

    Parameters
    ----------
    n : int
        Number of poses, ``>= 0``.
    free : array_like of bool, shape (height, width)
        The free cells (:func:`labkit.localization.free_cells`), indexed ``[iy, ix]``, at
        least one ``True``.
    grid : labkit.grid.GridSpec
        Their grid.
    rng : numpy.random.Generator
        Source of randomness (two calls, as above).

    Returns
    -------
    ndarray of float64, shape (n, 3)
        Poses in the world frame, metres and radians, each inside a free cell.

    Raises
    ------
    ValueError
        Naming the argument, for a negative count, a mask that is not boolean or not of the
        grid's shape or has no free cell, or an ``rng`` that is not a Generator.

    Examples
    --------
    >>> from labkit.grid import GridSpec
    >>> free = np.array([[False, True], [False, False]])  # only cell (iy=0, ix=1)
    >>> p = sample_free_poses(1000, free, GridSpec(0.5, 2, 2, 1.0, 0.0), np.random.default_rng(0))
    >>> bool(p[:, 0].min() >= 1.5 and p[:, 0].max() < 2.0 and p[:, 1].max() < 0.5)
    True
    """
    fn = "sample_free_poses"
    count = _count(n, fn, "n", 0)
    _of_type(grid, GridSpec, fn, "grid", "labkit.grid.GridSpec")
    mask = np.asarray(free)
    if mask.dtype != np.bool_:
        raise ValueError(f"{fn}: free must be a boolean array (True: free), found {mask.dtype}")
    if mask.shape != grid.shape:
        raise ValueError(f"{fn}: free must have the grid's shape {grid.shape}, found {mask.shape}")
    cells = np.flatnonzero(mask)
    if cells.size == 0:
        raise ValueError(f"{fn}: free has no free cell to draw poses from")
    _of_type(rng, np.random.Generator, fn, "rng", _GENERATOR)
    chosen = cells[rng.integers(cells.size, size=count)]
    u = rng.random((count, 3))
    iy, ix = np.divmod(chosen, grid.width)
    out = np.empty((count, 3), dtype=np.float64)
    out[:, 0] = grid.origin_x + (ix + u[:, 0]) * grid.resolution
    out[:, 1] = grid.origin_y + (iy + u[:, 1]) * grid.resolution
    out[:, 2] = _wrap(-np.pi + _TWO_PI * u[:, 2])
    return out


# --------------------------------------------------------------------------------------------
# 4. KLD-sampling
# --------------------------------------------------------------------------------------------


def _kld_bound(k: IntArray, kld_err: float, z: float) -> FloatArray:
    """Fox's bound ``(k - 1) / (2 err) (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) z)^3``.

    For ``k >= 2`` bins (0 for ``k <= 1``: one bin needs no particles beyond the minimum).
    """
    km1 = np.maximum(np.asarray(k, dtype=np.float64) - 1.0, 1.0)
    b = 2.0 / (9.0 * km1)
    cube = 1.0 - b + np.sqrt(b) * z
    return np.where(np.asarray(k) >= 2, km1 / (2.0 * kld_err) * cube * cube * cube, 0.0)


def kld_sample_size(
    k: int, kld_err: float, kld_z: float, min_particles: int, max_particles: int
) -> int:
    """How many particles KLD-sampling needs for ``k`` occupied bins (Fox 2003, table 8.4).

    With ``n`` particles drawn from a distribution that occupies ``k`` bins of the histogram,
    the Kullback-Leibler divergence between the sample's histogram and the true one is, with
    probability ``kld_z = 1 - delta``, at most ``kld_err`` when ``n`` is at least the
    ``1 - delta`` quantile of chi-square with ``k - 1`` degrees of freedom divided by
    ``2 kld_err``. Wilson and Hilferty's approximation of that quantile gives::

        n = (k - 1) / (2 err) * (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) z)^3

    with ``z = scipy.stats.norm.ppf(kld_z)``, the upper ``1 - delta`` quantile of the standard
    normal (2.326 for 0.99; AMCL's code uses 0.99 itself as ``z``). The result is rounded up
    and clamped to ``[min_particles, max_particles]``; ``k <= 1`` needs only the minimum.

    Parameters
    ----------
    k : int
        Number of occupied (non-empty) bins, ``>= 0`` (:func:`kld_bin_count`).
    kld_err : float
        Largest KL divergence, ``> 0`` (AMCL's 0.01).
    kld_z : float
        The probability ``1 - delta``, in ``(0.5, 1)`` (AMCL's 0.99).
    min_particles, max_particles : int
        The clamp, ``1 <= min_particles <= max_particles`` (AMCL's 500 and 5000).

    Returns
    -------
    int
        The number of particles.

    Raises
    ------
    ValueError
        Naming the argument, for a negative or non-integer ``k``, ``kld_err <= 0``, ``kld_z``
        outside ``(0.5, 1)``, or limits out of order.

    Examples
    --------
    >>> [kld_sample_size(k, 0.01, 0.99, 500, 5000) for k in (1, 5, 10, 50, 100)]
    [500, 666, 1085, 3747, 5000]
    """
    fn = "kld_sample_size"
    bins = _count(k, fn, "k", 0)
    err = _positive(kld_err, fn, "kld_err", "a KL divergence")
    real = isinstance(kld_z, numbers.Real) and not isinstance(kld_z, bool)
    if not (real and 0.5 < kld_z < 1.0):
        raise ValueError(f"{fn}: kld_z must be a probability in (0.5, 1), found {kld_z!r}")
    lo = _count(min_particles, fn, "min_particles", 1)
    hi = _count(max_particles, fn, "max_particles", 1)
    if lo > hi:
        raise ValueError(f"{fn}: need min_particles <= max_particles, found {lo} > {hi}")
    n = float(_kld_bound(np.array([bins]), err, float(stats.norm.ppf(kld_z)))[0])
    return int(min(max(math.ceil(n), lo), hi))


def _bin_keys(p: FloatArray, bin_size: tuple[float, float, float]) -> IntArray:
    """One int64 key per particle: its bin ``floor(x / bx), floor(y / by), floor(theta / bt)``."""
    cells = np.floor(p / np.asarray(bin_size)).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    return (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]


def kld_bin_count(particles: ArrayLike, bin_size: ArrayLike) -> int:
    """The number of occupied bins of a particle set: KLD-sampling's ``k``.

    The pose space is cut into bins ``bin_size = (bx, by, btheta)`` (AMCL: 0.5 m, 0.5 m, 10
    degrees); a particle ``(x, y, theta)`` lies in bin ``(floor(x / bx), floor(y / by),
    floor(theta / btheta))``. ``k`` counts the *distinct* bins that hold at least one particle,
    not the particles: 5000 particles in one bin give ``k = 1``.

    Parameters
    ----------
    particles : array_like of float, shape (N, 3)
        Particle poses, metres and radians (theta in ``[-pi, pi)``).
    bin_size : array_like of float, shape (3,)
        Bin sides, metres, metres, radians, each ``> 0``.

    Returns
    -------
    int
        ``k``, in ``[1, N]``.

    Raises
    ------
    ValueError
        Naming the argument, for a malformed particle set or bin size.

    Examples
    --------
    >>> p = np.array([[0.1, 0.1, 0.0], [0.4, 0.2, 0.1], [0.6, 0.1, 0.0], [0.1, 0.1, -0.1]])
    >>> kld_bin_count(p, (0.5, 0.5, np.radians(10)))  # x 0.6 and theta -0.1: two new bins
    3
    """
    fn = "kld_bin_count"
    p = _particles(particles, fn)
    b = _array(bin_size, fn, "bin_size", "3 numbers > 0")
    if b.shape != (3,) or not (np.isfinite(b).all() and b.min() > 0):
        raise ValueError(f"{fn}: bin_size must be 3 finite numbers > 0, found {bin_size!r}")
    keys = _bin_keys(p, (float(b[0]), float(b[1]), float(b[2])))
    return int(np.unique(keys).size)


# --------------------------------------------------------------------------------------------
# 5. the MCL step
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _StepInfo:
    """What one step did (for :func:`run_mcl`)."""

    updated: bool
    resampled: bool
    ess: float  # effective sample size after weighting (nan without an update)
    p_random: float  # probability of a random particle at this update (0 without injection)
    injected: int  # random particles put in at this step


def _beam_average(log_prior: FloatArray, log_lik: FloatArray, n_hits: int, power: float) -> float:
    """Augmented MCL's ``w_avg``: ``sum_i w_i exp(log p(z | x_i) / (power n_hits))``.

    The weighted average over the particles (weights before the update) of each particle's
    *per-beam* likelihood, the geometric mean of its beams' likelihoods (untempered), rather
    than of the whole scan's likelihood. Why: ``w_fast / w_slow`` must compare how well the
    scans fit over time, and the whole scan's likelihood changes by a factor of about
    ``e^0.65`` (a beam's best likelihood, 1.9) with every usable beam, and the shipped runs
    have from 15 to 57 usable beams of 60 from one scan to another; that alone would swing
    ``w_fast / w_slow`` by ``e^+-10`` and inject random particles into a filter that tracks
    well. Per beam, a scan that fits scores about ``e^0.6`` whatever its number of beams, a
    scan of a place the particles are not scores ``e^-1`` to ``e^-4``.
    """
    x = log_prior + log_lik / (power * n_hits)
    top = float(x.max())
    return math.exp(top) * float(np.exp(x - top).sum())


def _moved_enough(state: MCLState, odom_now: FloatArray, params: MCLParams) -> bool:
    """AMCL's update rule: forced, or moved ``>= update_min_d`` or turned ``>= update_min_a``."""
    if state.force_update:
        return True
    dx, dy = float(odom_now[0] - state.odom[0]), float(odom_now[1] - state.odom[1])
    turn = abs(float(_wrap(float(odom_now[2] - state.odom[2]))))
    return math.hypot(dx, dy) >= params.update_min_d or turn >= params.update_min_a


def _inject(
    particles: FloatArray,
    p_random: float,
    mcl_map: MCLMap,
    rng: np.random.Generator,
) -> NDArray[np.bool_]:
    """Replace each particle by a random free pose with probability ``p_random``, in place.

    Draws ``rng.random(N)`` (which slots), then :func:`sample_free_poses` for the chosen ones.
    Returns the mask of the replaced particles.
    """
    slots: NDArray[np.bool_] = np.less(rng.random(particles.shape[0]), p_random)
    m = int(slots.sum())
    if m:
        particles[slots] = sample_free_poses(m, mcl_map.free, mcl_map.grid, rng)
    return slots


def _kld_resample(
    particles: FloatArray,
    weights: FloatArray,
    p_random: float,
    mcl_map: MCLMap,
    params: MCLParams,
    rng: np.random.Generator,
) -> tuple[FloatArray, int]:
    """KLD-sampling (table 8.4), vectorised: the new particle set and how many are random.

    ``max_particles`` candidates drawn independently from the weights (``rng.random``, one
    uniform each, inverted on the cumulative weights), then, with augmented MCL, each replaced
    by a random free pose with probability ``p_random`` (:func:`_inject`). The new set is the
    shortest prefix of the candidates that holds at least :func:`kld_sample_size` of its own
    :func:`kld_bin_count` particles: where table 8.4, drawing one particle at a time, stops
    (with independent candidates every prefix is such a draw). Both sides grow with the prefix
    length ``n``, so the smallest ``n >= need(n)`` is the limit of ``n <- need(n)`` from
    ``n = min_particles``, which never passes it: a few calls, not one per candidate.
    """
    n_max = params.max_particles
    cumulative = np.cumsum(weights)
    idx = np.searchsorted(cumulative, rng.random(n_max) * cumulative[-1], side="right")
    candidates = particles[np.minimum(idx, weights.shape[0] - 1)]
    slots = _inject(candidates, p_random, mcl_map, rng) if p_random > 0 else None
    n = params.min_particles
    while True:  # n <= the answer at every turn; n grows strictly until it is reached
        k = kld_bin_count(candidates[:n], params.kld_bin)
        need = kld_sample_size(k, params.kld_err, params.kld_z, params.min_particles, n_max)
        if need <= n:
            break
        n = need
    return candidates[:n], 0 if slots is None else int(slots[:n].sum())


def _mcl_step(
    state: MCLState,
    odom_now: ArrayLike,
    ranges: ArrayLike,
    geometry: ScanGeometry,
    laser_pose: ArrayLike,
    mcl_map: MCLMap,
    params: MCLParams,
    rng: np.random.Generator,
) -> tuple[MCLState, _StepInfo]:
    """:func:`mcl_step`, also returning what happened (:class:`_StepInfo`)."""
    fn = "mcl_step"
    _of_type(state, MCLState, fn, "state", "labkit.localization.MCLState")
    _of_type(geometry, ScanGeometry, fn, "geometry", "labkit.scan.ScanGeometry")
    _of_type(mcl_map, MCLMap, fn, "mcl_map", "labkit.localization.MCLMap")
    _of_type(params, MCLParams, fn, "params", "labkit.localization.MCLParams")
    odom = _pose(odom_now, fn, "odom_now")
    r = _ranges(ranges, geometry, fn)
    mount = _pose(laser_pose, fn, "laser_pose")
    _of_type(rng, np.random.Generator, fn, "rng", _GENERATOR)
    if not _moved_enough(state, odom, params):
        return state, _StepInfo(False, False, math.nan, 0.0, 0)

    moved = sample_motion_odometry(state.particles, state.odom, odom, params.alphas, rng)
    grid = mcl_map.grid
    log_lik = scan_log_likelihood(moved, r, geometry, mount, mcl_map.distance, grid, params)
    with np.errstate(divide="ignore"):  # a weight of 0 is a log-weight of -inf
        log_prior = np.log(state.weights)
    log_w = log_lik + log_prior
    w = np.exp(log_w - log_w.max())  # normalised in log space: the largest term is exp(0)
    w /= w.sum()
    n_hits = _hits(r, geometry, params.max_beams)[0].size
    if n_hits:
        w_avg = _beam_average(log_prior, log_lik, n_hits, params.likelihood_power)
        w_slow, w_fast, p_random = augmented_mcl_update(
            state.w_slow, state.w_fast, w_avg, params.alpha_slow, params.alpha_fast
        )
    else:  # no usable beam: no evidence, nothing to average
        w_slow, w_fast, p_random = state.w_slow, state.w_fast, 0.0
    if not params.augmented:
        p_random = 0.0
    n = w.shape[0]
    ess = float(1.0 / np.dot(w, w))
    updates = state.updates_since_resample + 1
    if updates < params.resample_interval or ess >= params.resample_threshold * n:
        new = MCLState(moved, w, odom, False, updates, w_slow, w_fast)
        return new, _StepInfo(True, False, ess, p_random, 0)
    if params.kld:
        particles, injected = _kld_resample(moved, w, p_random, mcl_map, params, rng)
    else:
        particles = np.take(moved, low_variance_resample(w, rng), axis=0)
        injected = int(_inject(particles, p_random, mcl_map, rng).sum()) if p_random > 0 else 0
    m = particles.shape[0]
    new = MCLState(particles, np.full(m, 1.0 / m), odom, False, 0, w_slow, w_fast)
    return new, _StepInfo(True, True, ess, p_random, injected)


def mcl_step(
    state: MCLState,
    odom_now: ArrayLike,
    ranges: ArrayLike,
    geometry: ScanGeometry,
    laser_pose: ArrayLike,
    mcl_map: MCLMap,
    params: MCLParams,
    rng: np.random.Generator,
) -> MCLState:
    """One step of lidar Monte Carlo localization (AMCL's), given a new scan and odometry pose.

    1. **Update or wait.** Unless ``state.force_update``, nothing happens (the same ``state``
       is returned) until the odometry has moved ``>= params.update_min_d`` or turned ``>=
       params.update_min_a`` (wrapped) since ``state.odom``, the pose of the last update:
       scans taken standing still would re-count the same evidence over and over (they are
       not independent of each other: the map errors are the same each time), and would
       resample the cloud to nothing.
    2. **Predict**: every particle moves by the odometry displacement from ``state.odom`` to
       ``odom_now`` with notebook 03's model,
       :func:`~solutions.motion_models.sample_motion_odometry` (``params.alphas``).
    3. **Weight**: ``log w_i += scan_log_likelihood(...)`` (:func:`scan_log_likelihood` with
       ``mcl_map.distance`` and ``mcl_map.grid``), normalised in log space (subtract the
       largest before ``exp``).
    4. **Averages** (:func:`augmented_mcl_update`): ``w_avg = sum_i w_i p_i``, with the
       weights before this update and ``p_i`` particle ``i``'s likelihood *per beam*, the
       geometric mean ``exp(log p(z | x_i) / (likelihood_power M))`` over the scan's ``M``
       usable beams (the whole scan's likelihood grows by a factor of about 1.9 with each
       usable beam, and their number changes from scan to scan: per beam, the averages
       compare like with like); ``w_slow`` and ``w_fast`` are kept up to date in every mode
       (not changed by a scan without usable beams), ``p_random`` is used only with
       ``params.augmented``.
    5. **Resample** only when ``updates_since_resample + 1 >= params.resample_interval`` and
       the effective sample size ``1 / sum w_i^2`` is below ``params.resample_threshold * N``:
       resampling costs diversity, so do it when the weights have really degenerated, and not
       at two consecutive updates (AMCL: every ``resample_interval`` updates). Fixed size:
       notebook 04's :func:`~solutions.particle_filter.low_variance_resample`, then (augmented
       MCL) each new particle is replaced by a random pose with probability ``p_random``
       (:func:`sample_free_poses`). KLD (``params.kld``): the new set is drawn one particle at
       a time from the weights (each random with probability ``p_random``) until it holds
       :func:`kld_sample_size` of its :func:`kld_bin_count` particles (at least
       ``min_particles``, at most ``max_particles``). After resampling the weights are equal.
       Random particles are put in only when the step resamples (as in AMCL), and the particle
       count changes only then.

    A kidnapping needs nothing special: the scans stop fitting, ``w_fast`` drops below
    ``w_slow``, and augmented MCL injects random particles until some of them find the robot.

    Parameters
    ----------
    state : labkit.localization.MCLState
        The filter so far (:meth:`~labkit.localization.MCLState.start` for a fresh one).
    odom_now : array_like of float, shape (3,)
        The odometry pose at the scan (odom frame).
    ranges : array_like of float, shape (B,)
        The scan, metres, ``B = geometry.n_beams``.
    geometry : labkit.scan.ScanGeometry
        The scan's beam angles and valid range.
    laser_pose : array_like of float, shape (3,)
        The laser's pose in the robot frame (:func:`labkit.localization.laser_mount`).
    mcl_map : labkit.localization.MCLMap
        The likelihood field and the free cells.
    params : labkit.localization.MCLParams
        Every setting of the filter.
    rng : numpy.random.Generator
        Source of randomness, used only when the step updates, in this order: the motion noise
        (``3 N`` standard normals, see ``sample_motion_odometry``); when resampling with a
        fixed size, ``low_variance_resample``'s one uniform, then (augmented, ``p_random > 0``)
        ``rng.random(N)`` to pick the replaced particles and ``sample_free_poses``' draws for
        them; with KLD, ``rng.random(max_particles)`` for the candidates, then (augmented,
        ``p_random > 0``) ``rng.random(max_particles)`` and ``sample_free_poses``.

    Returns
    -------
    labkit.localization.MCLState
        The new state: particles and normalised weights (``N`` changes only with KLD),
        ``odom = odom_now`` after an update, ``force_update`` False, the resampling counter
        (0 after resampling), ``w_slow`` and ``w_fast``. The input state is unchanged.

    Raises
    ------
    ValueError
        Naming the argument: a state, geometry, map or params of the wrong type, a malformed
        or non-finite odometry or laser pose, ranges of another length than the geometry's.

    Examples
    --------
    >>> from labkit.localization import MCLMap, MCLParams, MCLState
    >>> from labkit.scan import ScanGeometry
    >>> grid = GridSpec(0.1, 40, 30)
    >>> room = np.zeros(grid.shape, dtype=bool)
    >>> room[[0, -1], :] = room[:, [0, -1]] = True
    >>> m = MCLMap(grid, likelihood_field(room, grid), ~room)
    >>> geometry = ScanGeometry(-np.pi, np.pi / 2, 4, 0.1, 3.5)
    >>> state = MCLState.start([[1.0, 1.0, 0.0], [2.5, 2.0, 1.0]], odom=[0.0, 0.0, 0.0])
    >>> ranges = [0.95, 0.95, 2.85, 1.85]  # back, right, ahead, left, from (1.0, 1.0, 0.0)
    >>> params = MCLParams(alphas=(0, 0, 0, 0))
    >>> new = mcl_step(state, [0.0, 0.0, 0.0], ranges, geometry, [0, 0, 0], m, params,
    ...                np.random.default_rng(0))
    >>> new.weights.round(3).tolist(), new.force_update
    ([1.0, 0.0], False)
    >>> mcl_step(new, [0.1, 0.0, 0.0], ranges, geometry, [0, 0, 0], m, params,
    ...          np.random.default_rng(0)) is new  # moved 0.1 m < update_min_d: no update
    True
    """
    new, _ = _mcl_step(state, odom_now, ranges, geometry, laser_pose, mcl_map, params, rng)
    return new


# --------------------------------------------------------------------------------------------
# the whole filter on a recorded run (not an exercise)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MCLTrack:
    """What :func:`run_mcl` returns: one row per scan of the log.

    Attributes
    ----------
    t : ndarray of float64, shape (S,)
        Scan times, seconds.
    pose : ndarray of float64, shape (S, 3)
        The estimate at each scan, world frame, metres and radians: the estimate of the last
        update (:func:`~solutions.particle_filter.estimate_pose`: the weighted mean, circular
        for the yaw) moved by the odometry since that update (as AMCL's ``map -> odom``
        transform does between updates).
    n_particles : ndarray of int64, shape (S,)
        The particle count after each scan.
    updated, resampled : ndarray of bool, shape (S,)
        Whether the step updated the filter, and whether it resampled.
    p_random : ndarray of float64, shape (S,)
        Augmented MCL's ``max(0, 1 - w_fast / w_slow)`` at each update (0 otherwise).
    injected : ndarray of int64, shape (S,)
        Random particles injected at each step.
    w_slow, w_fast : ndarray of float64, shape (S,)
        Augmented MCL's averages after each step (kept in every mode).
    compact : ndarray of bool, shape (S,)
        Whether the cloud was compact before the step (:func:`run_mcl`'s ``compact``), so that
        the step took the ``tracking`` settings; all False without them.
    power : ndarray of float64, shape (S,)
        The likelihood power of each step that updated (with ``min_ess``, the adaptive one);
        ``nan`` at the steps that did not update.
    """

    t: FloatArray
    pose: FloatArray
    n_particles: IntArray
    updated: NDArray[np.bool_]
    resampled: NDArray[np.bool_]
    p_random: FloatArray
    injected: IntArray
    w_slow: FloatArray
    w_fast: FloatArray
    compact: NDArray[np.bool_]
    power: FloatArray

    def error(self, truth: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Position error (metres) and absolute heading error (radians) against true poses.

        Parameters
        ----------
        truth : array_like of float, shape (S, 3)
            The true poses at the scans (``log.scan_pose``).

        Returns
        -------
        position, heading : ndarray of float64, shape (S,)
        """
        true = np.asarray(truth, dtype=np.float64)
        if true.shape != self.pose.shape:
            raise ValueError(
                f"MCLTrack.error: truth must have shape {self.pose.shape}, found {true.shape}"
            )
        position = np.hypot(*(self.pose[:, :2] - true[:, :2]).T)
        return position, np.abs(_wrap(self.pose[:, 2] - true[:, 2]))


def _carried(pose: FloatArray, odom_then: FloatArray, odom_now: FloatArray) -> FloatArray:
    """``pose`` moved by the odometry displacement from ``odom_then`` to ``odom_now``.

    The displacement is taken in ``odom_then``'s frame and applied in ``pose``'s: between two
    updates the estimate follows the odometry, as AMCL's published ``map -> odom`` transform
    makes it (otherwise the estimate would lag by up to ``update_min_d`` and ``update_min_a``).
    """
    dx, dy = odom_now[0] - odom_then[0], odom_now[1] - odom_then[1]
    c, s = math.cos(odom_then[2]), math.sin(odom_then[2])
    ahead, left = c * dx + s * dy, -s * dx + c * dy
    c, s = math.cos(pose[2]), math.sin(pose[2])
    turn = odom_now[2] - odom_then[2]
    return np.array(
        [pose[0] + c * ahead - s * left, pose[1] + s * ahead + c * left, _wrap(pose[2] + turn)]
    )


def _tempered(
    state: MCLState,
    odom_now: FloatArray,
    ranges: FloatArray,
    geometry: ScanGeometry,
    mount: FloatArray,
    mcl_map: MCLMap,
    params: MCLParams,
    min_ess: float,
) -> MCLParams:
    """``params`` with :func:`~labkit.localization.tempering_power` as its power, if it updates.

    The untempered likelihood of the scan at the particles as they are (before the step's
    motion); ``params`` unchanged when the step will not update (AMCL's ``update_min_*``).
    """
    if not _moved_enough(state, odom_now, params):
        return params
    whole = dataclasses.replace(params, likelihood_power=1.0)
    m = mcl_map
    log_lik = scan_log_likelihood(
        state.particles, ranges, geometry, mount, m.distance, m.grid, whole
    )
    alpha = tempering_power(log_lik, state.weights, min_ess, most=params.likelihood_power)
    return dataclasses.replace(params, likelihood_power=alpha)


def _compact_bounds(compact: object, fn: str) -> tuple[float, float]:
    """``compact`` as two positive finite numbers, or a ``ValueError`` naming it."""
    try:
        position, heading = (float(v) for v in compact)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ValueError(
            f"{fn}: compact must be two numbers (metres, radians), found {compact!r}"
        ) from None
    if not (0 < position < math.inf and 0 < heading < math.inf):
        raise ValueError(f"{fn}: compact must be two numbers > 0 and finite, found {compact!r}")
    return position, heading


def run_mcl(
    log: RunLog,
    mcl_map: MCLMap,
    particles: ArrayLike,
    params: MCLParams,
    rng: np.random.Generator,
    *,
    odom: ArrayLike | None = None,
    laser_pose: ArrayLike | None = None,
    tracking: MCLParams | None = None,
    compact: tuple[float, float] = COMPACT_SPREAD,
    min_ess: float | None = None,
) -> MCLTrack:
    """Run the filter over every scan of a recorded run.

    The filter starts from ``particles`` (equal weights, an update forced at the first scan:
    :meth:`~labkit.localization.MCLState.start`) and takes one :func:`mcl_step` per scan with
    the scan's odometry pose: tracking from a known start when the particles are drawn around
    it (:func:`labkit.localization.gaussian_poses`), global localization when they are uniform
    over the free cells (:func:`sample_free_poses`), a filter converged somewhere else for a
    kidnapping. The ground truth is not used; a kidnapped robot (the true pose jumps while the
    odometry goes on) needs nothing special.

    With ``tracking`` settings, a step whose cloud is *compact*
    (:func:`~labkit.localization.is_compact` with ``compact`` as its bounds)
    takes them instead of ``params``: global localization tempers its likelihood while the
    cloud is spread over several places (``params.likelihood_power < 1`` keeps them all alive
    until the scans tell them apart) and takes the full likelihood once it has collapsed onto
    one, so that KLD-sampling's particle count falls as the posterior narrows. A cloud split
    between two places is not compact, however tight each part.

    With ``min_ess``, the power of ``params`` is chosen anew at every update that takes them
    (adaptive tempering): :func:`~labkit.localization.tempering_power` of the scan's
    likelihood, at most ``params.likelihood_power``, so that the weights keep an effective
    sample size of ``min_ess * N``. The likelihood is taken at the particles before the step
    moves them (a stand-in for the moved ones: one more likelihood of the set per update, and
    :func:`mcl_step` itself is unchanged).

    Parameters
    ----------
    log : labkit.world.RunLog
        A run with scans (``scan_t``, ``scan_ranges``, ``scan_geometry``, ``scan_odom_pose``).
    mcl_map : labkit.localization.MCLMap
        The map to localize in (:func:`world_map`, :func:`occupancy_map`).
    particles : array_like of float, shape (N, 3)
        The initial particle set.
    params : labkit.localization.MCLParams
        Every setting of the filter.
    rng : numpy.random.Generator
        Source of randomness of every step.
    odom : array_like of float, shape (S, 3), optional
        Odometry poses at the scans; default ``log.scan_odom_pose``.
    laser_pose : array_like of float, shape (3,), optional
        The laser in the robot frame; default :func:`labkit.localization.laser_mount` of the log.
    tracking : labkit.localization.MCLParams, optional
        The settings of the steps that start from a compact cloud; default: ``params`` always.
    compact : (float, float), optional
        A cloud is compact below this position spread (metres) and heading spread (radians)
        (:func:`labkit.localization.is_compact`); default
        :data:`~labkit.localization.COMPACT_SPREAD`, 0.5 m and 0.3 rad (17 degrees).
    min_ess : float, optional
        In ``(0, 1]``: temper ``params``' steps adaptively to keep this share of the particles
        effective; default: ``params.likelihood_power`` as it is.

    Returns
    -------
    MCLTrack
        One row per scan.

    Raises
    ------
    ValueError
        If the log has no scans, ``odom`` has the wrong shape, or an argument is invalid.

    Examples
    --------
    >>> from labkit.localization import MCLParams, gaussian_poses
    >>> from labkit.world import load_log
    >>> from labkit.world.make_logs import LOGS_DIR
    >>> log = load_log(LOGS_DIR / "lab_room_lidar.npz")
    >>> rng = np.random.default_rng(0)
    >>> start = gaussian_poses(log.scan_pose[0], (0.3, 0.3, 0.2), 500, rng)
    >>> track = run_mcl(log, world_map("lab_room"), start, MCLParams(), rng)
    >>> position, heading = track.error(log.scan_pose)
    >>> bool(np.median(position) < 0.1), int(track.n_particles[-1])
    (True, 500)
    """
    fn = "run_mcl"
    _of_type(log, RunLog, fn, "log", "labkit RunLog")
    if log.n_scans == 0 or log.scan_geometry is None:
        raise ValueError(f"{fn}: the log {log.name!r} has no scans")
    odometry = log.scan_odom_pose if odom is None else _array(odom, fn, "odom", "(S, 3) poses")
    if odometry.shape != (log.n_scans, 3):
        raise ValueError(
            f"{fn}: odom must have shape ({log.n_scans}, 3), one pose per scan, found "
            f"{odometry.shape}"
        )
    mount = laser_mount(log) if laser_pose is None else _pose(laser_pose, fn, "laser_pose")
    if tracking is not None:
        _of_type(tracking, MCLParams, fn, "tracking", "labkit.localization.MCLParams")
    bounds = _compact_bounds(compact, fn)
    if min_ess is not None and not (
        isinstance(min_ess, numbers.Real) and not isinstance(min_ess, bool) and 0 < min_ess <= 1
    ):
        raise ValueError(f"{fn}: min_ess must be a number in (0, 1] or None, found {min_ess!r}")
    state = MCLState.start(_particles(particles, fn), odometry[0])
    s = log.n_scans
    pose = np.empty((s, 3))
    count = np.empty(s, dtype=np.int64)
    updated = np.zeros(s, dtype=bool)
    resampled = np.zeros(s, dtype=bool)
    p_random = np.zeros(s)
    injected = np.zeros(s, dtype=np.int64)
    w_slow, w_fast = np.zeros(s), np.zeros(s)
    tight = np.zeros(s, dtype=bool)
    power = np.full(s, math.nan)
    estimate = estimate_pose(state.particles, state.weights)
    for i in range(s):  # one step per scan; each step is vectorised over the particles
        if tracking is not None:
            tight[i] = is_compact(state.particles, state.weights, bounds)
        settings = tracking if tracking is not None and tight[i] else params
        if min_ess is not None and not tight[i]:
            scan = (log.scan_ranges[i], log.scan_geometry, mount)
            settings = _tempered(state, odometry[i], *scan, mcl_map, params, float(min_ess))
        state, info = _mcl_step(
            state, odometry[i], log.scan_ranges[i], log.scan_geometry, mount, mcl_map, settings, rng
        )
        if info.updated:
            estimate = estimate_pose(state.particles, state.weights)
            power[i] = settings.likelihood_power
        pose[i], count[i] = _carried(estimate, state.odom, odometry[i]), state.n_particles
        updated[i], resampled[i] = info.updated, info.resampled
        p_random[i], injected[i] = info.p_random, info.injected
        w_slow[i], w_fast[i] = state.w_slow, state.w_fast
    return MCLTrack(
        log.scan_t.copy(),
        pose,
        count,
        updated,
        resampled,
        p_random,
        injected,
        w_slow,
        w_fast,
        tight,
        power,
    )


def occupancy_map(occupancy: ArrayLike, grid: GridSpec, params: MCLParams | None = None) -> MCLMap:
    """The :class:`~labkit.localization.MCLMap` of an occupancy map.

    Parameters
    ----------
    occupancy : array_like, shape (height, width)
        Probabilities in ``[0, 1]`` (``logodds_to_prob`` of notebook 02's map) or a boolean
        raster.
    grid : labkit.grid.GridSpec
        Its grid.
    params : labkit.localization.MCLParams, optional
        For ``max_dist`` (default ``MCLParams()``).

    Returns
    -------
    labkit.localization.MCLMap
        :func:`likelihood_field` and :func:`labkit.localization.free_cells` of the map.
    """
    cap = (params or MCLParams()).max_dist
    return MCLMap(grid, likelihood_field(occupancy, grid, cap), free_cells(occupancy, grid))


def world_map(
    world: str | World,
    resolution: float = 0.05,
    params: MCLParams | None = None,
    boxes: bool = False,
) -> MCLMap:
    """The :class:`~labkit.localization.MCLMap` of a world's ground truth.

    The world's solids rasterised (:func:`labkit.world.occupancy_raster`) on the grid covering
    its bounds at ``resolution``. Free cells are those the robot can reach: the obstacle-free
    cells connected to the world's start pose (a world's bounds may reach beyond its outer
    walls, and random particles outside the building only waste slots).

    Movable boxes are left out by default: the robot pushes them (in the shipped
    ``warehouse_lidar`` run it pushes one along the top aisle), and a localization map, like a
    real building's, holds what stays put; the boxes are then unexplained readings, which the
    model's ``z_rand`` absorbs.

    Parameters
    ----------
    world : str or labkit.world.World
        A shipped world's name (``"office"``) or a world.
    resolution : float
        Cell side, metres (default 0.05 m, AMCL maps' usual).
    params : labkit.localization.MCLParams, optional
        For ``max_dist``.
    boxes : bool
        Draw the movable boxes at their start poses (default False).

    Returns
    -------
    labkit.localization.MCLMap

    Examples
    --------
    >>> m = world_map("lab_room")
    >>> m.grid.shape, float(m.distance.max()), round(float(m.free.mean()), 2)
    ((300, 300), 2.0, 0.21)
    """
    w = load_world(world) if isinstance(world, str) else world
    grid = GridSpec.covering(*w.bounds, resolution=resolution)
    raster = occupancy_raster(w, grid, movable_polygons=None if boxes else [])
    labels, _ = ndimage.label(~raster)
    ix = int((w.start_pose[0] - grid.origin_x) / resolution)
    iy = int((w.start_pose[1] - grid.origin_y) / resolution)
    free = labels == labels[iy, ix]
    cap = (params or MCLParams()).max_dist
    return MCLMap(grid, likelihood_field(raster, grid, cap), free)
