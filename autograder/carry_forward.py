"""Error carried forward: one mistake costs once.

Some exercises call the student's other exercises: ``particle_filter_step`` calls their
``sample_motion_odometry``, ``ips_likelihood``, ``normalize_log_weights``, ... (the catalogue's
:attr:`labkit.exercises.Exercise.uses`). A wrong helper would otherwise also cost every point of
a correct dependent function. So a hidden test of a dependent function computes what it expects
from a :class:`Helpers` (the fixture ``given``): the plugin runs it with the reference's helpers
first and, if it fails, once more with the student's own helpers. A function that is right
*given what its helpers return* keeps its points; the feedback says that it was graded with
the student's helpers.

A composition (:func:`particle_filter_step`, :func:`integrate_scan`, :func:`build_map`,
:func:`ips_likelihood`) is the reference algorithm written as calls of its helpers, in the
order and with the random streams the stub's contract gives. With the reference's helpers it
returns what the reference returns (``tests/autograder/test_carry_forward.py`` checks it); with
the student's helpers it returns what a correct dependent function returns on top of them.

The student's helpers are called through :class:`autograder.plugin.StudentFunction` (in the
jail when there is one), on copies; a ``numpy.random.Generator`` argument comes back as the
helper left it and is advanced in place, so a composition draws the same random numbers the
student's own dependent function would.

Examples
--------
>>> import numpy as np
>>> h = reference_helpers()
>>> p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 3.1]])
>>> z = [0.0, 0.0, -3.1]
>>> bool(np.allclose(ips_likelihood(h, p, z, 0.3, 0.2), h.ips_likelihood(p, z, 0.3, 0.2)))
True
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.exercises import get_exercise
from labkit.scan import ScanGeometry

__all__ = [
    "Helpers",
    "build_map",
    "integrate_scan",
    "ips_likelihood",
    "particle_filter_step",
    "reference_helpers",
    "student_helpers",
]

FloatArray = NDArray[np.float64]


class Helpers:
    """Where a composition takes its helper functions from, by exercise name.

    Parameters
    ----------
    lookup : callable
        ``lookup(name)`` returns the function of that exercise.
    label : str
        ``"reference"`` or ``"student"``: whose helpers these are (for messages).
    """

    def __init__(self, lookup: Callable[[str], Callable[..., Any]], label: str) -> None:
        self._lookup = lookup
        self.label = label

    def __getattr__(self, name: str) -> Callable[..., Any]:
        if name.startswith("_"):
            raise AttributeError(name)
        return self._lookup(name)

    def __repr__(self) -> str:
        return f"<{self.label} helpers>"


def _reference_function(name: str) -> Callable[..., Any]:
    """The reference solution of exercise ``name`` (from its notebook's solutions module)."""
    notebook = get_exercise(name).notebook
    module = importlib.import_module(f"solutions.{notebook[3:]}")
    fn: Callable[..., Any] = getattr(module, name)
    return fn


def reference_helpers() -> Helpers:
    """The reference solutions as helpers: a composition then returns the reference's answer."""
    return Helpers(_reference_function, "reference")


def student_helpers(student: Any) -> Helpers:
    """The student's own functions as helpers (``student`` is the plugin's ``student`` fixture).

    Each call goes through ``student.NAME.call`` (copies in, copies out); a
    ``numpy.random.Generator`` argument is then set to the state the student's function left
    its copy in, so the random stream goes on as in the student's own dependent function.
    A helper that raises raises :class:`autograder.plugin.StudentError`.
    """

    def lookup(name: str) -> Callable[..., Any]:
        fn = getattr(student, name)

        def call(*args: Any, **kwargs: Any) -> Any:
            done = fn.call(*args, **kwargs)
            _advance_generators(args, done.args)
            _advance_generators(kwargs, done.kwargs)
            return done.result

        call.__name__ = name
        return call

    return Helpers(lookup, "student")


def _advance_generators(before: Any, after: Any) -> None:
    """Give each ``numpy.random.Generator`` in ``before`` the state of its copy in ``after``."""
    pairs = before.items() if isinstance(before, Mapping) else enumerate(before)
    for key, value in pairs:
        if isinstance(value, np.random.Generator):
            copy = after.get(key) if isinstance(after, Mapping) else _nth(after, key)
            if isinstance(copy, np.random.Generator):
                value.bit_generator.state = copy.bit_generator.state


def _nth(items: Any, k: Any) -> Any:
    return items[k] if isinstance(k, int) and 0 <= k < len(items) else None


# ----------------------------------------------------------------------------- compositions
def ips_likelihood(
    h: Helpers, particles: Any, ips_pose: Any, sigma_xy: float, sigma_yaw: float
) -> FloatArray:
    """``ips_likelihood`` with the yaw difference wrapped by ``h.wrap_angle``.

    Parameters
    ----------
    h : Helpers
        Supplies ``wrap_angle``.
    particles : array_like of float, shape (N, 3)
        Particle poses, metres and radians.
    ips_pose : array_like of float, shape (3,)
        The reading ``(x, y, yaw)``.
    sigma_xy, sigma_yaw : float
        Standard deviations, metres and radians.

    Returns
    -------
    ndarray of float64, shape (N,)
        The Gaussian log-density of the reading, constants included.
    """
    p = np.asarray(particles, dtype=np.float64)
    z = np.asarray(ips_pose, dtype=np.float64)
    dyaw = np.asarray(h.wrap_angle(z[2] - p[:, 2]), dtype=np.float64)
    sq = (z[0] - p[:, 0]) ** 2 + (z[1] - p[:, 1]) ** 2
    const = math.log(2 * math.pi * sigma_xy**2) + math.log(math.sqrt(2 * math.pi) * sigma_yaw)
    out: FloatArray = -sq / (2 * sigma_xy**2) - dyaw**2 / (2 * sigma_yaw**2) - const
    return out


def particle_filter_step(
    h: Helpers,
    particles: Any,
    weights: Any,
    odom_prev: Any,
    odom_now: Any,
    ips_pose: Any,
    params: Any,
    rng: np.random.Generator,
) -> tuple[FloatArray, FloatArray]:
    """One step of the IPS particle filter, written as calls of its helpers.

    Predict with ``h.sample_motion_odometry`` (the motion noise first from ``rng``), weight
    with ``h.ips_likelihood`` and ``h.normalize_log_weights``, and, when
    ``h.effective_sample_size`` is below ``params.resample_threshold * N``, resample with
    ``h.low_variance_resample`` or ``h.resampling_wheel`` (``params.resampler``) from ``rng``.

    Parameters
    ----------
    h : Helpers
        Supplies the helpers named above.
    particles, weights, odom_prev, odom_now, ips_pose, params, rng
        As ``particle_filter_step`` (notebook 04).

    Returns
    -------
    particles : ndarray of float64, shape (N, 3)
        The new particles.
    weights : ndarray of float64, shape (N,)
        Their weights, summing to 1.
    """
    p = np.asarray(particles, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    moved = np.asarray(
        h.sample_motion_odometry(p, odom_prev, odom_now, params.alphas, rng), dtype=np.float64
    )
    if ips_pose is None:
        return moved, w
    with np.errstate(divide="ignore"):
        log_w = np.log(w)
    log_w = log_w + np.asarray(
        h.ips_likelihood(moved, ips_pose, params.sigma_xy, params.sigma_yaw), dtype=np.float64
    )
    w = np.asarray(h.normalize_log_weights(log_w), dtype=np.float64)
    n = w.shape[0]
    if float(h.effective_sample_size(w)) >= params.resample_threshold * n:
        return moved, w
    resample = h.resampling_wheel if params.resampler == "wheel" else h.low_variance_resample
    idx = np.asarray(resample(w, rng), dtype=np.intp)
    return moved[idx], np.full(n, 1.0 / n)


def integrate_scan(
    h: Helpers, logodds: Any, grid: Any, pose: Any, ranges: Any, geometry: Any, params: Any
) -> FloatArray:
    """One scan into a log-odds map, written as calls of its helpers.

    Beam end points and kinds as the contract says (a valid reading up to the usable range is
    a hit; beyond it, or a no-return, is traced free to ``min(range_max, usable_range)``;
    anything else is skipped); each traced beam's cells from ``h.bresenham`` between the
    cells ``h.world_to_cell`` gives the robot and the end point, its increments from
    ``h.inverse_sensor_model``; cells outside the grid dropped; summed; clamped.

    Parameters
    ----------
    h : Helpers
        Supplies ``world_to_cell``, ``bresenham`` and ``inverse_sensor_model``.
    logodds, grid, pose, ranges, geometry, params
        As ``integrate_scan`` (notebook 02).

    Returns
    -------
    ndarray of float64, shape (height, width)
        The clamped log-odds map after the scan.
    """
    out = np.array(logodds, dtype=np.float64)
    p = np.asarray(pose, dtype=np.float64)
    r = np.asarray(ranges, dtype=np.float64)
    rmin, rmax = float(geometry.range_min), float(geometry.range_max)
    usable = float(params.usable_range)
    with np.errstate(invalid="ignore"):
        valid = (r >= rmin) & (r <= rmax)
        no_return = r > rmax
        hit = valid & (r <= usable)
    traced = np.flatnonzero(valid | no_return)
    origin = np.array([grid.origin_x, grid.origin_y])
    if traced.size:
        dist = np.where(hit, r, min(rmax, usable))[traced]
        angle = p[2] + np.asarray(geometry.angles())[traced]
        ends = np.column_stack([p[0] + dist * np.cos(angle), p[1] + dist * np.sin(angle)])
        c0 = np.asarray(h.world_to_cell(p[:2], origin, grid.resolution)).reshape(2)
        c1 = np.asarray(h.world_to_cell(ends, origin, grid.resolution)).reshape(-1, 2)
        for k, beam in enumerate(traced):
            cells = np.asarray(
                h.bresenham(int(c0[0]), int(c0[1]), int(c1[k, 0]), int(c1[k, 1]))
            ).reshape(-1, 2)
            inc = np.asarray(
                h.inverse_sensor_model(cells, bool(hit[beam]), params.l_occ, params.l_free),
                dtype=np.float64,
            ).reshape(-1)
            ix, iy = cells[:, 0], cells[:, 1]
            inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
            np.add.at(out, (iy[inside], ix[inside]), inc[inside])
    result: FloatArray = np.clip(out, params.l_min, params.l_max)
    return result


def build_map(h: Helpers, log: Any, grid: Any, params: Any, beam_stride: int = 1) -> FloatArray:
    """The map of a whole run, written as calls of ``h.integrate_scan``, scan after scan.

    Parameters
    ----------
    h : Helpers
        Supplies ``integrate_scan``.
    log, grid, params, beam_stride
        As ``build_map`` (notebook 02): every cell starts at ``params.l_prior``, scan ``k``
        is integrated at ``log.scan_pose[k]`` with beams ``0, beam_stride, ...``.

    Returns
    -------
    ndarray of float64, shape (height, width)
        The log-odds map after the last scan.
    """
    g = log.scan_geometry
    geometry = ScanGeometry(
        angle_min=g.angle_min,
        angle_increment=g.angle_increment * beam_stride,
        n_beams=len(range(0, g.n_beams, beam_stride)),
        range_min=g.range_min,
        range_max=g.range_max,
    )
    lo: FloatArray = np.full(grid.shape, float(params.l_prior))
    for pose, ranges in zip(log.scan_pose, log.scan_ranges, strict=True):
        lo = np.asarray(
            h.integrate_scan(lo, grid, pose, ranges[::beam_stride], geometry, params),
            dtype=np.float64,
        )
    return lo
