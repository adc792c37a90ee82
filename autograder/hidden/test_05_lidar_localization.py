"""Hidden tests of notebook 05 (lidar Monte Carlo localization, as ROS AMCL).

Points: ``likelihood_field`` 3 (Euclidean metres 1.5, cap 0.5, threshold 0.5, bad input 0.5),
``scan_log_likelihood`` 5 (values 2, mount 0.5, readings without a hit 0.5, log space 0.5, beams
and tempering 0.5, off the map 0.5, bad input 0.5), ``augmented_mcl_update`` 2 (averages 1,
start 0.5, bad input 0.5), ``sample_free_poses`` 2 (inside free cells 0.5, uniform 1, bad input
0.5), ``kld_bin_count`` 2 (distinct bins 1, one bin and copies 0.5, bad input 0.5),
``kld_sample_size`` 2 (bound 1, clamp 0.5, bad input 0.5) and ``mcl_step`` 4 (update rule 0.5,
weights 1, resampling policy 0.5, augmented MCL 0.5, KLD 0.5, posterior 0.5, bad input 0.5).

Instructors only. Loaded by path by :func:`autograder.grade.grade_notebook` with the plugin
:mod:`autograder.plugin` (fixtures ``student``, ``ref`` and ``given``). The field is compared with
brute-force distances, the scan model with a beam-by-beam formula written here, the averages of
augmented MCL and the KLD bound with their closed forms (the exact chi-square quantile is
accepted as well as Wilson-Hilferty's). Only one test of the scan model compares its values with
the formula; the others test one aspect each by a property of the student's own function, so
that a wrong beam likelihood costs its points once: a laser mounted at ``l`` on a particle ``p``
scores as a laser at the centre of the particle ``p + l`` (composed), a scan scores the sum of
its usable beams scored one at a time (readings without a hit add nothing; 60 beams of about
``e^-30`` stay finite), ``max_beams`` of a scan score as the scan of those beams times the
tempering power, and end points off the map score as on a map padded with ``max_dist``. These
tests also ask for log-likelihoods that differ from particle to particle (a constant passes no
property). ``mcl_step`` uses every other exercise: its tests expect what
:func:`autograder.carry_forward.mcl_step` gives with ``given``'s helpers (the reference's first,
then the student's own, so that a wrong helper costs only its own points), exactly where the
step is deterministic (noiseless motion, no resampling), by properties and statistics where it
is not: a resampled set is drawn from the moved particles with equal weights, random particles
are put in as often as ``p_random`` says (binomial test), the particle count of KLD-sampling and
the posterior's mean and spread agree with the composition's over many seeds (two-sample
z-tests, other seeds than the student's, so that a correct step that draws in another order
passes). Statistical tests use fixed seeds and reject at p < 1e-4 (about 4 sigma).

Each test checks one aspect, so that each plausible wrong answer loses the tests of what it
gets wrong (``tests/autograder/test_hidden_05.py`` holds the matrix; with the reference's helpers
in the notebook, for the step's rows):

=============================================  =========================================
wrong answer                                   tests it fails
=============================================  =========================================
field in cells (resolution forgotten)          field_euclidean_metres
field as 4-connected steps (a BFS)             field_euclidean_metres
no cap, or an empty map not max_dist           field_cap
unknown cells (0.5) counted as obstacles       field_threshold
sigma where sigma squared goes, or the         scan_values
normaliser left out (AMCL's), field[ix, iy]
the likelihood, not its log                    scan_values, _no_hit, _log_space, _beams
log of the product of 60 likelihoods           scan_log_space
laser offset forgotten, or not turned          scan_mount
max-range readings (r == range_max) scored     scan_no_hit
every beam used, or the power ignored          scan_beams_and_power
end points off the map clipped to the border   scan_off_map
rates swapped, ratio inverted, not clamped     augmented_averages
averages started from 0                        augmented_start
free[ix, iy], origin forgotten, [0, 2 pi)      free_poses_inside
poses at the cells' centres, np.random         free_poses_uniform
bins counted over the particles                kld_bins_distinct, kld_bins_one_bin
int() instead of floor, yaw not binned         kld_bins_distinct
z = kld_z (AMCL's code), k degrees of freedom  kld_size_bound
no clamp                                       kld_size_clamp
step: always updates, turn not wrapped         mcl_update_rule
step: old weights forgotten, linear space      mcl_weights
step: resamples always                         mcl_weights, _resampling_policy,
                                               _augmented
step: never resamples                          mcl_resampling_policy, _augmented, _kld
step: injects without augmented MCL            mcl_augmented
step: ignores params.kld                       mcl_kld
step: np.random instead of rng                 mcl_posterior
no input checks at all                         the function's bad_input test
=============================================  =========================================

Failure messages show one offending case at most, never the inputs in bulk.

One file per notebook, whatever its length: the grader runs one hidden test file per notebook,
``autograder/hidden/test_<notebook>.py`` (:func:`autograder.grade.hidden_test_file`); the helpers
every notebook's tests share live in :mod:`autograder.hidden._common`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest
from scipy import stats

from autograder import carry_forward as cf
from autograder.hidden._common import (
    HINT,
    MISTAKE,
    NOISELESS,
    P_MIN,
    Z_MAX,
    Refusal,
    as_array,
    as_scalar,
    assert_headings_wrapped,
    assert_independent,
    assert_refuses,
    assert_same_moments,
    assert_same_particles,
    assert_seeded,
    assert_uniform,
    moved_without_noise,
    pose_moments,
    two_sample_z,
    wrap,
)
from labkit.grid import GridSpec
from labkit.localization import MCLMap, MCLParams, MCLState
from labkit.scan import ScanGeometry

FIELD = pytest.mark.exercise("likelihood_field")
SCAN = pytest.mark.exercise("scan_log_likelihood")
AUGMENTED = pytest.mark.exercise("augmented_mcl_update")
FREE = pytest.mark.exercise("sample_free_poses")
BINS = pytest.mark.exercise("kld_bin_count")
SIZE = pytest.mark.exercise("kld_sample_size")
STEP = pytest.mark.exercise("mcl_step")
SQRT_2PI = math.sqrt(2.0 * math.pi)


# ----------------------------------------------------------------------------- helpers
def _raster(rng: np.random.Generator, height: int, width: int, density: float) -> np.ndarray:
    """A random boolean map: scattered obstacles and one wall segment."""
    raster = rng.random((height, width)) < density
    row = int(rng.integers(height))
    raster[row, : width // 2] = True
    return raster


def _brute_field(obstacle: np.ndarray, resolution: float) -> np.ndarray:
    """Distance from every cell centre to the nearest obstacle cell centre, by brute force."""
    oy, ox = np.nonzero(obstacle)
    iy, ix = np.indices(obstacle.shape)
    d2 = (ix[..., None] - ox) ** 2 + (iy[..., None] - oy) ** 2
    return np.sqrt(d2.min(axis=-1)) * resolution


def _field_of(value: Any, grid: GridSpec, call: str) -> np.ndarray:
    got = as_array(value, call)
    if got.shape != grid.shape:
        pytest.fail(f"{call} returned shape {got.shape}, expected (height, width) = {grid.shape}")
    return got


def _beam_log(d: np.ndarray, params: MCLParams, z_max: float) -> np.ndarray:
    """log(z_hit N(d; 0, sigma) + z_rand / z_max), the density with its normaliser."""
    s = params.sigma_hit
    return np.log(
        params.z_hit * np.exp(-(d**2) / (2 * s * s)) / (s * SQRT_2PI) + params.z_rand / z_max
    )


def _oracle(
    particles: np.ndarray,
    ranges: np.ndarray,
    geometry: ScanGeometry,
    laser: np.ndarray,
    field: np.ndarray,
    grid: GridSpec,
    params: MCLParams,
) -> np.ndarray:
    """The likelihood-field model beam by beam, each beam vectorised over the particles."""
    n, m = geometry.n_beams, min(geometry.n_beams, params.max_beams)
    angles = geometry.angle_min + geometry.angle_increment * np.arange(n)
    x, y, th = particles.T
    total = np.zeros(particles.shape[0])
    for b in (np.arange(m) * n) // m:
        r = float(ranges[b])
        if not (math.isfinite(r) and geometry.range_min <= r < geometry.range_max):
            continue
        bx = laser[0] + r * math.cos(laser[2] + angles[b])
        by = laser[1] + r * math.sin(laser[2] + angles[b])
        ix = np.floor((x + np.cos(th) * bx - np.sin(th) * by - grid.origin_x) / grid.resolution)
        iy = np.floor((y + np.sin(th) * bx + np.cos(th) * by - grid.origin_y) / grid.resolution)
        inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
        d = np.full(particles.shape[0], params.max_dist)
        d[inside] = field[iy[inside].astype(int), ix[inside].astype(int)]
        total += _beam_log(d, params, geometry.range_max)
    return params.likelihood_power * total


def _cloud(rng: np.random.Generator, n: int, centre: Any, spread: float) -> np.ndarray:
    return np.column_stack(
        [
            centre[0] + rng.uniform(-spread, spread, n),
            centre[1] + rng.uniform(-spread, spread, n),
            rng.uniform(-math.pi, math.pi, n),
        ]
    )


def _scan_of(value: Any, n: int, call: str, *, varied: bool = False) -> np.ndarray:
    """Log-likelihoods (n,), finite; with ``varied``, not the same for every particle."""
    got = as_array(value, call, (n,), finite=True)
    if varied and n > 1 and np.all(got == got[0]):
        pytest.fail(f"{call}: every particle got the same log-likelihood {got[0]:.6g}")
    return got


def _assert_close(got: np.ndarray, want: np.ndarray, call: str, what: str) -> None:
    err = np.abs(got - want)
    if not np.all(err <= 1e-9 * (1.0 + np.abs(want))):
        i = int(np.argmax(err))
        pytest.fail(f"{call}: particle {i} got {got[i]:.6g}, expected {want[i]:.6g} ({what})")


def _compose(p: np.ndarray, laser: np.ndarray) -> np.ndarray:
    """The poses ``p`` composed with the robot-frame pose ``laser``: where the laser is."""
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    return np.column_stack(
        [
            p[:, 0] + c * laser[0] - s * laser[1],
            p[:, 1] + s * laser[0] + c * laser[1],
            wrap(p[:, 2] + laser[2]),
        ]
    )


def _one_beam(geometry: ScanGeometry, b: int) -> ScanGeometry:
    return dataclasses.replace(geometry, angle_min=float(geometry.angles()[b]), n_beams=1)


def _beam_sum(
    student: Any,
    p: np.ndarray,
    ranges: np.ndarray,
    geometry: ScanGeometry,
    beams: Any,
    field: np.ndarray,
    grid: GridSpec,
    params: MCLParams,
    call: str,
) -> np.ndarray:
    """The student's log-likelihoods of the given beams, each scored as a one-beam scan."""
    total = np.zeros(p.shape[0])
    one = dataclasses.replace(params, max_beams=1, likelihood_power=1.0)
    for b in beams:
        value = student.scan_log_likelihood(
            p, ranges[b : b + 1], _one_beam(geometry, b), np.zeros(3), field, grid, one
        )
        total += _scan_of(value, p.shape[0], f"{call} (beam {b} alone)")
    return total


