"""Kit tests of the reference motion models (notebook 03), against independent oracles.

Oracles (written here, sharing no code with ``solutions``): many small Euler steps of the
unicycle ODE, Probabilistic Robotics eq. 5.9 written out, rigid-body composition with
homogeneous matrices, and closed-form moments of Gaussian noise pushed through the models
(``E[cos N(0, s^2)] = exp(-s^2 / 2)``, ``Var[sin N(0, s^2)] = (1 - exp(-2 s^2)) / 2``), with
tolerances derived from the sample size.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solutions.motion_models import sample_motion_odometry, sample_motion_velocity, velocity_motion


def wrapped_diff(a, b):
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


def euler(pose, v, omega, dt, steps=200_000):
    """The unicycle ODE x' = v cos th, y' = v sin th, th' = omega, by explicit Euler."""
    h = dt / steps
    th = pose[2] + omega * h * np.arange(steps)
    return np.array(
        [
            pose[0] + h * v * np.cos(th).sum(),
            pose[1] + h * v * np.sin(th).sum(),
            pose[2] + omega * dt,
        ]
    )


def se2(p):
    c, s = math.cos(p[2]), math.sin(p[2])
    return np.array([[c, -s, p[0]], [s, c, p[1]], [0, 0, 1.0]])


def from_se2(m):
    return np.array([m[0, 2], m[1, 2], math.atan2(m[1, 0], m[0, 0])])


# --------------------------------------------------------------------------------------------
# velocity_motion
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "pose, v, omega, dt",
    [
        ([0.0, 0.0, 0.0], 1.0, 1.0, 1.0),
        ([1.0, -2.0, 2.5], 0.7, -3.14, 0.5),
        ([0.0, 0.0, -3.0], -0.4, 0.8, 2.0),  # backwards
        ([3.0, 1.0, 1.0], 0.5, 1e-4, 1.0),  # almost straight
        ([0.0, 0.0, 0.0], 0.0, 2.0, 1.0),  # turning on the spot
    ],
)
def test_velocity_motion_exact_arc_vs_euler(pose, v, omega, dt):
    got = velocity_motion(pose, v, omega, dt)
    ref = euler(np.array(pose), v, omega, dt)
    # Euler's global error is O(h): |v| dt * |omega| dt / steps, below 2e-5 here
    np.testing.assert_allclose(got[:2], ref[:2], atol=2e-5)
    assert abs(wrapped_diff(got[2], ref[2])) < 1e-12
    assert -np.pi <= got[2] < np.pi


def test_velocity_motion_equals_eq_5_9():
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.normal(0, 2, 100), rng.normal(0, 2, 100), rng.uniform(-3, 3, 100)])
    v, w, dt = rng.normal(0, 1, 100), rng.uniform(0.1, 3, 100) * rng.choice([-1, 1], 100), 0.7
    got = velocity_motion(poses, v, w, dt)
    r = v / w
    th = poses[:, 2]
    x = poses[:, 0] - r * np.sin(th) + r * np.sin(th + w * dt)
    y = poses[:, 1] + r * np.cos(th) - r * np.cos(th + w * dt)
    np.testing.assert_allclose(got[:, 0], x, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], y, atol=1e-12)
    np.testing.assert_allclose(wrapped_diff(got[:, 2], th + w * dt), 0, atol=1e-12)


def test_velocity_motion_continuous_at_omega_zero():
    pose = [1.0, 2.0, 0.3]
    straight = velocity_motion(pose, 0.8, 0.0, 1.5)
    np.testing.assert_allclose(
        straight, [1.0 + 1.2 * math.cos(0.3), 2.0 + 1.2 * math.sin(0.3), 0.3], atol=1e-15
    )
    for omega in (1e-12, -1e-10, 1e-9, 1.0001e-9, 1e-7, 1e-5):
        got = velocity_motion(pose, 0.8, omega, 1.5)
        # first order in omega: the chord bends by omega dt / 2 sideways, lateral offset
        # (v dt)^2 omega / 2 -> within 1.2^2 |omega| of the straight line
        assert np.all(np.abs(got[:2] - straight[:2]) <= 1.2**2 * abs(omega) + 1e-15)
        assert np.all(np.isfinite(got))


