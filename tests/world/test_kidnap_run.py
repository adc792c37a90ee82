"""The shipped kidnap run: the truth jumps, the odometry does not, and nothing before it changes."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from labkit.world import load_log, load_world
from labkit.world.make_logs import LOGS_DIR, RUNS

(SPEC,) = [r for r in RUNS if r.name == "office_kidnap_lidar"]
RUN = load_log(LOGS_DIR / "office_kidnap_lidar.npz")
WALLS = load_world("office").walls
STREAMS = {
    "true": ("true_pose",),
    "odom": ("odom_pose", "odom_twist"),
    "scan": ("scan_ranges", "scan_pose", "scan_odom_pose"),
    "ips": ("ips_pose",),
    "cmd": ("cmd",),
}


def kidnap():
    (k,) = RUN.metadata["kidnaps"]
    return k


def assert_same_until(a, b, t_end):
    """Every stream of a and b bit-identical up to t_end (commands: strictly before it)."""
    for stream, fields in STREAMS.items():
        ta, tb = getattr(a, f"{stream}_t"), getattr(b, f"{stream}_t")
        na = int(np.sum(ta < t_end if stream == "cmd" else ta <= t_end))
        assert na > 1 and np.array_equal(ta[:na], tb[:na]), stream
        for f in fields:
            assert np.array_equal(getattr(a, f)[:na], getattr(b, f)[:na], equal_nan=True), f


def crosses(a, b, c, d):
    """Whether segments ab and cd cross (orientation test; touching does not count)."""

    def side(p, q, r):
        return np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    return side(a, b, c) * side(a, b, d) < 0 and side(c, d, a) * side(c, d, b) < 0


def test_the_log_says_when_and_where_the_robot_was_carried():
    k = kidnap()
    assert k["t"] == SPEC.kidnap.t and list(SPEC.kidnap.to) == k["to"]
    i = int(np.searchsorted(RUN.true_t, k["t"]))
    assert RUN.true_t[i] == k["t"] and RUN.true_pose[i].tolist() == k["from"]
    # the next true pose is where it was put down (plus one tick of starting from rest)
    assert math.dist(RUN.true_pose[i + 1][:2], k["to"][:2]) < 1e-3
    # the IPS sees the jump too
    j = int(np.searchsorted(RUN.ips_t, k["t"], side="right"))
    assert (
        math.dist(RUN.ips_pose[j][:2], k["to"][:2])
        < 2.0
        < math.dist(RUN.ips_pose[j - 1][:2], k["to"][:2])
    )


def test_carried_far_into_another_room_after_15_s_then_driven_20_s_more():
    k = kidnap()
    start, end = np.array(k["from"]), np.array(k["to"])
    assert 10.0 <= k["t"] <= 20.0
    assert math.dist(start[:2], end[:2]) > 10.0
    # another room: the straight line between the two places crosses two walls at least
    lines = [np.vstack([w.points, w.points[:1]]) if w.closed else w.points for w in WALLS]
    walls = [pair for pts in lines for pair in itertools.pairwise(pts)]
    assert sum(crosses(start[:2], end[:2], p, q) for p, q in walls) >= 2
    after = RUN.true_t > k["t"]
    assert RUN.true_t[-1] - k["t"] >= 20.0
    path = np.sum(np.linalg.norm(np.diff(RUN.true_pose[after, :2], axis=0), axis=1))
    assert path > 8.0  # it drives, it does not sit where it was put down


def test_odometry_does_not_move_across_the_jump_and_the_truth_does():
    k = kidnap()
    i = int(np.searchsorted(RUN.odom_t, k["t"]))
    assert RUN.odom_t[i] == k["t"]  # the last reading before the carry
    odom_step = math.dist(RUN.odom_pose[i][:2], RUN.odom_pose[i + 1][:2])
    t0, t1 = RUN.odom_t[i], RUN.odom_t[i + 1]
    true_step = math.dist(RUN.pose_at(t0)[:2], RUN.pose_at(t1)[:2])
    assert true_step > 10.0
    # the wheels only rolled from rest for 0.05 s (at most 1 m/s^2): about a millimetre
    assert odom_step < 0.5 * 1.0 * 0.05**2 + 2e-3
    # and the odometry's typical step elsewhere is much larger: this one is not a lucky zero
    steps = np.linalg.norm(np.diff(RUN.odom_pose[:, :2], axis=0), axis=1)
    assert np.median(steps) > 10 * odom_step


def test_before_the_kidnap_it_is_office_lidar_bit_for_bit():
    office = load_log(LOGS_DIR / "office_lidar.npz")
    assert_same_until(RUN, office, kidnap()["t"])


def test_before_the_kidnap_it_is_the_same_run_without_it():
    unkidnapped = dataclasses.replace(SPEC, kidnap=None).simulate()
    assert "kidnaps" not in unkidnapped.metadata
    assert_same_until(RUN, unkidnapped, kidnap()["t"])
    # and it really is a different run afterwards
    assert not np.array_equal(RUN.true_pose[-1], unkidnapped.true_pose[-1])


def test_run_is_small_enough_to_ship():
    assert (LOGS_DIR / "office_kidnap_lidar.npz").stat().st_size < 2.5e6
    assert RUN.duration == pytest.approx(SPEC.duration)
