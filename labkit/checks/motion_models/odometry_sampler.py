"""Public checks of ``sample_motion_odometry`` (notebook 03), table 5.6 of the book; bad input."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import Fn, Text
from labkit.checks.motion_models.common import (
    BACKWARD_HINT,
    FRAME_HINT,
    HALF_TURN_HINT,
    N_SAMPLES,
    ODOM_SEED_HINT,
    ODOM_TABLE_HINT,
    ODOM_WORLD_HINT,
    PI,
    SEED,
    compare_poses,
    pose_text,
)
from labkit.checks.motion_models.sampling import (
    draw_samples,
    expect_mean,
    expect_sampler_rng,
    expect_sampler_shapes,
    expect_spread,
    spreads,
)
from labkit.checks.recurring import expect_refusals, refusal


def _smo_text(pose: str, prev: Any, now: Any, alphas: tuple[float, ...]) -> Text:
    a = ", ".join(f"{x:g}" for x in alphas)
    return Text(
        f"poses={pose}, odom_prev={pose_text(prev)}, odom_now={pose_text(now)}, alphas=({a})"
    )


def _smo_exact(
    fn: Fn,
    particles: list[list[float]],
    prev: list[float],
    now: list[float],
    expected: list[list[float]],
    mistakes: dict[str, list[list[float]]],
    fallback: str = ODOM_TABLE_HINT,
) -> None:
    zero = (0.0,) * 4
    p = np.array(particles, dtype=np.float64)
    shown = _smo_text(pose_text(p), prev, now, zero)
    want = np.array(expected)
    args = (p, np.array(prev), np.array(now), zero, np.random.default_rng(SEED))
    got = draw_samples(fn, args, shown, len(p), want)
    compare_poses(got, want, shown, {k: np.array(c) for k, c in mistakes.items()}, fallback)


@public_check(
    "sample_motion_odometry",
    "all alphas zero, 1 m straight ahead: odom (0, 0, 0) -> (1, 0, 0) moves (0, 0, 0) to "
    "(1, 0, 0) and (2, 3, pi/2) to (2, 4, pi/2)",
)
def check_smo_straight(fn: Fn) -> None:
    """Each particle drives 1 m along its own heading."""
    _smo_exact(
        fn,
        [[0, 0, 0], [2, 3, PI / 2]],
        [0, 0, 0],
        [1, 0, 0],
        [[1, 0, 0], [2, 4, PI / 2]],
        {FRAME_HINT: [[0, 1, 0], [3, 3, PI / 2]], ODOM_WORLD_HINT: [[1, 0, 0], [3, 3, PI / 2]]},
    )


@public_check(
    "sample_motion_odometry",
    "all alphas zero, turn, drive, turn: odom (0, 0, 0) -> (0, 1, pi/2) is rot1 = pi/2, "
    "trans = 1, rot2 = 0; it moves (0, 0, 0) to (0, 1, pi/2) and (5, 5, 3pi/4) to "
    "(5 - sqrt(1/2), 5 - sqrt(1/2), -3pi/4)",
)
def check_smo_turn(fn: Fn) -> None:
    """The particle facing 3pi/4 turns to 5pi/4 (wrapped: -3pi/4) and drives 1 m that way."""
    h = math.sqrt(0.5)
    _smo_exact(
        fn,
        [[0, 0, 0], [5, 5, 3 * PI / 4]],
        [0, 0, 0],
        [0, 1, PI / 2],
        [[0, 1, PI / 2], [5 - h, 5 - h, -3 * PI / 4]],
        {
            ODOM_SEED_HINT: [[1, 0, PI / 2], [5 - h, 5 + h, -3 * PI / 4]],
            FRAME_HINT: [[1, 0, PI / 2], [5 - h, 5 - h, -3 * PI / 4]],
            ODOM_WORLD_HINT: [[0, 1, PI / 2], [5, 6, -3 * PI / 4]],
        },
    )


@public_check(
    "sample_motion_odometry",
    "all alphas zero, the odometry frame turned: odom (1, 1, pi/2) -> (1, 2, pi/2) is 1 m "
    "straight ahead; it moves (0, 0, 0) to (1, 0, 0) and (5, 5, -pi) to (4, 5, -pi)",
)
def check_smo_turned_frame(fn: Fn) -> None:
    """The motion is relative to the odometry heading, not the odometry frame's axes."""
    _smo_exact(
        fn,
        [[0, 0, 0], [5, 5, -PI]],
        [1, 1, PI / 2],
        [1, 2, PI / 2],
        [[1, 0, 0], [4, 5, -PI]],
        {ODOM_WORLD_HINT: [[0, 1, 0], [5, 6, -PI]]},
    )


