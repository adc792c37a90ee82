"""The exercise catalogue: one source of truth for every graded function of the kit.

An exercise is a function with a fixed name and signature. The same function is

1. a stub in its notebook: a code cell whose metadata is ``{"labkit": {"exercise": NAME}}``,
   holding the signature, the docstring and ``raise NotImplementedError``;
2. checked in the notebook by its public self-checks: ``check(NAME_OF_FUNCTION)``
   (:func:`labkit.checks.check`);
3. used by demos and later cells, which call it through :func:`attempt` so that an unfinished
   exercise says so in one line instead of a traceback;
4. graded by hidden tests (instructors only) against the reference solution, with the points
   declared here.

Grading runs the whole notebook top to bottom and takes the functions by name from the final
namespace: students may add helper cells and move cells around.

Examples
--------
>>> get_exercise("wrap_angle").notebook
'00_robot_world'
>>> [e.name for e in exercises_in("00_robot_world")]
['wrap_angle', 'scan_to_points']
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = [
    "CATALOGUE",
    "METADATA_KEY",
    "Exercise",
    "attempt",
    "exercises_in",
    "get_exercise",
]

METADATA_KEY = "labkit"
"""Key of the cell metadata that marks an exercise cell: ``{"labkit": {"exercise": name}}``."""


@dataclass(frozen=True)
class Exercise:
    """One graded function.

    Attributes
    ----------
    name : str
        The function's name, as students must define it.
    notebook : str
        The notebook it belongs to, without ``.ipynb`` (``"00_robot_world"``).
    signature : str
        The exact parameter list, as the stub declares it.
    points : int
        Points the hidden tests award in total for this exercise.
    summary : str
        One line: what the function does.
    bonus : bool
        A bonus exercise (its points come on top of the notebook's total).
    uses : tuple of str
        The other exercises this one calls in the student's notebook (their functions, from
        the same namespace). A wrong helper is then charged once: the self-checks say so
        first, and the grader also grades this exercise given the student's own helpers
        (error carried forward, :mod:`autograder.carry_forward`).
    """

    name: str
    notebook: str
    signature: str
    points: int
    summary: str
    bonus: bool = False
    uses: tuple[str, ...] = ()


CATALOGUE: tuple[Exercise, ...] = (
    Exercise(
        name="wrap_angle",
        notebook="00_robot_world",
        signature="(angle)",
        points=4,
        summary="Wrap angles in radians (a float or an array of any shape) to [-pi, pi).",
    ),
    Exercise(
        name="scan_to_points",
        notebook="00_robot_world",
        signature="(ranges, pose, angle_min, angle_increment, range_min, range_max)",
        points=6,
        summary="World-frame hit points (K, 2) of a laser scan's valid readings, in beam order.",
    ),
    Exercise(
        name="world_to_cell",
        notebook="01_grids_and_bresenham",
        signature="(points, origin, resolution)",
        points=3,
        summary="Cell indices (..., 2) [ix, iy] (int64, floor semantics) of world points (..., 2).",
    ),
    Exercise(
        name="cell_to_world",
        notebook="01_grids_and_bresenham",
        signature="(cells, origin, resolution)",
        points=2,
        summary="World coordinates (..., 2) of the centres of cells (..., 2) [ix, iy].",
    ),
    Exercise(
        name="bresenham",
        notebook="01_grids_and_bresenham",
        signature="(x0, y0, x1, y1)",
        points=6,
        summary="Bresenham cells (n, 2) [ix, iy] from (x0, y0) to (x1, y1) inclusive, all octants.",
    ),
    Exercise(
        name="grid_traversal",
        notebook="01_grids_and_bresenham",
        signature="(start, end, origin, resolution)",
        points=3,
        summary="Every cell (n, 2) a world segment passes through, in order (Amanatides-Woo).",
        bonus=True,
    ),
    Exercise(
        name="prob_to_logodds",
        notebook="02_occupancy_mapping",
        signature="(p)",
        points=1,
        summary="Log-odds log(p / (1 - p)) of probabilities in (0, 1), any shape.",
    ),
    Exercise(
        name="logodds_to_prob",
        notebook="02_occupancy_mapping",
        signature="(logodds)",
        points=2,
        summary="Probabilities from log-odds, numerically stable for any finite log-odds.",
    ),
    Exercise(
        name="inverse_sensor_model",
        notebook="02_occupancy_mapping",
        signature="(ray_cells, hit, l_occ, l_free)",
        points=2,
        summary="Log-odds increments (n,) for the cells of one traced beam: free, then occupied "
        "at the end if it is a hit.",
    ),
    Exercise(
        name="integrate_scan",
        notebook="02_occupancy_mapping",
        signature="(logodds, grid, pose, ranges, geometry, params)",
        points=6,
        summary="The log-odds grid after one scan from a pose (a new array, clamped).",
        uses=("world_to_cell", "bresenham", "inverse_sensor_model"),
    ),
    Exercise(
        name="build_map",
        notebook="02_occupancy_mapping",
        signature="(log, grid, params, beam_stride=1)",
        points=4,
        summary="The log-odds grid of a whole recorded run, from the prior.",
        uses=("integrate_scan",),
    ),
    Exercise(
        name="velocity_motion",
        notebook="03_motion_models",
        signature="(poses, v, omega, dt)",
        points=4,
        summary="Poses after driving (v, omega) for dt along the exact arc; omega near 0 handled.",
    ),
    Exercise(
        name="sample_motion_velocity",
        notebook="03_motion_models",
        signature="(poses, v, omega, dt, alphas, rng)",
        points=4,
        summary="Samples of the velocity motion model (Probabilistic Robotics, table 5.3).",
    ),
    Exercise(
        name="sample_motion_odometry",
        notebook="03_motion_models",
        signature="(poses, odom_prev, odom_now, alphas, rng)",
        points=5,
        summary="Samples of the odometry motion model (Probabilistic Robotics, table 5.6).",
    ),
    Exercise(
        name="init_particles",
        notebook="04_particle_filter",
        signature="(n, bounds, rng)",
        points=2,
        summary="n particles (n, 3) uniform over the box bounds and over yaw in [-pi, pi).",
    ),
    Exercise(
        name="ips_likelihood",
        notebook="04_particle_filter",
        signature="(particles, ips_pose, sigma_xy, sigma_yaw)",
        points=3,
        summary="Log-likelihood (N,) of an IPS reading: Gaussian in position and wrapped yaw.",
        uses=("wrap_angle",),
    ),
    Exercise(
        name="normalize_log_weights",
        notebook="04_particle_filter",
        signature="(log_weights)",
        points=2,
        summary="Normalised weights (N,) from log-weights, computed stably in log space.",
    ),
    Exercise(
        name="effective_sample_size",
        notebook="04_particle_filter",
        signature="(weights)",
        points=1,
        summary="Effective sample size (sum w)^2 / sum(w^2): the weights normalised first.",
    ),
    Exercise(
        name="resampling_wheel",
        notebook="04_particle_filter",
        signature="(weights, rng)",
        points=3,
        summary="N indices drawn with the resampling wheel (multinomial in distribution).",
    ),
    Exercise(
        name="low_variance_resample",
        notebook="04_particle_filter",
        signature="(weights, rng)",
        points=3,
        summary="N indices by low-variance (systematic) resampling.",
    ),
    Exercise(
        name="estimate_pose",
        notebook="04_particle_filter",
        signature="(particles, weights)",
        points=2,
        summary="Weighted mean pose (3,), with a circular mean for yaw.",
    ),
    Exercise(
        name="particle_filter_step",
        notebook="04_particle_filter",
        signature="(particles, weights, odom_prev, odom_now, ips_pose, params, rng)",
        points=4,
        summary="One predict / weight / resample step; returns (particles, weights).",
        uses=(
            "sample_motion_odometry",
            "ips_likelihood",
            "normalize_log_weights",
            "effective_sample_size",
            "low_variance_resample",
            "resampling_wheel",
        ),
    ),
    Exercise(
        name="likelihood_field",
        notebook="05_lidar_localization",
        signature="(occupancy, grid, max_dist=2.0, occupied_thresh=0.65)",
        points=3,
        summary="Distance (H, W), metres, from every cell to the nearest obstacle, capped.",
    ),
    Exercise(
        name="scan_log_likelihood",
        notebook="05_lidar_localization",
        signature="(particles, ranges, geometry, laser_pose, field, grid, params)",
        points=5,
        summary="Log-likelihood (N,) of one scan for N particles: the likelihood-field model.",
    ),
    Exercise(
        name="augmented_mcl_update",
        notebook="05_lidar_localization",
        signature="(w_slow, w_fast, w_avg, alpha_slow, alpha_fast)",
        points=2,
        summary="Augmented MCL's w_slow, w_fast and the probability of a random particle.",
    ),
    Exercise(
        name="sample_free_poses",
        notebook="05_lidar_localization",
        signature="(n, free, grid, rng)",
        points=2,
        summary="n poses (n, 3) uniform over a map's free cells and over all headings.",
    ),
    Exercise(
        name="kld_bin_count",
        notebook="05_lidar_localization",
        signature="(particles, bin_size)",
        points=2,
        summary="The number of occupied (x, y, yaw) bins of a particle set: KLD's k.",
    ),
    Exercise(
        name="kld_sample_size",
        notebook="05_lidar_localization",
        signature="(k, kld_err, kld_z, min_particles, max_particles)",
        points=2,
        summary="KLD-sampling's particle count for k occupied bins (Wilson-Hilferty), clamped.",
    ),
    Exercise(
        name="mcl_step",
        notebook="05_lidar_localization",
        signature="(state, odom_now, ranges, geometry, laser_pose, mcl_map, params, rng)",
        points=4,
        summary="One lidar MCL step (AMCL's): move, weigh by the scan, resample, inject, adapt.",
        uses=(
            "sample_motion_odometry",
            "scan_log_likelihood",
            "low_variance_resample",
            "augmented_mcl_update",
            "sample_free_poses",
            "kld_bin_count",
            "kld_sample_size",
        ),
    ),
)

_BY_NAME = {e.name: e for e in CATALOGUE}


def get_exercise(name: str) -> Exercise:
    """The catalogue entry for an exercise, by function name.

    Raises
    ------
    KeyError
        With the closest known names when there is no such exercise.
    """
    try:
        return _BY_NAME[name]
    except KeyError:
        close = difflib.get_close_matches(name, _BY_NAME, n=3)
        hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
        raise KeyError(
            f"no exercise named {name!r} in the catalogue{hint} (known: {sorted(_BY_NAME)})"
        ) from None


def exercises_in(notebook: str) -> list[Exercise]:
    """The exercises of one notebook (name without ``.ipynb``), in catalogue order."""
    return [e for e in CATALOGUE if e.notebook == notebook]


def attempt(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Call an exercise function for a demo or a later cell; ``None`` if it is not done yet.

    An unimplemented exercise (it raises ``NotImplementedError``) prints one short line, such as
    ``wrap_angle is not implemented yet: fill in its cell above, then run this cell again.``, and
    returns ``None``. Any other exception propagates: the student needs to see it.

    Examples
    --------
    >>> def wrap_angle(angle):
    ...     raise NotImplementedError
    >>> attempt(wrap_angle, 1.0) is None
    wrap_angle is not implemented yet: fill in its cell above, then run this cell again.
    True
    """
    try:
        return fn(*args, **kwargs)
    except NotImplementedError:
        name = getattr(fn, "__name__", repr(fn))
        print(f"{name} is not implemented yet: fill in its cell above, then run this cell again.")
        return None
