"""Tests for labkit.world.controllers, each fed hand-made observations with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labkit.scan import ScanGeometry
from labkit.world.controllers import Explorer, Scripted, Switch, WallFollower, WaypointFollower
from labkit.world.sim import Observation

GEOMETRY = ScanGeometry(
    angle_min=-math.pi, angle_increment=math.pi / 180, n_beams=360, range_min=0.1, range_max=3.5
)


def obs(pose=(0.0, 0.0, 0.0), t=0.0, ranges=None, geometry=GEOMETRY) -> Observation:
    """An observation at ``pose`` (true and odometry alike) with an optional scan."""
    p = np.asarray(pose, dtype=float)
    scan = None if ranges is None else np.asarray(ranges, dtype=float)
    return Observation(t=t, pose=p, odom_pose=p.copy(), ranges=scan, geometry=geometry)


def beam_directions() -> np.ndarray:
    return -math.pi + np.arange(360) * math.pi / 180


# ----------------------------------------------------------------------------- Scripted
def test_scripted_legs_are_half_open_intervals_then_stop():
    c = Scripted([(1.0, 0.2, 0.0), (2.0, 0.0, 0.5), (0.5, -0.1, 0.1)])
    # legs cover [0, 1), [1, 3), [3, 3.5); afterwards the robot stops
    expected = {0.0: (0.2, 0.0), 0.99: (0.2, 0.0), 1.0: (0.0, 0.5), 2.9: (0.0, 0.5)}
    expected |= {3.0: (-0.1, 0.1), 3.49: (-0.1, 0.1), 3.5: (0.0, 0.0), 100.0: (0.0, 0.0)}
    for t, command in expected.items():
        assert c(obs(t=t)) == command, t


@pytest.mark.parametrize("legs", [[(-1.0, 0.2, 0.0)], [(1.0, math.nan, 0.0)]])
def test_scripted_refuses_negative_durations_and_non_finite_legs(legs):
    with pytest.raises(ValueError, match="Scripted: legs must be finite"):
        Scripted(legs)


# ----------------------------------------------------------------------------- WaypointFollower
def test_waypoint_follower_drives_at_cruise_speed_when_facing_the_waypoint():
    c = WaypointFollower([(2.0, 0.0)], speed=0.4)
    v, w = c(obs((0.0, 0.0, 0.0)))
    assert v == pytest.approx(0.4) and w == pytest.approx(0.0)


def test_waypoint_follower_turns_on_the_spot_toward_a_waypoint_behind_its_side():
    c = WaypointFollower([(0.0, 2.0)], turn_gain=2.5, max_turn_rate=3.14)
    v, w = c(obs((0.0, 0.0, 0.0)))  # the waypoint is 90 degrees to the left
    assert v == pytest.approx(0.0, abs=1e-12)  # cos(90 deg)^3
    assert w == pytest.approx(3.14)  # 2.5 * pi / 2 = 3.93, clipped to the limit


def test_waypoint_follower_moves_on_within_tolerance_and_stops_after_the_last():
    c = WaypointFollower([(1.0, 0.0), (1.0, 1.0)], tolerance=0.15)
    c(obs((0.9, 0.05, 0.0)))  # within 0.15 m of the first waypoint
    assert c.index == 1 and not c.done
    assert c(obs((1.0, 0.95, 0.0))) == (0.0, 0.0)
    assert c.done


def test_a_looping_waypoint_follower_starts_again():
    c = WaypointFollower([(1.0, 0.0), (1.0, 1.0)], loop=True)
    c(obs((1.0, 0.0, 0.0)))
    c(obs((1.0, 1.0, 0.0)))
    assert c.index == 0 and not c.done


def test_waypoint_follower_refuses_empty_or_non_finite_waypoints():
    for bad in ([], [(0.0, math.inf)]):
        with pytest.raises(ValueError, match="WaypointFollower: waypoints"):
            WaypointFollower(bad)


# ----------------------------------------------------------------------------- WallFollower
def test_wall_follower_needs_a_side_and_a_scan():
    with pytest.raises(ValueError, match="side must be 'left' or 'right'"):
        WallFollower("up")
    assert WallFollower()(obs()) == (0.0, 0.0)  # no scan yet


@pytest.mark.parametrize(("side", "sign"), [("left", 1.0), ("right", -1.0)])
def test_wall_follower_turns_away_from_its_wall_when_blocked_ahead(side, sign):
    ranges = np.full(360, 3.0)
    ranges[np.abs(beam_directions()) < 0.45] = 0.5  # something 0.5 m ahead
    v, w = WallFollower(side, distance=0.6)(obs(ranges=ranges))
    assert v == 0.0 and w == pytest.approx(-sign * 1.2)


def test_wall_follower_goes_straight_when_no_wall_is_in_sight():
    v, w = WallFollower("left", distance=0.6, speed=0.35)(obs(ranges=np.full(360, np.inf)))
    assert (v, w) == (0.35, 0.0)


# ----------------------------------------------------------------------------- Explorer
def test_explorer_needs_a_generator_and_a_scan():
    with pytest.raises(TypeError, match=r"numpy\.random\.Generator"):
        Explorer(rng=0)
    assert Explorer(np.random.default_rng(0))(obs()) == (0.0, 0.0)


def test_explorer_drives_ahead_when_clear_and_picks_the_only_open_heading_when_blocked():
    e = Explorer(np.random.default_rng(3), speed=0.4, stop_distance=0.6)
    assert e(obs(ranges=np.full(360, np.inf))) == (pytest.approx(0.4), 0.0)  # open space
    ranges = np.full(360, 0.5)  # boxed in ...
    directions = beam_directions()
    ranges[np.abs(directions - math.pi / 2) < 0.05] = 3.0  # ... but for a gap to the left
    assert e(obs((0.0, 0.0, 0.2), ranges=ranges)) == (0.0, 0.0)
    assert e.target is not None
    assert abs(e.target - (0.2 + math.pi / 2)) < 0.05
    v, w = e(obs((0.0, 0.0, 0.2), ranges=ranges))  # now it turns toward the gap
    assert v == 0.0 and w == pytest.approx(1.5)


# ----------------------------------------------------------------------------- Switch
class Recorder:
    """A controller that returns a fixed command and remembers the times it was asked."""

    def __init__(self, command):
        self.command, self.asked = command, []

    def __call__(self, o):
        self.asked.append(o.t)
        return self.command


def test_switch_hands_over_at_its_time_and_only_asks_the_controller_in_charge():
    first, then = Recorder((0.3, 0.0)), Recorder((0.0, -0.5))
    c = Switch(first, then, at=1.5)
    # simulated times are ticks of 0.01 s: 150 * 0.01 may fall just short of 1.5
    times = [0.0, 1.0, 1.49, 150 * 0.01, math.nextafter(1.5, 0.0), 2.0]
    commands = [c(obs(t=t)) for t in times]
    assert commands == [(0.3, 0.0)] * 3 + [(0.0, -0.5)] * 3
    assert first.asked == times[:3] and then.asked == times[3:]


@pytest.mark.parametrize(
    ("first", "then", "at", "error", "words"),
    [
        (Recorder((0, 0)), "drive", 1.0, TypeError, "first and then must be controllers"),
        (Recorder((0, 0)), Recorder((0, 0)), math.nan, ValueError, "at must be a finite time"),
        (Recorder((0, 0)), Recorder((0, 0)), "1", ValueError, "at must be a finite time"),
    ],
)
def test_switch_refuses_what_is_not_a_controller_or_a_time(first, then, at, error, words):
    with pytest.raises(error, match=words):
        Switch(first, then, at)
