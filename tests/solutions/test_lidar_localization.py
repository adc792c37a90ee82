"""Kit tests of notebook 05's reference and its shared types (:mod:`labkit.localization`).

The reference is :mod:`solutions.lidar_localization`. Oracles, each independent of the code
under test: a brute-force distance field on small grids; a per-particle, per-beam Python loop
of the likelihood field that places the beams from the laser's world pose (the reference goes
through the robot frame); :func:`scipy.stats.chi2.ppf` for the Wilson-Hilferty bound; a set of
bin tuples for the KLD bin count; the closed-form geometric recurrences of ``w_slow`` and
``w_fast``; the composition of notebooks 03 and 04's references (motion, low-variance
resampling) for the MCL step and its random stream; chi-square and Kolmogorov-Smirnov tests for
the random poses; and the shipped runs' ground truth for the issue's quality targets (fixed
seeds; one run each, seconds each).

One file of some 950 lines: the tests of one reference module, in its order.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest
from scipy import stats

from labkit.data import INTEL_LOG
from labkit.grid import GridSpec
from labkit.localization import (
    MCLMap,
    MCLParams,
    MCLState,
    as_occupancy,
    beam_indices,
    cloud_spread,
    free_cells,
    gaussian_poses,
    is_compact,
    laser_mount,
    tempering_power,
)
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world import (
    OdometryConfig,
    RunLog,
    Simulator,
    WallFollower,
    lidar360_config,
    load_log,
    read_carmen,
)
from labkit.world.make_logs import LOGS_DIR
from solutions.filter_run import odometry_at
from solutions.lidar_localization import (
    _mcl_step,
    augmented_mcl_update,
    kld_bin_count,
    kld_sample_size,
    likelihood_field,
    mcl_step,
    occupancy_map,
    run_mcl,
    sample_free_poses,
    scan_log_likelihood,
    world_map,
)
from solutions.motion_models import sample_motion_odometry
from solutions.occupancy_mapping import build_map, logodds_to_prob
from solutions.particle_filter import low_variance_resample

DEG = math.pi / 180.0


def angle_diff(a, b):
    """``a - b`` on the circle, through complex numbers (independent of any wrap helper)."""
    return np.angle(np.exp(1j * (np.asarray(a, dtype=float) - np.asarray(b, dtype=float))))


@cache
def shipped(name: str) -> RunLog:
    return load_log(LOGS_DIR / f"{name}.npz")


@cache
def shipped_map(world: str) -> MCLMap:
    return world_map(world)


# --------------------------------------------------------------------------------------------
# labkit.localization
# --------------------------------------------------------------------------------------------


def test_params_defaults_are_amcls():
    p = MCLParams()
    assert (p.z_hit, p.z_rand, p.sigma_hit, p.max_dist, p.max_beams) == (0.95, 0.05, 0.2, 2.0, 30)
    assert (p.update_min_d, p.update_min_a, p.resample_interval) == (0.2, math.pi / 6, 2)
    assert (p.alpha_slow, p.alpha_fast, p.kld_err, p.kld_z) == (0.001, 0.1, 0.01, 0.99)
    assert (p.min_particles, p.max_particles) == (500, 5000)
    assert p.kld_bin == pytest.approx((0.5, 0.5, 10 * DEG))
    assert p.alphas == (0.2,) * 4 and p.likelihood_power == 1.0
    assert not p.augmented and not p.kld


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("alphas", (0.2, 0.2, 0.2)),
        ("alphas", (0.2, 0.2, 0.2, -0.1)),
        ("z_hit", 0.0),
        ("z_rand", -0.1),
        ("sigma_hit", math.nan),
        ("max_dist", 0.0),
        ("max_beams", 0),
        ("max_beams", 2.5),
        ("likelihood_power", 1.5),
        ("likelihood_power", 0.0),
        ("update_min_d", -1.0),
        ("resample_interval", 0),
        ("resample_threshold", 0.0),
        ("augmented", 1),
        ("alpha_slow", 0.2),
        ("kld_z", 0.3),
        ("kld_z", 1.0),
        ("min_particles", 6000),
        ("kld_bin", (0.5, 0.5)),
        ("kld_bin", (0.5, 0.0, 0.1)),
    ],
)
def test_params_refuse_bad_values(field, value):
    with pytest.raises(ValueError, match=rf"MCLParams\.{field} must be .*found"):
        MCLParams(**{field: value})


def test_beam_indices_are_evenly_spaced():
    assert set(np.diff(beam_indices(360, 30))) == {12}
    assert set(np.diff(beam_indices(360, 60))) == {6}
    assert set(np.diff(beam_indices(180, 60))) == {3}
    for n, m in [(181, 30), (640, 60), (7, 3)]:
        idx = beam_indices(n, m)
        assert len(idx) == m and idx[0] == 0 and np.all(np.diff(idx) > 0) and idx[-1] < n
        gaps = np.diff(np.r_[idx, idx[0] + n])  # going round the circle
        assert gaps.max() - gaps.min() <= 1
    assert beam_indices(5, 30).tolist() == [0, 1, 2, 3, 4]
    with pytest.raises(ValueError, match="max_beams must be an integer >= 1"):
        beam_indices(360, 0)


def test_state_owns_read_only_copies_and_checks_its_fields():
    particles = np.zeros((3, 3))
    state = MCLState.start(particles, odom=[1.0, 2.0, 0.5])
    particles[0, 0] = 9.0
    assert state.particles[0, 0] == 0.0
    assert not state.particles.flags.writeable and not state.weights.flags.writeable
    assert state.force_update and state.updates_since_resample == 0
    assert state.weights.tolist() == pytest.approx([1 / 3] * 3)
    good = {"particles": np.zeros((2, 3)), "weights": [0.5, 0.5], "odom": [0, 0, 0]}
    for field, value, message in [
        ("particles", np.zeros((2, 2)), r"particles must have shape \(N, 3\)"),
        ("weights", [0.6, 0.6], "weights must be .* sum to 1"),
        ("weights", [1.0], r"weights must have shape \(2,\), one per particle"),
        ("odom", [0, 0, math.inf], "odom must be one finite pose"),
        ("w_slow", -1.0, "w_slow must be a finite number >= 0"),
        ("updates_since_resample", -1, "updates_since_resample must be an integer >= 0"),
    ]:
        with pytest.raises(ValueError, match=f"MCLState.{message}"):
            MCLState(**(good | {field: value}))


def test_occupancy_maps_are_probabilities_of_the_grids_shape():
    grid = GridSpec(0.5, 3, 2)
    assert as_occupancy(np.array([[True, False, False], [False] * 3]), grid)[0, 0] == 1.0
    with pytest.raises(ValueError, match="a log-odds map"):
        as_occupancy(np.full((2, 3), 2.2), grid)
    with pytest.raises(ValueError, match=r"transposed\? arrays are \(height, width\)"):
        as_occupancy(np.zeros((3, 2)), grid)
    assert free_cells([[0.1, 0.5, 0.9], [0.0, 0.19, 0.2]], grid).tolist() == [
        [True, False, False],
        [True, True, False],
    ]


def test_laser_mount_is_read_from_the_log():
    assert laser_mount(shipped("office_lidar")).tolist() == [0.0, 0.0, 0.0]
    sim = RunLog(name="m", source="sim:x", metadata={"laser": {"mount_x": 0.12}})
    assert laser_mount(sim).tolist() == [0.12, 0.0, 0.0]
    carmen = RunLog(name="c", source="carmen:x", metadata={"carmen_params": {
        "robot_frontlaser_offset": "0.3"}})  # fmt: skip
    assert laser_mount(carmen).tolist() == [0.3, 0.0, 0.0]
    assert laser_mount(RunLog(name="n", source="x")).tolist() == [0.0, 0.0, 0.0]


def test_gaussian_poses_have_the_asked_mean_and_spread():
    n = 20_000
    p = gaussian_poses([1.0, -2.0, 3.0], [0.5, 0.2, 0.3], n, np.random.default_rng(4))
    assert np.all((-math.pi <= p[:, 2]) & (p[:, 2] < math.pi))
    err = np.column_stack([p[:, 0] - 1.0, p[:, 1] + 2.0, angle_diff(p[:, 2], 3.0)])
    assert np.abs(err.mean(axis=0)) == pytest.approx(0.0, abs=5 * 0.5 / math.sqrt(n))
    assert err.std(axis=0) == pytest.approx([0.5, 0.2, 0.3], rel=5 / math.sqrt(2 * n))


@pytest.mark.parametrize(("sigma_xy", "sigma_yaw"), [(0.05, 0.02), (0.4, 0.3), (2.0, 1.2)])
def test_cloud_spread_of_gaussian_clouds(sigma_xy, sigma_yaw):
    """Normal errors: the RMS distance is sigma sqrt(2); a wrapped normal's R is exp(-s^2 / 2)."""
    n = 40_000
    rng = np.random.default_rng(11)
    p = gaussian_poses([3.0, -1.0, 3.0], [sigma_xy, sigma_xy, sigma_yaw], n, rng)
    position, heading = cloud_spread(p, np.ones(n))
    assert position == pytest.approx(sigma_xy * math.sqrt(2.0), rel=6 / math.sqrt(n))
    assert heading == pytest.approx(sigma_yaw, rel=0.03)


