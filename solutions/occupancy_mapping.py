"""Reference solutions of notebook 02 (occupancy-grid mapping with log-odds).

A map is a float64 array of log-odds, shaped ``(height, width)`` and indexed ``[iy, ix]`` like
every array over a :class:`labkit.grid.GridSpec`. One scan adds, along every beam, the inverse
sensor model's increment ``l_free`` to the cells the beam passed through and ``l_occ`` to the
cell where it ended on a hit; the result is clamped to ``[l_min, l_max]``
(:class:`labkit.mapping.MappingParams`). A beam is trusted only up to
``MappingParams.usable_range`` (infinite by default): beyond it, nothing is marked, neither
free nor occupied.

This module is self-contained (graders call its functions next to a student's namespace): its
beam tracing uses the same closed-form Bresenham as :func:`solutions.grids_and_bresenham.bresenham`
(ties round half up in the minor coordinate), vectorised over all the beams of a scan.

The seed lab's mapping bugs, each avoided here: its Bresenham vectors were never cleared between
beams (every beam re-freed all earlier beams' cells, hits included); out-of-map end points were
clamped to the positive edge; the cell index flipped y; the log-odds were clamped at +-50.
"""

from __future__ import annotations

import numbers

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

__all__ = [
    "build_map",
    "integrate_scan",
    "inverse_sensor_model",
    "logodds_to_prob",
    "prob_to_logodds",
]


def prob_to_logodds(p: ArrayLike) -> float | NDArray[np.float64]:
    """Log-odds ``log(p / (1 - p))`` of probabilities.

    Parameters
    ----------
    p : float or array_like of float, any shape
        Probabilities strictly between 0 and 1.

    Returns
    -------
    float or ndarray of float64
        A float for a scalar input, else an array of the same shape as ``p``.

    Raises
    ------
    ValueError
        Naming ``p``, for non-finite values or values outside ``(0, 1)`` (whose log-odds are
        infinite or undefined).

    Examples
    --------
    >>> prob_to_logodds(0.5)
    0.0
    >>> prob_to_logodds([0.9, 0.4]).round(4).tolist()
    [2.1972, -0.4055]
    """
    try:
        a = np.asarray(p, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"prob_to_logodds: p must be probabilities (numbers), found {type(p).__name__}"
        ) from None
    bad = ~(np.isfinite(a) & (a > 0.0) & (a < 1.0))
    if np.any(bad):
        first = a[bad].flat[0]
        raise ValueError(
            f"prob_to_logodds: p must be strictly between 0 and 1, found {float(first)!r} "
            f"({int(bad.sum())} bad value(s))"
        )
    out = np.log(a) - np.log1p(-a)
    return float(out) if out.ndim == 0 else out


def logodds_to_prob(logodds: ArrayLike) -> float | NDArray[np.float64]:
    """Probabilities ``1 / (1 + exp(-l))`` from log-odds, stable for any finite log-odds.

    Parameters
    ----------
    logodds : float or array_like of float, any shape
        Log-odds, finite (``+-inf`` also map cleanly to 1 and 0; ``nan`` stays ``nan``).

    Returns
    -------
    float or ndarray of float64
        Probabilities in ``[0, 1]``; a float for a scalar input, else the same shape.

    Notes
    -----
    Computed from ``e = exp(-|l|) <= 1``, which never overflows: ``1 / (1 + e)`` for ``l >= 0``
    and ``e / (1 + e)`` for ``l < 0``.

    Examples
    --------
    >>> logodds_to_prob(0.0)
    0.5
    >>> logodds_to_prob([-1000.0, 0.0, 1000.0]).tolist()
    [0.0, 0.5, 1.0]
    >>> round(logodds_to_prob(prob_to_logodds(0.9)), 12)
    0.9
    """
    a = np.asarray(logodds, dtype=np.float64)
    e = np.exp(-np.abs(a))
    out = np.where(a >= 0.0, 1.0 / (1.0 + e), e / (1.0 + e))
    return float(out) if out.ndim == 0 else out


