"""The likelihood-field scan model, beam by beam, for the derived fixture of notebook 05.

:func:`scan_log_likelihood` is the model of the notebook (Probabilistic Robotics table 6.3, as
AMCL uses it) written as plainly as possible: one particle and one beam at a time, in Python
floats, with a ``variant`` switch for each typical mistake whose values the public checks'
hints name. It never calls the reference solution; ``tests/checks/test_localization_checks.py``
compares its values with the reference's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from labkit.grid import GridSpec
from labkit.localization import MCLParams
from labkit.scan import ScanGeometry

__all__ = ["MARGIN", "beam_log", "end_point", "scan_log_likelihood", "usable_beams"]

FloatArray = NDArray[np.float64]
MARGIN = 1e-6
"""An end point inside the map lies at least this far (in cells) from a cell border: a case
whose end points come closer would depend on rounding, and the builder refuses it."""


def beam_log(d: float, params: MCLParams, z_max: float, variant: str = "") -> float:
    """``log(z_hit N(d; 0, sigma) + z_rand / z_max)`` of one distance, or a mistake's value."""
    s = params.sigma_hit
    root = math.sqrt(2.0 * math.pi)
    hit = {
        "sigma_squared_normaliser": math.exp(-d * d / (2 * s * s)) / (s * s * root),
        "sigma_in_exponent": math.exp(-d * d / (2 * s)) / (s * root),
        "variance_for_sigma": math.exp(-d * d / (2 * s)) / (math.sqrt(s) * root),
        "no_normaliser": math.exp(-d * d / (2 * s * s)),
    }.get(variant, math.exp(-d * d / (2 * s * s)) / (s * root))
    rand = {"no_random_part": 0.0, "z_rand_not_divided": params.z_rand}.get(
        variant, params.z_rand / z_max
    )
    total = params.z_hit * hit + rand
    return math.log(total) if total > 0 else -math.inf


def usable_beams(n: int, max_beams: int, variant: str = "") -> list[int]:
    """The beams the model uses: ``floor(k n / m)``, ``m = min(n, max_beams)``, or a mistake's."""
    if variant == "all_beams":
        return list(range(n))
    if variant == "first_beams":
        return list(range(min(n, max_beams)))
    if variant == "stride_max_beams":
        return list(range(0, n, max_beams))
    m = min(n, max_beams)
    return [k * n // m for k in range(m)]


def end_point(
    pose: Sequence[float] | FloatArray,
    r: float,
    angle: float,
    laser: Sequence[float] | FloatArray,
    variant: str = "",
) -> tuple[float, float]:
    """The world end point of a beam of reading ``r`` and angle ``angle`` (laser frame)."""
    x, y, theta = pose
    lx, ly, lyaw = laser
    if variant == "mount_ignored":
        lx = ly = lyaw = 0.0
    if variant == "mount_unrotated":
        return (
            x + lx + r * math.cos(theta + lyaw + angle),
            y + ly + r * math.sin(theta + lyaw + angle),
        )
    turn = 0.0 if variant == "mount_yaw_ignored" else lyaw
    bx, by = lx + r * math.cos(turn + angle), ly + r * math.sin(turn + angle)
    if variant == "heading_ignored":
        return x + bx, y + by
    c, s = math.cos(theta), math.sin(theta)
    return x + c * bx - s * by, y + s * bx + c * by


def _is_hit(r: float, geometry: ScanGeometry, variant: str) -> bool:
    if not math.isfinite(r) or r < geometry.range_min:
        return False
    return r <= geometry.range_max if variant == "max_range_counted" else r < geometry.range_max


def _distance(
    ex: float, ey: float, field: FloatArray, grid: GridSpec, max_dist: float, variant: str
) -> float:
    """The field's value in the end point's cell (``max_dist`` off the map), checked for margin."""
    fx, fy = (ex - grid.origin_x) / grid.resolution, (ey - grid.origin_y) / grid.resolution
    if variant == "rounded_cells":
        ix, iy = round(fx), round(fy)
    elif variant == "int_truncation":
        ix, iy = int(fx), int(fy)
    else:
        ix, iy = math.floor(fx), math.floor(fy)
    inside = 0 <= ix < grid.width and 0 <= iy < grid.height
    if not variant:  # the model's end points, on the map or off it
        for f in (fx, fy):
            if min(f - math.floor(f), math.floor(f) + 1 - f) < MARGIN:
                raise ValueError(f"an end point lies within {MARGIN} cells of a cell border")
    if variant == "clipped_to_edge":
        ix, iy = min(max(ix, 0), grid.width - 1), min(max(iy, 0), grid.height - 1)
        inside = True
    return float(field[iy, ix]) if inside else max_dist


def scan_log_likelihood(
    particles: FloatArray,
    ranges: FloatArray,
    geometry: ScanGeometry,
    laser: Sequence[float] | FloatArray,
    field: FloatArray,
    grid: GridSpec,
    params: MCLParams,
    variant: str = "",
) -> FloatArray:
    """The model's log-likelihood of a scan for each particle, or a mistake's (``variant``).

    Parameters
    ----------
    particles : ndarray of float, shape (N, 3)
        Poses, metres and radians.
    ranges : ndarray of float, shape (B,)
        The readings, metres (invalid ones allowed).
    geometry : labkit.scan.ScanGeometry
        Beam angles and valid range.
    laser : sequence of 3 floats
        The laser's pose in the robot frame.
    field : ndarray of float, shape (height, width)
        Distances, metres, indexed ``[iy, ix]``.
    grid : labkit.grid.GridSpec
        The field's grid.
    params : labkit.localization.MCLParams
        The model's numbers.
    variant : str
        ``""`` for the model, else the name of a mistake (see the functions above, and
        ``invalid_scored``, ``beyond_clipped``, ``mean_over_beams``, ``power_ignored``,
        ``power_divided``).

    Returns
    -------
    ndarray of float64, shape (N,)

    Raises
    ------
    ValueError
        When an end point of the model lies within :data:`MARGIN` of a cell border.
    """
    angles = geometry.angle_min + geometry.angle_increment * np.arange(geometry.n_beams)
    beams = usable_beams(geometry.n_beams, params.max_beams, variant)
    out = []
    for pose in particles:
        total, used = 0.0, 0
        for b in beams:
            r = float(ranges[b])
            d: float | None = None
            if _is_hit(r, geometry, variant):
                ex, ey = end_point(pose, r, float(angles[b]), laser, variant)
                d = _distance(ex, ey, field, grid, params.max_dist, variant)
            elif variant == "invalid_scored":
                d = params.max_dist
            elif variant == "beyond_clipped" and r >= geometry.range_max:
                ex, ey = end_point(pose, geometry.range_max, float(angles[b]), laser)
                d = _distance(ex, ey, field, grid, params.max_dist, variant)
            if d is not None:
                total += beam_log(d, params, geometry.range_max, variant)
                used += 1
        if variant == "mean_over_beams" and used:
            total /= used
        power = params.likelihood_power
        out.append(
            {"power_ignored": total, "power_divided": total / power}.get(variant, total * power)
        )
    return np.array(out)
