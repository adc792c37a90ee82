"""Run logs for the RunLog tests: a log with every stream filled, and a bit-for-bit comparison.

:data:`ARRAY_FIELDS` is the tests' own list of the array fields (what the module docstring of
labkit.world.log promises), not the package's table.
"""

from __future__ import annotations

import numpy as np

from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

ARRAY_FIELDS = (
    "true_t",
    "true_pose",
    "cmd_t",
    "cmd",
    "odom_t",
    "odom_pose",
    "odom_twist",
    "scan_t",
    "scan_ranges",
    "scan_pose",
    "scan_odom_pose",
    "ips_t",
    "ips_pose",
)


GEOM = ScanGeometry(angle_min=-1.0, angle_increment=0.5, n_beams=5, range_min=0.1, range_max=10.0)


def full_log(**overrides) -> RunLog:
    """A log with every stream filled with hand-picked values (nan/inf among the ranges)."""
    kw = dict(
        name="full",
        source="sim:test",
        metadata={"world": "office", "seed": 7, "lidar": {"beams": 5, "fov": [1.0, -1.0]}},
        true_t=[0.0, 0.5, 1.0, 1.5],
        true_pose=[[0, 0, 0.1], [0.5, 0, 0.2], [1.0, 0.1, 0.3], [1.4, 0.3, -3.0]],
        cmd_t=[0.0, 1.0],
        cmd=[[0.5, 0.0], [0.4, 0.2]],
        odom_t=[0.0, 0.5, 1.0],
        odom_pose=[[0, 0, 0], [0.51, 0.0, 0.21], [1.02, 0.12, 0.33]],
        odom_twist=[[0.0, 0.0], [0.5, 0.1], [0.5, 0.1]],
        scan_geometry=GEOM,
        scan_t=[0.25, 1.25],
        scan_ranges=[[1.0, np.inf, np.nan, -np.inf, 81.83], [0.05, 2.0, 3.0, np.nan, 4.0]],
        scan_pose=[[0.25, 0.0, 0.15], [1.2, 0.2, 0.5]],
        scan_odom_pose=[[0.26, 0.0, 0.16], [1.25, 0.22, 0.55]],
        ips_t=[0.1, 0.6, 1.1],
        ips_pose=[[0.1, 0.0, 4.0], [0.6, 0.0, 6.2], [1.1, 0.1, -7.0]],
    )
    kw.update(overrides)
    return RunLog(**kw)


def assert_logs_identical(a: RunLog, b: RunLog) -> None:
    assert a.name == b.name
    assert a.source == b.source
    assert a.metadata == b.metadata
    assert a.scan_geometry == b.scan_geometry
    for f in ARRAY_FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype == np.float64, f
        assert x.shape == y.shape, f
        assert np.array_equal(x, y, equal_nan=True), f
        # bit-identical, not just equal: -0.0 and 0.0 differ here
        assert x.tobytes() == y.tobytes(), f