def inverse_sensor_model(
    ray_cells: ArrayLike, hit: bool, l_occ: float, l_free: float
) -> NDArray[np.float64]:
    """Log-odds increments for the cells of one traced beam.

    Parameters
    ----------
    ray_cells : array_like of int, shape (n, 2)
        The beam's cells ``[ix, iy]`` from the robot's cell to the end cell inclusive (as
        Bresenham traces them).
    hit : bool
        Whether the beam ended on an obstacle (a valid reading) in its last cell.
    l_occ, l_free : float
        Log-odds increments of a hit and of a pass-through (``MappingParams.l_occ``, ``l_free``).

    Returns
    -------
    ndarray of float64, shape (n,)
        ``l_free`` for every cell, except the last, which gets ``l_occ`` when ``hit``. An empty
        beam (``n == 0``) gives shape ``(0,)``.

    Examples
    --------
    >>> inverse_sensor_model([[0, 0], [1, 0], [2, 1]], True, 2.0, -0.5).tolist()
    [-0.5, -0.5, 2.0]
    >>> inverse_sensor_model([[0, 0], [1, 0]], False, 2.0, -0.5).tolist()
    [-0.5, -0.5]
    >>> inverse_sensor_model(np.empty((0, 2)), True, 2.0, -0.5).shape
    (0,)
    """
    cells = np.asarray(ray_cells)
    if cells.ndim != 2 or cells.shape[1] != 2:
        if cells.size == 0:
            return np.empty(0, dtype=np.float64)
        raise ValueError(
            f"inverse_sensor_model: ray_cells must have shape (n, 2), found {cells.shape}"
        )
    out = np.full(cells.shape[0], float(l_free), dtype=np.float64)
    if hit and out.size:
        out[-1] = float(l_occ)
    return out


def _trace_beams(
    grid: GridSpec, pose: NDArray[np.float64], ends: NDArray[np.float64], hits: NDArray[np.bool_]
) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """Cells of many Bresenham beams from the robot's cell, as flat grid indices.

    Parameters
    ----------
    grid : GridSpec
        The map.
    pose : ndarray of float64, shape (3,)
        Robot pose; only ``x, y`` are used.
    ends : ndarray of float64, shape (K, 2)
        World end points of the beams, metres.
    hits : ndarray of bool, shape (K,)
        Whether each beam's last cell is a hit.

    Returns
    -------
    flat : ndarray of intp, shape (N,)
        ``iy * width + ix`` of every traced cell inside the grid, beam after beam.
    occupied : ndarray of bool, shape (N,)
        True for a hit beam's last cell.
    """
    res = grid.resolution
    origin = np.array([grid.origin_x, grid.origin_y])
    c0 = np.floor((pose[:2] - origin) / res)
    c1 = np.floor((ends - origin) / res)
    d = c1 - c0  # (K, 2) cell steps, integral floats
    m = np.abs(d).max(axis=1)  # Bresenham steps per beam
    n = (m + 1).astype(np.intp)  # cells per beam
    total = int(n.sum())
    # Ragged layout: beam k owns rows first[k] : first[k] + n[k]; t counts 0..m[k] within it.
    last = np.cumsum(n) - 1
    t = np.arange(total, dtype=np.float64) - np.repeat(last - m, n)
    mm = np.repeat(np.maximum(m, 1.0), n)
    # Closed-form Bresenham, rounding half up: floor(t * d / m + 1/2). In float64 this is exact:
    # t * d is an exact integer, the division is correctly rounded, a tie quotient (k + 1/2) is
    # representable exactly, and any other quotient is at least 1 / (2 m) away from a tie.
    ix = np.floor(t * np.repeat(d[:, 0], n) / mm + 0.5) + c0[0]
    iy = np.floor(t * np.repeat(d[:, 1], n) / mm + 0.5) + c0[1]
    occupied = np.zeros(total, dtype=bool)
    occupied[last[hits]] = True
    inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
    flat = (iy[inside] * grid.width + ix[inside]).astype(np.intp)
    return flat, occupied[inside]