def test_velocity_motion_backward_retraces_forward():
    p = np.array([[0.5, -1.0, 2.9], [0.0, 0.0, -np.pi]])
    there = velocity_motion(p, 0.6, 1.3, 0.8)
    back = velocity_motion(there, -0.6, -1.3, 0.8)
    np.testing.assert_allclose(back[:, :2], p[:, :2], atol=1e-12)
    np.testing.assert_allclose(wrapped_diff(back[:, 2], p[:, 2]), 0, atol=1e-12)


@pytest.mark.parametrize(
    "args, match",
    [
        (([0, 0], 1.0, 0.0, 1.0), "poses must have shape"),
        (([0, 0, np.nan], 1.0, 0.0, 1.0), "poses must be finite"),
        (([0, 0, 0], np.inf, 0.0, 1.0), "v must be finite"),
        (([0, 0, 0], 1.0, 0.0, -1.0), "dt must be >= 0"),
        ((np.zeros((0, 3)), 1.0, 0.0, 1.0), "empty particle set"),
    ],
)
def test_velocity_motion_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        velocity_motion(*args)


# --------------------------------------------------------------------------------------------
# sample_motion_velocity (table 5.3)
# --------------------------------------------------------------------------------------------

N = 200_000


def test_sample_motion_velocity_noiseless_is_velocity_motion():
    p = np.random.default_rng(1).normal(0, 1, (50, 3))
    got = sample_motion_velocity(p, 0.5, 0.7, 0.3, (0,) * 6, np.random.default_rng(2))
    np.testing.assert_allclose(got, velocity_motion(p, 0.5, 0.7, 0.3), atol=1e-15)


def test_sample_motion_velocity_straight_line_moments_exact():
    # omega = 0 and only alpha1: v_hat = v + N(0, a1 v^2), omega_hat = 0, gamma = 0, so
    # x' = v_hat dt exactly: mean v dt, variance a1 v^2 dt^2
    v, dt, a1 = 0.5, 2.0, 0.04
    out = sample_motion_velocity(
        np.zeros((N, 3)), v, 0.0, dt, (a1, 0, 0, 0, 0, 0), np.random.default_rng(3)
    )
    sd = math.sqrt(a1) * v * dt
    assert abs(out[:, 0].mean() - v * dt) < 5 * sd / math.sqrt(N)
    assert out[:, 0].var() == pytest.approx(sd**2, rel=5 * math.sqrt(2 / N))
    assert np.all(out[:, 1:] == 0)


def test_sample_motion_velocity_covariance_first_order():
    # small noise: the end-pose covariance is J diag(var) J^T, J the Jacobian of eq. 5.9 in
    # (v, omega, gamma), by central differences of the formula written out here
    v, w, dt = 0.6, 1.2, 0.5
    alphas = np.array([1e-4, 2e-4, 3e-4, 1e-4, 2e-4, 1e-4])

    def f59(u):  # start pose 0: x = r sin(w dt), y = r (1 - cos(w dt))
        vv, ww, gg = u
        r = vv / ww
        return np.array([r * math.sin(ww * dt), r * (1 - math.cos(ww * dt)), ww * dt + gg * dt])

    u0 = np.array([v, w, 0.0])
    jac = np.column_stack([(f59(u0 + h) - f59(u0 - h)) / 2e-6 for h in np.eye(3) * 1e-6])
    var = np.array(
        [
            alphas[0] * v * v + alphas[1] * w * w,
            alphas[2] * v * v + alphas[3] * w * w,
            alphas[4] * v * v + alphas[5] * w * w,
        ]
    )
    cov = jac @ np.diag(var) @ jac.T
    out = sample_motion_velocity(np.zeros((N, 3)), v, w, dt, alphas, np.random.default_rng(4))
    mean = f59(u0)
    sd = np.sqrt(np.diag(cov))
    assert np.all(np.abs(out.mean(axis=0) - mean) < 5 * sd / math.sqrt(N) + 1e-6)
    emp = np.cov(out.T)
    # sample covariance: standard error about sqrt((s_i^2 s_j^2 + c_ij^2) / N); the second
    # order terms of the noise are ~1e-4 relative
    se = np.sqrt((np.outer(sd, sd) ** 2 + cov**2) / N)
    assert np.all(np.abs(emp - cov) < 6 * se + 2e-3 * np.outer(sd, sd))


