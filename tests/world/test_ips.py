"""Tests for labkit.world.ips: reading moments, the seed lab's yaw convention, bad fields."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sensor_stats import assert_mean, assert_std

from labkit.angles import normalize_angle
from labkit.world.ips import IPSConfig, sample_ips


def test_ips_error_moments():
    cfg = IPSConfig(position_std=0.05, yaw_std=0.04)
    true = np.tile([2.0, -1.0, 3.1], (20_000, 1))  # yaw near +pi: errors wrap
    got = sample_ips(cfg, true, np.random.default_rng(12))
    assert got.shape == true.shape
    for i in (0, 1):
        assert_mean(got[:, i] - true[:, i], 0.0, 0.05)
        assert_std(got[:, i] - true[:, i], 0.05)
    yaw_err = normalize_angle(got[:, 2] - true[:, 2])
    assert_mean(yaw_err, 0.0, 0.04)
    assert_std(yaw_err, 0.04)
    assert np.all((got[:, 2] >= -math.pi) & (got[:, 2] < math.pi))
    assert abs(np.corrcoef(got[:, 0], got[:, 1])[0, 1]) < 4 / math.sqrt(20_000)


def test_ips_seed_yaw_convention():
    true = np.column_stack(
        [np.zeros(2000), np.zeros(2000), np.linspace(-math.pi, math.pi, 2000, endpoint=False)]
    )
    seed = sample_ips(IPSConfig(yaw_convention="seed"), true, np.random.default_rng(3))
    wrapped = sample_ips(IPSConfig(), true, np.random.default_rng(3))
    yaw = seed[:, 2]
    assert np.all((yaw >= -2 * math.pi) & (yaw < 0.0))
    np.testing.assert_array_equal(seed[:, :2], wrapped[:, :2])
    # Same heading modulo 2 pi ...
    np.testing.assert_allclose(normalize_angle(yaw - wrapped[:, 2]), 0.0, atol=1e-12)
    # ... and exactly: negative wrapped yaws kept, non-negative ones shifted by -2 pi.
    w = wrapped[:, 2]
    np.testing.assert_array_equal(yaw[w < 0], w[w < 0])
    np.testing.assert_allclose(yaw[w >= 0], w[w >= 0] - 2 * math.pi, rtol=0, atol=1e-15)
    assert np.any(w >= 0) and np.any(w < 0)


def test_ips_single_pose_and_reproducibility():
    cfg = IPSConfig()
    a = sample_ips(cfg, [1.0, 2.0, 0.5], np.random.default_rng(1))
    b = sample_ips(cfg, [1.0, 2.0, 0.5], np.random.default_rng(1))
    assert a.shape == (3,)
    np.testing.assert_array_equal(a, b)
    exact = sample_ips(
        IPSConfig(position_std=0, yaw_std=0), [1.0, 2.0, 4.0], np.random.default_rng(0)
    )
    np.testing.assert_allclose(exact, [1.0, 2.0, 4.0 - 2 * math.pi])
    # Interval ends of the "seed" convention: 0 maps to -2 pi, -pi (and +pi) stay at -pi.
    seed = IPSConfig(position_std=0, yaw_std=0, yaw_convention="seed")
    edges = sample_ips(
        seed, [[0, 0, 0.0], [0, 0, -math.pi], [0, 0, math.pi]], np.random.default_rng(0)
    )
    assert edges[:, 2].tolist() == [-2 * math.pi, -math.pi, -math.pi]
    with pytest.raises(ValueError, match="true_pose"):
        sample_ips(cfg, [1.0, 2.0], np.random.default_rng(0))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("position_std", -0.1),
        ("yaw_std", math.nan),
        ("rate_hz", 0.0),
        ("yaw_convention", "degrees"),
    ],
)
def test_bad_config_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=rf"IPSConfig\.{field} must be .*found"):
        IPSConfig(**{field: value})


def test_good_configs_construct():
    IPSConfig(yaw_convention="seed")