def test_cloud_spread_weights_count_as_copies_and_two_places_are_not_compact():
    rng = np.random.default_rng(12)
    p = rng.normal(size=(50, 3))
    copies = rng.integers(0, 4, size=50)
    copies[0] = 1
    repeated = np.repeat(p, copies, axis=0)  # each particle as many times as its weight
    assert cloud_spread(p, copies) == pytest.approx(cloud_spread(repeated, np.ones(len(repeated))))
    # two tight clusters 6 m apart, equal weight: 3 m from their mean, each tight
    cluster = gaussian_poses([0.0, 0.0, 0.5], [0.01, 0.01, 0.01], 500, rng)
    twin = cluster + np.array([6.0, 0.0, 0.0])
    position, heading = cloud_spread(np.r_[cluster, twin], np.ones(1000))
    assert position == pytest.approx(3.0, abs=0.01) and heading < 0.02
    faint = np.r_[np.full(500, 0.99), np.full(500, 0.01)]  # D sqrt(s (1 - s)), s = 0.99
    assert cloud_spread(np.r_[cluster, twin], faint)[0] == pytest.approx(0.597, abs=0.01)
    opposite = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi]])
    assert cloud_spread(opposite, [1.0, 1.0])[1] > 5.0  # headings that cancel out


def test_is_compact_is_both_spreads_below_their_bounds():
    """Clouds built to a known spread: sigma sqrt(2) in position, sigma in heading."""
    rng = np.random.default_rng(13)
    n = 40_000
    for sigma_xy, sigma_yaw, compact in [(0.2, 0.1, True), (0.5, 0.1, False), (0.2, 0.5, False)]:
        p = gaussian_poses([1.0, 1.0, 0.0], [sigma_xy, sigma_xy, sigma_yaw], n, rng)
        assert is_compact(p, np.ones(n)) is compact  # 0.28 / 0.71 m against 0.5; 0.1 / 0.5 rad
    two = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])  # spread 0.5 m exactly: not below it
    assert not is_compact(two, [1.0, 1.0]) and is_compact(two, [1.0, 1.0], (0.51, 0.3))


@pytest.mark.parametrize(
    ("particles", "weights", "message"),
    [
        (np.zeros((0, 3)), np.zeros(0), "particles must be a non-empty"),
        (np.zeros((2, 2)), np.ones(2), "particles must be a non-empty"),
        ([[0, 0, math.nan]], [1.0], "particles must be a non-empty"),
        (np.zeros((2, 3)), np.ones(3), "weights must be 2 finite numbers"),
        (np.zeros((2, 3)), [1.0, -1.0], "weights must be 2 finite numbers"),
        (np.zeros((2, 3)), [0.0, 0.0], "weights must be 2 finite numbers"),
        ([["a", "b", "c"]], [1.0], "particles must be an array of numbers"),
        (np.zeros((2, 3)), {"w": 1}, "weights must be an array of numbers"),
    ],
)
def test_cloud_spread_refuses_bad_input(particles, weights, message):
    with pytest.raises(ValueError, match=f"cloud_spread: {message}"):
        cloud_spread(particles, weights)


def ess_by_hand(log_lik, weights, alpha):
    """(sum w p^alpha)^2 / sum (w p^alpha)^2, term by term (shifted by the largest log)."""
    terms = [math.log(w) + alpha * ll for w, ll in zip(weights, log_lik, strict=True) if w > 0]
    top = max(terms)
    linear = [math.exp(t - top) for t in terms]
    return sum(linear) ** 2 / sum(v * v for v in linear)


@pytest.mark.parametrize("seed", range(5))
def test_tempering_power_is_the_largest_that_keeps_the_effective_share(seed):
    """2001 powers, each ESS by hand: the answer is the largest of them that keeps the share."""
    rng = np.random.default_rng(seed)
    n = 60
    log_lik = rng.normal(0.0, rng.uniform(5, 80), n)
    weights = rng.uniform(0.2, 1.0, n)
    share = rng.uniform(0.1, 0.6)
    alpha = tempering_power(log_lik, weights, share)
    grid = np.linspace(1e-3, 1.0, 2001)
    kept = [a for a in grid if ess_by_hand(log_lik, weights, a) >= share * n]
    assert kept, "the test's own draw should leave some power that keeps the share"
    assert alpha == pytest.approx(max(kept), abs=grid[1] - grid[0])
    assert ess_by_hand(log_lik, weights, alpha) == pytest.approx(share * n, rel=1e-3)