# --------------------------------------------------------------------------------------------
# sample_motion_odometry (table 5.6, AMCL's alphas)
# --------------------------------------------------------------------------------------------


def test_odometry_noiseless_is_rigid_composition():
    rng = np.random.default_rng(5)
    for _ in range(50):
        prev = np.array([*rng.normal(0, 3, 2), rng.uniform(-np.pi, np.pi)])
        now = prev + np.array([*rng.normal(0, 0.3, 2), rng.normal(0, 0.5)])
        particle = np.array([*rng.normal(0, 3, 2), rng.uniform(-np.pi, np.pi)])
        delta = np.linalg.inv(se2(prev)) @ se2(now)
        expected = from_se2(se2(particle) @ delta)
        got = sample_motion_odometry(particle, prev, now, (0, 0, 0, 0), rng)
        np.testing.assert_allclose(got[:2], expected[:2], atol=1e-12)
        assert abs(wrapped_diff(got[2], expected[2])) < 1e-12


def test_odometry_alpha3_translation_noise_from_translation():
    # straight 0.5 m, only alpha3: trans_hat ~ N(0.5, a3 0.25) exactly, no rotation
    a3 = 0.2
    out = sample_motion_odometry(
        np.zeros((N, 3)), [0, 0, 0], [0.5, 0, 0], (0, 0, a3, 0), np.random.default_rng(6)
    )
    sd = math.sqrt(a3) * 0.5
    assert abs(out[:, 0].mean() - 0.5) < 5 * sd / math.sqrt(N)
    assert out[:, 0].var() == pytest.approx(sd**2, rel=5 * math.sqrt(2 / N))
    assert np.all(out[:, 1:] == 0)


def test_odometry_alpha2_rotation_noise_from_translation():
    # straight t = 0.5 m, only alpha2: rot1_hat, rot2_hat ~ N(0, a2 t^2) independent, so
    # yaw variance 2 a2 t^2, E[x] = t exp(-s^2 / 2), Var[y] = t^2 (1 - exp(-2 s^2)) / 2
    a2, t = 0.2, 0.5
    s2 = a2 * t * t
    out = sample_motion_odometry(
        np.zeros((N, 3)), [1, 1, 0], [1 + t, 1, 0], (0, a2, 0, 0), np.random.default_rng(7)
    )
    assert out[:, 2].var() == pytest.approx(2 * s2, rel=5 * math.sqrt(2 / N))
    assert abs(out[:, 0].mean() - t * math.exp(-s2 / 2)) < 5 * t / math.sqrt(N)
    assert out[:, 1].var() == pytest.approx(
        t * t * (1 - math.exp(-2 * s2)) / 2, rel=5 * math.sqrt(2 / N) + 0.01
    )


def test_odometry_alpha1_rotation_noise_from_rotation_pure_turn():
    # turning on the spot by 1 rad, only alpha1: rot1 = 0, rot2 = 1, yaw ~ N(1, a1), no motion
    a1 = 0.05
    out = sample_motion_odometry(
        np.zeros((N, 3)), [2, 3, 0.5], [2, 3, 1.5], (a1, 0, 0, 0), np.random.default_rng(8)
    )
    assert np.all(out[:, :2] == 0)
    assert abs(wrapped_diff(out[:, 2], 1.0).mean()) < 5 * math.sqrt(a1 / N)
    assert wrapped_diff(out[:, 2], 1.0).var() == pytest.approx(a1, rel=5 * math.sqrt(2 / N))