# ----------------------------------------------------------------------------- likelihood_field
FIELD_GRIDS = [
    GridSpec(0.1, 23, 17, origin_x=-1.2, origin_y=0.35),
    GridSpec(0.05, 31, 12, origin_x=3.0, origin_y=-2.0),
    GridSpec(0.3, 9, 26, origin_x=0.0, origin_y=0.0),
]
"""Maps wider than high and higher than wide, at three resolutions."""


@FIELD
@pytest.mark.points(1.5)
@MISTAKE("distances in cells, or steps of a 4- or 8-connected search instead of Euclidean")
@HINT("Euclidean distance between cell centres, times the resolution: distance_transform_edt.")
def test_field_euclidean_metres(student: Any) -> None:
    """Every cell holds the Euclidean distance in metres to the nearest obstacle; rows are y."""
    rng = np.random.default_rng(5101)
    for k, grid in enumerate(FIELD_GRIDS):
        raster = _raster(rng, grid.height, grid.width, 0.04)
        occupancy = np.where(
            raster, rng.uniform(0.7, 1.0, grid.shape), rng.uniform(0, 0.45, grid.shape)
        )
        for shown, value in (("a boolean map", raster), ("a probability map", occupancy)):
            call = f"likelihood_field({shown} on grid {k + 1}, max_dist=100)"
            got = _field_of(student.likelihood_field(value, grid, 100.0), grid, call)
            want = _brute_field(raster, grid.resolution)
            err = np.abs(got - want)
            if not np.all(err <= 1e-9):
                iy, ix = np.unravel_index(int(np.argmax(err)), err.shape)
                pytest.fail(
                    f"{call}: cell [ix={ix}, iy={iy}] holds {got[iy, ix]:.6g}, expected "
                    f"{want[iy, ix]:.6g} m to the nearest obstacle"
                )


@FIELD
@pytest.mark.points(0.5)
@MISTAKE("distances not capped at max_dist (or no obstacle: not max_dist everywhere)")
@HINT("np.minimum(distance, max_dist); a map without obstacles is max_dist in every cell.")
def test_field_cap(student: Any) -> None:
    """No distance exceeds max_dist, far cells hold max_dist, and an empty map is max_dist."""
    rng = np.random.default_rng(5102)
    grid = FIELD_GRIDS[0]
    for cap in (0.3, 0.75):
        raster = _raster(rng, grid.height, grid.width, 0.01)
        call = f"likelihood_field(a sparse map, max_dist={cap})"
        got = _field_of(student.likelihood_field(raster, grid, cap), grid, call)
        far = _brute_field(raster, grid.resolution) >= cap
        assert got.max() <= cap + 1e-12, f"{call}: a distance of {got.max():.4g} m > max_dist"
        assert np.allclose(got[far], cap, rtol=0, atol=1e-12), (
            f"{call}: cells at least max_dist from any obstacle must hold max_dist"
        )
    for cap in (1.5, 0.2):
        call = f"likelihood_field(a map without obstacles, max_dist={cap})"
        value = student.likelihood_field(np.zeros(grid.shape), grid, cap)
        got = _field_of(value, grid, call)
        assert np.allclose(got, cap, rtol=0, atol=1e-12), (
            f"{call}: found values from {got.min():.4g} to {got.max():.4g}, expected max_dist"
        )


@FIELD
@pytest.mark.points(0.5)
@MISTAKE("unknown cells (0.5) counted as obstacles, or the threshold argument ignored")
@HINT("An obstacle is a cell with occupancy > occupied_thresh, strictly; 0.5 is unknown, not one.")
def test_field_threshold(student: Any) -> None:
    """Exactly the cells above occupied_thresh are obstacles (distance 0), for any threshold."""
    rng = np.random.default_rng(5103)
    grid = FIELD_GRIDS[1]
    levels = np.array([0.0, 0.1, 0.3, 0.5, 0.6, 0.65, 0.7, 0.8, 1.0])
    occupancy = rng.choice(levels, grid.shape, p=[0.2, 0.3, 0.1, 0.2, 0.06, 0.06, 0.04, 0.02, 0.02])
    for thresh in (0.65, 0.45, 0.75):
        call = f"likelihood_field(a probability map, occupied_thresh={thresh})"
        got = _field_of(student.likelihood_field(occupancy, grid, 2.0, thresh), grid, call)
        want = occupancy > thresh
        zero = np.abs(got) < 1e-12
        if not np.array_equal(zero, want):
            iy, ix = np.argwhere(zero != want)[0]
            pytest.fail(
                f"{call}: cell [ix={ix}, iy={iy}] with occupancy {occupancy[iy, ix]} has distance "
                f"{got[iy, ix]:.4g}"
            )


