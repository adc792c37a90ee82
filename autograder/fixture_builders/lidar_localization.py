"""The derived fixture of notebook 05's checks: expected values of the fixed cases, and mistakes.

The checks of notebook 05 (``labkit/checks/lidar_localization/``) define their small cases in
code: the room and its made-up field, particles, scans, KLD's bins and bounds, filter steps with
noiseless motion. What a right answer gives on them is computed here, on the instructors' side,
with the formulas of the notebook written out plainly: distances by brute force over the
obstacles, the scan model beam by beam (:mod:`autograder.fixture_builders.lidar_scans`), the
Wilson-Hilferty bound and the exact chi-square quantile, the rigid odometry displacement, the
log-sum-exp normalisation, augmented MCL's averages of the per-beam likelihood. The same goes
for the values of typical mistakes, which the hints name. Each case is stored with the inputs
it was built from. ``tests/checks/test_localization_checks.py`` compares these values with the
reference solutions; ``tests/checks/test_fixture_builders.py`` rebuilds the file and compares it
with the committed one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from autograder.fixture_builders.encoding import floats_json
from autograder.fixture_builders.lidar_scans import MARGIN, scan_log_likelihood, usable_beams
from autograder.fixture_builders.particle_filter import noiseless_move, softmax
from labkit.checks.lidar_localization import kld, likelihood, step
from labkit.checks.lidar_localization.common import ROOM_GRID, ROOM_OBSTACLES, room
from labkit.checks.lidar_localization.field import MISTAKE_HINTS as FIELD_MISTAKES
from labkit.checks.lidar_localization.likelihood import MISTAKE_HINTS as SCAN_MISTAKES
from labkit.localization import MCLParams

__all__ = ["build", "distances", "kld_bound"]

FloatArray = NDArray[np.float64]


# ------------------------------------------------------------------------------ the field
def distances(obstacle: NDArray[np.bool_], resolution: float, metric: str = "") -> FloatArray:
    """Distance from every cell's centre to the nearest obstacle cell's, by brute force.

    ``metric`` ``""`` is Euclidean; ``"manhattan"`` and ``"chessboard"`` are the step counts of a
    4- and an 8-connected search, in metres; ``"to_free"`` is the Euclidean distance of each
    obstacle cell to the nearest free cell (0 on free cells).
    """
    target = ~obstacle if metric == "to_free" else obstacle
    ty, tx = np.nonzero(target)
    index = np.indices(obstacle.shape)
    iy, ix = index[0], index[1]
    dx = np.abs(ix[..., None] - tx).astype(float)
    dy = np.abs(iy[..., None] - ty).astype(float)
    if metric == "manhattan":
        cells = dx + dy
    elif metric == "chessboard":
        cells = np.maximum(dx, dy)
    else:
        cells = np.sqrt(dx**2 + dy**2)
    out: FloatArray = cells.min(axis=-1) * resolution
    if metric == "to_free":
        out[~obstacle] = 0.0
    return out


def _differing(expected: FloatArray, mistakes: dict[str, FloatArray]) -> dict[str, Any]:
    """The mistakes whose values differ from the expected ones, in hint order, as JSON."""
    return {
        name: floats_json(v)
        for name, v in mistakes.items()
        if v.shape != expected.shape or not np.allclose(v, expected, rtol=0, atol=1e-6)
    }


def field_cases() -> dict[str, Any]:
    """The room's distances (no cap), and those of the mistakes the check names from storage.

    Distances in cells and no cap are recognised by the check from the expected values; the
    capped cases are hand-worked (``lidar_localization.json``).
    """
    raster, res = room(), ROOM_GRID.resolution
    right = distances(raster, res)
    wrong = {name: distances(raster, res, name) for name in ("manhattan", "chessboard", "to_free")}
    assert set(wrong) <= set(FIELD_MISTAKES)
    return {
        "room": {
            "obstacles": [list(c) for c in ROOM_OBSTACLES],
            "max_dist": 10.0,
            "expected": floats_json(right),
            "mistakes": _differing(right, wrong),
        }
    }


# ------------------------------------------------------------------------------ the scan model
def _scan_case(
    particles: FloatArray,
    ranges: FloatArray,
    geometry: Any,
    laser: FloatArray,
    field: FloatArray,
    params: MCLParams,
    mistakes: tuple[str, ...],
) -> dict[str, Any]:
    """One case: its inputs (the field only where it is not the made-up one), its values."""

    def ll(variant: str = "") -> FloatArray:
        return scan_log_likelihood(
            particles, ranges, geometry, laser, field, ROOM_GRID, params, variant
        )

    expected = ll()
    assert set(mistakes) <= set(SCAN_MISTAKES)
    with np.errstate(all="ignore"):
        wrong = {name: ll(name) for name in mistakes}
    fields = {} if field is likelihood.SCAN_FIELD else {"field": floats_json(field)}
    return {
        "particles": floats_json(particles),
        "ranges": floats_json(ranges),
        "laser_pose": floats_json(laser),
        **fields,
        "expected": floats_json(expected),
        "mistakes": _differing(expected, wrong),
    }


MODEL_MISTAKES = (
    "sigma_squared_normaliser",
    "sigma_in_exponent",
    "variance_for_sigma",
    "no_normaliser",
    "no_random_part",
    "z_rand_not_divided",
    "mean_over_beams",
    "rounded_cells",
    "heading_ignored",
)


def scan_cases() -> dict[str, Any]:
    """The log-likelihoods of ``scan_log_likelihood``'s cases, and of their typical mistakes."""
    lk = likelihood
    p, field, none = lk.PARTICLES, lk.SCAN_FIELD, lk.NO_LASER
    mount = ("mount_ignored", "mount_unrotated", "mount_yaw_ignored")
    invalid = ("max_range_counted", "invalid_scored", "beyond_clipped")
    beams = ("all_beams", "first_beams", "stride_max_beams", "power_ignored", "power_divided")
    cases = {
        "values": _scan_case(p, lk.RANGES, lk.GEOMETRY, none, field, MCLParams(), MODEL_MISTAKES),
        "mount": _scan_case(p, lk.RANGES, lk.GEOMETRY, lk.LASER, field, MCLParams(), mount),
        "invalid": _scan_case(
            p, lk.INVALID_RANGES, lk.SHORT_GEOMETRY, none, field, MCLParams(), invalid
        ),
        "log_space": _scan_case(
            p, lk.RANGES60, lk.GEOMETRY60, none, lk.FAR_FIELD, lk.PARAMS60, MODEL_MISTAKES
        ),
        "beams_and_power": _scan_case(
            p, lk.RANGES36, lk.GEOMETRY36, none, field, lk.PARAMS36, beams
        ),
        "off_map": _scan_case(
            lk.EDGE_PARTICLES,
            lk.RANGES,
            lk.GEOMETRY,
            none,
            field,
            MCLParams(),
            ("clipped_to_edge", "int_truncation"),
        ),
    }
    if max(cases["log_space"]["expected"]) > -745.0:
        raise ValueError("the log-space case does not underflow: its product would not be 0")
    return cases