def integrate_scan(
    logodds: ArrayLike,
    grid: GridSpec,
    pose: ArrayLike,
    ranges: ArrayLike,
    geometry: ScanGeometry,
    params: MappingParams,
) -> NDArray[np.float64]:
    """The log-odds map after one laser scan (a new array; the input is not modified).

    Parameters
    ----------
    logodds : array_like of float, shape (height, width)
        Current log-odds map, indexed ``[iy, ix]``.
    grid : GridSpec
        Placement and size of the map.
    pose : array_like of float, shape (3,)
        Pose ``(x, y, theta)`` of the sensor in the world, metres and radians.
    ranges : array_like of float, shape (geometry.n_beams,)
        Readings, metres (``sensor_msgs/LaserScan`` semantics).
    geometry : ScanGeometry
        Beam directions (beam ``i`` at world angle ``theta + angle_min + i * angle_increment``)
        and valid interval ``[range_min, range_max]``.
    params : MappingParams
        Increments ``l_occ``, ``l_free``, clamp ``[l_min, l_max]`` and ``usable_range``.

    Returns
    -------
    ndarray of float64, shape (height, width)
        ``clip(logodds + increments, l_min, l_max)`` (every cell is clamped).

    Raises
    ------
    ValueError
        If ``logodds`` does not have ``grid.shape``, ``pose`` is not 3 finite numbers or
        ``ranges`` does not hold ``geometry.n_beams`` readings.

    Notes
    -----
    Per beam:

    * a **valid** reading (finite, in ``[range_min, range_max]``) up to the usable range
      ``u = params.usable_range`` (``r <= u``, the bound included) traces Bresenham from the
      robot's cell to the cell of the hit point: ``l_free`` for the cells before it, ``l_occ``
      for the hit cell;
    * a valid reading **beyond the usable range** (``r > u``) is not trusted as a hit: it
      traces free cells up to ``u`` along the beam, its last cell included, and marks nothing
      occupied (GMapping's ``maxUrange``);
    * a **no-return** reading (``+inf``, or finite above ``range_max``) traces free cells up to
      ``min(range_max, u)`` along the beam and marks nothing occupied;
    * any other reading (``nan``, ``-inf``, below ``range_min``) changes nothing.

    With the default ``u = inf`` the usable range changes nothing.

    Cells outside the grid are dropped (beams that leave the map, a robot outside it). A beam
    counts each of its cells once (its hit cell is not also counted free); the increments of
    all beams are summed per cell, so the robot's own cell gets ``l_free`` from every traced
    beam (the ``-0.81`` below: two beams). All beams are traced at once: the ragged cell lists are
    laid out with ``np.repeat``/``np.cumsum`` and summed with ``np.add.at``.

    Examples
    --------
    >>> g = GridSpec(resolution=1.0, width=5, height=3)
    >>> geo = ScanGeometry(angle_min=0.0, angle_increment=np.pi / 2, n_beams=2,
    ...                    range_min=0.1, range_max=10.0)
    >>> out = integrate_scan(np.zeros(g.shape), g, (0.5, 0.5, 0.0), [3.0, np.inf], geo,
    ...                      MappingParams())
    >>> out.round(2)
    array([[-0.81, -0.41, -0.41,  2.2 ,  0.  ],
           [-0.41,  0.  ,  0.  ,  0.  ,  0.  ],
           [-0.41,  0.  ,  0.  ,  0.  ,  0.  ]])

    With a usable range of 2 m, the hit at 3 m only frees the cells up to 2 m, and the
    no-return beam stops at 2 m instead of range_max:

    >>> integrate_scan(np.zeros(g.shape), g, (0.5, 0.5, 0.0), [3.0, np.inf], geo,
    ...                MappingParams(usable_range=2.0)).round(2)
    array([[-0.81, -0.41, -0.41,  0.  ,  0.  ],
           [-0.41,  0.  ,  0.  ,  0.  ,  0.  ],
           [-0.41,  0.  ,  0.  ,  0.  ,  0.  ]])
    """
    lo = np.asarray(logodds, dtype=np.float64)
    _check_logodds(lo, grid, "integrate_scan")
    out = lo.copy()
    flat, weights = _scan_increments(grid, pose, ranges, geometry, params)
    np.add.at(out.reshape(-1), flat, weights)
    np.clip(out, params.l_min, params.l_max, out=out)
    return out


def _check_logodds(lo: NDArray[np.float64], grid: GridSpec, func: str) -> None:
    if not isinstance(grid, GridSpec):
        raise ValueError(f"{func}: grid must be a GridSpec, found {type(grid).__name__}")
    if lo.shape != grid.shape:
        raise ValueError(
            f"{func}: logodds must have the grid's shape {grid.shape} (height, width), "
            f"found {lo.shape}"
        )