@FIELD
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check the map's shape against grid.shape, its values in [0, 1], max_dist and the threshold.")
def test_field_bad_input(student: Any) -> None:
    """A map of the wrong shape or values, a bad max_dist or threshold raise ValueError."""
    grid = GridSpec(0.2, 5, 3)
    good = np.zeros(grid.shape)
    good[1, 2] = 1.0
    cases: list[Refusal] = [
        ("a map of shape (3, 6)", (np.zeros((3, 6)), grid, 2.0, 0.65), "occupancy"),
        ("a map with values up to 3 (log-odds?)", (good * 3.0, grid, 2.0, 0.65), "occupancy"),
        ("a map with inf", (np.where(good > 0, np.inf, 0.0), grid, 2.0, 0.65), "occupancy"),
        ("max_dist = -1", (good, grid, -1.0, 0.65), "max_dist"),
        ("max_dist = nan", (good, grid, math.nan, 0.65), "max_dist"),
        ("occupied_thresh = -0.1", (good, grid, 2.0, -0.1), "occupied_thresh"),
        ("grid = None", (good, None, 2.0, 0.65), "grid"),
    ]
    assert_refuses(student.likelihood_field, "likelihood_field", cases)


# ----------------------------------------------------------------------------- scan_log_likelihood
WIDE = GridSpec(0.1, 40, 25, origin_x=-2.0, origin_y=1.0)
"""The values test's map: 4 m x 2.5 m, wider than high (field[ix, iy] shows)."""
SQUARE = GridSpec(0.1, 30, 30, origin_x=-1.5, origin_y=-1.5)
"""The property tests' map: 3 m x 3 m around the origin."""


def _random_field(rng: np.random.Generator, grid: GridSpec, top: float = 2.0) -> np.ndarray:
    return np.round(rng.uniform(0.0, top, grid.shape), 3)


@SCAN
@pytest.mark.points(2)
@MISTAKE("not the likelihood-field model: sigma for sigma^2, no normaliser, field[ix, iy]")
@HINT(
    "Sum over beams of log(z_hit N(d; 0, sigma) + z_rand / z_max), N with 1 / (sigma sqrt(2 pi))."
)
def test_scan_values(student: Any) -> None:
    """Log-likelihoods equal the model's: the field at each end point's cell, summed in logs."""
    rng = np.random.default_rng(5201)
    geometry = ScanGeometry(-math.pi + 0.1, 2 * math.pi / 24, 24, 0.05, 6.0)
    for k, params in enumerate(
        [
            MCLParams(),
            MCLParams(sigma_hit=0.05, z_rand=0.2),
            MCLParams(sigma_hit=0.6, z_hit=0.8, z_rand=0.01, max_dist=1.5),
        ]
    ):
        field = _random_field(rng, WIDE, params.max_dist)
        p = _cloud(rng, 40, (0.0, 2.25), 0.4)
        ranges = rng.uniform(0.1, 0.7, 24)
        call = f"scan_log_likelihood(40 particles, a 24-beam scan, parameter set {k + 1})"
        value = student.scan_log_likelihood(p, ranges, geometry, np.zeros(3), field, WIDE, params)
        got = _scan_of(value, 40, call)
        want = _oracle(p, ranges, geometry, np.zeros(3), field, WIDE, params)
        _assert_close(got, want, call, "the sum of the beams' log(z_hit N(d) + z_rand / z_max)")


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("the laser's mounting offset forgotten, or added without turning it with the particle")
@HINT("A beam starts at laser_pose in the robot frame: turn (lx, ly) by the particle's heading.")
def test_scan_mount(student: Any) -> None:
    """A laser mounted at l on particle p scores as a laser at the centre of particle p + l."""
    rng = np.random.default_rng(5202)
    geometry = ScanGeometry(-2.0, 4.0 / 15, 16, 0.05, 5.0)
    params = MCLParams()
    for laser in ([0.25, 0.0, 0.0], [0.1, -0.15, 0.4], [-0.2, 0.1, -math.pi / 2]):
        mount = np.array(laser)
        field = _random_field(rng, SQUARE)
        p = _cloud(rng, 30, (0.0, 0.0), 0.3)
        ranges = rng.uniform(0.1, 0.8, 16)
        call = f"scan_log_likelihood(30 particles, laser_pose={laser})"
        value = student.scan_log_likelihood(p, ranges, geometry, mount, field, SQUARE, params)
        got = _scan_of(value, 30, call, varied=True)
        centred = student.scan_log_likelihood(
            _compose(p, mount), ranges, geometry, np.zeros(3), field, SQUARE, params
        )
        want = _scan_of(centred, 30, "scan_log_likelihood(the particles composed with the laser)")
        _assert_close(got, want, call, "as from the laser's own pose with laser_pose 0")


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("max-range readings (r >= range_max), inf or nan scored as hits")
@HINT("Skip readings that carry no hit: not finite, below range_min, or r >= range_max.")
def test_scan_no_hit(student: Any) -> None:
    """A scan scores the sum of its hits scored alone; readings without a hit add nothing."""
    rng = np.random.default_rng(5203)
    geometry = ScanGeometry(-math.pi, 2 * math.pi / 16, 16, 0.1, 1.2)
    params = MCLParams()
    bad = [math.nan, math.inf, -math.inf, 0.05, 1.2, 1.5, -0.3]
    for _ in range(2):
        field = _random_field(rng, SQUARE)
        p = _cloud(rng, 25, (0.0, 0.0), 0.3)
        ranges = rng.uniform(0.1, 1.1, 16)
        slots = rng.permutation(16)[: len(bad) + 1]
        ranges[slots[:-1]] = bad
        ranges[slots[-1]] = 1.1999  # just below range_max: a hit
        hits = [b for b in range(16) if b not in slots[:-1]]
        call = "scan_log_likelihood(16 beams with nan, inf, -inf, r < range_min, r >= range_max)"
        value = student.scan_log_likelihood(p, ranges, geometry, np.zeros(3), field, SQUARE, params)
        got = _scan_of(value, 25, call, varied=True)
        want = _beam_sum(student, p, ranges, geometry, hits, field, SQUARE, params, call)
        _assert_close(got, want, call, "the sum over the beams that carry a hit")
    none = np.array(bad * 2 + [1.2, 7.0])
    geometry = dataclasses.replace(geometry, n_beams=none.size)
    call = "scan_log_likelihood(a scan without a single hit)"
    value = student.scan_log_likelihood(p, none, geometry, np.zeros(3), field, SQUARE, params)
    got = as_array(value, call, (25,))
    assert np.all(got == 0.0), f"{call} gave {got[0]!r} for particle 0, expected 0 (no evidence)"


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("the likelihood computed in probability space: 60 beams underflow to 0, log(0) = -inf")
@HINT("Add the beams' log-likelihoods; never multiply 60 likelihoods of e^-30 each.")
def test_scan_log_space(student: Any) -> None:
    """Many beams far from any obstacle stay finite: the sum of the beams scored alone."""
    rng = np.random.default_rng(5204)
    geometry = ScanGeometry(-math.pi, 2 * math.pi / 60, 60, 0.05, 4.0)
    params = MCLParams(z_rand=0.0, max_beams=60)
    for _ in range(2):
        field = np.round(rng.uniform(1.3, 2.0, SQUARE.shape), 3)
        p = _cloud(rng, 20, (0.0, 0.0), 0.3)
        ranges = rng.uniform(0.2, 0.9, 60)
        call = "scan_log_likelihood(60 beams, every end point 1.3 m or more from an obstacle)"
        value = student.scan_log_likelihood(p, ranges, geometry, np.zeros(3), field, SQUARE, params)
        got = _scan_of(value, 20, call, varied=True)
        want = _beam_sum(student, p, ranges, geometry, range(60), field, SQUARE, params, call)
        _assert_close(got, want, call, "the sum of the 60 beams' log-likelihoods")


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("every beam used instead of max_beams evenly spaced, or the tempering power ignored")
@HINT("Use beam_indices(n_beams, params.max_beams); multiply the sum by params.likelihood_power.")
def test_scan_beams_and_power(student: Any) -> None:
    """max_beams of a scan score as a scan of just those beams, times likelihood_power."""
    rng = np.random.default_rng(5205)
    field = _random_field(rng, SQUARE)
    p = _cloud(rng, 25, (0.0, 0.0), 0.3)
    geometry = ScanGeometry(-math.pi, 2 * math.pi / 360, 360, 0.05, 8.0)
    ranges = rng.uniform(0.2, 0.8, 360)
    for m, power in ((30, 1.0), (60, 0.4), (45, 0.7)):
        params = MCLParams(max_beams=m, likelihood_power=power)
        call = f"scan_log_likelihood(a 360-beam scan, max_beams={m}, likelihood_power={power})"
        value = student.scan_log_likelihood(p, ranges, geometry, np.zeros(3), field, SQUARE, params)
        got = _scan_of(value, 25, call, varied=True)
        step = 360 // m
        sub = dataclasses.replace(
            geometry, angle_increment=geometry.angle_increment * step, n_beams=m
        )
        plain = dataclasses.replace(params, likelihood_power=1.0)
        value = student.scan_log_likelihood(
            p, ranges[::step], sub, np.zeros(3), field, SQUARE, plain
        )
        want = power * _scan_of(value, 25, f"scan_log_likelihood(the {m} beams alone)")
        _assert_close(got, want, call, f"{power} x the scan of beams 0, {step}, {2 * step}, ...")
    geometry = ScanGeometry(-1.5, 3.0 / 100, 100, 0.05, 8.0)
    ranges = rng.uniform(0.2, 0.8, 100)
    params = MCLParams(max_beams=30, likelihood_power=0.5)
    call = "scan_log_likelihood(a 100-beam scan, max_beams=30, likelihood_power=0.5)"
    value = student.scan_log_likelihood(p, ranges, geometry, np.zeros(3), field, SQUARE, params)
    got = _scan_of(value, 25, call, varied=True)
    beams = (np.arange(30) * 100) // 30
    want = 0.5 * _beam_sum(student, p, ranges, geometry, beams, field, SQUARE, params, call)
    _assert_close(got, want, call, "0.5 x the sum of beams floor(k 100 / 30)")


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("end points off the map clipped onto its border (or wrapped by negative indices)")
@HINT("An end point outside the map gets d = params.max_dist; cells are floor(), not int().")
def test_scan_off_map(student: Any) -> None:
    """End points off the map score as on a map padded with max_dist all round."""
    rng = np.random.default_rng(5206)
    geometry = ScanGeometry(-math.pi, 2 * math.pi / 20, 20, 0.05, 5.0)
    pad = 12
    big = GridSpec(
        0.1,
        SQUARE.width + 2 * pad,
        SQUARE.height + 2 * pad,
        SQUARE.origin_x - 1.2,
        SQUARE.origin_y - 1.2,
    )
    for params in (MCLParams(), MCLParams(max_dist=1.0)):
        field = _random_field(rng, SQUARE, params.max_dist)
        padded = np.full(big.shape, params.max_dist)
        padded[pad:-pad, pad:-pad] = field
        p = _cloud(rng, 30, (0.0, 0.0), 1.4)
        side = rng.integers(4, size=30)  # each particle within 0.25 m of one side of the map
        near = rng.choice([-1.45, 1.45], 30) + rng.uniform(-0.25, 0.25, 30)
        p[side < 2, 0], p[side >= 2, 1] = near[side < 2], near[side >= 2]
        ranges = rng.uniform(0.1, 1.0, 20)
        call = (
            f"scan_log_likelihood(30 particles near the map's border, max_dist={params.max_dist})"
        )
        value = student.scan_log_likelihood(p, ranges, geometry, np.zeros(3), field, SQUARE, params)
        got = _scan_of(value, 30, call, varied=True)
        value = student.scan_log_likelihood(p, ranges, geometry, np.zeros(3), padded, big, params)
        want = _scan_of(value, 30, "scan_log_likelihood(the same on the map padded with max_dist)")
        _assert_close(got, want, call, "as on the map padded with max_dist")