def test_tempering_power_takes_a_flat_scan_whole_and_stops_at_its_bounds():
    n = 200
    assert tempering_power(np.zeros(n), np.ones(n), 0.9) == 1.0
    assert tempering_power(np.zeros(n), np.ones(n), 0.9, most=0.25) == 0.25
    spike = np.r_[0.0, np.full(n - 1, -1e6)]  # even the least power leaves one particle
    assert tempering_power(spike, np.ones(n), 0.5, least=0.01) == 0.01
    uneven = np.r_[np.ones(10), np.full(n - 10, 1e-9)]  # the prior itself has ESS ~ 10
    assert tempering_power(np.zeros(n), uneven, 0.5) == 1e-3
    with_minus_inf = np.r_[0.0, -np.inf, np.zeros(n - 2)]
    assert tempering_power(with_minus_inf, np.ones(n), 0.5) == 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"log_likelihood": np.zeros((2, 2))}, "log_likelihood must be a non-empty 1-d"),
        ({"log_likelihood": [0.0, math.nan, 0.0]}, "log_likelihood must be a non-empty 1-d"),
        ({"log_likelihood": [0.0, math.inf, 0.0]}, "log_likelihood must be a non-empty 1-d"),
        ({"log_likelihood": [-math.inf] * 3}, "log_likelihood is -inf for every particle"),
        ({"log_likelihood": "abc"}, "log_likelihood must be an array of numbers"),
        ({"weights": [1.0, 1.0]}, "weights must be 3 finite numbers"),
        ({"weights": [1.0, -1.0, 1.0]}, "weights must be 3 finite numbers"),
        ({"min_ess": 0.0}, "min_ess must be a number in"),
        ({"min_ess": 1.5}, "min_ess must be a number in"),
        ({"min_ess": True}, "min_ess must be a number in"),
        ({"most": 0.0}, "most must be a number in"),
        ({"least": 0.5, "most": 0.2}, "least must be <= most"),
    ],
)
def test_tempering_power_refuses_bad_input(kwargs, message):
    args = {"log_likelihood": [0.0, -1.0, -2.0], "weights": [1.0, 1.0, 1.0], "min_ess": 0.5}
    with pytest.raises(ValueError, match=f"tempering_power: {message}"):
        tempering_power(**{**args, **kwargs})


# --------------------------------------------------------------------------------------------
# 1. the likelihood field
# --------------------------------------------------------------------------------------------


def brute_force_field(occupied: np.ndarray, resolution: float, cap: float) -> np.ndarray:
    iy, ix = np.nonzero(occupied)
    out = np.full(occupied.shape, cap)
    for r in range(occupied.shape[0]):
        for c in range(occupied.shape[1]):
            if len(iy):
                out[r, c] = min(cap, resolution * float(np.min(np.hypot(iy - r, ix - c))))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_field_is_the_distance_to_the_nearest_obstacle(seed):
    rng = np.random.default_rng(seed)
    grid = GridSpec(0.25, 11, 7, -1.0, 2.0)
    prob = rng.choice([0.05, 0.5, 0.65, 0.66, 0.97], size=grid.shape, p=[0.5, 0.2, 0.1, 0.1, 0.1])
    field = likelihood_field(prob, grid, max_dist=1.0)
    assert field.dtype == np.float64 and field.shape == grid.shape
    # obstacles are the cells above 0.65: unknown (0.5) and the threshold itself are not
    np.testing.assert_allclose(field, brute_force_field(prob > 0.65, 0.25, 1.0), atol=1e-12)


def test_field_rows_are_y_and_a_map_without_obstacles_is_max_dist():
    grid = GridSpec(1.0, 5, 2)
    occ = np.zeros(grid.shape, dtype=bool)
    occ[0, 3] = True  # iy = 0, ix = 3: the bottom row, fourth column
    field = likelihood_field(occ, grid, max_dist=10.0)
    assert field[0].tolist() == [3.0, 2.0, 1.0, 0.0, 1.0]
    assert field[1, 3] == 1.0
    assert np.all(likelihood_field(np.zeros(grid.shape), grid, max_dist=2.0) == 2.0)


def test_field_refuses_log_odds_and_bad_arguments():
    grid = GridSpec(1.0, 3, 2)
    with pytest.raises(ValueError, match="logodds_to_prob"):
        likelihood_field(np.full(grid.shape, -0.4), grid)
    with pytest.raises(ValueError, match=r"likelihood_field: max_dist must be a finite number > 0"):
        likelihood_field(np.zeros(grid.shape), grid, max_dist=0.0)
    with pytest.raises(ValueError, match=r"grid must be a labkit\.grid\.GridSpec"):
        likelihood_field(np.zeros(grid.shape), (1.0, 3, 2))


# --------------------------------------------------------------------------------------------
# 2. the scan log-likelihood
# --------------------------------------------------------------------------------------------


def loop_log_likelihood(particles, ranges, geometry, laser_pose, field, grid, params):
    """Table 6.3 one particle and one beam at a time, from the laser's pose in the world."""
    n = geometry.n_beams
    m = min(n, params.max_beams)
    lx, ly, lyaw = (float(v) for v in laser_pose)
    sigma = params.sigma_hit
    out = []
    for x, y, th in np.asarray(particles, dtype=float).tolist():
        sx = x + lx * math.cos(th) - ly * math.sin(th)  # the laser in the world
        sy = y + lx * math.sin(th) + ly * math.cos(th)
        total = 0.0
        for k in range(m):
            j = k * n // m
            r = float(ranges[j])
            if not (math.isfinite(r) and geometry.range_min <= r < geometry.range_max):
                continue
            a = th + lyaw + geometry.angle_min + j * geometry.angle_increment
            ix = math.floor((sx + r * math.cos(a) - grid.origin_x) / grid.resolution)
            iy = math.floor((sy + r * math.sin(a) - grid.origin_y) / grid.resolution)
            inside = 0 <= ix < grid.width and 0 <= iy < grid.height
            d = float(field[iy, ix]) if inside else params.max_dist
            gauss = math.exp(-d * d / (2 * sigma * sigma)) / (sigma * math.sqrt(2 * math.pi))
            total += math.log(params.z_hit * gauss + params.z_rand / geometry.range_max)
        out.append(params.likelihood_power * total)
    return np.array(out)


def small_world(seed: int):
    rng = np.random.default_rng(seed)
    grid = GridSpec(0.1, 40, 30, -1.0, 0.5)  # 4 m x 3 m, not at the origin
    occ = np.zeros(grid.shape, dtype=bool)
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    occ[rng.integers(1, 29, 6), rng.integers(1, 39, 6)] = True
    geometry = ScanGeometry(-2.0, 0.1, 41, 0.2, 3.0)
    ranges = rng.uniform(0.1, 3.2, 41)  # some below range_min, some above range_max
    ranges[[3, 7, 11, 15]] = [math.nan, math.inf, -math.inf, 3.0]  # 3.0 = range_max: no hit
    return grid, likelihood_field(occ, grid), geometry, ranges


# n = 12 particles x 9 beams < 1200 cells: distances looked up; n = 300: the field tabulated
@pytest.mark.parametrize("n", [12, 300])
@pytest.mark.parametrize(
    ("laser_pose", "power", "max_beams"),
    [((0.0, 0.0, 0.0), 1.0, 9), ((0.2, -0.05, 0.3), 1.0, 9), ((-0.1, 0.0, 0.0), 0.3, 41)],
)
def test_scan_log_likelihood_matches_a_per_beam_loop(n, laser_pose, power, max_beams):
    grid, field, geometry, ranges = small_world(n)
    rng = np.random.default_rng(7)
    particles = np.column_stack(
        [rng.uniform(-2.0, 4.0, n), rng.uniform(0.0, 4.0, n), rng.uniform(-math.pi, math.pi, n)]
    )  # some off the map
    params = MCLParams(max_beams=max_beams, likelihood_power=power)
    got = scan_log_likelihood(particles, ranges, geometry, laser_pose, field, grid, params)
    want = loop_log_likelihood(particles, ranges, geometry, laser_pose, field, grid, params)
    assert got.shape == (n,) and got.dtype == np.float64
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)


