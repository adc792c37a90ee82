"""Tests for labkit.world.odometry: the increment noise model and the Odometer.

Noiseless odometry is checked against the true motion in the odom frame and closed-form arcs;
the noise against the configured variances (which must grow linearly with distance and angle,
whatever the step size) with the asserts of sensor_stats.py.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from scipy import stats
from sensor_stats import ALPHA, assert_mean, assert_std

from labkit.angles import normalize_angle
from labkit.world.odometry import Odometer, OdometryConfig, noisy_odometry_increment


def test_noiseless_increment_is_identity_and_keeps_sign():
    cfg = OdometryConfig.noiseless()
    d = np.array([-0.3, 0.0, 0.2, 1.5])
    a = np.array([0.1, -0.4, 0.0, 2.0])
    dn, an = noisy_odometry_increment(d, a, cfg, np.random.default_rng(0))
    np.testing.assert_array_equal(dn, d)
    np.testing.assert_array_equal(an, a)


def test_increment_noise_moments():
    cfg = OdometryConfig(
        trans_var_per_m=4e-4,
        rot_var_per_rad=1e-3,
        rot_var_per_m=2e-4,
        scale_error=0.02,
        yaw_bias_per_m=0.01,
    )
    n = 40_000
    d, a = -0.5, 0.8  # reversing while turning
    dn, an = noisy_odometry_increment(np.full(n, d), np.full(n, a), cfg, np.random.default_rng(3))
    assert_mean(dn, d * 1.02, math.sqrt(4e-4 * 0.5))
    assert_std(dn, math.sqrt(4e-4 * 0.5))
    rot_std = math.sqrt(1e-3 * 0.8 + 2e-4 * 0.5)
    assert_mean(an, a + 0.01 * d, rot_std)
    assert_std(an, rot_std)
    assert np.all(dn < 0)  # backward stays backward


def curvy_trajectory(n: int = 600, dt: float = 0.05) -> np.ndarray:
    """Poses (n, 3) along a smooth path with forward and reverse stretches, spins and slips."""
    t = np.arange(n) * dt
    v = 0.4 * np.sin(0.4 * t) + 0.1  # changes sign: reverses for part of the time
    omega = 1.2 * np.cos(0.23 * t) + 0.3 * np.sin(1.1 * t)
    theta = 2.5 + np.concatenate([[0.0], np.cumsum(omega[:-1] * dt)])
    x = 3.0 + np.concatenate([[0.0], np.cumsum(v[:-1] * np.cos(theta[:-1]) * dt)])
    y = -2.0 + np.concatenate([[0.0], np.cumsum(v[:-1] * np.sin(theta[:-1]) * dt)])
    x += 0.002 * np.sin(3.0 * t)  # a little lateral motion, as from collisions
    return np.column_stack([x, y, normalize_angle(theta)])


def run_odometer(cfg: OdometryConfig, poses: np.ndarray, seed: int, dt: float = 0.05):
    odo = Odometer(cfg, np.random.default_rng(seed))
    out, twists = [np.zeros(3)], []
    for prev, now in itertools.pairwise(poses):
        pose, twist = odo.update(prev, now, dt)
        out.append(pose)
        twists.append(twist)
    return np.array(out), np.array(twists)


def test_noiseless_odometry_is_true_pose_in_odom_frame():
    poses = curvy_trajectory()
    odom, _ = run_odometer(OdometryConfig.noiseless(), poses, seed=0)
    x0, y0, th0 = poses[0]
    c, s = math.cos(th0), math.sin(th0)
    dx, dy = poses[:, 0] - x0, poses[:, 1] - y0
    want_x = c * dx + s * dy
    want_y = -s * dx + c * dy
    np.testing.assert_allclose(odom[:, 0], want_x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(odom[:, 1], want_y, rtol=0, atol=1e-9)
    heading_err = normalize_angle(odom[:, 2] - (poses[:, 2] - th0))
    np.testing.assert_allclose(heading_err, 0.0, atol=1e-9)
    assert np.all((odom[:, 2] >= -math.pi) & (odom[:, 2] < math.pi))


@pytest.mark.parametrize(("v", "omega"), [(0.22, 0.0), (0.2, 0.8), (-0.15, -1.5), (0.0, 2.0)])
def test_noiseless_twist_on_constant_twist_arc(v, omega):
    dt = 0.1
    t = np.arange(30) * dt
    theta0 = 0.7
    theta = theta0 + omega * t
    if omega == 0.0:
        x, y = v * t * math.cos(theta0), v * t * math.sin(theta0)
    else:
        x = v / omega * (np.sin(theta) - math.sin(theta0))
        y = -v / omega * (np.cos(theta) - math.cos(theta0))
    poses = np.column_stack([x, y, theta])
    _, twists = run_odometer(OdometryConfig.noiseless(), poses, seed=0, dt=dt)
    np.testing.assert_allclose(twists[:, 0], v, atol=1e-12)
    np.testing.assert_allclose(twists[:, 1], omega, atol=1e-12)


def test_backward_motion_stays_backward():
    # Reverse 2 m along the world x axis while facing +x, in 40 steps.
    poses = np.column_stack([-np.linspace(0, 2.0, 41), np.zeros(41), np.zeros(41)])
    odom, twists = run_odometer(OdometryConfig.noiseless(), poses, seed=0)
    np.testing.assert_allclose(odom[-1], [-2.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(twists[:, 0], -0.05 / 0.05, atol=1e-12)
    noisy, twists = run_odometer(OdometryConfig(scale_error=0.03), poses, seed=1)
    assert np.all(twists[:, 0] < 0)
    assert noisy[-1, 0] == pytest.approx(-2.06, abs=0.03)


def straight_errors(cfg: OdometryConfig, distance: float, step: float, runs: int, seed: int):
    """Final odometry pose minus truth, (runs, 3), for straight runs along the x axis."""
    n = round(distance / step)
    poses = np.column_stack([np.linspace(0.0, distance, n + 1), np.zeros(n + 1), np.zeros(n + 1)])
    rng = np.random.default_rng(seed)
    final = []
    for _ in range(runs):
        odo = Odometer(cfg, rng)
        for prev, now in itertools.pairwise(poses):
            pose, _ = odo.update(prev, now, 0.1)
        final.append(pose)
    return np.array(final) - [distance, 0.0, 0.0]


def test_translation_error_variance_grows_linearly_with_distance():
    k = 4e-4
    cfg = dataclasses.replace(OdometryConfig.noiseless(), trans_var_per_m=k)
    runs = 800
    errors = {d: straight_errors(cfg, d, 0.5, runs, seed=int(d))[:, 0] for d in (1.0, 4.0, 16.0)}
    for d, e in errors.items():
        assert_mean(e, 0.0, math.sqrt(k * d))
        assert_std(e, math.sqrt(k * d))
    lo, hi = stats.f.ppf([ALPHA / 2, 1 - ALPHA / 2], runs - 1, runs - 1)
    for short, long in ((1.0, 4.0), (4.0, 16.0)):
        ratio = errors[long].var(ddof=1) / errors[short].var(ddof=1)
        assert lo <= ratio / 4.0 <= hi


def test_error_variance_does_not_depend_on_step_size():
    # The seed lab's noise "proportional to speed" per step changes with the loop rate; this
    # random walk must not: 4 m in 0.05 m steps or in 1 m steps gives the same spread.
    k = 4e-4
    cfg = dataclasses.replace(OdometryConfig.noiseless(), trans_var_per_m=k, rot_var_per_m=1e-3)
    fine = straight_errors(cfg, 4.0, 0.05, 400, seed=1)
    coarse = straight_errors(cfg, 4.0, 1.0, 400, seed=2)
    for e in (fine, coarse):
        assert_std(e[:, 2], math.sqrt(1e-3 * 4.0))
    lo, hi = stats.f.ppf([ALPHA / 2, 1 - ALPHA / 2], 399, 399)
    assert lo <= fine[:, 2].var(ddof=1) / coarse[:, 2].var(ddof=1) <= hi


def test_vectorised_random_walk_variance_is_linear_in_distance():
    # Many runs at once with the pure increment model: variance = trans_var_per_m * D.
    cfg = OdometryConfig(trans_var_per_m=1e-3, rot_var_per_rad=0.0, rot_var_per_m=5e-4)
    rng = np.random.default_rng(8)
    for distance in (1.0, 4.0, 16.0):
        steps = np.full((5000, round(distance / 0.1)), 0.1)
        dn, an = noisy_odometry_increment(steps, 0.0, cfg, rng)
        assert_std(dn.sum(axis=1) - distance * (1 + cfg.scale_error), math.sqrt(1e-3 * distance))
        assert_std(an.sum(axis=1) - cfg.yaw_bias_per_m * distance, math.sqrt(5e-4 * distance))


def test_rotation_error_variance_per_radian_turned():
    cfg = dataclasses.replace(OdometryConfig.noiseless(), rot_var_per_rad=2e-3)
    angles = np.linspace(0.0, 6.0, 31)  # turn in place, 0.2 rad per step
    poses = np.column_stack([np.zeros(31), np.zeros(31), normalize_angle(angles)])
    rng = np.random.default_rng(4)
    final = []
    for _ in range(1500):
        odo = Odometer(cfg, rng)
        for prev, now in itertools.pairwise(poses):
            pose, _ = odo.update(prev, now, 0.1)
        final.append(pose)
    err = normalize_angle(np.array(final)[:, 2] - 6.0)
    assert_mean(err, 0.0, math.sqrt(2e-3 * 6.0))
    assert_std(err, math.sqrt(2e-3 * 6.0))


def test_systematic_errors_give_expected_mean():
    cfg = dataclasses.replace(OdometryConfig.noiseless(), scale_error=0.01, yaw_bias_per_m=0.02)
    err = straight_errors(cfg, 3.0, 0.1, 1, seed=0)[0]
    # Heading drifts linearly (0.06 rad over 3 m) while the distance reads 1 % long; with the
    # midpoint rule the path is an exact arc of length 3.03 m turning 0.06 rad.
    length, turn = 3.03, 0.06
    radius = length / turn
    np.testing.assert_allclose(
        err, [radius * math.sin(turn) - 3.0, radius * (1 - math.cos(turn)), turn], atol=1e-9
    )
    # With noise on top, the mean is unchanged.
    noisy = dataclasses.replace(cfg, trans_var_per_m=1e-4)
    errs = straight_errors(noisy, 3.0, 0.5, 400, seed=3)
    np.testing.assert_allclose(errs[:, 2], turn, atol=1e-9)  # heading has no random part here
    assert_mean(errs[:, 0], radius * math.sin(turn) - 3.0, math.sqrt(1e-4 * 3.0))


def test_odometry_is_reproducible():
    poses = curvy_trajectory(200)
    a = run_odometer(OdometryConfig(), poses, seed=5)
    b = run_odometer(OdometryConfig(), poses, seed=5)
    c = run_odometer(OdometryConfig(), poses, seed=6)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_odometer_reset_and_bad_dt():
    odo = Odometer(OdometryConfig.noiseless(), np.random.default_rng(0))
    odo.update([0, 0, 0], [1, 0, 0], 1.0)
    assert odo.pose.tolist() == [1.0, 0.0, 0.0]
    odo.reset()
    assert odo.pose.tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="dt"):
        odo.update([0, 0, 0], [1, 0, 0], 0.0)
    with pytest.raises(ValueError, match="true_pose_now"):
        odo.update([0, 0, 0], [1, 0], 0.1)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("trans_var_per_m", -1e-4),
        ("rot_var_per_rad", math.inf),
        ("rot_var_per_m", -1.0),
        ("scale_error", -1.0),
        ("yaw_bias_per_m", math.nan),
        ("rate_hz", -5.0),
    ],
)
def test_bad_config_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=rf"OdometryConfig\.{field} must be .*found"):
        OdometryConfig(**{field: value})


def test_good_configs_construct():
    OdometryConfig()
    OdometryConfig.noiseless()