@SCAN
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check particles (N, 3), ranges (n_beams,), laser_pose (3,), the field, and the types.")
def test_scan_bad_input(student: Any) -> None:
    """Malformed particles, ranges, laser pose, field, geometry, grid or params raise ValueError."""
    grid = GridSpec(0.5, 4, 3)
    field = np.ones(grid.shape)
    geo = ScanGeometry(0.0, 0.5, 3, 0.1, 4.0)
    p, r, laser, prm = np.zeros((2, 3)), np.array([1.0, 2.0, 3.0]), np.zeros(3), MCLParams()
    with_nan = field.copy()
    with_nan[2, 1] = math.nan
    cases: list[Refusal] = [
        ("particles of shape (3,)", (np.zeros(3), r, geo, laser, field, grid, prm), "particles"),
        (
            "a particle with inf",
            (np.array([[0.0, math.inf, 0.0]]), r, geo, laser, field, grid, prm),
            "particles",
        ),
        ("no particles", (np.zeros((0, 3)), r, geo, laser, field, grid, prm), "particles"),
        ("ranges of shape (1, 3)", (p, r[None, :].copy(), geo, laser, field, grid, prm), "ranges"),
        (
            "laser_pose with inf",
            (p, r, geo, np.array([0.0, math.inf, 0.0]), field, grid, prm),
            "laser_pose",
        ),
        ("a field with nan", (p, r, geo, laser, with_nan, grid, prm), "field"),
        ("a field of shape (4, 4)", (p, r, geo, laser, np.ones((4, 4)), grid, prm), "field"),
        ("geometry = None", (p, r, None, laser, field, grid, prm), "geometry"),
        ("params as a dict", (p, r, geo, laser, field, grid, {"z_hit": 0.95}), "params"),
    ]
    assert_refuses(student.scan_log_likelihood, "scan_log_likelihood", cases)


# ----------------------------------------------------------------------------- augmented MCL
def _triple(value: Any, call: str) -> np.ndarray:
    if not isinstance(value, tuple | list) or len(value) != 3:
        pytest.fail(
            f"{call} returned a {type(value).__name__}, expected (w_slow, w_fast, p_random)"
        )
    return np.array([as_scalar(v, call) for v in value])


def _averages(
    w_slow: float, w_fast: float, w_avg: float, a_slow: float, a_fast: float
) -> np.ndarray:
    slow = w_avg if w_slow == 0 else w_slow + a_slow * (w_avg - w_slow)
    fast = w_avg if w_fast == 0 else w_fast + a_fast * (w_avg - w_fast)
    return np.array([slow, fast, max(0.0, 1.0 - fast / slow) if slow > 0 else 0.0])


@AUGMENTED
@pytest.mark.points(1)
@MISTAKE("rates swapped, the ratio inverted (w_slow / w_fast), or p_random negative")
@HINT("w += alpha (w_avg - w) for each average, then p_random = max(0, 1 - w_fast / w_slow).")
def test_augmented_averages(student: Any) -> None:
    """Both averages follow w_avg at their rates; p_random = max(0, 1 - w_fast / w_slow)."""
    rng = np.random.default_rng(5301)
    for a_slow, a_fast in ((0.001, 0.1), (0.05, 0.5), (0.2, 1.0), (0.01, 0.011)):
        for _ in range(25):
            w_slow, w_fast = rng.uniform(0.01, 5.0, 2)
            w_avg = float(rng.choice([0.0, rng.uniform(0, 6.0)]))
            args = (float(w_slow), float(w_fast), w_avg, a_slow, a_fast)
            call = f"augmented_mcl_update({', '.join(f'{a:.4g}' for a in args)})"
            got = _triple(student.augmented_mcl_update(*args), call)
            want = _averages(*args)
            assert np.allclose(got, want, rtol=1e-12, atol=1e-15), (
                f"{call} = ({', '.join(f'{g:.6g}' for g in got)}), expected "
                f"({', '.join(f'{w:.6g}' for w in want)})"
            )


@AUGMENTED
@pytest.mark.points(0.5)
@MISTAKE("an average of 0 (not started) moved from 0 instead of set to w_avg")
@HINT("An average that is still 0 has not started: set it to w_avg (AMCL's rule).")
def test_augmented_start(student: Any) -> None:
    """An average of 0 is set to w_avg; p_random is 0 at the start, also when w_avg is 0."""
    for args, want in [
        ((0.0, 0.0, 0.37, 0.001, 0.1), (0.37, 0.37, 0.0)),
        ((0.0, 0.0, 0.0, 0.001, 0.1), (0.0, 0.0, 0.0)),
        ((0.0, 0.0, 12.5, 0.3, 0.6), (12.5, 12.5, 0.0)),
    ]:
        call = f"augmented_mcl_update{args}"
        got = _triple(student.augmented_mcl_update(*args), call)
        assert np.allclose(got, want, rtol=1e-12, atol=0), f"{call} = {tuple(got)}, expected {want}"
    for args, k in (((3.0, 0.0, 1.2, 0.05, 0.5), 1), ((0.0, 2.0, 0.8, 0.05, 0.5), 0)):
        call = f"augmented_mcl_update{args}"
        got = _triple(student.augmented_mcl_update(*args), call)
        name = ("w_slow", "w_fast")[k]
        assert abs(got[k] - args[2]) <= 1e-12 * args[2], (
            f"{call}: {name} = {got[k]:.6g}, expected w_avg = {args[2]}: an average that is 0 "
            "starts at w_avg"
        )


