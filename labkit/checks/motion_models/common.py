"""Constants, hints and pose helpers that the checks of every exercise of notebook 03 share."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.angles import normalize_angle
from labkit.checks.core import Mismatch
from labkit.checks.helpers import FloatArray, Fn, Text, angle_text, returned_none

PI = math.pi
R = 2.0 / PI
"""Radius (m) of the arc driven at 1 m/s and pi/2 rad/s: v / omega."""
SQRT2 = math.sqrt(2.0)
ATOL = 1e-9
"""Tolerance of the deterministic comparisons, metres or radians."""
N_SAMPLES = 4000
"""Particles per statistical check."""
SEED = 20_544
"""Seed of the generators the statistical checks pass (fixed: same feedback every run)."""
REL_TOL = 0.1
"""Relative tolerance on a sample standard deviation: 10 %, about 9 standard errors at 4000
samples (the standard error of a sample std is about std / sqrt(2 n), 1.1 % here)."""
EXACT = 1e-9
"""A spread below this (m or rad) counts as no noise at all."""


# ------------------------------------------------------------------------------------- hints
FRAME_HINT = (
    "x and y are mixed up: in ROS frames theta is measured counter-clockwise from the x axis, so "
    "driving a distance d moves x by d cos(theta) and y by d sin(theta). (The seed report's "
    "equations 2-3, x += d sin(theta), y += d cos(theta), make this mistake; its code does not.)"
)
OMEGA0_HINT = (
    "omega = 0 (driving straight) gave nan, inf or a ZeroDivisionError: the arc formula divides "
    "by omega. When "
    "|omega| is tiny (say below 1e-9 rad/s), use the straight line x + v dt cos(theta), "
    "y + v dt sin(theta) instead"
)
TINY_OMEGA_HINT = (
    "for an angular rate of almost zero the arc formula (v / omega) (sin(theta + omega dt) - "
    "sin(theta)) subtracts two nearly equal sines and multiplies the rounding error by a huge "
    "v / omega: treat |omega| below a small threshold (say 1e-9 rad/s) as driving straight, not "
    "only omega == 0"
)
ARC_HINT = (
    "the exact arc (Probabilistic Robotics eq. 5.9): x' = x - (v/omega) sin(theta) + (v/omega) "
    "sin(theta + omega dt), y' = y + (v/omega) cos(theta) - (v/omega) cos(theta + omega dt), "
    "theta' = theta + omega dt"
)
ARC_SWAP_HINT = (
    "sin and cos are swapped in the arc formula: x' = x - (v/omega) sin(theta) + (v/omega) "
    "sin(theta + omega dt) uses sines, y' = y + (v/omega) cos(theta) - (v/omega) cos(theta + "
    "omega dt) cosines"
)
EULER_HINT = (
    "this is one straight Euler step along the start heading; the model drives the exact arc "
    "of the circle (Probabilistic Robotics eq. 5.9), which curves towards the turn"
)
WRAP_HINT = (
    "the heading is not wrapped: return theta in [-pi, pi), e.g. with your wrap_angle of "
    "notebook 00 (np.mod(theta + pi, 2 pi) - pi)"
)
DEGREES_HINT = (
    "angles are in radians, not degrees: a full turn is 2 pi, not 360 (no np.degrees, no 180 or "
    "360 anywhere)"
)
BACKWARD_HINT = (
    "a negative velocity (or a step behind the heading) must drive backwards, and a negative "
    "angular rate turn clockwise: yours went the other way. Keep the sign: the seed lab's "
    "dist = abs(sqrt(dx^2 + dy^2)) lost it"
)
ONE_POSE_HINT = (
    "one pose of shape (3,) must work as well as (N, 3): index the columns with poses[..., 0], "
    "poses[..., 1], poses[..., 2] (or reshape to (-1, 3) and back)"
)
IN_PLACE_HINT = (
    "do not change the caller's arrays in place (poses[:, 0] += ..., out=poses): compute new "
    "arrays, or work on a copy (np.array(poses, dtype=float) copies, np.asarray does not)"
)
NEG_STD_HINT = (
    "a backward or clockwise motion gave a negative standard deviation: the noise variances of "
    "the tables are built from squares (alpha1 v^2 + alpha2 omega^2), which are never negative; "
    "the seed lab's normal_distribution(0, dang * 0.2) broke for every right turn"
)
NAN_STD_HINT = (
    "your samples contain nan: a square root of a negative number? The variances are alpha "
    "times squares (v^2, omega^2, rot1^2, trans^2, rot2^2), never alpha times v"
)
STD_VS_VAR_HINT = (
    "the spread is about the square of what it should be: alpha1 v^2 + alpha2 omega^2 (and the "
    "like) are variances; the standard deviation is their square root, e.g. "
    "rng.normal(0.0, np.sqrt(variance))"
)
NOT_RNG_HINT = (
    "your function does not draw from the rng it is given (its state did not change): use "
    "rng.normal(...) or rng.standard_normal(...), not np.random.normal (the global generator) "
    "nor a generator made inside the function"
)
GLOBAL_HINT = (
    "the same seed gave different samples: the noise does not come from rng alone. Use "
    "rng.normal(...) or rng.standard_normal(...), never np.random.* (the global generator)"
)
RECREATED_HINT = (
    "two calls with the same rng gave identical samples: every step draws the same noise, like "
    "the seed lab's generator re-created in every call. Draw from the rng you are given; do not "
    "create a generator inside the function"
)
SHARED_NOISE_HINT = (
    "all particles got the same noise: draw one noise value per particle (arrays of shape "
    "(N,), e.g. rng.normal(0.0, std, size=N)), not one number for them all"
)
ZERO_MEAN_HINT = (
    "the samples are not centred on the noiseless motion: the noise must have zero mean "
    "(rng.normal(0.0, std), not rng.random() or rng.uniform(0, std))"
)
ODOM_WORLD_HINT = (
    "the odometry step is measured in the odometry frame: a particle with another heading must "
    "make the same motion relative to its own heading. Decompose the step into rot1, trans, "
    "rot2 (table 5.6) and apply them from the particle's pose, instead of adding dx, dy"
)
ODOM_SEED_HINT = (
    "the particle drove along its heading and then turned: first turn by rot1 = atan2(y' - y, "
    "x' - x) - theta (the bearing of the odometry step), then drive trans, then turn by rot2"
)
ODOM_TABLE_HINT = (
    "rot1 = atan2(y' - y, x' - x) - theta, trans = sqrt((x' - x)^2 + (y' - y)^2), rot2 = "
    "theta' - theta - rot1 (odometry poses), then x + trans cos(theta_p + rot1), y + trans "
    "sin(theta_p + rot1), theta_p + rot1 + rot2 from each particle (theta_p its heading)"
)
HALF_TURN_HINT = (
    "a robot that reversed in a straight line got rotation noise: table 5.6 as printed turns by "
    "rot1 = pi, drives forwards and turns back by rot2 = -pi, so alpha1 adds alpha1 pi^2 of "
    "heading variance to a robot that never turned. Detect reversing (the step's component "
    "along the heading is negative): use trans = -sqrt(...) and the bearing of the reversed "
    "step, so that rot1 and rot2 stay small"
)


# ------------------------------------------------------------------------------------ helpers
def angle_shown(v: float) -> str:
    """``v`` as a multiple of pi when it is one (``-pi/2``, ``3pi/4``), else as a number."""
    return angle_text(v, (1, 2, 3, 4, 6, 8))


def pose_text(p: Any) -> str:
    """One pose ``(x, y, theta)`` or a list of them, headings as multiples of pi where exact."""
    rows = np.asarray(p, dtype=np.float64).reshape(-1, 3)
    text = [f"({r[0]:g}, {r[1]:g}, {angle_shown(float(r[2]))})" for r in rows]
    return text[0] if np.ndim(p) == 1 else "[" + ", ".join(text) + "]"


def call_model(fn: Fn, args: tuple[Any, ...], shown: Text, expected: Any) -> Any:
    """``fn(*args)``, turning the typical crashes of this notebook into hints."""
    try:
        got = fn(*args)
    except IndexError as exc:
        if np.ndim(args[0]) == 1:
            raise Mismatch(shown, expected, Text(f"IndexError: {exc}"), ONE_POSE_HINT) from None
        raise
    except ZeroDivisionError as exc:
        raise Mismatch(shown, expected, Text(f"ZeroDivisionError: {exc}"), OMEGA0_HINT) from None
    except ValueError as exc:
        if "scale" in str(exc):
            raise Mismatch(shown, expected, Text(f"ValueError: {exc}"), NEG_STD_HINT) from None
        raise
    returned_none(got, shown, expected)
    return got


def as_poses(got: Any, shape: tuple[int, ...], shown: Text, expected: Any) -> FloatArray:
    """The returned poses as float64 of ``shape``, or a Mismatch naming what is wrong."""
    try:
        arr = np.asarray(got, dtype=np.float64)
    except (TypeError, ValueError):
        raise Mismatch(shown, expected, got, "return a numpy array of floats") from None
    if arr.shape != shape:
        if shape == (3,):
            hint = (
                f"one pose of shape (3,) in gives one pose of shape (3,) out, not {arr.shape}: "
                "keep the input's shape (no np.atleast_2d without reshaping back)"
            )
        elif arr.shape == shape[::-1]:
            hint = f"one row per pose: shape {shape}, not {arr.shape} (transposed?)"
        else:
            hint = f"return one (x, y, theta) row per pose: shape {shape}, not {arr.shape}"
        raise Mismatch(shown, expected, got, hint)
    return arr


def same_pose(a: FloatArray, b: FloatArray, atol: float = ATOL) -> bool:
    """Poses equal: positions within ``atol``, headings within ``atol`` modulo 2 pi."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        return False
    pos = np.abs(a[..., :2] - b[..., :2])
    turn = np.abs(normalize_angle(a[..., 2] - b[..., 2]))
    return bool(np.all(pos <= atol) and np.all(turn <= atol))