def test_the_mounting_offset_moves_the_laser_not_the_robot():
    grid, field, geometry, ranges = small_world(1)
    p = np.array([[1.0, 1.5, 0.4], [0.3, 2.0, -2.0]])
    mount = np.array([0.15, 0.05, 0.2])
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    laser_x = p[:, 0] + c * mount[0] - s * mount[1]
    laser_y = p[:, 1] + s * mount[0] + c * mount[1]
    laser = np.column_stack([laser_x, laser_y, p[:, 2] + mount[2]])
    params = MCLParams(max_beams=41)
    mounted = scan_log_likelihood(p, ranges, geometry, mount, field, grid, params)
    at_laser = scan_log_likelihood(laser, ranges, geometry, [0, 0, 0], field, grid, params)
    np.testing.assert_allclose(mounted, at_laser, rtol=1e-12)
    centre = scan_log_likelihood(p, ranges, geometry, [0, 0, 0], field, grid, params)
    assert np.all(np.abs(mounted - centre) > 0.1)


def test_scan_log_likelihood_stays_finite_where_the_product_underflows():
    grid = GridSpec(0.1, 20, 20)
    field = np.full(grid.shape, 2.0)
    field[10, 10] = 0.0
    geometry = ScanGeometry(-math.pi, 2 * math.pi / 360, 360, 0.1, 3.5)
    params = MCLParams(max_beams=360)
    ll = scan_log_likelihood([[1.0, 1.0, 0.0], [1.05, 1.0, 0.0]], np.full(360, 1.0), geometry,
                             [0, 0, 0], field, grid, params)  # fmt: skip
    floor = math.log(0.95 * math.exp(-50) / (0.2 * math.sqrt(2 * math.pi)) + 0.05 / 3.5)
    assert math.prod([math.exp(floor)] * 360) == 0.0  # what a product of probabilities gives
    np.testing.assert_allclose(ll, [360 * floor, 360 * floor], rtol=1e-12)


def test_tempering_scales_the_log_likelihood_and_no_hit_is_no_information():
    grid, field, geometry, ranges = small_world(2)
    p = np.array([[1.0, 1.5, 0.4], [0.3, 2.0, -2.0], [2.5, 1.0, 1.0]])
    full = scan_log_likelihood(p, ranges, geometry, [0, 0, 0], field, grid, MCLParams())
    half = scan_log_likelihood(
        p, ranges, geometry, [0, 0, 0], field, grid, MCLParams(likelihood_power=0.5)
    )
    np.testing.assert_allclose(half, 0.5 * full, rtol=1e-12)
    none = np.array([math.inf, math.nan, 0.1, 3.0] * 10 + [math.inf])
    assert scan_log_likelihood(p, none, geometry, [0, 0, 0], field, grid, MCLParams()).tolist() == [
        0.0,
        0.0,
        0.0,
    ]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"particles": np.zeros((2, 2))}, r"particles must have shape \(N, 3\)"),
        ({"ranges": np.ones(40)}, r"ranges must have shape \(41,\)"),
        ({"laser_pose": [0.0, 0.0]}, "laser_pose must be one finite pose"),
        ({"field": np.zeros((40, 30))}, "field must have the grid's shape .*transposed"),
        ({"field": -np.ones((30, 40))}, "field must hold finite distances >= 0"),
        ({"geometry": (-2.0, 0.1, 41)}, "geometry must be a labkit.scan.ScanGeometry"),
        ({"params": {}}, "params must be a labkit.localization.MCLParams"),
    ],
)
def test_scan_log_likelihood_refuses_bad_input(change, message):
    grid, field, geometry, ranges = small_world(3)
    args = {
        "particles": np.zeros((2, 3)),
        "ranges": ranges,
        "geometry": geometry,
        "laser_pose": [0, 0, 0],
        "field": field,
        "grid": grid,
        "params": MCLParams(),
    }
    with pytest.raises(ValueError, match=f"scan_log_likelihood: {message}"):
        scan_log_likelihood(**(args | change))


# --------------------------------------------------------------------------------------------
# 3. augmented MCL
# --------------------------------------------------------------------------------------------


def test_augmented_update_follows_table_8_3():
    assert augmented_mcl_update(0.0, 0.0, 3.0, 0.001, 0.1) == (3.0, 3.0, 0.0)
    w_slow, w_fast, p = augmented_mcl_update(2.0, 1.0, 0.5, 0.01, 0.2)
    assert (w_slow, w_fast) == pytest.approx((2.0 + 0.01 * (0.5 - 2.0), 1.0 + 0.2 * (0.5 - 1.0)))
    assert p == pytest.approx(1.0 - w_fast / w_slow)
    assert augmented_mcl_update(1.0, 2.0, 2.0, 0.001, 0.1)[2] == 0.0  # w_fast > w_slow: none
    # the likelihood drops from b to a: geometric recurrences, p = 1 - w_fast / w_slow
    a, b, slow, fast = 0.2, 1.8, 1.8, 1.8
    for k in range(1, 31):
        slow, fast, p = augmented_mcl_update(slow, fast, a, 0.001, 0.1)
        want_fast, want_slow = a + (b - a) * 0.9**k, a + (b - a) * 0.999**k
        assert (slow, fast, p) == pytest.approx((want_slow, want_fast, 1 - want_fast / want_slow))
    assert p > 0.8
    for name, args in [
        ("w_avg", (1.0, 1.0, -1.0, 0.001, 0.1)),
        ("w_slow", (math.nan, 1.0, 1.0, 0.001, 0.1)),
        ("alpha_slow < alpha_fast", (1.0, 1.0, 1.0, 0.2, 0.1)),
    ]:
        with pytest.raises(ValueError, match=f"augmented_mcl_update: .*{name}"):
            augmented_mcl_update(*args)


def test_free_poses_are_uniform_over_the_free_cells():
    grid = GridSpec(0.5, 6, 4, -1.0, 1.0)
    free = np.zeros(grid.shape, dtype=bool)
    free[0, 1] = free[2, 2:5] = free[3, 0] = True  # 5 free cells, not contiguous
    n = 10_000
    poses = sample_free_poses(n, free, grid, np.random.default_rng(5))
    assert poses.shape == (n, 3)
    ix = np.floor((poses[:, 0] - grid.origin_x) / grid.resolution).astype(int)
    iy = np.floor((poses[:, 1] - grid.origin_y) / grid.resolution).astype(int)
    assert free[iy, ix].all()
    counts = np.bincount(iy * grid.width + ix, minlength=free.size)[free.ravel()]
    assert stats.chisquare(counts).pvalue > 1e-3
    assert stats.kstest(poses[:, 2], "uniform", args=(-math.pi, 2 * math.pi)).pvalue > 1e-3
    within = (poses[:, :2] - [grid.origin_x, grid.origin_y]) / grid.resolution % 1.0
    assert stats.kstest(within.ravel(), "uniform").pvalue > 1e-3
    again = sample_free_poses(n, free, grid, np.random.default_rng(5))
    assert np.array_equal(poses, again)
    with pytest.raises(ValueError, match="sample_free_poses: free has no free cell"):
        sample_free_poses(3, np.zeros(grid.shape, dtype=bool), grid, np.random.default_rng(0))
    with pytest.raises(ValueError, match="sample_free_poses: free must be a boolean array"):
        sample_free_poses(3, free.astype(float), grid, np.random.default_rng(0))


# --------------------------------------------------------------------------------------------
# 4. KLD-sampling
# --------------------------------------------------------------------------------------------