@AUGMENTED
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Refuse negative or non-finite averages and rates outside 0 < alpha_slow < alpha_fast <= 1.")
def test_augmented_bad_input(student: Any) -> None:
    """Negative or non-finite averages, and rates out of order, raise ValueError naming them."""
    cases: list[Refusal] = [
        ("w_fast = -0.5", (1.0, -0.5, 0.2, 0.001, 0.1), "w_fast"),
        ("w_avg = inf", (1.0, 1.0, math.inf, 0.001, 0.1), "w_avg"),
        ("alpha_slow = 0", (1.0, 1.0, 0.2, 0.0, 0.1), "alpha_slow"),
        ("alpha_slow > alpha_fast", (1.0, 1.0, 0.2, 0.3, 0.1), "alpha"),
        ("alpha_fast = nan", (1.0, 1.0, 0.2, 0.001, math.nan), "alpha_fast"),
    ]
    assert_refuses(student.augmented_mcl_update, "augmented_mcl_update", cases)


# ----------------------------------------------------------------------------- free poses
def _cells(p: np.ndarray, grid: GridSpec) -> tuple[np.ndarray, np.ndarray]:
    ix = np.floor((p[:, 0] - grid.origin_x) / grid.resolution).astype(np.int64)
    iy = np.floor((p[:, 1] - grid.origin_y) / grid.resolution).astype(np.int64)
    return ix, iy


def _poses_of(value: Any, n: int, call: str) -> np.ndarray:
    return as_array(value, call, (n, 3), finite=True)


@FREE
@pytest.mark.points(0.5)
@MISTAKE("free[ix, iy] instead of free[iy, ix], the origin forgotten, or headings in [0, 2 pi)")
@HINT("free[iy, ix]: rows are y. x = origin_x + (ix + u) * resolution; headings in [-pi, pi).")
def test_free_poses_inside(student: Any) -> None:
    """Each pose lies in a free cell of the map, its heading in [-pi, pi); n = 0 and 1 work."""
    rng = np.random.default_rng(5401)
    grid = GridSpec(0.2, 17, 9, origin_x=-3.1, origin_y=2.2)
    free = rng.random(grid.shape) < 0.4
    for n in (1, 5000, 0):
        call = f"sample_free_poses({n}, a 17 x 9 mask with {int(free.sum())} free cells)"
        p = _poses_of(student.sample_free_poses(n, free, grid, np.random.default_rng(n)), n, call)
        ix, iy = _cells(p, grid)
        inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
        ok = inside.copy()
        ok[inside] = free[iy[inside], ix[inside]]
        if not np.all(ok):
            i = int(np.flatnonzero(~ok)[0])
            pytest.fail(f"{call}: pose {i} at ({p[i, 0]:.3f}, {p[i, 1]:.3f}) is not in a free cell")
        assert_headings_wrapped(p, call)


@FREE
@pytest.mark.points(1)
@MISTAKE("poses at the cells' centres (or corners), cells not equally likely, or np.random")
@HINT("A free cell uniformly, a point uniform inside it (independent x and y), a uniform heading.")
def test_free_poses_uniform(student: Any) -> None:
    """Every free cell equally often, uniform inside its cell, uniform headings; from rng."""
    rng = np.random.default_rng(5402)
    grid = GridSpec(0.25, 12, 12)
    free = rng.random(grid.shape) < 0.25
    free |= free.T  # the same mask read either way
    n = 20000
    call = f"sample_free_poses({n}, {int(free.sum())} free cells)"
    p = _poses_of(student.sample_free_poses(n, free, grid, np.random.default_rng(77)), n, call)
    ix, iy = _cells(p, grid)
    inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
    assert np.all(inside) and np.all(free[iy, ix]), f"{call}: some poses are not in free cells"
    counts = np.bincount(iy * grid.width + ix, minlength=free.size)[free.ravel()]
    pvalue = stats.chisquare(counts).pvalue
    assert pvalue >= P_MIN, (
        f"{call}: the free cells are not equally likely (chi-square p = {pvalue:.2g}, counts from "
        f"{counts.min()} to {counts.max()})"
    )
    u = np.column_stack(
        [
            (p[:, 0] - grid.origin_x) / grid.resolution - ix,
            (p[:, 1] - grid.origin_y) / grid.resolution - iy,
        ]
    )
    assert_uniform(u[:, 0], 0, 1, f"{call}: x in its cell")
    assert_uniform(u[:, 1], 0, 1, f"{call}: y in its cell")
    heading = wrap(p[:, 2])
    assert_uniform(heading, -math.pi, math.pi, f"{call}: the heading")
    assert_independent(np.column_stack([u, heading]), call, "x, y (in the cell) and heading")
    args = (300, free, grid)
    assert_seeded(student.sample_free_poses, args, "sample_free_poses", "poses", (5, 6))


@FREE
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check n (an integer >= 0), the mask (boolean, grid.shape, one free cell) and rng.")
def test_free_poses_bad_input(student: Any) -> None:
    """A bad count, a mask that is not a boolean map of the grid with a free cell, or rng."""
    grid = GridSpec(0.5, 4, 2)
    free = np.array([[False, True, True, False], [False, False, True, False]])
    g = np.random.default_rng(0)
    cases: list[Refusal] = [
        ("n = 3.5", (3.5, free, grid, g), "n"),
        ("n = -2", (-2, free, grid, g), "n"),
        ("a mask of 0 and 1", (4, free.astype(np.int64), grid, g), "free"),
        ("a mask of shape (3, 4)", (4, np.ones((3, 4), dtype=bool), grid, g), "free"),
        ("a mask without a free cell", (4, np.zeros((2, 4), dtype=bool), grid, g), "free"),
        ("rng = 42", (4, free, grid, 42), "rng"),
    ]
    assert_refuses(student.sample_free_poses, "sample_free_poses", cases)


# ----------------------------------------------------------------------------- KLD
def _bins(p: np.ndarray, size: tuple[float, float, float]) -> int:
    return len({tuple(math.floor(v / b) for v, b in zip(row, size, strict=True)) for row in p})


