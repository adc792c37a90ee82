"""Tests for labkit.world.laser_model.simulate_scan: ranges, noise, censoring and dropouts.

The noiseless cases are checked against closed forms (distances in a square room, a wall at a
known distance); the noisy ones against the configured distributions with the asserts of
sensor_stats.py.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats
from sensor_stats import ALPHA, assert_fraction, assert_mean, assert_std

from labkit.world.laser import LaserConfig, kinect_config, lidar360_config
from labkit.world.laser_model import simulate_scan


def square_room(half: float) -> np.ndarray:
    h = half
    return np.array([[-h, -h, h, -h], [h, -h, h, h], [h, h, -h, h], [-h, h, -h, -h]], dtype=float)


NO_SEGMENTS = np.empty((0, 4))
NO_CIRCLES = np.empty((0, 3))


def ideal(cfg: LaserConfig) -> LaserConfig:
    return dataclasses.replace(
        cfg, range_noise_std=0.0, range_noise_quadratic=0.0, dropout_prob=0.0
    )


@pytest.mark.parametrize("theta", [0.0, 0.9, -2.5])
def test_noiseless_scan_in_square_room_matches_closed_form(theta):
    half = 1.5
    cfg = ideal(lidar360_config(n_beams=72))
    got = simulate_scan(
        cfg, [0.0, 0.0, theta], square_room(half), NO_CIRCLES, np.random.default_rng(1)
    )
    world = theta + cfg.geometry().angles()
    want = half / np.maximum(np.abs(np.cos(world)), np.abs(np.sin(world)))
    np.testing.assert_allclose(got, want, rtol=1e-12)


@pytest.mark.parametrize("theta", [0.0, math.pi / 2, 2.0])
def test_mount_offset_moves_the_scan_origin_along_the_heading(theta):
    cfg = ideal(LaserConfig(n_beams=1, fov=0.1, range_min=0.05, range_max=10.0, mount_x=0.25))
    # A wall 3 m ahead of the robot centre, perpendicular to its heading.
    c, s = math.cos(theta), math.sin(theta)
    centre = np.array([3 * c, 3 * s])
    seg = np.array([[*(centre + 2 * np.array([-s, c])), *(centre - 2 * np.array([-s, c]))]])
    got = simulate_scan(cfg, [0.0, 0.0, theta], seg, NO_CIRCLES, np.random.default_rng(0))
    np.testing.assert_allclose(got, [2.75], rtol=1e-12)
    backwards = dataclasses.replace(cfg, mount_x=-0.1)
    got = simulate_scan(backwards, [0.0, 0.0, theta], seg, NO_CIRCLES, np.random.default_rng(0))
    np.testing.assert_allclose(got, [3.1], rtol=1e-12)


def ring_scan(cfg: LaserConfig, radius: float, n_scans: int, seed: int) -> np.ndarray:
    """Readings from the centre of a round room: every beam's true range is ``radius``."""
    rng = np.random.default_rng(seed)
    ring = np.array([[0.0, 0.0, radius]])
    return np.concatenate(
        [simulate_scan(cfg, [0.0, 0.0, 0.3], NO_SEGMENTS, ring, rng) for _ in range(n_scans)]
    )


@pytest.mark.parametrize(
    ("cfg", "radius"),
    [
        (lidar360_config(n_beams=2000, dropout_prob=0.0), 2.0),
        (lidar360_config(n_beams=2000, dropout_prob=0.0, range_noise_std=0.03), 1.0),
        (kinect_config(n_beams=2000, dropout_prob=0.0), 1.0),
        (kinect_config(n_beams=2000, dropout_prob=0.0), 3.0),
    ],
)
def test_range_noise_mean_and_spread_match_config(cfg, radius):
    readings = ring_scan(cfg, radius, n_scans=10, seed=7)  # 20,000 readings
    assert readings.size == 20_000
    sigma = cfg.range_noise_std + cfg.range_noise_quadratic * radius**2
    assert np.all(np.isfinite(readings))  # far from both range limits: nothing censored
    assert_mean(readings, radius, sigma)
    assert_std(readings, sigma)


def test_kinect_noise_grows_with_square_of_range():
    cfg = kinect_config(n_beams=2000, dropout_prob=0.0, range_noise_std=0.0)
    near = ring_scan(cfg, 1.0, 10, seed=3).std()
    far = ring_scan(cfg, 3.0, 10, seed=4).std()
    # F test on the variance ratio against the expected factor 3^4 = 81.
    ratio = far**2 / near**2 / 81.0
    lo, hi = stats.f.ppf([ALPHA / 2, 1 - ALPHA / 2], 19_999, 19_999)
    assert lo <= ratio <= hi