def test_kld_sample_size_is_fox_s_bound_rounded_up_and_clamped():
    z = stats.norm.ppf(0.99)
    for k in (2, 3, 7, 40, 120):
        b = 2 / (9 * (k - 1))
        want = math.ceil((k - 1) / 0.02 * (1 - b + math.sqrt(b) * z) ** 3)
        assert kld_sample_size(k, 0.01, 0.99, 1, 10**9) == want
    assert kld_sample_size(0, 0.01, 0.99, 500, 5000) == 500
    assert kld_sample_size(1, 0.01, 0.99, 500, 5000) == 500
    assert kld_sample_size(3, 0.01, 0.99, 500, 5000) == 500  # the bound is ~461
    assert kld_sample_size(1000, 0.01, 0.99, 500, 5000) == 5000
    with pytest.raises(ValueError, match="kld_sample_size: kld_z must be a probability"):
        kld_sample_size(10, 0.01, 2.33, 500, 5000)  # the quantile instead of the probability
    with pytest.raises(ValueError, match="kld_sample_size: need min_particles <= max_particles"):
        kld_sample_size(10, 0.01, 0.99, 600, 500)


@pytest.mark.parametrize("k", [2, 3, 5, 10, 30, 100, 400])
def test_wilson_hilferty_is_within_one_percent_of_the_chi_square_quantile(k):
    exact = stats.chi2.ppf(0.99, k - 1) / (2 * 0.01)
    approx = kld_sample_size(k, 0.01, 0.99, 1, 10**9)
    assert approx == pytest.approx(exact, rel=0.01, abs=1.0)


def test_kld_bins_are_counted_once_however_many_particles_they_hold():
    rng = np.random.default_rng(8)
    p = np.column_stack(
        [rng.uniform(-3, 3, 2000), rng.uniform(0, 2, 2000), rng.uniform(-math.pi, math.pi, 2000)]
    )
    size = (0.5, 0.5, 10 * DEG)
    bins = {tuple(math.floor(v / s) for v, s in zip(row, size, strict=True)) for row in p}
    assert kld_bin_count(p, size) == len(bins)
    assert kld_bin_count(np.tile([[0.1, 0.2, 0.05]], (5000, 1)), size) == 1
    with pytest.raises(ValueError, match="kld_bin_count: bin_size must be 3 finite numbers > 0"):
        kld_bin_count(p, (0.5, 0.5, 0.0))


# --------------------------------------------------------------------------------------------
# 5. the MCL step
# --------------------------------------------------------------------------------------------


def room():
    grid = GridSpec(0.05, 100, 80)  # a 5 m x 4 m room with a pillar
    occ = np.zeros(grid.shape, dtype=bool)
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    occ[30:40, 60:66] = True
    geometry = ScanGeometry(-math.pi, 2 * math.pi / 90, 90, 0.1, 3.5)
    return grid, occupancy_map(occ, grid), geometry


def scan_from(pose, grid, mcl_map, geometry):
    """A noiseless scan: march each beam until it enters an obstacle cell (0.005 m steps)."""
    ranges = np.full(geometry.n_beams, math.inf)
    steps = np.arange(0.0, geometry.range_max, 0.005)
    for j, a in enumerate(geometry.angles()):
        x = pose[0] + steps * math.cos(pose[2] + a)
        y = pose[1] + steps * math.sin(pose[2] + a)
        ix = np.clip(np.floor(x / grid.resolution).astype(int), 0, grid.width - 1)
        iy = np.clip(np.floor(y / grid.resolution).astype(int), 0, grid.height - 1)
        hit = np.flatnonzero(mcl_map.distance[iy, ix] == 0.0)
        if hit.size:
            ranges[j] = steps[hit[0]]
    return ranges


def test_step_waits_until_the_robot_has_moved_enough():
    grid, m, geometry = room()
    ranges = scan_from([1.0, 1.0, 0.0], grid, m, geometry)
    state = MCLState(np.array([[1.0, 1.0, 0.0]] * 4), np.full(4, 0.25), [0.0, 0.0, 0.0])
    params = MCLParams()
    rng = np.random.default_rng(0)
    for odom in ([0.19, 0.0, 0.0], [0.1, 0.1, 0.5], [0.0, 0.0, -0.52]):
        assert mcl_step(state, odom, ranges, geometry, [0, 0, 0], m, params, rng) is state
    for odom in ([0.2, 0.0, 0.0], [0.0, 0.0, math.pi / 6], [0.0, 0.0, 6.0]):  # 6 rad: -16 deg
        new = mcl_step(state, odom, ranges, geometry, [0, 0, 0], m, params, rng)
        turned = abs(angle_diff(odom[2], 0.0)) >= math.pi / 6
        assert (new is not state) == (odom[0] >= 0.2 or turned)
    forced = MCLState.start(state.particles, [0.0, 0.0, 0.0])
    new = mcl_step(forced, [0.0, 0.0, 0.0], ranges, geometry, [0, 0, 0], m, params, rng)
    assert new is not forced and not new.force_update and new.updates_since_resample == 1


def composed_step(state, odom, ranges, geometry, m, params, rng):
    """The step as calls of notebooks 03 and 04's references, in the documented order."""
    moved = sample_motion_odometry(state.particles, state.odom, odom, params.alphas, rng)
    ll = scan_log_likelihood(moved, ranges, geometry, [0, 0, 0], m.distance, m.grid, params)
    with np.errstate(divide="ignore"):
        log_prior = np.log(state.weights)
    lw = log_prior + ll
    w = np.exp(lw - lw.max())
    w /= w.sum()
    used = beam_indices(geometry.n_beams, params.max_beams)
    r = ranges[used]
    hits = int(np.sum(np.isfinite(r) & (r >= geometry.range_min) & (r < geometry.range_max)))
    w_avg = float(np.sum(np.exp(log_prior + ll / (params.likelihood_power * hits))))
    slow, fast, _ = augmented_mcl_update(
        state.w_slow, state.w_fast, w_avg, params.alpha_slow, params.alpha_fast
    )
    ess = 1.0 / np.sum(w * w)
    count = state.updates_since_resample + 1
    if count >= params.resample_interval and ess < params.resample_threshold * len(w):
        n = len(w)
        return moved[low_variance_resample(w, rng)], np.full(n, 1 / n), 0, slow, fast
    return moved, w, count, slow, fast


@pytest.mark.parametrize("interval", [1, 2])
def test_step_is_motion_then_weights_then_resampling(interval):
    grid, m, geometry = room()
    rng = np.random.default_rng(11)
    truth = np.array([1.2, 1.0, 0.3])
    state = MCLState.start(gaussian_poses(truth, (0.3, 0.3, 0.2), 300, rng), [0.5, 0.5, 0.1])
    state = MCLState(state.particles, state.weights, state.odom, w_slow=1.5, w_fast=1.2)
    params = MCLParams(resample_interval=interval, max_beams=45)
    odom = np.array([0.8, 0.5, 0.1])
    ranges = scan_from(truth + np.array([0.29, 0.09, 0.0]), grid, m, geometry)
    new, info = _mcl_step(state, odom, ranges, geometry, [0, 0, 0], m, params,
                          np.random.default_rng(3))  # fmt: skip
    p, w, count, slow, fast = composed_step(
        state, odom, ranges, geometry, m, params, np.random.default_rng(3)
    )
    assert info.resampled == (interval == 1)  # a wide cloud: the ESS is low
    np.testing.assert_allclose(new.particles, p, rtol=1e-12)
    np.testing.assert_allclose(new.weights, w, rtol=1e-9, atol=1e-15)
    assert new.updates_since_resample == count and new.odom.tolist() == odom.tolist()
    assert (new.w_slow, new.w_fast) == pytest.approx((slow, fast), rel=1e-9)
    assert state.particles.flags.writeable is False  # and the input state is untouched
    again = mcl_step(state, odom, ranges, geometry, [0, 0, 0], m, params, np.random.default_rng(3))
    assert np.array_equal(again.particles, new.particles)