# ------------------------------------------------------------------------------ KLD
def kld_bound(k: int, kld_err: float, z: float, variant: str = "") -> int:
    """The KLD particle count for ``k`` bins (no clamp): Wilson-Hilferty, rounded up.

    ``z`` is the normal quantile (or, for AMCL's slip, ``kld_z`` itself); ``variant``
    ``"rounded_down"`` floors, ``"k_degrees"`` takes ``k`` degrees of freedom, not ``k - 1``.
    """
    dof = k if variant == "k_degrees" else k - 1
    if dof < 1:
        return 0
    b = 2.0 / (9.0 * dof)
    n = dof / (2 * kld_err) * (1.0 - b + math.sqrt(b) * z) ** 3
    return math.floor(n) if variant == "rounded_down" else math.ceil(n)


def size_cases() -> dict[str, Any]:
    """The bounds of ``kld_sample_size``'s checks, exact and Wilson-Hilferty, and mistakes."""
    out = {}
    for err, kld_z in kld.SIZE_SETTINGS:
        z = float(stats.norm.ppf(kld_z))
        wh = np.array([kld_bound(k, err, z) for k in kld.SIZE_KS])
        wrong = {
            "z_is_kld_z": np.array([kld_bound(k, err, kld_z) for k in kld.SIZE_KS]),
            "rounded_down": np.array([kld_bound(k, err, z, "rounded_down") for k in kld.SIZE_KS]),
            "k_degrees": np.array([kld_bound(k, err, z, "k_degrees") for k in kld.SIZE_KS]),
        }
        exact = np.array(
            [math.ceil(float(stats.chi2.ppf(kld_z, k - 1)) / (2 * err)) for k in kld.SIZE_KS]
        )
        out[f"err_{err}_z_{kld_z}"] = {
            "k": list(kld.SIZE_KS),
            "kld_err": err,
            "kld_z": kld_z,
            "wilson_hilferty": floats_json(wh),
            "chi_square": floats_json(exact),
            "mistakes": _differing(
                wh.astype(float), {k: v.astype(float) for k, v in wrong.items()}
            ),
        }
    return out


