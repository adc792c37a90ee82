"""Tests for labkit.world.robot: the robot's parameters and the command limiter, directly.

(The limiter inside the simulator, and what the robot does with its commands, is tested in
test_sim.py.) The oracles are the documented limits: a ramp of at most max_accel * dt per step,
commands clipped to max_speed and max_turn_rate.
"""

from __future__ import annotations

import math
import warnings

import pytest

from labkit.world.robot import CommandLimiter, RobotConfig


def test_defaults_are_the_turtlebot2_of_the_docstring():
    cfg = RobotConfig()
    assert (cfg.radius, cfg.mass, cfg.max_speed, cfg.max_turn_rate) == (0.177, 6.3, 0.7, 3.14)
    assert (cfg.max_accel, cfg.max_turn_accel) == (1.0, 5.0)


@pytest.mark.parametrize("field", ["radius", "mass", "max_speed", "max_accel", "friction"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.inf, math.nan])
def test_every_parameter_must_be_finite_and_positive(field, value):
    with pytest.raises(ValueError, match=rf"RobotConfig\.{field} must be a finite number > 0"):
        RobotConfig(**{field: value})


def test_ramp_climbs_at_most_max_accel_per_step_then_holds():
    lim = CommandLimiter(RobotConfig(max_accel=1.0, max_turn_accel=5.0))
    speeds = [lim.applied(0.5, -1.2, dt=0.1) for _ in range(8)]
    want_v = [min(0.5, 0.1 * k) for k in range(1, 9)]
    want_w = [max(-1.2, -0.5 * k) for k in range(1, 9)]
    assert [v for v, _ in speeds] == pytest.approx(want_v, abs=1e-12)
    assert [w for _, w in speeds] == pytest.approx(want_w, abs=1e-12)
    # and down again, at the same rate
    v, _ = lim.applied(0.0, 0.0, dt=0.1)
    assert v == pytest.approx(0.4, abs=1e-12)


def test_check_clips_counts_and_warns_once():
    lim = CommandLimiter(RobotConfig())
    assert lim.check(0.3, -1.0) == (0.3, -1.0)  # within the limits: unchanged
    with pytest.warns(UserWarning, match="exceeds the robot's limits"):
        assert lim.check(5.0, 0.0) == (0.7, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert lim.check(-5.0, -9.0) == (-0.7, -3.14)
    assert lim.clipped == 2


@pytest.mark.parametrize(("v", "w", "name"), [(True, 0.0, "v"), (0.0, "1", "omega")])
def test_check_refuses_what_is_not_a_number(v, w, name):
    with pytest.raises(ValueError, match=rf"command {name} must be a number"):
        CommandLimiter(RobotConfig()).check(v, w)