def test_step_keeps_its_weights_when_they_have_not_degenerated():
    grid, m, geometry = room()
    state = MCLState.start(np.tile([2.0, 2.0, 0.0], (50, 1)), [0.0, 0.0, 0.0])
    ranges = scan_from([2.0, 2.0, 0.0], grid, m, geometry)
    params = MCLParams(alphas=(0, 0, 0, 0), resample_interval=1)
    _, info = _mcl_step(state, [0, 0, 0], ranges, geometry, [0, 0, 0], m, params,
                        np.random.default_rng(0))  # fmt: skip
    assert not info.resampled and info.ess == pytest.approx(50.0)  # equal likelihoods


def test_kld_shrinks_a_converged_cloud_and_keeps_a_spread_one():
    grid, m, geometry = room()
    truth = np.array([1.2, 1.0, 0.3])
    ranges = scan_from(truth, grid, m, geometry)
    rng = np.random.default_rng(1)
    counts = []
    for std, power in [((0.02, 0.02, 0.01), 1.0), ((0.2, 0.2, 0.15), 0.05), (None, 0.01)]:
        if std is None:
            start = sample_free_poses(2000, m.free, grid, rng)
        else:
            start = gaussian_poses(truth, std, 5000, rng)
        params = MCLParams(kld=True, resample_interval=1, resample_threshold=1.0,
                           likelihood_power=power)  # fmt: skip
        new = mcl_step(MCLState.start(start, truth), truth, ranges, geometry, [0, 0, 0], m,
                       params, rng)  # fmt: skip
        n, k = new.n_particles, kld_bin_count(new.particles, params.kld_bin)
        assert n >= kld_sample_size(k, 0.01, 0.99, 500, 5000)
        if 500 < n < 5000:  # the shortest such prefix of the drawn particles
            shorter = kld_bin_count(new.particles[:-1], params.kld_bin)
            assert n - 1 < kld_sample_size(shorter, 0.01, 0.99, 500, 5000)
        counts.append(n)
    tight, medium, spread = counts
    assert 500 <= tight < 1000 and 1000 < medium < 5000 and spread > 4000


def test_augmented_mcl_injects_random_particles_when_the_scans_stop_fitting():
    grid, m, geometry = room()
    truth = np.array([1.2, 1.0, 0.3])
    ranges = scan_from([3.5, 3.0, 2.0], grid, m, geometry)  # the robot is somewhere else
    cloud = gaussian_poses(truth, (0.02, 0.02, 0.01), 1000, np.random.default_rng(2))
    state = MCLState(cloud, np.full(1000, 1e-3), truth, True, w_slow=1.9, w_fast=1.9)
    counts = {}
    for augmented in (False, True):
        params = MCLParams(augmented=augmented, resample_interval=1, resample_threshold=1.0)
        new, info = _mcl_step(state, truth, ranges, geometry, [0, 0, 0], m, params,
                              np.random.default_rng(9))  # fmt: skip
        far = np.hypot(*(new.particles[:, :2] - truth[:2]).T) > 0.5
        counts[augmented] = (int(far.sum()), info.injected, info.p_random)
    assert counts[False][:2] == (0, 0)
    far, injected, p_random = counts[True]
    sd = math.sqrt(1000 * p_random * (1 - p_random))
    assert 0 < p_random < 1 and injected == pytest.approx(1000 * p_random, abs=5 * sd)
    assert injected >= far > 0.8 * injected  # random poses: most land far away


def test_step_refuses_bad_input():
    _, m, geometry = room()
    state = MCLState.start(np.zeros((2, 3)), [0, 0, 0])
    good = (state, [0, 0, 0], np.ones(90), geometry, [0, 0, 0], m, MCLParams(),
            np.random.default_rng(0))  # fmt: skip
    for position, value, message in [
        (0, np.zeros((2, 3)), "state must be a labkit.localization.MCLState"),
        (1, [0, 0], "odom_now must be one finite pose"),
        (2, np.ones(89), r"ranges must have shape \(90,\)"),
        (5, m.distance, "mcl_map must be a labkit.localization.MCLMap"),
        (7, 0, "rng must be a numpy.random.Generator"),
    ]:
        args = list(good)
        args[position] = value
        with pytest.raises(ValueError, match=f"mcl_step: {message}"):
            mcl_step(*args)


# --------------------------------------------------------------------------------------------
# 6. the whole filter on the shipped runs: the quality targets
# --------------------------------------------------------------------------------------------


def converged_at(track, truth, pos=0.3, yaw=10 * DEG, before=math.inf):
    """The first time from which every later estimate is within ``pos`` and ``yaw``, or None.

    Only the scans before ``before`` (seconds, the log's clock) are judged.
    """
    e_pos, e_yaw = track.error(truth)
    judged = int(np.sum(track.t < before))
    bad = np.flatnonzero(((e_pos >= pos) | (e_yaw >= yaw))[:judged])
    if bad.size == 0:
        return float(track.t[0])
    return None if bad[-1] == judged - 1 else float(track.t[bad[-1] + 1])


@pytest.mark.parametrize("name", ["office_lidar", "warehouse_lidar"])
def test_tracking_from_a_known_start(name):
    """Within 0.15 m and 5 degrees after 2 s, at every update (Nav2's 60 beams, 2000 particles).

    Measured at the filter's updates; between updates the estimate follows the odometry, which
    in the office's fastest turns (150 degrees/s) drifts the heading by up to 5.7 degrees before
    the next update corrects it.
    """
    log = shipped(name)
    rng = np.random.default_rng(0)
    start = gaussian_poses(log.scan_pose[0], (0.5, 0.5, math.pi / 12), 2000, rng)
    track = run_mcl(log, shipped_map(log.source[4:]), start, MCLParams(max_beams=60), rng)
    e_pos, e_yaw = track.error(log.scan_pose)
    judged = track.updated & (track.t - track.t[0] >= 2.0)
    assert judged.sum() > 150
    assert e_pos[judged].max() < 0.15 and e_yaw[judged].max() < 5 * DEG


GLOBAL = MCLParams(max_beams=60, kld=True, likelihood_power=0.05)
"""Global localization: the likelihood tempered (power 0.05), KLD from 5000 particles."""
TRACKING = MCLParams(max_beams=60, kld=True)
"""Once the cloud is compact: AMCL's full likelihood of 60 beams, KLD."""


LIDAR_RUNS = sorted(p.stem for p in LOGS_DIR.glob("*_lidar.npz"))
"""Every shipped lidar run (a new one is tested without anyone listing it)."""


def test_the_shipped_lidar_runs_are_the_five_known():
    assert LIDAR_RUNS == [
        "lab_room_lidar", "office_kidnap_lidar", "office_lidar", "two_rooms_lidar",
        "warehouse_lidar",
    ]  # fmt: skip