def bins(particles: FloatArray, size: tuple[float, float, float]) -> int:
    """The number of distinct ``(floor(x / bx), floor(y / by), floor(theta / bt))``."""
    return len(
        {tuple(math.floor(v / b) for v, b in zip(row, size, strict=True)) for row in particles}
    )


# ------------------------------------------------------------------------------ the MCL step
def _used_hits(ranges: FloatArray, geometry: Any, params: MCLParams) -> int:
    """How many of the used beams carry a hit (finite, in [range_min, range_max))."""
    return sum(
        1
        for b in usable_beams(geometry.n_beams, params.max_beams)
        if math.isfinite(ranges[b]) and geometry.range_min <= ranges[b] < geometry.range_max
    )


def _w_avg(prior: FloatArray, ll: FloatArray, m: int, power: float) -> float:
    """Augmented MCL's average of the per-beam likelihood ``exp(ll / (power m))``."""
    return float(np.sum(prior * np.exp(ll / (power * m))))


def _averages(w_slow: float, w_fast: float, w_avg: float, params: MCLParams) -> FloatArray:
    slow = w_avg if w_slow == 0 else w_slow + params.alpha_slow * (w_avg - w_slow)
    fast = w_avg if w_fast == 0 else w_fast + params.alpha_fast * (w_avg - w_fast)
    return np.array([slow, fast, max(0.0, 1.0 - fast / slow) if slow > 0 else 0.0])


def _step_inputs(ranges: FloatArray) -> dict[str, Any]:
    return {
        "particles": floats_json(step.STEP_PARTICLES),
        "weights": floats_json(step.STEP_WEIGHTS),
        "odom_prev": floats_json(step.ODOM_PREV),
        "odom_now": floats_json(step.ODOM_NOW),
        "ranges": floats_json(ranges),
    }