def test_odometry_alpha4_translation_noise_from_rotation():
    # an L-shaped odometry step: rot1 = pi/4 (bearing of (0.3, 0.3)), trans = 0.3 sqrt(2),
    # rot2 = pi/2 - pi/4; only alpha4: trans_hat ~ N(trans, a4 (rot1^2 + rot2^2)) along the
    # exact bearing
    a4 = 0.1
    out = sample_motion_odometry(
        np.zeros((N, 3)), [0, 0, 0], [0.3, 0.3, np.pi / 2], (0, 0, 0, a4), np.random.default_rng(9)
    )
    dist = (out[:, 0] + out[:, 1]) / math.sqrt(2)  # signed distance along the 45 degree line
    np.testing.assert_allclose(out[:, 0], out[:, 1], atol=1e-12)
    var = a4 * 2 * (np.pi / 4) ** 2
    assert abs(dist.mean() - 0.3 * math.sqrt(2)) < 5 * math.sqrt(var / N)
    assert dist.var() == pytest.approx(var, rel=5 * math.sqrt(2 / N))
    np.testing.assert_allclose(out[:, 2], np.pi / 2, atol=1e-12)


def test_odometry_backward_motion_keeps_small_rotations():
    # reversing 0.4 m: no rotation noise from "turning by pi" (the printed table's rot1 = pi)
    # and the particle moves backwards, not forwards (the seed lab's abs(dist))
    out = sample_motion_odometry(
        np.array([[0.0, 0.0, np.pi / 2]] * 1000),
        [1, 1, 0],
        [0.6, 1, 0],
        (0.2, 0, 0, 0),
        np.random.default_rng(10),
    )
    np.testing.assert_allclose(out, [[0.0, -0.4, np.pi / 2]] * 1000, atol=1e-12)
    noisy = sample_motion_odometry(
        np.zeros((N, 3)), [0, 0, 0], [-0.4, 0, 0], (0, 0, 0.2, 0), np.random.default_rng(11)
    )
    assert abs(noisy[:, 0].mean() + 0.4) < 5 * math.sqrt(0.2) * 0.4 / math.sqrt(N)
    assert noisy[:, 0].var() == pytest.approx(0.2 * 0.16, rel=5 * math.sqrt(2 / N))


def test_odometry_amcl_defaults_mean_follows_odometry():
    # AMCL's alpha1..4 = 0.2: the sample mean is the odometry displacement to within the
    # second-order shrinkage E[cos] = exp(-s^2 / 2) of the bearing noise
    out = sample_motion_odometry(
        np.zeros((N, 3)), [0, 0, 0], [0.2, 0.0, 0.0], (0.2,) * 4, np.random.default_rng(12)
    )
    s2 = 0.2 * 0.04
    assert abs(out[:, 0].mean() - 0.2 * math.exp(-s2 / 2)) < 5 * 0.2 / math.sqrt(N)
    assert abs(out[:, 1].mean()) < 5 * 0.2 / math.sqrt(N)


@pytest.mark.parametrize(
    "args, match",
    [
        ((np.zeros((0, 3)), [0, 0, 0], [1, 0, 0], (0,) * 4), "empty particle set"),
        ((np.zeros((2, 3)), [0, 0, np.nan], [1, 0, 0], (0,) * 4), "odom_prev must be finite"),
        ((np.zeros((2, 3)), [0, 0, 0], [1, 0], (0,) * 4), "odom_now must be one pose"),
        ((np.zeros((2, 3)), [0, 0, 0], [1, 0, 0], (0.1, 0.1, 0.1)), "alphas must be 4"),
        ((np.zeros((2, 3)), [0, 0, 0], [1, 0, 0], (0.1, -0.1, 0.1, 0.1)), "alphas must be 4"),
    ],
)
def test_odometry_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        sample_motion_odometry(*args, np.random.default_rng(0))