@pytest.mark.parametrize("name", LIDAR_RUNS)
def test_global_localization_converges_within_15_s_and_kld_then_shrinks_the_set(name):
    """Uniform over the free cells, at most 5000 particles: within 0.3 m and 10 degrees by 15 s.

    Converged means within the bounds at every scan from then to the end of the run (in the
    kidnap run, to the kidnapping at 15 s: what follows is the kidnap test's); in the two
    identical rooms, not before the crate that tells them apart is in view (10.5 s).

    Tempered while the cloud is spread, adaptively (``min_ess=0.3``: at each update the largest
    power that keeps 30 % of the particles effective, :func:`labkit.localization
    .tempering_power`; median 0.04, the floor 0.001 where the weights had already lost 70 %),
    and untempered once the cloud is compact (:func:`labkit.localization.cloud_spread` below
    0.5 m and 0.3 rad), so that KLD shrinks the set. Seeds 0-39 converge by these rules in 40,
    40, 35 and 36 of 40 runs (lab room 3.4-4.4 s, office 3.3-6.9 s, warehouse 4.0-12.0 s, two
    rooms 11.0-14.6 s); the warehouse's other five commit to the twin pose of its shelving
    (symmetric under a half turn) and stay there; in the two rooms three pick the right room
    before the crate (by luck) and one never converges. KLD's count is below 1000 within 5 s
    of convergence in 150 of those 151 runs (one warehouse run: 2611). The kidnap run's first
    15 s: 10 of 10 (seeds 0-9, 3.7 to 6.9 s).

    Against a fixed power 0.05 (same rules, seeds 0-39): 40, 40, 32 and 16 of 40 (two rooms:
    8 picked a room before the crate, 9 converged after 15 s). Untempered, the first resampling
    keeps the few particles that happen to fit best, often not near the robot (seeds 0-9: 9, 6
    and 3 of 10 in the lab room, the office and the warehouse).
    """
    log = shipped(name)
    m = shipped_map(log.source[4:])
    rng = np.random.default_rng(0)
    lost = sample_free_poses(5000, m.free, m.grid, rng)
    track = run_mcl(log, m, lost, TRACKING, rng, tracking=TRACKING, min_ess=0.3)
    kidnaps = log.metadata.get("kidnaps", [])
    t = converged_at(track, log.scan_pose, before=kidnaps[0]["t"] if kidnaps else math.inf)
    assert t is not None and t - log.scan_t[0] <= 15.0
    assert track.n_particles.max() <= 5000 and track.n_particles[0] > 4000
    notes = log.metadata.get("notes", {})
    if "symmetry_broken_t" in notes:  # not before the scans could tell the rooms apart
        assert t - log.scan_t[0] >= notes["symmetry_broken_t"]
        assert not track.compact[log.scan_t - log.scan_t[0] < notes["symmetry_broken_t"]].any()
    soon = (track.t >= t) & (track.t <= t + 5.0)
    assert track.n_particles[soon].min() < 1000


def test_the_tracking_settings_only_replace_the_settings_of_compact_steps():
    """Same seed: tracking=params is the plain run; compact=(inf-ish) switches at every step."""
    log = shipped("lab_room_lidar")
    m = shipped_map("lab_room")
    start = gaussian_poses(log.scan_pose[0], (0.3, 0.3, 0.2), 800, np.random.default_rng(3))
    plain = run_mcl(log, m, start, TRACKING, np.random.default_rng(4))
    same = run_mcl(log, m, start, TRACKING, np.random.default_rng(4), tracking=TRACKING)
    assert np.array_equal(plain.pose, same.pose) and not plain.compact.any()
    always = run_mcl(log, m, start, GLOBAL, np.random.default_rng(4), tracking=TRACKING,
                     compact=(1e9, 1e9))  # fmt: skip
    assert always.compact.all() and np.array_equal(always.pose, plain.pose)
    tempered = run_mcl(log, m, start, GLOBAL, np.random.default_rng(4))
    assert not np.array_equal(tempered.pose, plain.pose)
    for bad, message in [
        ({"tracking": "amcl"}, "tracking must be"),
        ({"compact": 0.5}, "compact must be two numbers"),
        ({"compact": (0.5, 0.0)}, "compact must be two numbers > 0"),
        ({"min_ess": 0.0}, "min_ess must be a number in"),
        ({"min_ess": "0.3"}, "min_ess must be a number in"),
    ]:
        with pytest.raises(ValueError, match=f"run_mcl: {message}"):
            run_mcl(log, m, start, GLOBAL, np.random.default_rng(4), **bad)


def test_adaptive_tempering_keeps_the_share_or_takes_the_scan_whole():
    """min_ess: each update's power in [1e-3, most]; never binding, the plain run itself."""
    log = shipped("lab_room_lidar")
    m = shipped_map("lab_room")
    lost = sample_free_poses(3000, m.free, m.grid, np.random.default_rng(5))
    plain = run_mcl(log, m, lost, TRACKING, np.random.default_rng(6))
    loose = run_mcl(log, m, lost, TRACKING, np.random.default_rng(6), min_ess=1e-12)
    assert np.array_equal(loose.pose, plain.pose)
    assert np.all(loose.power[loose.updated] == 1.0) and np.isnan(loose.power[~loose.updated]).all()
    capped = dataclasses.replace(TRACKING, likelihood_power=0.2)
    adaptive = run_mcl(log, m, lost, capped, np.random.default_rng(6), min_ess=0.3)
    used = adaptive.power[adaptive.updated]
    assert np.all((used >= 1e-3) & (used <= 0.2))
    assert adaptive.updated[0] and used[0] < 0.2  # the first scan is forced and is tempered
    first = scan_log_likelihood(lost, log.scan_ranges[0], log.scan_geometry, laser_mount(log),
                                m.distance, m.grid, TRACKING)  # fmt: skip
    assert ess_by_hand(first, np.ones(3000), used[0]) == pytest.approx(900, rel=1e-3)
    assert np.isnan(adaptive.power[~adaptive.updated]).all()


def test_kld_drops_below_1000_particles_within_5_s_of_convergence():
    """Global localization with KLD and the untempered likelihood, in the lab room.

    Untempered: the power 0.05 that global localization needs keeps the converged cloud wide
    (1200 to 2500 particles, seeds 0-9); untempered, every converged run (9 of 10 in the lab
    room, 6 in the office, 3 in the warehouse) is down to 500 within 5 s.
    """
    log = shipped("lab_room_lidar")
    m = shipped_map("lab_room")
    rng = np.random.default_rng(0)
    params = MCLParams(max_beams=60, kld=True)
    track = run_mcl(log, m, sample_free_poses(5000, m.free, m.grid, rng), params, rng)
    t = converged_at(track, log.scan_pose)
    assert t is not None and t - log.scan_t[0] <= 15.0
    assert track.n_particles[0] > 4000  # thousands while lost
    soon = (track.t >= t) & (track.t <= t + 5.0)
    assert track.n_particles[soon].min() < 1000


