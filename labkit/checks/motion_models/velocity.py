"""Public checks of ``velocity_motion`` (notebook 03): straight, arcs, wrapping, bad input."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import public_check
from labkit.checks.helpers import FloatArray, Fn, Text
from labkit.checks.motion_models.common import (
    ARC_HINT,
    ARC_SWAP_HINT,
    BACKWARD_HINT,
    DEGREES_HINT,
    EULER_HINT,
    FRAME_HINT,
    IN_PLACE_HINT,
    OMEGA0_HINT,
    PI,
    TINY_OMEGA_HINT,
    WRAP_HINT,
    R,
    angle_shown,
    as_poses,
    call_model,
    compare_poses,
    pose_text,
    same_pose,
)
from labkit.checks.recurring import expect_refusals, expect_unchanged, refusal


def _vm(fn: Fn, pose: list[Any], v: float, omega: float, dt: float, expected: FloatArray, **kw):
    shown = Text(f"poses={pose_text(pose)}, v={v:g}, omega={angle_shown(omega)}, dt={dt:g}")
    poses = np.array(pose, dtype=np.float64)
    got = as_poses(
        call_model(fn, (poses, v, omega, dt), shown, expected), poses.shape, shown, expected
    )
    compare_poses(got, expected, shown, **kw)


@public_check(
    "velocity_motion",
    "driving straight (omega = 0): 0.5 m/s for 2 s moves (1, 2, 0) to (2, 2, 0) and (1, 2, pi/2) "
    "to (1, 3, pi/2)",
)
def check_straight(fn: Fn) -> None:
    """Facing +x the robot moves along x; facing +y, along y."""
    # x + v dt cos(theta), y + v dt sin(theta): v dt = 1 m
    _vm(
        fn,
        [1.0, 2.0, 0.0],
        0.5,
        0.0,
        2.0,
        np.array([2.0, 2.0, 0.0]),
        mistakes={FRAME_HINT: np.array([1.0, 3.0, 0.0])},
        fallback=OMEGA0_HINT,
    )
    _vm(
        fn,
        [1.0, 2.0, PI / 2],
        0.5,
        0.0,
        2.0,
        np.array([1.0, 3.0, PI / 2]),
        mistakes={FRAME_HINT: np.array([2.0, 2.0, PI / 2])},
        fallback=OMEGA0_HINT,
    )


@public_check(
    "velocity_motion",
    "a quarter circle: 1 m/s at pi/2 rad/s for 1 s from (1, -1, pi/2) ends at (1 - 2/pi, "
    "-1 + 2/pi, pi)",
)
def check_quarter_circle(fn: Fn) -> None:
    """Radius R = v / omega = 2/pi; the centre is to the left, at (1 - R, -1)."""
    # facing +y, the robot is at centre + (R, 0); a quarter turn left brings it to
    # centre + (0, R) = (1 - R, -1 + R), facing -x: theta = pi, wrapped to -pi.
    expected = np.array([1.0 - R, -1.0 + R, -PI])
    mistakes = {
        ARC_SWAP_HINT: np.array([1.0 + R, -1.0 - R, PI]),  # cos in x, sin in y
        EULER_HINT: np.array([1.0, 0.0, PI]),  # 1 m straight along +y
    }
    # a heading of pi is checked modulo 2 pi here; the wrap check below asks for [-pi, pi)
    shown = Text("poses=(1, -1, pi/2), v=1, omega=pi/2, dt=1")
    poses = np.array([1.0, -1.0, PI / 2])
    got = as_poses(
        call_model(fn, (poses, 1.0, PI / 2, 1.0), shown, expected), (3,), shown, expected
    )
    if same_pose(got, expected):
        return
    compare_poses(got, expected, shown, mistakes=mistakes, fallback=ARC_HINT)


@public_check(
    "velocity_motion",
    "headings are wrapped to [-pi, pi): turning 1 rad/s for 1 s from theta = 3 gives 4 - 2 pi, "
    "from -3 backwards -4 + 2 pi, and 10 rad/s for 1 s from 0 gives 10 - 4 pi",
)
def check_wrapped(fn: Fn) -> None:
    """Turning on the spot (v = 0) across pi, in both directions, and over several turns."""
    for theta, omega, want in [
        (3.0, 1.0, 4.0 - 2 * PI),
        (-3.0, -1.0, -4.0 + 2 * PI),
        (0.0, 10.0, 10.0 - 4 * PI),
    ]:
        expected = np.array([0.0, 0.0, want])
        _vm(
            fn,
            [0.0, 0.0, theta],
            0.0,
            omega,
            1.0,
            expected,
            mistakes={DEGREES_HINT: np.array([0.0, 0.0, math.degrees(want)])},
            fallback=WRAP_HINT,
        )


@public_check(
    "velocity_motion",
    "backward motion: -0.5 m/s for 2 s moves (1, 2, 0) to (0, 2, 0); -1 m/s at pi/2 rad/s for "
    "1 s from the origin ends at (-2/pi, -2/pi, pi/2)",
)
def check_backward(fn: Fn) -> None:
    """A negative velocity drives backwards, straight or along an arc."""
    _vm(
        fn,
        [1.0, 2.0, 0.0],
        -0.5,
        0.0,
        2.0,
        np.array([0.0, 2.0, 0.0]),
        mistakes={BACKWARD_HINT: np.array([2.0, 2.0, 0.0])},
        fallback=OMEGA0_HINT,
    )
    # v / omega = -R: x' = -R sin(pi/2) = -R, y' = -R (1 - cos(pi/2)) = -R
    _vm(
        fn,
        [0.0, 0.0, 0.0],
        -1.0,
        PI / 2,
        1.0,
        np.array([-R, -R, PI / 2]),
        mistakes={BACKWARD_HINT: np.array([R, R, PI / 2])},
        fallback=ARC_HINT,
    )


@public_check(
    "velocity_motion",
    "an angular rate of almost zero (1e-12 rad/s) drives the straight line, to 1e-7 m",
)
def check_tiny_omega(fn: Fn) -> None:
    """The arc formula loses all precision as omega -> 0; the straight line does not."""
    for omega in (1e-12, -1e-12):
        # 1 m/s for 2 s from (1, 2, 0.5): 2 m along the heading 0.5 rad (the arc's sagitta,
        # v dt^2 omega / 8 ~ 5e-13 m, is far below the tolerance)
        expected = np.array([1.0 + 2 * math.cos(0.5), 2.0 + 2 * math.sin(0.5), 0.5 + 2 * omega])
        _vm(fn, [1.0, 2.0, 0.5], 1.0, omega, 2.0, expected, fallback=TINY_OMEGA_HINT, atol=1e-7)


@public_check(
    "velocity_motion",
    "N poses (N, 3) in, N poses (N, 3) out, each moved from its own heading",
)
def check_many_poses(fn: Fn) -> None:
    """Three poses facing +x, +y and -x drive 1 m straight ahead."""
    poses = [[0.0, 0.0, 0.0], [1.0, 2.0, PI / 2], [-1.0, 0.0, -PI]]
    expected = np.array([[1.0, 0.0, 0.0], [1.0, 3.0, PI / 2], [-2.0, 0.0, -PI]])
    swapped = np.array([[0.0, 1.0, 0.0], [2.0, 2.0, PI / 2], [-1.0, -1.0, -PI]])
    _vm(fn, poses, 1.0, 0.0, 1.0, expected, mistakes={FRAME_HINT: swapped}, fallback=OMEGA0_HINT)


@public_check("velocity_motion", "the input poses are not modified in place")
def check_vm_no_side_effect(fn: Fn) -> None:
    """The caller's array holds the same values after the call."""
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    before = poses.copy()
    fn(poses, 1.0, 0.5, 1.0)
    expect_unchanged(
        before, poses, before, "the input", got=f"it became {poses}", hint=IN_PLACE_HINT
    )


VM_RAISES = (
    "ValueError if poses does not have shape (3,) or (N, 3), or anything is not finite, or dt < 0"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "velocity_motion",
    "bad input raises ValueError: poses of shape (2, 4), a pose with inf, v = inf, omega = nan, "
    "dt = -0.1",
)
def check_vm_bad_input(fn: Fn) -> None:
    """A wrong shape, non-finite numbers, a negative duration (any message will do)."""
    good = {
        "poses": np.array([[1.0, -0.5, 0.2], [0.0, 2.0, -1.0]]),
        "v": 0.3,
        "omega": 0.2,
        "dt": 0.5,
    }
    calls = [
        refusal("", good, poses=np.zeros((2, 4))),
        refusal("", good, poses=np.array([1.0, -math.inf, 0.2])),
        refusal("", good, v=math.inf),
        refusal("", good, omega=math.nan),
        refusal("", good, dt=-0.1),
    ]
    expect_refusals(fn, calls, VM_RAISES)
