"""Tests for labkit.world.log_streams: the checks every RunLog passes when it is built.

Each error must name the field, what was expected and what was found.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from log_samples import ARRAY_FIELDS, GEOM, full_log

from labkit.world.log import RunLog
from labkit.world.log_streams import ARRAY_FIELDS as PACKAGE_ARRAY_FIELDS
from labkit.world.log_streams import STREAMS, TEXT_FIELDS


def test_shape_error_names_field_expected_and_found():
    with pytest.raises(
        ValueError, match=r"^RunLog\.scan_pose: expected shape \(2, 3\), found \(1, 3\)$"
    ):
        full_log(scan_pose=[[0.0, 0.0, 0.0]])


def test_trailing_dim_error():
    with pytest.raises(ValueError, match=r"RunLog\.cmd: expected shape \(2, 2\), found \(2, 3\)"):
        full_log(cmd=[[0, 0, 0], [0, 0, 0]])


def test_beam_count_must_match_geometry():
    with pytest.raises(
        ValueError, match=r"RunLog\.scan_ranges: expected shape \(2, 5\), found \(2, 4\)"
    ):
        full_log(scan_ranges=np.ones((2, 4)))


def test_scans_require_geometry():
    with pytest.raises(ValueError, match="scan_geometry"):
        full_log(scan_geometry=None, scan_ranges=np.ones((2, 0)))


def test_empty_scan_stream_with_geometry_is_fine():
    log = RunLog(name="g", source="s", scan_geometry=GEOM, scan_ranges=np.empty((0, 5)))
    assert log.scan_ranges.shape == (0, 5)


def test_wrong_ndim_time():
    with pytest.raises(ValueError, match=r"RunLog\.true_t: expected a 1-D array"):
        full_log(true_t=np.zeros((4, 1)))


def test_decreasing_times_rejected_with_index():
    with pytest.raises(ValueError, match=r"RunLog\.odom_t: expected non-decreasing.*odom_t\[2\]"):
        full_log(odom_t=[0.0, 0.5, 0.4])


def test_equal_times_allowed():
    log = full_log(odom_t=[0.0, 0.5, 0.5])
    assert log.odom_t.tolist() == [0.0, 0.5, 0.5]


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_nonfinite_time_rejected(bad):
    with pytest.raises(ValueError, match=r"RunLog\.ips_t: expected finite"):
        full_log(ips_t=[0.1, bad, 1.1])


@pytest.mark.parametrize("field", ["true_pose", "odom_pose", "cmd", "odom_twist", "ips_pose"])
def test_nonfinite_pose_rejected(field):
    arr = np.array(getattr(full_log(), field))
    arr[1, 0] = np.nan
    with pytest.raises(ValueError, match=rf"RunLog\.{field}: expected finite.*\[1, 0\]"):
        full_log(**{field: arr})


@pytest.mark.parametrize("field", ["true_pose", "odom_pose", "scan_pose", "scan_odom_pose"])
@pytest.mark.parametrize("theta", [math.pi, 3.5, -3.2])
def test_unwrapped_theta_rejected(field, theta):
    arr = np.array(getattr(full_log(), field))
    arr[0, 2] = theta
    with pytest.raises(ValueError, match=rf"RunLog\.{field}: expected theta .*\[-pi, pi\)"):
        full_log(**{field: arr})


def test_minus_pi_is_a_valid_theta():
    log = RunLog(name="m", source="s", true_t=[0.0], true_pose=[[0.0, 0.0, -math.pi]])
    assert log.true_pose[0, 2] == -math.pi


@pytest.mark.parametrize("meta", [{"a": {1, 2}}, {"a": float("nan")}, {"a": object()}, {1.5: 2}])
def test_metadata_must_be_json(meta):
    with pytest.raises(ValueError, match=r"RunLog\.metadata: expected a JSON"):
        full_log(metadata=meta)


def test_metadata_with_non_str_keys_or_cycles():
    with pytest.raises(ValueError, match=r"RunLog\.metadata: .*str dict keys.*None"):
        full_log(metadata={"a": [{"b": 1, None: 2}]})
    cyclic: dict = {"a": []}
    cyclic["a"].append(cyclic)
    with pytest.raises(ValueError, match=r"RunLog\.metadata: expected a JSON"):
        full_log(metadata=cyclic)


def test_metadata_not_a_dict():
    with pytest.raises(ValueError, match=r"RunLog\.metadata: expected dict"):
        full_log(metadata=[1, 2])


def test_metadata_stored_as_json_round_trip_copy():
    meta = {"fov": (1.0, 2.0), "nested": {"k": [1, 2]}}
    log = full_log(metadata=meta)
    assert log.metadata == {"fov": [1.0, 2.0], "nested": {"k": [1, 2]}}
    meta["nested"]["k"].append(3)
    assert log.metadata["nested"]["k"] == [1, 2]


def test_name_must_be_str():
    with pytest.raises(ValueError, match=r"RunLog\.name: expected str"):
        full_log(name=3)


def test_the_stream_table_lists_every_field_of_the_type_once():
    assert PACKAGE_ARRAY_FIELDS == ARRAY_FIELDS
    names = [f for f in RunLog.__dataclass_fields__]
    assert sorted(names) == sorted((*TEXT_FIELDS, *ARRAY_FIELDS))
    assert [t for t, _ in STREAMS.values()] == [f for f in ARRAY_FIELDS if f.endswith("_t")]