@public_check(
    "sample_motion_odometry",
    "all alphas zero, reversing: odom (2, 0, 0) -> (1.5, 0, 0) moves (0, 0, 0) to (-0.5, 0, 0) "
    "and (1, 1, pi/2) to (1, 0.5, pi/2)",
)
def check_smo_backward(fn: Fn) -> None:
    """A step behind the heading drives backwards."""
    _smo_exact(
        fn,
        [[0, 0, 0], [1, 1, PI / 2]],
        [2, 0, 0],
        [1.5, 0, 0],
        [[-0.5, 0, 0], [1, 0.5, PI / 2]],
        {BACKWARD_HINT: [[0.5, 0, 0], [1, 1.5, PI / 2]]},
    )


@public_check(
    "sample_motion_odometry",
    "reversing is not a half turn: backing 0.5 m with only alpha1 = 0.2 (rotation noise from "
    "rotation) gives no noise at all",
)
def check_smo_reverse_no_rotation_noise(fn: Fn) -> None:
    """rot1 = rot2 = 0 for a straight reverse, so alpha1 (times rot^2) adds nothing."""
    alphas = (0.2, 0.0, 0.0, 0.0)
    shown = _smo_text(f"{N_SAMPLES} particles at (0, 0, 0)", [2, 0, 0], [1.5, 0, 0], alphas)
    args = (
        np.zeros((N_SAMPLES, 3)),
        np.array([2.0, 0, 0]),
        np.array([1.5, 0, 0]),
        alphas,
        np.random.default_rng(SEED + 40),
    )
    got = draw_samples(fn, args, shown, N_SAMPLES)
    s = spreads(got, np.array([-0.5, 0.0, 0.0]))
    if np.any(s > 1e-6):
        raise Mismatch(
            shown,
            Text("every particle at (-0.5, 0, 0)"),
            Text(f"std x {s[0]:.3g}, y {s[1]:.3g}, theta {s[2]:.3g}"),
            HALF_TURN_HINT,
        )


@public_check(
    "sample_motion_odometry",
    "(N, 3) particles in, (N, 3) out; one pose (3,) in, (3,) out; the inputs are not modified",
)
def check_smo_shapes(fn: Fn) -> None:
    """Shapes and side effects (alphas zero for the one-pose value: (1, 2, 0) -> (2, 2, 0))."""
    zero = (0.0,) * 4
    expect_sampler_shapes(
        fn,
        lambda p: (
            p,
            np.array([0.0, 0, 0]),
            np.array([1.0, 0, 0]),
            zero,
            np.random.default_rng(SEED),
        ),
        "poses={poses}, odom_prev=(0, 0, 0), odom_now=(1, 0, 0), alphas=(0, 0, 0, 0)",
        np.array([2.0, 2.0, 0.0]),
    )


@public_check(
    "sample_motion_odometry",
    "randomness comes from rng only: the same seed gives the same samples, two calls with one "
    "rng differ, each particle draws its own noise",
)
def check_smo_rng(fn: Fn) -> None:
    """The generator is used, and only it."""
    alphas = (0.2, 0.2, 0.2, 0.2)
    prev, now = np.array([0.0, 0, 0]), np.array([0.3, 0.1, 0.2])
    expect_sampler_rng(
        fn,
        lambda n, rng: (np.zeros((n, 3)), prev, now, alphas, rng),
        _smo_text("50 particles at (0, 0, 0)", prev, now, alphas),
    )


# One alpha = 0.01 at a time, particles at the origin: (alpha index, odom_now from (0, 0, 0),
# {component: std}, components without noise, noiseless end pose)
SMO_ALPHA_CASES = [
    # a right turn step first (rot1 = -pi/2): squares, so the same spread as to the left
    (0, (0.0, -1.0, -PI / 2), {2: 0.05 * PI}, (), (0.0, -1.0, -PI / 2)),
    # left turn step (rot1 = pi/2, trans = 1, rot2 = 0): rot1_hat = pi/2 + N(0, alpha1 rot1^2),
    # std 0.1 pi/2; rot2 gets no noise, so the heading's std is 0.1 pi/2
    (0, (0.0, 1.0, PI / 2), {2: 0.05 * PI}, (), (0.0, 1.0, PI / 2)),
    # 1 m straight: rot1_hat, rot2_hat ~ N(0, alpha2 trans^2) each: heading std 0.1 sqrt(2);
    # y = sin(rot1_hat), std about 0.1 (0.0995)
    (1, (1.0, 0.0, 0.0), {1: 0.0995, 2: 0.1 * math.sqrt(2)}, (), (1.0, 0.0, 0.0)),
    # 1 m straight: trans_hat = 1 + N(0, alpha3 trans^2): x std 0.1, y and heading exact
    (2, (1.0, 0.0, 0.0), {0: 0.1}, (1, 2), (1.0, 0.0, 0.0)),
    # left turn step: trans_hat = 1 + N(0, alpha4 (rot1^2 + rot2^2)): y = trans_hat, std
    # 0.1 pi/2, the heading exact
    (3, (0.0, 1.0, PI / 2), {1: 0.05 * PI}, (2,), (0.0, 1.0, PI / 2)),
    # the same step to the right
    (3, (0.0, -1.0, -PI / 2), {1: 0.05 * PI}, (2,), (0.0, -1.0, -PI / 2)),
]


