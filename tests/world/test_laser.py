"""Tests for labkit.world.laser: the beam fan of a LaserConfig, the presets, and bad fields."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labkit.world.laser import LaserConfig, kinect_config, lidar360_config

# ============================================================================ geometry


def test_partial_fan_is_symmetric_with_edge_beams():
    cfg = LaserConfig(n_beams=11, fov=math.radians(90), range_min=0.1, range_max=5.0)
    angles = cfg.geometry().angles()
    assert angles.shape == (11,)
    np.testing.assert_allclose(angles[[0, -1]], [-math.pi / 4, math.pi / 4], rtol=1e-12)
    np.testing.assert_allclose(np.diff(angles), math.radians(9), rtol=1e-12)
    np.testing.assert_allclose(angles, -angles[::-1], atol=1e-15)


@pytest.mark.parametrize("n", [4, 360, 1000])
def test_full_fan_has_no_duplicate_direction(n):
    g = LaserConfig(n_beams=n, fov=2 * math.pi, range_min=0.1, range_max=5.0).geometry()
    assert g.angle_min == -math.pi
    assert g.angle_increment == pytest.approx(2 * math.pi / n, rel=1e-15)
    directions = np.sort(np.mod(g.angles(), 2 * math.pi))
    gaps = np.diff(np.concatenate([directions, directions[:1] + 2 * math.pi]))
    np.testing.assert_allclose(gaps, 2 * math.pi / n, rtol=1e-9)


def test_single_beam_points_ahead():
    g = LaserConfig(n_beams=1, fov=0.5, range_min=0.1, range_max=5.0).geometry()
    assert g.angles().tolist() == [0.0]


def test_presets():
    k = kinect_config()
    assert (k.n_beams, k.range_min, k.range_max) == (640, 0.45, 4.0)
    assert math.degrees(k.fov) == pytest.approx(57.0)
    assert math.isnan(k.no_return_value)
    assert k.range_noise_quadratic == pytest.approx(0.0028)
    assert 0 < k.dropout_prob < 0.05
    lidar = lidar360_config()
    assert (lidar.n_beams, lidar.range_min, lidar.range_max) == (360, 0.12, 3.5)
    assert lidar.full_circle and lidar.no_return_value == math.inf
    assert lidar.range_noise_std == pytest.approx(0.01)
    assert lidar360_config(n_beams=90, mount_x=-0.03).n_beams == 90
    with pytest.raises(ValueError, match=r"LaserConfig\.range_max"):
        kinect_config(range_max=0.2)


# ============================================================================ bad configs

LASER_OK = {"n_beams": 10, "fov": 1.0, "range_min": 0.1, "range_max": 4.0}


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("n_beams", 0),
        ("n_beams", 2.5),
        ("fov", 0.0),
        ("fov", 7.0),
        ("range_min", -0.1),
        ("range_max", 0.05),
        ("range_max", math.inf),
        ("range_noise_std", -0.01),
        ("range_noise_quadratic", math.nan),
        ("dropout_prob", 1.5),
        ("rate_hz", 0.0),
        ("mount_x", math.inf),
        ("no_return_value", 3.0),
        ("no_return_value", -math.inf),
    ],
)
def test_bad_config_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=rf"LaserConfig\.{field} must be .*found"):
        LaserConfig(**{**LASER_OK, field: value})


def test_good_configs_construct():
    LaserConfig(**LASER_OK)
    LaserConfig(**{**LASER_OK, "no_return_value": math.nan})
    LaserConfig(**{**LASER_OK, "fov": 2 * math.pi})