def headings_wrapped(a: FloatArray) -> bool:
    """Whether every heading (the last column) lies in [-pi, pi)."""
    th = a[..., 2]
    return bool(np.all((th >= -PI) & (th < PI)))


def compare_poses(
    got: FloatArray,
    expected: FloatArray,
    shown: Text,
    mistakes: dict[str, FloatArray] | None = None,
    fallback: str = "",
    atol: float = ATOL,
) -> None:
    """Raise a Mismatch naming the likely mistake unless ``got`` equals ``expected``.

    Equal means within ``atol``, with headings wrapped to [-pi, pi); ``mistakes`` maps a hint to
    the poses of the mistake it names, ``fallback`` is the hint when none matches.
    """
    if not np.all(np.isfinite(got)):
        raise Mismatch(shown, expected, got, fallback or "your poses contain nan or inf")
    if same_pose(got, expected, atol):
        if not headings_wrapped(got):
            raise Mismatch(shown, expected, got, WRAP_HINT)
        if np.allclose(got, expected, rtol=0, atol=atol):
            return
    for hint, candidate in (mistakes or {}).items():
        if same_pose(got, candidate, 1e-6):
            raise Mismatch(shown, expected, got, hint)
    th = got[..., 2]
    if np.any(np.abs(th) > 2 * PI + 0.1) and np.allclose(
        got[..., :2], expected[..., :2], rtol=0, atol=atol
    ):
        raise Mismatch(shown, expected, got, DEGREES_HINT)
    raise Mismatch(shown, expected, got, fallback)