def _count_of(value: Any, call: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        pytest.fail(f"{call} returned a {type(value).__name__}, expected an int")
    return int(value)


AMCL_BIN = (0.5, 0.5, math.radians(10.0))


@BINS
@pytest.mark.points(1)
@MISTAKE("bins by int() or round() instead of floor, the heading not binned, or particles counted")
@HINT("k = the number of distinct (floor(x / bx), floor(y / by), floor(theta / btheta)).")
def test_kld_bins_distinct(student: Any) -> None:
    """The count is the number of distinct occupied (x, y, theta) bins, on both sides of 0."""
    rng = np.random.default_rng(5501)
    for size in (AMCL_BIN, (0.2, 0.3, math.radians(5.0)), (1.0, 1.0, math.radians(30.0))):
        for centre, spread in (((0.1, -0.2), 0.6), ((-3.0, 4.0), 2.0), ((0.0, 0.0), 0.15)):
            n = int(rng.integers(50, 800))
            p = np.column_stack(
                [
                    rng.normal(centre[0], spread, n),
                    rng.normal(centre[1], spread, n),
                    wrap(rng.normal(rng.uniform(-3, 3), 1.0, n)),
                ]
            )
            call = f"kld_bin_count({n} particles, bin_size={tuple(round(b, 4) for b in size)})"
            got = _count_of(student.kld_bin_count(p, size), call)
            want = _bins(p, size)
            assert got == want, f"{call} = {got}, expected {want} occupied bins"


@BINS
@pytest.mark.points(0.5)
@MISTAKE("the particles counted instead of the occupied bins")
@HINT("Particles that share a bin count once: 3000 particles in one bin give k = 1.")
def test_kld_bins_one_bin(student: Any) -> None:
    """Many particles in one bin give k = 1; copies of particles add no bin."""
    rng = np.random.default_rng(5502)
    one = np.column_stack(
        [rng.uniform(0.52, 0.7, 3000), rng.uniform(1.05, 1.2, 3000), rng.uniform(0.19, 0.25, 3000)]
    )
    call = "kld_bin_count(3000 particles in one bin)"
    assert _count_of(student.kld_bin_count(one, AMCL_BIN), call) == 1, f"{call} is not 1"
    ten = np.column_stack([0.25 + 0.5 * np.arange(10), np.full(10, 0.3), np.full(10, 0.05)])
    copies = np.repeat(ten, 40, axis=0)[rng.permutation(400)]
    call = "kld_bin_count(40 copies each of 10 particles in 10 bins)"
    got = _count_of(student.kld_bin_count(copies, AMCL_BIN), call)
    assert got == 10, f"{call} = {got}, expected 10"


@BINS
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check particles (N, 3), N >= 1, finite, and bin_size: 3 finite numbers > 0.")
def test_kld_bins_bad_input(student: Any) -> None:
    """Malformed particles or bin sizes raise ValueError naming them."""
    p = np.array([[0.1, 0.2, 0.3], [1.0, -1.0, 2.0]])
    size = np.array(AMCL_BIN)
    cases: list[Refusal] = [
        ("particles of shape (2, 4)", (np.zeros((2, 4)), size), "particles"),
        ("particles of shape (3,)", (np.zeros(3), size), "particles"),
        ("a particle with nan", (np.array([[0.1, math.nan, 0.0]]), size), "particles"),
        ("bin_size with a negative side", (p, np.array([0.5, -0.5, 0.2])), "bin_size"),
        ("bin_size with inf", (p, np.array([0.5, 0.5, math.inf])), "bin_size"),
        ("bin_size of 4 numbers", (p, np.array([0.5, 0.5, 0.2, 0.1])), "bin_size"),
    ]
    assert_refuses(student.kld_bin_count, "kld_bin_count", cases)


def _kld_sizes(k: int, err: float, kld_z: float) -> set[int]:
    """The accepted counts for k bins: Wilson-Hilferty's bound or the exact chi-square's, up."""
    z = float(stats.norm.ppf(kld_z))
    b = 2.0 / (9.0 * (k - 1))
    wh = (k - 1) / (2 * err) * (1 - b + math.sqrt(b) * z) ** 3
    exact = float(stats.chi2.ppf(kld_z, k - 1)) / (2 * err)
    return {math.ceil(v * (1 + s)) for v in (wh, exact) for s in (-1e-12, 1e-12)}


@SIZE
@pytest.mark.points(1)
@MISTAKE("z = kld_z itself (AMCL's code), k degrees of freedom, or the bound rounded down")
@HINT("n = (k-1)/(2 err) (1 - 2/(9(k-1)) + sqrt(2/(9(k-1))) z)^3, z = norm.ppf(kld_z), rounded up.")
def test_kld_size_bound(student: Any) -> None:
    """The Wilson-Hilferty bound with the normal quantile of kld_z, rounded up (chi-square too)."""
    for err, kld_z in ((0.01, 0.99), (0.02, 0.9), (0.005, 0.999), (0.1, 0.6)):
        for k in (2, 3, 4, 7, 20, 99, 250, 1000, 4000):
            call = f"kld_sample_size({k}, {err}, {kld_z}, 1, 10**9)"
            got = _count_of(student.kld_sample_size(k, err, kld_z, 1, 10**9), call)
            accepted = _kld_sizes(k, err, kld_z)
            assert got in accepted, f"{call} = {got}, expected {min(accepted)} (Wilson-Hilferty)"


@SIZE
@pytest.mark.points(0.5)
@MISTAKE("the bound not clamped to [min_particles, max_particles], or k <= 1 not handled")
@HINT("max(min_particles, min(n, max_particles)); k = 0 or 1 bins need min_particles.")
def test_kld_size_clamp(student: Any) -> None:
    """Counts stay in [min_particles, max_particles]; k = 0 or 1 needs min_particles."""
    for k, lo, hi, want in [
        (0, 500, 5000, {500}),
        (1, 500, 5000, {500}),
        (2, 500, 5000, {500}),
        (200, 500, 5000, {5000}),
        (40, 700, 700, {700}),
        (1, 3, 10, {3}),
    ]:
        call = f"kld_sample_size({k}, 0.01, 0.99, {lo}, {hi})"
        got = _count_of(student.kld_sample_size(k, 0.01, 0.99, lo, hi), call)
        assert got in want, f"{call} = {got}, expected {min(want)}"


@SIZE
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Refuse k < 0 or not an integer, kld_err <= 0, kld_z outside (0.5, 1), bad limits.")
def test_kld_size_bad_input(student: Any) -> None:
    """A bad k, error bound, probability or limits raise ValueError naming them."""
    cases: list[Refusal] = [
        ("k = -3", (-3, 0.01, 0.99, 500, 5000), "k"),
        ("k = 1.5", (1.5, 0.01, 0.99, 500, 5000), "k"),
        ("kld_err = -0.1", (10, -0.1, 0.99, 500, 5000), "kld_err"),
        ("kld_err = nan", (10, math.nan, 0.99, 500, 5000), "kld_err"),
        ("kld_z = 0.5", (10, 0.01, 0.5, 500, 5000), "kld_z"),
        ("kld_z = 1.2", (10, 0.01, 1.2, 500, 5000), "kld_z"),
        ("min_particles = 0", (10, 0.01, 0.99, 0, 5000), "min_particles"),
        ("max_particles below min_particles", (10, 0.01, 0.99, 500, 50), ""),
    ]
    assert_refuses(student.kld_sample_size, "kld_sample_size", cases)


# ----------------------------------------------------------------------------- mcl_step
MCL_GRID = GridSpec(0.1, 50, 36, origin_x=-1.3, origin_y=0.7)
"""The step tests' world: 5 m x 3.6 m, walls all round, three boxes."""
MCL_GEOMETRY = ScanGeometry(-math.pi, 2 * math.pi / 90, 90, 0.05, 4.0)
TRUTH = np.array([1.0, 2.3, 0.3])
ELSEWHERE = np.array([-0.5, 3.8, 2.0])
"""Where the robot really is when the scans fit none of the particles (around TRUTH)."""


def _world() -> tuple[np.ndarray, MCLMap]:
    raster = np.zeros(MCL_GRID.shape, dtype=bool)
    raster[[0, -1], :] = raster[:, [0, -1]] = True
    raster[8:12, 6:18] = raster[20:29, 31:34] = raster[4:8, 38:45] = True
    field = np.minimum(_brute_field(raster, MCL_GRID.resolution), 2.0)
    return raster, MCLMap(MCL_GRID, field, ~raster)


RASTER, WORLD = _world()


def _cast(pose: np.ndarray, geometry: ScanGeometry = MCL_GEOMETRY) -> np.ndarray:
    """The world's ranges from ``pose``: each beam marched in steps of a quarter cell."""
    t = np.arange(1, int(geometry.range_max / 0.025)) * 0.025
    a = pose[2] + geometry.angles()
    x = pose[0] + np.outer(np.cos(a), t)
    y = pose[1] + np.outer(np.sin(a), t)
    ix, iy = _cells(np.column_stack([x.ravel(), y.ravel()]), MCL_GRID)
    inside = (ix >= 0) & (ix < MCL_GRID.width) & (iy >= 0) & (iy < MCL_GRID.height)
    hit = np.zeros(ix.shape, dtype=bool)
    hit[inside] = RASTER[iy[inside], ix[inside]]
    hit = hit.reshape(x.shape)
    return np.where(hit.any(axis=1), t[np.argmax(hit, axis=1)], np.inf)


def _moved_odometry(odom: np.ndarray, ahead: float, turn: float) -> np.ndarray:
    return np.array(
        [
            odom[0] + ahead * math.cos(odom[2]),
            odom[1] + ahead * math.sin(odom[2]),
            wrap(odom[2] + turn),
        ]
    )


def _start(rng: np.random.Generator, n: int, spread: float = 0.25, **fields: Any) -> MCLState:
    p = _cloud(rng, n, TRUTH[:2], spread)
    p[:, 2] = wrap(TRUTH[2] + rng.normal(0, 0.2, n))
    w = rng.dirichlet(np.full(n, 4.0))
    return MCLState(p, w, np.array([0.4, -0.2, 1.0]), **fields)


def _state_of(value: Any, call: str) -> MCLState:
    if not isinstance(value, MCLState):
        pytest.fail(f"{call} returned a {type(value).__name__}, expected an MCLState")
    return value


def _step(
    student: Any,
    state: MCLState,
    odom: np.ndarray,
    ranges: np.ndarray,
    params: MCLParams,
    seed: int,
    call: str,
) -> MCLState:
    value = student.mcl_step(
        state, odom, ranges, MCL_GEOMETRY, np.zeros(3), WORLD, params, np.random.default_rng(seed)
    )
    return _state_of(value, call)


def _expected(
    given: Any, state: MCLState, odom: np.ndarray, ranges: np.ndarray, params: MCLParams, seed: int
) -> MCLState:
    return cf.mcl_step(
        given,
        state,
        odom,
        ranges,
        MCL_GEOMETRY,
        np.zeros(3),
        WORLD,
        params,
        np.random.default_rng(seed),
    )


def _same(a: MCLState, b: MCLState) -> bool:
    return (
        a.n_particles == b.n_particles
        and np.allclose(a.particles, b.particles, rtol=0, atol=1e-12)
        and np.allclose(a.weights, b.weights, rtol=1e-12, atol=0)
        and np.array_equal(a.odom, b.odom)
        and (a.force_update, a.updates_since_resample) == (b.force_update, b.updates_since_resample)
        and np.allclose([a.w_slow, a.w_fast], [b.w_slow, b.w_fast], rtol=1e-12, atol=0)
    )


def _drawn_from(got: MCLState, moved: np.ndarray) -> np.ndarray:
    """For each particle of ``got``, whether it is one of the moved particles."""
    return np.array([np.any(np.all(np.abs(moved - row) <= 1e-9, axis=1)) for row in got.particles])


def _noiseless_moved(given: Any, state: MCLState, odom: np.ndarray) -> np.ndarray:
    return moved_without_noise(given, state.particles, state.odom, odom)


@STEP
@pytest.mark.points(0.5)
@MISTAKE("updating at every scan, or the turn since the last update not wrapped")
@HINT("Update only when forced, or after update_min_d metres or update_min_a radians (wrapped).")
def test_mcl_update_rule(student: Any) -> None:
    """No update before the odometry moved update_min_d or turned update_min_a; forced: update."""
    rng = np.random.default_rng(5601)
    params = MCLParams(alphas=NOISELESS)
    ranges = _cast(TRUTH)
    base = _start(rng, 30)
    across = dataclasses.replace(base, odom=np.array([0.4, -0.2, 3.0]))
    cases = [
        (base, _moved_odometry(base.odom, 0.15, 0.0), params, False, "moved 0.15 m"),
        (base, _moved_odometry(base.odom, 0.0, 0.45), params, False, "turned 0.45 rad"),
        (across, np.array([0.4, -0.2, -2.88]), params, False, "turned 3.0 to -2.88 rad (0.40)"),
        (
            base,
            _moved_odometry(base.odom, 0.3, 0.0),
            dataclasses.replace(params, update_min_d=0.5),
            False,
            "moved 0.3 m, update_min_d 0.5",
        ),
        (base, _moved_odometry(base.odom, 0.25, 0.0), params, True, "moved 0.25 m"),
        (base, _moved_odometry(base.odom, 0.0, -0.6), params, True, "turned -0.6 rad"),
        (dataclasses.replace(base, force_update=True), base.odom.copy(), params, True, "forced"),
    ]
    for state, odom, prm, update, what in cases:
        call = f"mcl_step(a state, odometry {what})"
        got = _step(student, state, odom, ranges, prm, 1, call)
        if not update:
            assert _same(got, state), f"{call}: expected the state unchanged (no update yet)"
        else:
            assert np.array_equal(got.odom, odom) and not got.force_update, (
                f"{call}: expected an update (odom = odom_now, force_update False)"
            )


@STEP
@pytest.mark.points(1)
@MISTAKE("the old weights forgotten, or the weights normalised in linear space (0 / 0)")
@HINT("log w = log(state.weights) + scan_log_likelihood(moved, ...); subtract the max before exp.")
def test_mcl_weights(student: Any, given: Any) -> None:
    """Noiseless motion and no resampling yet: the moved particles, weighted by the scan."""
    rng = np.random.default_rng(5602)
    sharp = MCLParams(
        alphas=NOISELESS, sigma_hit=0.07, z_rand=0.0, max_beams=90, resample_interval=50
    )
    for k, (params, spread) in enumerate(
        [
            (MCLParams(alphas=NOISELESS, resample_interval=50), 0.25),
            (
                MCLParams(
                    alphas=NOISELESS, resample_interval=50, likelihood_power=0.3, max_beams=60
                ),
                0.5,
            ),
            (sharp, 0.5),
        ]
    ):
        state = _start(rng, 40, spread, updates_since_resample=int(rng.integers(0, 5)))
        odom = _moved_odometry(state.odom, 0.3, 0.1)
        seen_from = _moved_odometry(TRUTH, 0.3, 0.1) if params is not sharp else ELSEWHERE
        ranges = _cast(seen_from)
        if params is sharp:  # the case is built so that exp(log-likelihood) is 0 for all
            ref = cf.reference_helpers()
            ll = ref.scan_log_likelihood(
                _noiseless_moved(ref, state, odom),
                ranges,
                MCL_GEOMETRY,
                np.zeros(3),
                WORLD.distance,
                MCL_GRID,
                params,
            )
            assert ll.max() < -745.0, "test case broken: the sharp scan does not underflow"
        call = f"mcl_step(40 particles, no resampling due, parameter set {k + 1})"
        got = _step(student, state, odom, ranges, params, 2, call)
        want = _expected(given, state, odom, ranges, params, 2)
        assert got.n_particles == want.n_particles, (
            f"{call}: {got.n_particles} particles, expected 40"
        )
        why = "moved by the odometry, not resampled"
        assert_same_particles(got.particles, want.particles, call, why)
        assert np.allclose(got.weights, want.weights, rtol=1e-7, atol=1e-300), (
            f"{call}: the weights are not normalise(log w + log-likelihood): largest error "
            f"{np.max(np.abs(got.weights - want.weights)):.3g}"
        )
        assert np.array_equal(got.odom, odom) and not got.force_update, f"{call}: odom not updated"
        assert got.updates_since_resample == state.updates_since_resample + 1, (
            f"{call}: updates_since_resample is {got.updates_since_resample}, expected "
            f"{state.updates_since_resample + 1} (one more update, no resampling)"
        )


@STEP
@pytest.mark.points(0.5)
@MISTAKE("resampling always, never, or ignoring resample_interval")
@HINT("Resample iff updates_since_resample + 1 >= resample_interval and ESS < threshold * N.")
def test_mcl_resampling_policy(student: Any, given: Any) -> None:
    """Resample exactly when the interval allows and the ESS is below the threshold."""
    rng = np.random.default_rng(5603)
    for interval, counter in ((1, 0), (2, 0), (2, 1), (3, 1), (3, 4)):
        state = _start(rng, 40, 0.3, updates_since_resample=counter)
        odom = _moved_odometry(state.odom, 0.25, -0.1)
        ranges = _cast(_moved_odometry(TRUTH, 0.25, -0.1))
        free = MCLParams(alphas=NOISELESS, resample_interval=50)
        ess = 1.0 / float(np.sum(_expected(given, state, odom, ranges, free, 0).weights ** 2))
        for threshold in (min(1.0, 1.5 * ess / 40), 0.6 * ess / 40):
            params = MCLParams(
                alphas=NOISELESS, resample_interval=interval, resample_threshold=threshold
            )
            due = counter + 1 >= interval and ess < threshold * 40
            call = (
                f"mcl_step(N = 40, ESS {ess:.1f}, resample_threshold {threshold:.3f}, "
                f"resample_interval {interval}, updates_since_resample {counter})"
            )
            got = _step(student, state, odom, ranges, params, 3, call)
            moved = _noiseless_moved(given, state, odom)
            if due:
                assert (
                    np.all(_drawn_from(got, moved))
                    and np.allclose(got.weights, 1.0 / got.n_particles, rtol=0, atol=1e-12)
                    and got.updates_since_resample == 0
                ), f"{call}: expected resampling: moved particles, weights 1 / N, counter 0"
            else:
                assert got.n_particles == 40 and np.allclose(got.particles, moved, atol=1e-7), (
                    f"{call}: expected no resampling: the moved particles in order"
                )
                assert got.updates_since_resample == counter + 1, f"{call}: counter not counted up"


@STEP
@pytest.mark.points(0.5)
@MISTAKE("random particles injected without augmented MCL, without resampling, or too often")
@HINT("Only with params.augmented, when resampling: each particle replaced with prob. p_random.")
def test_mcl_augmented(student: Any, given: Any) -> None:
    """Averages follow the per-beam likelihood; free random poses replace p_random of a set."""
    rng = np.random.default_rng(5604)
    state = _start(rng, 40, 0.25, w_slow=3.0, w_fast=3.0)
    odom = _moved_odometry(state.odom, 0.3, 0.0)
    ranges = _cast(ELSEWHERE)  # the scans fit badly
    params = MCLParams(
        alphas=NOISELESS,
        augmented=True,
        alpha_fast=0.3,
        resample_interval=1,
        resample_threshold=1.0,
    )
    design = _expected(cf.reference_helpers(), state, odom, ranges, params, 0)
    assert 0.1 < 1.0 - design.w_fast / design.w_slow < 0.9, "test case broken: p_random"
    want = _expected(given, state, odom, ranges, params, 0)
    p_random = max(0.0, 1.0 - want.w_fast / want.w_slow)
    moved = _noiseless_moved(given, state, odom)
    fresh = total = 0
    call = "mcl_step(augmented MCL after the scans stopped fitting)"
    for seed in range(60):
        got = _step(student, state, odom, ranges, params, 100 + seed, call)
        assert np.allclose(
            [got.w_slow, got.w_fast], [want.w_slow, want.w_fast], rtol=1e-9, atol=0
        ), (
            f"{call}: (w_slow, w_fast) = ({got.w_slow:.6g}, {got.w_fast:.6g}), expected "
            f"({want.w_slow:.6g}, {want.w_fast:.6g}): the average of the per-beam likelihood"
        )
        new = ~_drawn_from(got, moved)
        fresh, total = fresh + int(new.sum()), total + got.n_particles
    pvalue = stats.binomtest(fresh, total, p_random).pvalue
    assert pvalue >= P_MIN, (
        f"{call}: {fresh} of {total} resampled particles are random, expected about "
        f"{p_random * total:.0f} (p_random {p_random:.3f}, binomial p = {pvalue:.2g})"
    )
    for prm, why in (
        (dataclasses.replace(params, augmented=False), "params.augmented is False"),
        (dataclasses.replace(params, resample_interval=3), "the step does not resample"),
    ):
        got = _step(student, state, odom, ranges, prm, 7, f"mcl_step(... {why})")
        assert np.all(_drawn_from(got, moved)), f"mcl_step: random particles although {why}"


@STEP
@pytest.mark.points(0.5)
@MISTAKE("params.kld ignored: the particle count does not adapt")
@HINT("With params.kld, keep drawing until the set holds kld_sample_size(kld_bin_count(set)).")
def test_mcl_kld(student: Any, given: Any) -> None:
    """KLD-sampling: one bin keeps min_particles; a spread set as many as the bound says."""
    rng = np.random.default_rng(5605)
    params = MCLParams(
        alphas=NOISELESS,
        kld=True,
        min_particles=30,
        max_particles=2000,
        kld_err=0.05,
        likelihood_power=0.05,
        resample_interval=1,
        resample_threshold=1.0,
    )
    tight = MCLState(
        np.column_stack([np.full(40, 0.61), np.full(40, 2.12), rng.uniform(0.19, 0.25, 40)]),
        rng.dirichlet(np.full(40, 4.0)),
        np.array([0.4, -0.2, 1.0]),
    )
    odom = _moved_odometry(tight.odom, 0.2, 0.0)
    ranges = _cast(TRUTH)
    call = "mcl_step(KLD, 40 particles in one bin)"
    got = _step(student, tight, odom, ranges, params, 9, call)
    want = _expected(given, tight, odom, ranges, params, 9).n_particles  # min_particles
    assert got.n_particles == want, f"{call} kept {got.n_particles} particles, expected {want}"
    spread = _start(rng, 40, 1.4)
    call = "mcl_step(KLD, 40 particles spread over the room)"
    mine = np.array(
        [_step(student, spread, odom, ranges, params, s, call).n_particles for s in range(30)]
    )
    theirs = np.array(
        [_expected(given, spread, odom, ranges, params, 5000 + s).n_particles for s in range(30)]
    )
    z = two_sample_z(mine, theirs, floor=1e-9)
    assert abs(z) <= Z_MAX, (
        f"{call}: {mine.mean():.1f} particles on average over 30 seeds, the bound asks for "
        f"{theirs.mean():.1f}"
    )


def _posterior(state: MCLState) -> np.ndarray:
    return pose_moments(state.particles, state.weights)


@STEP
@pytest.mark.points(0.5)
@MISTAKE("random numbers not from rng, or a posterior of the wrong mean or spread")
@HINT("Draw the motion noise and the resampling from the rng argument.")
def test_mcl_posterior(student: Any, given: Any) -> None:
    """One noisy step gives the filter's posterior (mean and spread), reproducibly from rng."""
    rng = np.random.default_rng(5606)
    state = _start(rng, 60, 0.3)
    odom = _moved_odometry(state.odom, 0.3, 0.2)
    ranges = _cast(_moved_odometry(TRUTH, 0.3, 0.2))
    params = MCLParams(max_beams=30, resample_interval=1)
    call = "mcl_step(60 particles, AMCL's noise)"
    runs = 150
    mine = np.array(
        [_posterior(_step(student, state, odom, ranges, params, s, call)) for s in range(runs)]
    )
    theirs = np.array(
        [_posterior(_expected(given, state, odom, ranges, params, 20_000 + s)) for s in range(runs)]
    )
    assert_same_moments(mine, theirs, call, "the filter's")
    a = _step(student, state, odom, ranges, params, 3, call)
    b = _step(student, state, odom, ranges, params, 3, call)
    assert np.array_equal(a.particles, b.particles) and np.array_equal(a.weights, b.weights), (
        "mcl_step gave different states for two generators with the same seed: draw every random "
        "number from rng"
    )


@STEP
@pytest.mark.points(0.5)
@MISTAKE("bad input not refused with a ValueError")
@HINT("Check the types of state, geometry, mcl_map and params, the poses and the ranges' length.")
def test_mcl_bad_input(student: Any) -> None:
    """A bad state, odometry, scan, laser pose, geometry, map, params or rng raises ValueError."""
    state = _start(np.random.default_rng(5607), 5)
    odom = _moved_odometry(state.odom, 0.3, 0.0)
    r, geo, laser, prm, g = (
        _cast(TRUTH),
        MCL_GEOMETRY,
        np.zeros(3),
        MCLParams(),
        np.random.default_rng(0),
    )
    cases: list[Refusal] = [
        ("state = None", (None, odom, r, geo, laser, WORLD, prm, g), "state"),
        (
            "odom_now with inf",
            (state, np.array([0.1, math.inf, 0.0]), r, geo, laser, WORLD, prm, g),
            "odom_now",
        ),
        (
            "odom_now of shape (3, 1)",
            (state, odom[:, None].copy(), r, geo, laser, WORLD, prm, g),
            "odom_now",
        ),
        (
            "91 readings for 90 beams",
            (state, odom, np.append(r, 1.0), geo, laser, WORLD, prm, g),
            "ranges",
        ),
        (
            "laser_pose with nan",
            (state, odom, r, geo, np.array([0.0, math.nan, 0.0]), WORLD, prm, g),
            "laser_pose",
        ),
        ("geometry = None", (state, odom, r, None, laser, WORLD, prm, g), "geometry"),
        ("mcl_map as a string", (state, odom, r, geo, laser, "room", prm, g), "mcl_map"),
        ("params as a dict", (state, odom, r, geo, laser, WORLD, {"kld": True}, g), "params"),
        ("rng = 7", (state, odom, r, geo, laser, WORLD, prm, 7), "rng"),
    ]
    assert_refuses(student.mcl_step, "mcl_step", cases)
