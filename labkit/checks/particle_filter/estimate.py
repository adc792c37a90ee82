"""Public checks of ``estimate_pose`` (notebook 04): weighted means and a circular mean of yaw.

The fixed cases are :data:`POSE_CASES`; their poses are stored in the derived fixture.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.angles import normalize_angle
from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text
from labkit.checks.particle_filter.common import PI, as_floats, expect_shape, quiet, stored
from labkit.checks.recurring import expect_refusals, expect_unchanged, refusal

_THREE = np.array([[0.0, 0.0, 0.1], [2.0, 0.0, 0.1], [0.0, 4.0, 0.1]])
POSE_CASES = {
    "weighted": (_THREE, np.array([0.5, 0.25, 0.25])),
    "not_normalised": (_THREE, np.array([2.0, 1.0, 1.0])),
    "across_pi": (np.array([[1.0, 1.0, PI - 0.1], [1.0, 1.0, -PI + 0.1]]), np.array([0.6, 0.4])),
    "yaws": (
        np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5], [0.0, 0.0, -0.3], [0.0, 0.0, 2.9]]),
        np.array([0.4, 0.3, 0.2, 0.1]),
    ),
}
"""(particles, weights) of ``estimate_pose``'s checks, by case. Stored for each: the pose, and
the ``mistakes``: the unweighted mean position, the weights not divided by their sum, the
arithmetic mean of the yaws."""


def _pose_call(fn: Fn, particles: FloatArray, w: FloatArray) -> tuple[FloatArray, Any, Text]:
    with np.printoptions(precision=4, suppress=True):
        rows = np.array2string(particles, separator=", ").replace("\n", "")
    shown = Text(f"particles={rows}, weights={w.tolist()}")
    expected = Text("a pose (x, y, yaw), shape (3,)")
    got = quiet(fn, particles.copy(), w.copy())
    arr = as_floats(got, shown, expected, "a float array (x, y, yaw), shape (3,)")
    if arr.shape == (2,):
        raise Mismatch(
            shown,
            expected,
            got,
            "your estimate has no yaw (the seed lab never estimated it): return (x, y, yaw), "
            "with the circular mean of the yaws",
        )
    expect_shape(arr, (3,), shown, expected, got, "one pose (x, y, yaw)")
    return arr, got, shown


def _compare_pose(fn: Fn, name: str) -> None:
    particles, w = POSE_CASES[name]
    case = stored("estimate_pose", name, particles=particles, weights=w)
    want, mistakes = stored_floats(case["pose"]), case["mistakes"]
    g, got, shown = _pose_call(fn, particles, w)
    if not np.allclose(g[:2], want[:2], rtol=0, atol=1e-9):
        if np.allclose(g[:2], stored_floats(mistakes["unweighted"]), rtol=0, atol=1e-9):
            hint = (
                "you average the particles without their weights (as the seed lab did): "
                "x = sum(w * x) / sum(w), likewise y"
            )
        elif np.allclose(g[:2], stored_floats(mistakes["not_normalised"]), rtol=0, atol=1e-9):
            hint = "these weights do not sum to 1: divide by their sum, x = sum(w * x) / sum(w)"
        else:
            hint = "x and y are the weighted means sum(w * x) / sum(w), sum(w * y) / sum(w)"
        raise Mismatch(shown, want, got, hint)
    if not abs(float(normalize_angle(g[2] - want[2]))) <= 1e-9:
        if abs(g[2] - mistakes["arithmetic_yaw"]) <= 1e-9:
            hint = (
                "an arithmetic mean of yaws fails across +-pi (3.1 and -3.1 average to 0, "
                "pointing the opposite way): use the circular mean atan2(sum(w sin(yaw)), "
                "sum(w cos(yaw)))"
            )
        elif abs(g[2]) <= 1e-12:
            hint = (
                "your yaw is 0: estimate it (the seed lab never did), with the circular mean "
                "atan2(sum(w sin(yaw)), sum(w cos(yaw)))"
            )
        else:
            hint = "the yaw is the circular mean atan2(sum(w sin(yaw)), sum(w cos(yaw)))"
        raise Mismatch(shown, want, got, hint)


@public_check(
    "estimate_pose", "x and y are the weighted means of the particles' (weights normalised or not)"
)
def check_pose_weighted(fn: Fn) -> None:
    """Three particles, weights 0.5, 0.25, 0.25: (0.5, 1.0, 0.1)."""
    _compare_pose(fn, "weighted")
    _compare_pose(fn, "not_normalised")  # the same pose


@public_check(
    "estimate_pose",
    "the yaw is a circular mean: yaws 3.04 and -3.04 average to about 3.12, not to 0",
)
def check_pose_circular(fn: Fn) -> None:
    """Yaws on both sides of +-pi, and an ordinary case."""
    _compare_pose(fn, "across_pi")
    _compare_pose(fn, "yaws")


@public_check("estimate_pose", "returns (x, y, yaw) with yaw in [-pi, pi); inputs unchanged")
def check_pose_inputs(fn: Fn) -> None:
    """Yaws near +-pi; the particles and the weights are not modified."""
    particles = np.array([[0.5, -1.0, 3.0], [0.7, -1.2, -3.0], [0.6, -0.8, 2.8]])
    w = np.array([0.2, 0.7, 0.1])
    p_in, w_in = particles.copy(), w.copy()
    g, got, shown = _pose_call(fn, particles, w)
    if not -PI <= g[2] < PI:
        raise Mismatch(shown, Text("yaw in [-pi, pi)"), got, "wrap the yaw to [-pi, pi)")
    quiet(fn, p_in, w_in)
    expect_unchanged(particles, p_in, shown, "particles")
    expect_unchanged(w, w_in, shown, "weights")


POSE_RAISES = (
    "ValueError on an empty or malformed particle set, weights of another length, or invalid "
    "weights (empty, non-finite, negative, all zero)"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "estimate_pose",
    "bad input raises ValueError: no particles ([]), particles of shape (2, 4), a particle with "
    "inf, 3 weights for 2 particles, a negative weight, weights all zero",
)
def check_pose_bad_input(fn: Fn) -> None:
    """The errors of the docstring (any message will do)."""
    good = {
        "particles": np.array([[0.0, 1.0, 0.5], [0.2, 1.1, 0.4]]),
        "weights": np.array([0.7, 0.3]),
    }
    calls = [
        refusal("", good, particles=np.array([]), weights=np.array([])),
        refusal("", good, particles=np.zeros((2, 4))),
        refusal("", good, particles=np.array([[0.0, 1.0, math.inf], [0.2, 1.1, 0.4]])),
        refusal("", good, weights=np.full(3, 1 / 3)),
        refusal("", good, weights=np.array([1.2, -0.2])),
        refusal("", good, weights=np.zeros(2)),
    ]
    expect_refusals(fn, calls, POSE_RAISES, ignore=RuntimeWarning)