@pytest.mark.parametrize("p", [0.01, 0.2])
def test_dropout_fraction_matches_probability(p):
    cfg = lidar360_config(n_beams=2000, dropout_prob=p)
    readings = ring_scan(cfg, 2.0, 10, seed=11)
    dropped = np.isnan(readings)
    assert_fraction(int(dropped.sum()), readings.size, p)
    assert np.all(np.isfinite(readings[~dropped]))


def test_no_return_and_too_close_semantics():
    rng = np.random.default_rng(0)
    lidar = ideal(lidar360_config(n_beams=36))
    kinect = ideal(kinect_config(n_beams=36))
    # Nothing within range: +inf for the lidar (REP 117), NaN for the Kinect fake laser.
    assert np.all(simulate_scan(lidar, [0, 0, 0], NO_SEGMENTS, NO_CIRCLES, rng) == math.inf)
    assert np.all(np.isnan(simulate_scan(kinect, [0, 0, 0], NO_SEGMENTS, NO_CIRCLES, rng)))
    # A wall just beyond range_max is not seen.
    wall = np.array([[3.6, -50.0, 3.6, 50.0]])
    one = ideal(LaserConfig(n_beams=1, fov=0.1, range_min=0.12, range_max=3.5))
    assert simulate_scan(one, [0, 0, 0], wall, NO_CIRCLES, rng).tolist() == [math.inf]
    # Everything closer than range_min: -inf.
    tiny = np.array([[0.0, 0.0, 0.1]])
    assert np.all(simulate_scan(lidar, [0, 0, 0], NO_SEGMENTS, tiny, rng) == -math.inf)
    # A configured finite no-return value (CARMEN style) is used as is.
    carmen = dataclasses.replace(lidar, no_return_value=81.83)
    assert np.all(simulate_scan(carmen, [0, 0, 0], NO_SEGMENTS, NO_CIRCLES, rng) == 81.83)


def test_noise_across_range_max_reports_no_return_never_a_clipped_value():
    cfg = lidar360_config(n_beams=2000, dropout_prob=0.0, range_noise_std=0.05)
    radius = cfg.range_max - 0.025  # half a sigma inside the limit
    readings = ring_scan(cfg, radius, 10, seed=5)
    out = np.isinf(readings)
    assert np.all(readings[out] == math.inf)
    assert np.all(readings[~out] <= cfg.range_max)
    assert np.all(cfg.geometry().valid(readings[~out]))
    # The fraction pushed out is P(Z > 0.5).
    assert_fraction(int(out.sum()), readings.size, stats.norm.sf(0.5))


def test_noise_below_range_min_reports_minus_inf():
    cfg = lidar360_config(n_beams=2000, dropout_prob=0.0, range_noise_std=0.02)
    radius = cfg.range_min + 0.02  # one sigma inside the limit
    readings = ring_scan(cfg, radius, 10, seed=6)
    low = readings == -math.inf
    assert np.all(cfg.geometry().valid(readings[~low]))
    assert_fraction(int(low.sum()), readings.size, stats.norm.cdf(-1.0))


def test_every_reading_is_valid_or_a_marker():
    cfg = kinect_config(dropout_prob=0.1)
    rng = np.random.default_rng(2)
    seg = square_room(3.0)
    circles = np.array([[1.0, 0.5, 0.3], [2.0, -1.0, 0.2]])
    for _ in range(20):
        pose = [*rng.uniform(-2.5, 2.5, 2), rng.uniform(-math.pi, math.pi)]
        r = simulate_scan(cfg, pose, seg, circles, rng)
        assert r.shape == (640,) and r.dtype == np.float64
        markers = np.isnan(r) | (r == -math.inf)
        assert np.all(cfg.geometry().valid(r) | markers)


def test_scan_is_reproducible_and_draws_a_fixed_amount():
    cfg = kinect_config(dropout_prob=0.2)
    a = simulate_scan(cfg, [0.1, 0.2, 0.3], square_room(2.0), NO_CIRCLES, np.random.default_rng(42))
    b = simulate_scan(cfg, [0.1, 0.2, 0.3], square_room(2.0), NO_CIRCLES, np.random.default_rng(42))
    np.testing.assert_array_equal(a, b)
    # The stream after a scan does not depend on what the beams hit.
    r1, r2 = np.random.default_rng(9), np.random.default_rng(9)
    simulate_scan(cfg, [0, 0, 0], square_room(2.0), NO_CIRCLES, r1)
    simulate_scan(cfg, [0, 0, 0], NO_SEGMENTS, NO_CIRCLES, r2)
    assert r1.random() == r2.random()
