"""Tests for labkit.world.log: the RunLog type and its views.

The checks a RunLog passes are tested in test_log_streams.py, its ``.npz`` file in
test_log_file.py, the names the module re-exports in test_facades.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from log_samples import full_log

from labkit.world.log import RunLog

# ---------------------------------------------------------------- construction


def test_defaults_are_empty_streams_with_trailing_dims():
    log = RunLog(name="e", source="sim:none")
    expected = {
        "true_t": (0,),
        "true_pose": (0, 3),
        "cmd_t": (0,),
        "cmd": (0, 2),
        "odom_t": (0,),
        "odom_pose": (0, 3),
        "odom_twist": (0, 2),
        "scan_t": (0,),
        "scan_ranges": (0, 0),
        "scan_pose": (0, 3),
        "scan_odom_pose": (0, 3),
        "ips_t": (0,),
        "ips_pose": (0, 3),
    }
    for f, shape in expected.items():
        assert getattr(log, f).shape == shape, f
        assert getattr(log, f).dtype == np.float64, f
    assert log.n_scans == 0
    assert log.duration == 0.0
    assert log.scan_geometry is None
    assert log.metadata == {}


def test_flat_empty_input_becomes_empty_stream():
    log = RunLog(name="e", source="s", cmd_t=[], cmd=[])
    assert log.cmd.shape == (0, 2)


def test_inputs_are_copied_to_readonly_float64():
    t = np.array([0, 1, 2], dtype=np.int32)
    pose = np.zeros((3, 3), dtype=np.float32)
    log = RunLog(name="c", source="s", true_t=t, true_pose=pose)
    assert log.true_t.dtype == np.float64 and log.true_pose.dtype == np.float64
    t[0] = -5
    assert log.true_t[0] == 0.0
    with pytest.raises(ValueError):
        log.true_pose[0, 0] = 1.0
    with pytest.raises(AttributeError):
        log.name = "other"  # type: ignore[misc]


def test_full_log_accepts_nonfinite_ranges_and_unwrapped_ips_yaw():
    log = full_log()
    assert np.isnan(log.scan_ranges[0, 2]) and np.isinf(log.scan_ranges[0, 1])
    assert log.ips_pose[2, 2] == -7.0
    assert log.n_scans == 2


def test_repr_is_short():
    r = repr(full_log())
    assert "full" in r and "scans=2x5" in r and len(r) < 200


# ---------------------------------------------------------------- helpers


def test_duration_spans_all_streams():
    # streams start at 0.0 (true, cmd, odom) and end at 1.5 (true); ips ends at 1.1
    assert full_log().duration == 1.5
    log = RunLog(
        name="d",
        source="s",
        cmd_t=[2.0, 3.0],
        cmd=np.zeros((2, 2)),
        ips_t=[10.0],
        ips_pose=[[0.0, 0.0, 0.0]],
    )
    assert log.duration == 8.0


def test_scan_helper_returns_row_and_pose():
    log = full_log()
    ranges, pose = log.scan(1)
    assert np.array_equal(ranges, [0.05, 2.0, 3.0, np.nan, 4.0], equal_nan=True)
    assert pose.tolist() == [1.2, 0.2, 0.5]
    r_last, _ = log.scan(-1)
    assert np.array_equal(r_last, ranges, equal_nan=True)
    with pytest.raises(IndexError):
        log.scan(2)
    with pytest.raises(IndexError):
        log.scan(-3)


def _linear_truth(t):
    """Independent oracle: x = 1 + 2t, y = -t, theta = 2.8 + 0.6t (crosses +pi at t ~ 0.57)."""
    t = np.asarray(t, dtype=float)
    theta = 2.8 + 0.6 * t
    wrapped = np.array([math.remainder(a, 2 * math.pi) for a in np.ravel(theta)]).reshape(t.shape)
    return np.stack([1 + 2 * t, -t, wrapped], axis=-1)


def _angle_diff(a, b):
    return np.abs(np.vectorize(math.remainder)(np.asarray(a) - np.asarray(b), 2 * math.pi))


def _truth_log():
    ts = np.array([0.0, 0.4, 0.9, 1.0, 2.0])
    poses = _linear_truth(ts)
    poses[:, 2] = np.where(poses[:, 2] >= math.pi, poses[:, 2] - 2 * math.pi, poses[:, 2])
    return RunLog(name="t", source="s", true_t=ts, true_pose=poses)


def test_pose_at_matches_linear_motion_between_samples():
    log = _truth_log()
    tq = np.array([0.1, 0.5, 0.57, 0.6, 0.95, 1.7, 1.999])
    got = log.pose_at(tq)
    want = _linear_truth(tq)
    assert got.shape == (7, 3)
    np.testing.assert_allclose(got[:, :2], want[:, :2], rtol=0, atol=1e-12)
    assert np.all(_angle_diff(got[:, 2], want[:, 2]) < 1e-12)
    assert np.all((got[:, 2] >= -math.pi) & (got[:, 2] < math.pi))


def test_pose_at_short_arc_across_pi():
    log = RunLog(
        name="p",
        source="s",
        true_t=[0.0, 1.0],
        true_pose=[[0.0, 0.0, math.pi - 0.1], [0.0, 0.0, -math.pi + 0.1]],
    )
    # the short way goes through +-pi, not through 0
    assert _angle_diff(log.pose_at(0.5)[2], math.pi) < 1e-12
    assert _angle_diff(log.pose_at(0.25)[2], math.pi - 0.05) < 1e-12


def test_pose_at_sample_times_exact():
    log = _truth_log()
    got = log.pose_at(log.true_t)
    assert np.array_equal(got, log.true_pose)


def test_pose_at_shapes():
    log = _truth_log()
    assert log.pose_at(0.3).shape == (3,)
    assert log.pose_at(np.full((2, 4), 0.3)).shape == (2, 4, 3)
    assert np.allclose(log.pose_at(np.full((2, 4), 0.3)), log.pose_at(0.3))


@pytest.mark.parametrize("t", [-0.01, 2.01, np.nan, [0.5, 3.0]])
def test_pose_at_outside_span(t):
    with pytest.raises(ValueError, match=r"outside|within"):
        _truth_log().pose_at(t)


def test_pose_at_without_truth():
    with pytest.raises(ValueError, match="no ground-truth"):
        RunLog(name="n", source="s").pose_at(0.0)


def test_pose_at_single_sample():
    log = RunLog(name="1", source="s", true_t=[3.0], true_pose=[[1.0, 2.0, 0.5]])
    assert log.pose_at(3.0).tolist() == [1.0, 2.0, 0.5]
    with pytest.raises(ValueError):
        log.pose_at(3.1)


def test_pose_at_duplicate_times_at_end():
    log = RunLog(
        name="dup", source="s", true_t=[0.0, 1.0, 1.0], true_pose=[[0, 0, 0], [1, 0, 0], [2, 0, 0]]
    )
    assert np.all(np.isfinite(log.pose_at([0.5, 1.0])))
    assert log.pose_at(0.5).tolist() == [0.5, 0.0, 0.0]


# ---------------------------------------------------------------- storage


# ---------------------------------------------------------------- where it is defined


def test_runlog_is_defined_in_the_module_the_grader_names():
    # autograder/boundary.py lets a RunLog cross the jail by (module, class) name.
    assert RunLog.__module__ == "labkit.world.log" and RunLog.__qualname__ == "RunLog"