def _scan_increments(
    grid: GridSpec,
    pose: ArrayLike,
    ranges: ArrayLike,
    geometry: ScanGeometry,
    params: MappingParams,
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Validated inputs of one scan -> flat cell indices ``(N,)`` and their increments ``(N,)``.

    A cell appears once per beam that traced it; the caller sums duplicates (``np.add.at``).
    """
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(
            f"integrate_scan: pose must be 3 finite numbers (x, y, theta), found {p.tolist()!r}"
        )
    r = np.asarray(ranges, dtype=np.float64)
    if r.shape != (geometry.n_beams,):
        raise ValueError(
            f"integrate_scan: ranges must hold geometry.n_beams = {geometry.n_beams} readings, "
            f"found shape {r.shape}"
        )
    rmin, rmax = float(geometry.range_min), float(geometry.range_max)
    usable = float(params.usable_range)
    with np.errstate(invalid="ignore"):
        valid = (r >= rmin) & (r <= rmax)  # False for nan and +-inf outside the interval
        no_return = r > rmax  # +inf, or finite above range_max
        hit = valid & (r <= usable)  # a valid reading beyond the usable range is no hit
    traced = valid | no_return
    if not np.any(traced):
        return np.empty(0, dtype=np.intp), np.empty(0, dtype=np.float64)
    # A hit ends at its reading; every other traced beam (beyond the usable range, or no
    # return) is free up to min(range_max, usable): for a valid reading beyond the usable range
    # that is usable itself (usable < r <= range_max). With usable = inf this is range_max.
    dist = np.where(hit, r, min(rmax, usable))[traced]
    angle = p[2] + geometry.angles()[traced]
    ends = np.column_stack([p[0] + dist * np.cos(angle), p[1] + dist * np.sin(angle)])
    flat, occupied = _trace_beams(grid, p, ends, hit[traced])
    weights = np.where(occupied, params.l_occ, params.l_free)
    return flat, weights


def build_map(
    log: RunLog, grid: GridSpec, params: MappingParams, beam_stride: int = 1
) -> NDArray[np.float64]:
    """The log-odds map of a whole recorded run, from the prior.

    Parameters
    ----------
    log : RunLog
        A run with at least one scan; each scan is integrated at its ``scan_pose``.
    grid : GridSpec
        Placement and size of the map.
    params : MappingParams
        Inverse sensor model, clamp and usable range (as :func:`integrate_scan` uses them);
        every cell starts at ``params.l_prior``.
    beam_stride : int, default 1
        Use beams ``0, beam_stride, 2 * beam_stride, ...`` of every scan (the seed lab used 10
        of 640), a positive integer.

    Returns
    -------
    ndarray of float64, shape (height, width)
        The log-odds map after all scans, in time order, indexed ``[iy, ix]``.

    Raises
    ------
    ValueError
        For a log without scans or a ``beam_stride`` that is not a positive integer.

    Examples
    --------
    >>> log = RunLog(name="one", source="test", scan_geometry=ScanGeometry(0.0, np.pi, 2, 0.1, 5.0),
    ...              scan_t=[0.0], scan_ranges=[[2.0, 1.0]], scan_pose=[[2.5, 0.5, 0.0]],
    ...              scan_odom_pose=[[2.5, 0.5, 0.0]])
    >>> build_map(log, GridSpec(1.0, 6, 1), MappingParams()).round(2).tolist()
    [[0.0, 2.2, -0.81, -0.41, 2.2, 0.0]]
    >>> build_map(log, GridSpec(1.0, 6, 1), MappingParams(), beam_stride=2).round(2).tolist()
    [[0.0, 0.0, -0.41, -0.41, 2.2, 0.0]]
    """
    if not isinstance(log, RunLog):
        raise ValueError(f"build_map: log must be a RunLog, found {type(log).__name__}")
    if (
        isinstance(beam_stride, bool | np.bool_)
        or not isinstance(beam_stride, numbers.Integral)
        or beam_stride < 1
    ):
        raise ValueError(
            f"build_map: beam_stride must be a positive integer, found {beam_stride!r}"
        )
    if log.n_scans == 0 or log.scan_geometry is None:
        raise ValueError(f"build_map: the log {log.name!r} has no scans to build a map from")
    stride = int(beam_stride)
    g = log.scan_geometry
    if stride == 1:
        geometry = g
    else:
        geometry = ScanGeometry(
            angle_min=g.angle_min,
            angle_increment=g.angle_increment * stride,
            n_beams=len(range(0, g.n_beams, stride)),
            range_min=g.range_min,
            range_max=g.range_max,
        )
    logodds = np.full(grid.shape, params.l_prior, dtype=np.float64)
    cells = logodds.reshape(-1)  # a view: updated in place
    for pose, ranges in zip(log.scan_pose, log.scan_ranges[:, ::stride], strict=True):
        # integrate_scan in place: every cell starts inside [l_min, l_max] (the prior is), so
        # clamping the touched cells only is the same as clamping the whole map.
        flat, weights = _scan_increments(grid, pose, ranges, geometry, params)
        np.add.at(cells, flat, weights)
        cells[flat] = np.clip(cells[flat], params.l_min, params.l_max)
    return logodds
