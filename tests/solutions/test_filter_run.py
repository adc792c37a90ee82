"""Kit tests of the whole reference filter on recorded runs (:mod:`solutions.filter_run`).

Oracles: the shipped runs' ground truth (filter quality of issue 5: converged within 3 s,
position error well under the raw IPS error, yaw error under 0.1 rad), a kidnapped robot, and
reproducibility from a seed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from labkit.filtering import FilterParams
from labkit.world import RunLog, load_log
from labkit.world.make_logs import LOGS_DIR, RUNS
from solutions.filter_run import run_filter


def wrapped_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A - b on the circle, through complex numbers (independent of any wrap helper)."""
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


# --------------------------------------------------------------------------------------------
# Filter quality (issue 5): every shipped run, 1000 particles, uniform start
# --------------------------------------------------------------------------------------------

CONVERGE_S = 3.0
LOST_XY, LOST_YAW = 0.75, 0.5  # "lost": 2.5 sigma_xy in position, or 0.5 rad in yaw
SEEDS = (0, 1, 2)


def filter_errors(name: str, seed: int, **kwargs):
    log = load_log(LOGS_DIR / f"{name}.npz")
    track = run_filter(log, 1000, FilterParams(), np.random.default_rng(seed), **kwargs)
    truth = log.pose_at(track.t)
    e_xy = np.linalg.norm(track.pose[:, :2] - truth[:, :2], axis=1)
    e_yaw = np.abs(wrapped_diff(track.pose[:, 2], truth[:, 2]))
    raw = np.sqrt(np.mean(np.sum((log.ips_pose[:, :2] - truth[:, :2]) ** 2, axis=1)))
    return log, track, e_xy, e_yaw, raw


@pytest.mark.parametrize("name", [r.name for r in RUNS])
def test_filter_quality_on_shipped_runs(name):
    log = load_log(LOGS_DIR / f"{name}.npz")
    ips_err = log.ips_pose - log.pose_at(log.ips_t)
    # the runs carry the IPS noise the criterion is specified for (0.3 m, 0.2 rad)
    n = len(log.ips_t)
    assert np.std(ips_err[:, :2]) == pytest.approx(0.3, rel=5 / math.sqrt(2 * n))
    for seed in SEEDS:
        _, track, e_xy, e_yaw, raw = filter_errors(name, seed)
        # time since the start or since the latest kidnap (the robot carried elsewhere)
        since = np.full(track.t.shape, np.inf)
        for k in [{"t": track.t[0]}, *log.metadata.get("kidnaps", [])]:
            since = np.where(track.t > k["t"], np.minimum(since, track.t - k["t"]), since)
        since[0] = 0.0
        lost = (e_xy > LOST_XY) | (e_yaw > LOST_YAW)
        converged_at = since[np.nonzero(lost)[0].max() + 1] if lost.any() else 0.0
        after = since >= CONVERGE_S
        rmse_xy = math.sqrt(np.mean(e_xy[after] ** 2))
        rmse_yaw = math.sqrt(np.mean(e_yaw[after] ** 2))
        where = f"{name} seed {seed}"
        assert converged_at <= CONVERGE_S, f"{where}: lost until {converged_at:.1f} s"
        assert rmse_xy < 0.5 * raw, f"{where}: position RMSE {rmse_xy:.3f} vs raw IPS {raw:.3f}"
        assert rmse_yaw < 0.1, f"{where}: yaw RMSE {rmse_yaw:.3f} rad"


def test_filter_holds_at_top_speed_and_turn_rate():
    log, track, e_xy, e_yaw, _ = filter_errors("lab_room_fast", 0)
    # the run really is at the robot's limits
    assert np.percentile(np.abs(log.odom_twist[:, 0]), 95) > 0.6
    assert np.percentile(np.abs(log.odom_twist[:, 1]), 99) > 2.5
    turning = np.abs(np.interp(track.t, log.odom_t, log.odom_twist[:, 1])) > 2.0
    assert turning.sum() >= 5
    after = track.t - track.t[0] >= CONVERGE_S
    assert np.all(e_xy[after & turning] < LOST_XY) and np.all(e_yaw[after & turning] < LOST_YAW)


def test_run_filter_track_shape_and_sensor_reset_only_when_surprised():
    log, track, _, _, _ = filter_errors("office_lidar", 0)
    assert track.t.shape == log.ips_t.shape and track.pose.shape == (len(log.ips_t), 3)
    assert np.all((track.pose[:, 2] >= -np.pi) & (track.pose[:, 2] < np.pi))
    assert np.all((track.ess >= 1 - 1e-9) & (track.ess <= 1000 + 1e-9))
    # once tracking, the reset (a probably-lost test at the 0.999 level, twice in a row)
    # hardly ever fires
    assert np.count_nonzero(track.reset[track.t - track.t[0] >= CONVERGE_S]) <= 2


def kidnapped(log: RunLog, t_kidnap: float, shift: tuple[float, float, float]) -> RunLog:
    """The log with the robot carried away at t_kidnap.

    Every later true pose and IPS reading is moved by the rigid motion `shift` (dx, dy, dtheta
    about the kidnap point); odometry, which only sees relative motion, is unchanged.
    """
    dx, dy, dth = shift
    c0 = log.pose_at(t_kidnap)[:2]
    rot = np.array([[math.cos(dth), -math.sin(dth)], [math.sin(dth), math.cos(dth)]])

    def move(t: np.ndarray, poses: np.ndarray) -> np.ndarray:
        out = poses.copy()
        late = t >= t_kidnap
        out[late, :2] = (poses[late, :2] - c0) @ rot.T + c0 + [dx, dy]
        out[late, 2] = wrapped_diff(poses[late, 2] + dth, 0.0)
        return out

    return RunLog(
        name="kidnapped",
        source=log.source,
        true_t=log.true_t,
        true_pose=move(log.true_t, log.true_pose),
        odom_t=log.odom_t,
        odom_pose=log.odom_pose,
        odom_twist=log.odom_twist,
        ips_t=log.ips_t,
        ips_pose=move(log.ips_t, log.ips_pose),
    )


def test_sensor_reset_recovers_a_kidnapped_robot():
    log = kidnapped(load_log(LOGS_DIR / "office_wall_follow.npz"), 30.0, (4.0, -2.0, 1.5))
    for reset, recovers in ((True, True), (False, False)):
        track = run_filter(log, 1000, FilterParams(), np.random.default_rng(0), sensor_reset=reset)
        truth = log.pose_at(track.t)
        e_xy = np.linalg.norm(track.pose[:, :2] - truth[:, :2], axis=1)
        late = track.t >= 31.0  # one second after the kidnap
        assert bool(np.all(e_xy[late] < LOST_XY)) is recovers
        assert np.all(e_xy[(track.t >= CONVERGE_S) & (track.t < 30.0)] < LOST_XY)


def test_run_filter_reproducible():
    log = load_log(LOGS_DIR / "office_wall_follow.npz")
    a = run_filter(log, 200, FilterParams(), np.random.default_rng(3))
    b = run_filter(log, 200, FilterParams(), np.random.default_rng(3))
    assert np.array_equal(a.pose, b.pose)