@public_check(
    "sample_motion_odometry",
    "each alpha puts its noise where table 5.6 does, for left and right turns (one alpha = 0.01 "
    "at a time, 4000 samples, spreads within 10 %)",
)
def check_smo_each_alpha(fn: Fn) -> None:
    """Each alpha alone, where table 5.6 puts its noise.

    alpha1: rotation from rotation, alpha2: rotation from translation, alpha3: translation from
    translation, alpha4: translation from rotation.
    """
    prev = np.zeros(3)
    for k, (i, now, stds, exact, centre) in enumerate(SMO_ALPHA_CASES):
        alphas = tuple(0.01 if j == i else 0.0 for j in range(4))
        shown = _smo_text(f"{N_SAMPLES} particles at (0, 0, 0)", prev, now, alphas)
        args = (
            np.zeros((N_SAMPLES, 3)),
            prev.copy(),
            np.array(now),
            alphas,
            np.random.default_rng(SEED + 50 + k),
        )
        got = draw_samples(fn, args, shown, N_SAMPLES)
        expect_spread(shown, got, np.array(centre), stds, exact, f"only alpha{i + 1} > 0")


@public_check(
    "sample_motion_odometry",
    "the mean of 4000 samples (small alphas) is the noiseless pose: odom (0, 0, 0) -> "
    "(0, 1, pi/2) moves (1, 2, 0) to (1, 3, pi/2), within 0.005",
)
def check_smo_mean(fn: Fn) -> None:
    """Zero-mean noise: the samples are centred on the noiseless motion."""
    alphas = (5e-4,) * 4
    prev, now = np.zeros(3), np.array([0.0, 1.0, PI / 2])
    shown = _smo_text(f"{N_SAMPLES} particles at (1, 2, 0)", prev, now, alphas)
    args = (
        np.tile([1.0, 2.0, 0.0], (N_SAMPLES, 1)),
        prev,
        now,
        alphas,
        np.random.default_rng(SEED + 60),
    )
    got = draw_samples(fn, args, shown, N_SAMPLES)
    # the bearing's std is about 0.04 rad: the mean's standard error 7e-4, its bias
    # trans (1 - cos) ~ 9e-4 m
    expect_mean(shown, got, np.array([1.0, 3.0, PI / 2]), 0.005)


SMO_RAISES = (
    "ValueError naming the argument: an empty particle set, a pose that is not finite or of the "
    "wrong shape, alphas that are not four numbers >= 0"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "sample_motion_odometry",
    "bad input raises ValueError naming the argument: no particles ([]), poses of shape (2, 4), "
    "a particle with -inf, odom_prev of shape (4,), odom_now with inf, five alphas, a negative "
    "alpha3",
)
def check_smo_bad_input(fn: Fn) -> None:
    """The errors of the docstring; the message names the argument."""
    good = {
        "poses": np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 2.0]]),
        "odom_prev": np.array([1.0, -2.0, 0.1]),
        "odom_now": np.array([1.3, -1.9, 0.4]),
        "alphas": (0.05, 0.02, 0.03, 0.01),
        "rng": np.random.default_rng(SEED),
    }
    calls = [
        refusal("poses", good, poses=np.array([])),
        refusal("poses", good, poses=np.zeros((2, 4))),
        refusal("poses", good, poses=np.array([[0.0, -math.inf, 0.0], [1.0, 1.0, 1.0]])),
        refusal("odom_prev", good, odom_prev=np.array([1.0, -2.0, 0.1, 0.0])),
        refusal("odom_now", good, odom_now=np.array([1.3, math.inf, 0.4])),
        refusal("alphas", good, alphas=(0.05, 0.02, 0.03, 0.01, 0.01)),
        refusal("alphas", good, alphas=(0.05, 0.02, -0.03, 0.01)),
    ]
    expect_refusals(fn, calls, SMO_RAISES)