def kidnapped(log: RunLog, t_kidnap: float, t_land: float) -> tuple[RunLog, float]:
    """The run with the robot carried, at ``t_kidnap``, to where it was at ``t_land``.

    Scans from ``t_land`` on replace those from ``t_kidnap`` on; the odometry goes on smoothly
    (the motion after ``t_land``, continued from the odometry pose at ``t_kidnap``).
    """
    i, j = np.searchsorted(log.scan_t, [t_kidnap, t_land])
    o = log.scan_odom_pose
    d = o[j:, :2] - o[j - 1, :2]
    turn = o[i - 1, 2] - o[j - 1, 2]
    c, s = math.cos(turn), math.sin(turn)
    after_x = o[i - 1, 0] + c * d[:, 0] - s * d[:, 1]
    after_y = o[i - 1, 1] + s * d[:, 0] + c * d[:, 1]
    after = np.column_stack([after_x, after_y, angle_diff(o[j:, 2] + turn, 0.0)])
    dt = log.scan_t[1] - log.scan_t[0]
    t = np.r_[log.scan_t[:i], log.scan_t[i - 1] + dt * np.arange(1, log.n_scans - j + 1)]
    spliced = RunLog(
        name=f"{log.name}_kidnapped", source=log.source, metadata=log.metadata,
        scan_geometry=log.scan_geometry, scan_t=t,
        scan_ranges=np.r_[log.scan_ranges[:i], log.scan_ranges[j:]],
        scan_pose=np.r_[log.scan_pose[:i], log.scan_pose[j:]],
        scan_odom_pose=np.r_[o[:i], after],
    )  # fmt: skip
    return spliced, float(t[i])


def recovered_within_15_s(log: RunLog, m: MCLMap, t_kidnap: float) -> dict[bool, bool]:
    """Whether plain and augmented MCL are back for good within 15 s of the kidnapping.

    Both from the known start, same seed, and tracking until the kidnapping (asserted); back
    means within 0.3 m and 10 degrees at every scan from then on.
    """
    recovered = {}
    for augmented in (False, True):
        rng = np.random.default_rng(0)
        start = gaussian_poses(log.scan_pose[0], (0.3, 0.3, 0.2), 2000, rng)
        params = MCLParams(max_beams=60, kld=True, augmented=augmented)
        track = run_mcl(log, m, start, params, rng)
        e_pos, _ = track.error(log.scan_pose)
        assert e_pos[(track.t > 2.0) & (track.t < t_kidnap)].max() < 0.3
        t = converged_at(track, log.scan_pose)
        recovered[augmented] = t is not None and t - t_kidnap <= 15.0
    return recovered


def test_augmented_mcl_recovers_from_a_kidnapping_and_plain_mcl_does_not():
    """Lab room: carried at 15 s to where the robot was at 35 s (2.4 m away, facing back).

    Plain and augmented MCL, same seed, both tracking before; only augmented MCL is within 0.3 m
    and 10 degrees again within 15 s and stays so (seeds 0-9: augmented 10 of 10, in 2.0 to
    5.8 s; plain 0 of 10; the same kidnapping in the office, 15 s to 45 s: augmented 3 of 10).
    """
    log, t_kidnap = kidnapped(shipped("lab_room_lidar"), 15.0, 35.0)
    jump = np.hypot(*(log.scan_pose[log.scan_t >= t_kidnap][0, :2] - log.scan_pose[149, :2]))
    assert jump > 2.0
    assert recovered_within_15_s(log, shipped_map("lab_room"), t_kidnap) == {
        False: False,
        True: True,
    }


def test_augmented_mcl_recovers_on_the_shipped_kidnap_run():
    """office_kidnap_lidar: carried at 15 s from the south-west room to the north-east one.

    Seeds 0-9: augmented MCL back within 0.3 m and 10 degrees (and staying so) within 15 s in
    7 of 10 runs (5.0 to 12.0 s; the others at 16.3 s, 18.1 s and never), plain MCL in none.
    """
    log = shipped("office_kidnap_lidar")
    t_kidnap = log.metadata["kidnaps"][0]["t"]
    assert recovered_within_15_s(log, shipped_map("office"), t_kidnap) == {False: False, True: True}


def test_tracking_with_a_mounted_laser_needs_its_offset():
    """A 20 s simulated run with the lidar 0.25 m ahead of the centre (no shipped run has one)."""
    sim = Simulator("lab_room", rng=np.random.default_rng(0),
                    laser=lidar360_config(mount_x=0.25), odometry=OdometryConfig())  # fmt: skip
    sim.run(WallFollower("left"), duration=20.0)
    log = sim.log(name="mounted")
    assert laser_mount(log).tolist() == [0.25, 0.0, 0.0]
    m = shipped_map("lab_room")
    median = {}
    for mount in (None, [0.0, 0.0, 0.0]):
        rng = np.random.default_rng(0)
        start = gaussian_poses(log.scan_pose[0], (0.2, 0.2, 0.1), 1000, rng)
        track = run_mcl(log, m, start, MCLParams(max_beams=60), rng, laser_pose=mount)
        median[mount is None] = float(np.median(track.error(log.scan_pose)[0][20:]))
    assert median[True] < 0.08 and median[False] > 0.15  # the offset forgotten: ~0.25 m off


@cache
def intel() -> tuple[RunLog, MCLMap]:
    """The Intel log and the map notebook 02 builds from it (section (g): 0.05 m, +-8 m)."""
    log = read_carmen(INTEL_LOG)
    xy = log.scan_pose[:, :2]
    grid = GridSpec.covering(*(xy.min(axis=0) - 8), *(xy.max(axis=0) + 8), resolution=0.05)
    logodds = build_map(log, grid, MappingParams())
    return log, occupancy_map(logodds_to_prob(logodds), grid)


def median_once_converged(track, truth, run=10):
    """Median position error from the first scan followed by ``run`` scans within bounds."""
    e_pos, e_yaw = track.error(truth)
    ok = (e_pos < 0.3) & (e_yaw < 10 * DEG)
    windows = np.lib.stride_tricks.sliding_window_view(ok, run).all(axis=1)
    assert windows.any(), "never converged"
    return float(np.median(e_pos[int(np.argmax(windows)) :]))


def test_intel_log_tracking_against_the_corrected_poses():
    """From the first corrected pose, with the log's ODOM stream (not the corrected poses)."""
    log, m = intel()
    odom = odometry_at(log, log.scan_t)
    rng = np.random.default_rng(0)
    start = gaussian_poses(log.scan_pose[0], (0.5, 0.5, math.pi / 12), 1000, rng)
    track = run_mcl(log, m, start, MCLParams(max_beams=60), rng, odom=odom)
    assert median_once_converged(track, log.scan_pose) < 0.2


def test_intel_log_global_localization_against_the_corrected_poses():
    log, m = intel()
    rng = np.random.default_rng(0)
    start = sample_free_poses(5000, m.free, m.grid, rng)
    track = run_mcl(log, m, start, GLOBAL, rng, odom=odometry_at(log, log.scan_t))
    assert median_once_converged(track, log.scan_pose) < 0.2


def test_scan_log_likelihood_stays_finite_without_a_random_term():
    """z_rand = 0 and an end point far from any obstacle: the Gaussian's log, never -inf."""
    from labkit.grid import GridSpec as _Grid
    from labkit.localization import MCLParams as _Params
    from labkit.scan import ScanGeometry as _Geometry
    from solutions.lidar_localization import scan_log_likelihood as _sll

    grid = _Grid(0.5, 6, 2)
    field = np.full(grid.shape, 2.0)
    params = _Params(z_rand=0.0, sigma_hit=0.05)
    got = _sll(
        [[0.25, 0.25, 0.0]], [0.5], _Geometry(0.0, 0.0, 1, 0.1, 3.5), [0, 0, 0], field, grid, params
    )
    want = math.log(0.95 / (0.05 * math.sqrt(2 * math.pi))) - 4.0 / (2 * 0.05**2)
    assert got.shape == (1,) and got[0] == pytest.approx(want, rel=1e-12)