def step_cases() -> dict[str, Any]:
    """The moved particles, weights, averages and KLD counts of ``mcl_step``'s checks."""
    field = distances(room(), ROOM_GRID.resolution)
    p0, w0 = step.STEP_PARTICLES, step.STEP_WEIGHTS / step.STEP_WEIGHTS.sum()
    moved = noiseless_move(p0, step.ODOM_PREV, step.ODOM_NOW)

    def ll(
        particles: FloatArray, ranges: FloatArray, geometry: Any, params: MCLParams
    ) -> FloatArray:
        return scan_log_likelihood(
            particles, ranges, geometry, step.NO_LASER, field, ROOM_GRID, params
        )

    g8, g60 = likelihood.GEOMETRY, likelihood.GEOMETRY60
    lw = ll(moved, step.STEP_RANGES, g8, step.WEIGHTS_PARAMS)
    weights = {
        **_step_inputs(step.STEP_RANGES),
        "moved": floats_json(moved),
        "expected": floats_json(softmax(np.log(w0) + lw)),
        "old_weights_forgotten": floats_json(softmax(lw)),
        "weighted_before_moving": floats_json(
            softmax(np.log(w0) + ll(p0, step.STEP_RANGES, g8, step.WEIGHTS_PARAMS))
        ),
    }
    deep = ll(moved, step.STEP_RANGES60, g60, step.LOG_PARAMS)
    if deep.max() > -745.0 or not np.all(np.isfinite(deep)):
        raise ValueError("the log-space step does not underflow in linear space (or is -inf)")
    log_space = {
        **_step_inputs(step.STEP_RANGES60),
        "expected": floats_json(softmax(np.log(w0) + deep)),
    }
    params = step.AUGMENTED_PARAMS
    la = ll(moved, step.STEP_RANGES, g8, params)
    m = _used_hits(step.STEP_RANGES, g8, params)
    new_w = softmax(np.log(w0) + la)
    averages = _averages(*step.AVERAGES, _w_avg(w0, la, m, params.likelihood_power), params)
    if not 0.2 < averages[2] < 0.8:
        raise ValueError(f"the augmented case's p_random {averages[2]} is not about 1/2")
    augmented = {
        **_step_inputs(step.STEP_RANGES),
        "moved": floats_json(moved),
        "averages": floats_json(averages),
        "whole_scan": floats_json(_averages(*step.AVERAGES, float(w0 @ np.exp(la)), params)[:2]),
        "new_weights": floats_json(
            _averages(*step.AVERAGES, _w_avg(new_w, la, m, params.likelihood_power), params)[:2]
        ),
    }
    kp = step.KLD_PARAMS
    size = kld_bound(6, kp.kld_err, float(stats.norm.ppf(kp.kld_z)))
    tight = noiseless_move(step.TIGHT, step.ODOM_PREV, step.ODOM_NOW)
    if bins(moved, kp.kld_bin) != 6 or bins(tight, kp.kld_bin) != 1:
        raise ValueError("the KLD case's particles do not occupy six bins (and one)")
    kw = softmax(np.log(w0) + ll(moved, step.STEP_RANGES, g8, kp))
    if kw.min() < 0.05 or not kp.min_particles < size < kp.max_particles:
        raise ValueError("the KLD case's weights or bound leave k = 6 to chance")
    return {
        "weights": weights,
        "log_space": log_space,
        "augmented": augmented,
        "kld": {**_step_inputs(step.STEP_RANGES), "n_six_bins": size},
    }


def build() -> dict[str, Any]:
    """The whole ``lidar_localization.derived.json``.

    Returns
    -------
    dict
        ``comment`` and one section per exercise with stored values.
    """
    return {
        "comment": (
            "Derived from the cases of labkit/checks/lidar_localization/ by autograder/"
            "fixture_builders/lidar_localization.py (python -m autograder.fixture_builders): do "
            "not edit. Each case holds its inputs and what a right answer gives on them; "
            "'mistakes' are the values of typical wrong answers, which the hints name. End "
            f"points of the scan cases lie at least {MARGIN} cells from a cell border."
        ),
        "likelihood_field": field_cases(),
        "scan_log_likelihood": scan_cases(),
        "kld_bin_count": {
            "cloud": {"particles": floats_json(kld.CLOUD), "expected": bins(kld.CLOUD, kld.BIN)}
        },
        "kld_sample_size": size_cases(),
        "mcl_step": step_cases(),
    }
