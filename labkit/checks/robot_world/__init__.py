"""Public checks of notebook 00 (the robot world): ``wrap_angle`` and ``scan_to_points``.

Each check runs the student's function on one small case and, when the answer is wrong, names
the likely mistake. ``wrap_angle`` is checked with known values and properties (range,
congruence modulo 2 pi, shapes, no side effects), in :mod:`~labkit.checks.robot_world.angles`.
``scan_to_points`` is checked against small hand-computed scans stored in
``labkit/data/fixtures/robot_world.json``, which also lists the points that typical wrong answers
give (heading forgotten, sin and cos swapped, ...), so that the feedback can say which one it
is; the cases and their checks are in :mod:`~labkit.checks.robot_world.scans`. Nothing here uses
the hidden solutions, and the hidden tests use other cases.

Examples
--------
>>> from labkit.checks import run_checks
>>> def wrap_angle(angle):
...     return angle
>>> report = run_checks(wrap_angle)
>>> report.passed
False
>>> "returns its input unchanged" in str(report)
True
"""

from labkit.checks.robot_world import angles  # noqa: F401  (registers the checks of wrap_angle)
from labkit.checks.robot_world.scans import (
    FIXTURE,
    MISTAKE_HINTS,
    ScanCase,
    load_fixture,
    scan_case,
)

__all__ = ["FIXTURE", "MISTAKE_HINTS", "ScanCase", "load_fixture", "scan_case"]
