"""Public checks of ``sample_motion_velocity`` (notebook 03), table 5.3 of the book; bad input."""

from __future__ import annotations

import math

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import Fn, Text
from labkit.checks.motion_models.common import (
    ARC_HINT,
    ARC_SWAP_HINT,
    BACKWARD_HINT,
    EULER_HINT,
    FRAME_HINT,
    N_SAMPLES,
    OMEGA0_HINT,
    PI,
    SEED,
    SQRT2,
    WRAP_HINT,
    ZERO_MEAN_HINT,
    R,
    angle_shown,
    compare_poses,
    pose_text,
    same_pose,
)
from labkit.checks.motion_models.sampling import (
    draw_samples,
    expect_mean,
    expect_sampler_rng,
    expect_sampler_shapes,
    expect_spread,
)
from labkit.checks.recurring import expect_refusals, refusal


def _smv_text(pose: str, v: float, omega: float, dt: float, alphas: tuple[float, ...]) -> Text:
    a = ", ".join(f"{x:g}" for x in alphas)
    return Text(f"poses={pose}, v={v:g}, omega={angle_shown(omega)}, dt={dt:g}, alphas=({a})")


@public_check(
    "sample_motion_velocity",
    "all alphas zero: exactly the noiseless motion (straight: (0, 0, 0) -> (1, 0, 0); a quarter "
    "circle: (0, 0, pi/4) -> (0, 2 sqrt(2)/pi, 3pi/4))",
)
def check_smv_noiseless(fn: Fn) -> None:
    """Without noise, the sampler is the velocity motion model."""
    zero = (0.0,) * 6
    rng = np.random.default_rng(SEED)
    for pose, v, omega, expected, mistakes in [
        ([0.0, 0.0, 0.0], 1.0, 0.0, [1.0, 0.0, 0.0], {FRAME_HINT: [0.0, 1.0, 0.0]}),
        # x' = -R sin(pi/4) + R sin(3pi/4) = 0, y' = R cos(pi/4) - R cos(3pi/4) = R sqrt(2)
        (
            [0.0, 0.0, PI / 4],
            1.0,
            PI / 2,
            [0.0, R * SQRT2, 3 * PI / 4],
            {
                ARC_SWAP_HINT: [R * SQRT2, 0.0, 3 * PI / 4],
                EULER_HINT: [SQRT2 / 2, SQRT2 / 2, 3 * PI / 4],
            },
        ),
    ]:
        n = 3
        shown = _smv_text(f"{n} particles at {pose_text(pose)}", v, omega, 1.0, zero)
        want = np.tile(expected, (n, 1))
        got = draw_samples(fn, (np.tile(pose, (n, 1)), v, omega, 1.0, zero, rng), shown, n, want)
        compare_poses(
            got,
            want,
            shown,
            {k: np.tile(c, (n, 1)) for k, c in mistakes.items()},
            fallback=OMEGA0_HINT if omega == 0 else ARC_HINT,
        )


@public_check(
    "sample_motion_velocity",
    "(N, 3) particles in, (N, 3) out; one pose (3,) in, (3,) out; the inputs are not modified",
)
def check_smv_shapes(fn: Fn) -> None:
    """Shapes and side effects (alphas zero for the one-pose value: (1, 2, 0) -> (2, 2, 0))."""
    zero = (0.0,) * 6
    expect_sampler_shapes(
        fn,
        lambda p: (p, 1.0, 0.0, 1.0, zero, np.random.default_rng(SEED)),
        "poses={poses}, v=1, omega=0, dt=1, alphas=(0, 0, 0, 0, 0, 0)",
        np.array([2.0, 2.0, 0.0]),
    )


@public_check(
    "sample_motion_velocity",
    "randomness comes from rng only: the same seed gives the same samples, two calls with one "
    "rng differ, each particle draws its own noise",
)
def check_smv_rng(fn: Fn) -> None:
    """The generator is used, and only it."""
    alphas = (0.01, 0.01, 0.01, 0.01, 0.01, 0.01)
    expect_sampler_rng(
        fn,
        lambda n, rng: (np.zeros((n, 3)), 1.0, 0.5, 1.0, alphas, rng),
        _smv_text("50 particles at (0, 0, 0)", 1.0, 0.5, 1.0, alphas),
    )


# One alpha = 0.01 at a time (std 0.1 per unit of speed), dt = 1 s, particles at the origin:
# (alpha index, v, omega, {component: std}, components without noise, noiseless end pose)
SMV_ALPHA_CASES = [
    # v_hat = 1 + N(0, alpha1 v^2): x = v_hat, std 0.1; straight, no turn
    (0, 1.0, 0.0, {0: 0.1}, (1, 2), (1.0, 0.0, 0.0)),
    # v_hat = 1 + N(0, alpha2 omega^2) along the arc of omega = 1: x = v_hat sin 1,
    # y = v_hat (1 - cos 1); the heading is exactly 1
    (
        1,
        1.0,
        1.0,
        {0: 0.1 * math.sin(1.0), 1: 0.1 * (1 - math.cos(1.0))},
        (2,),
        (math.sin(1.0), 1 - math.cos(1.0), 1.0),
    ),
    # omega_hat = N(0, alpha3 v^2): theta = omega_hat, std 0.1
    (2, 1.0, 0.0, {2: 0.1}, (), (1.0, 0.0, 0.0)),
    # omega_hat = 1 + N(0, alpha4 omega^2) with v = 0: turning on the spot, theta std 0.1
    (3, 0.0, 1.0, {2: 0.1}, (0, 1), (0.0, 0.0, 1.0)),
    # gamma_hat = N(0, alpha5 v^2): a final turn only, theta std 0.1; x = 1, y = 0 exactly
    (4, 1.0, 0.0, {2: 0.1}, (0, 1), (1.0, 0.0, 0.0)),
    # gamma_hat = N(0, alpha6 omega^2) on the arc of (1, 1): theta std 0.1, the position exact
    (5, 1.0, 1.0, {2: 0.1}, (0, 1), (math.sin(1.0), 1 - math.cos(1.0), 1.0)),
]


@public_check(
    "sample_motion_velocity",
    "each alpha puts its noise where table 5.3 does (one alpha = 0.01 at a time, 4000 samples, "
    "spreads within 10 %)",
)
def check_smv_each_alpha(fn: Fn) -> None:
    """v_hat gets alpha1, alpha2; omega_hat alpha3, alpha4; the final turn alpha5, alpha6."""
    for i, v, omega, stds, exact, centre in SMV_ALPHA_CASES:
        alphas = tuple(0.01 if j == i else 0.0 for j in range(6))
        shown = _smv_text(f"{N_SAMPLES} particles at (0, 0, 0)", v, omega, 1.0, alphas)
        rng = np.random.default_rng(SEED + i)
        got = draw_samples(
            fn, (np.zeros((N_SAMPLES, 3)), v, omega, 1.0, alphas, rng), shown, N_SAMPLES
        )
        expect_spread(shown, got, np.array(centre), stds, exact, f"only alpha{i + 1} > 0")


@public_check(
    "sample_motion_velocity",
    "noise grows with speed, backwards and clockwise too: with alpha1 = 0.01 the spread of x is "
    "0.1 m at 1 m/s, 0.2 m at 2 m/s and 0.1 m at -1 m/s; with alpha4 = 0.01 the heading's is "
    "0.1 rad at -1 rad/s",
)
def check_smv_speed(fn: Fn) -> None:
    """Standard deviations proportional to |v| and |omega|, never negative."""
    a1 = (0.01, 0.0, 0.0, 0.0, 0.0, 0.0)
    a4 = (0.0, 0.0, 0.0, 0.01, 0.0, 0.0)
    for k, (v, omega, alphas, centre, stds) in enumerate(
        [
            (-1.0, 0.0, a1, (-1.0, 0.0, 0.0), {0: 0.1}),
            (0.0, -1.0, a4, (0.0, 0.0, -1.0), {2: 0.1}),
            (1.0, 0.0, a1, (1.0, 0.0, 0.0), {0: 0.1}),
            (2.0, 0.0, a1, (2.0, 0.0, 0.0), {0: 0.2}),
        ]
    ):
        shown = _smv_text(f"{N_SAMPLES} particles at (0, 0, 0)", v, omega, 1.0, alphas)
        rng = np.random.default_rng(SEED + 10 + k)
        got = draw_samples(
            fn, (np.zeros((N_SAMPLES, 3)), v, omega, 1.0, alphas, rng), shown, N_SAMPLES
        )
        centre_ = np.array(centre)
        median = np.median(got, axis=0)
        if not same_pose(median, centre_, 0.05):
            mirrored = same_pose(median, -centre_, 0.05)
            raise Mismatch(shown, centre_, median, BACKWARD_HINT if mirrored else ZERO_MEAN_HINT)
        what = "alpha1 = 0.01" if alphas is a1 else "alpha4 = 0.01"
        expect_spread(shown, got, centre_, stds, (1,), what)


@public_check(
    "sample_motion_velocity",
    "the mean of 4000 samples (small alphas) is the noiseless pose: a quarter circle from "
    "(0, 0, pi/4) to (0, 2 sqrt(2)/pi, 3pi/4), within 0.005",
)
def check_smv_mean(fn: Fn) -> None:
    """Zero-mean noise: the samples are centred on the noiseless motion."""
    alphas = (1e-4,) * 6
    shown = _smv_text(f"{N_SAMPLES} particles at (0, 0, pi/4)", 1.0, PI / 2, 1.0, alphas)
    poses = np.tile([0.0, 0.0, PI / 4], (N_SAMPLES, 1))
    rng = np.random.default_rng(SEED + 20)
    got = draw_samples(fn, (poses, 1.0, PI / 2, 1.0, alphas, rng), shown, N_SAMPLES)
    # the position's std is about 0.02 m: its mean's standard error 3e-4 m, and the arc's
    # curvature biases it by O(std^2), 4e-4 m
    expect_mean(shown, got, np.array([0.0, R * SQRT2, 3 * PI / 4]), 0.005)


@public_check(
    "sample_motion_velocity", "sampled headings are wrapped to [-pi, pi) (a turn across pi)"
)
def check_smv_wrapped(fn: Fn) -> None:
    """Turning on the spot from theta = 3 at 0.3 rad/s, with heading noise, crosses pi."""
    alphas = (0.0, 0.0, 0.0, 0.01, 0.0, 0.0)
    shown = _smv_text(f"{N_SAMPLES} particles at (0, 0, 3)", 0.0, 0.3, 1.0, alphas)
    poses = np.tile([0.0, 0.0, 3.0], (N_SAMPLES, 1))
    got = draw_samples(
        fn, (poses, 0.0, 0.3, 1.0, alphas, np.random.default_rng(SEED + 30)), shown, N_SAMPLES
    )
    th = got[:, 2]
    if not np.all((th >= -PI) & (th < PI)):
        bad = th[(th < -PI) | (th >= PI)]
        raise Mismatch(shown, Text("headings in [-pi, pi)"), bad[:5], WRAP_HINT)


SMV_RAISES = (
    "ValueError on an empty particle set, non-finite inputs, dt < 0 or alphas that are not six "
    "numbers >= 0"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "sample_motion_velocity",
    "bad input raises ValueError: no particles ([]), a particle with nan, omega = -inf, "
    "dt = -2, seven alphas, a negative alpha4",
)
def check_smv_bad_input(fn: Fn) -> None:
    """The errors of the docstring (any message will do)."""
    good = {
        "poses": np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 2.0]]),
        "v": 0.3,
        "omega": 0.2,
        "dt": 0.5,
        "alphas": (0.05, 0.01, 0.02, 0.05, 0.01, 0.01),
        "rng": np.random.default_rng(SEED),
    }
    calls = [
        refusal("", good, poses=np.array([])),
        refusal("", good, poses=np.array([[1.0, 0.0, 0.0], [0.0, 1.0, math.nan]])),
        refusal("", good, omega=-math.inf),
        refusal("", good, dt=-2.0),
        refusal("", good, alphas=(0.05, 0.01, 0.02, 0.05, 0.01, 0.01, 0.01)),
        refusal("", good, alphas=(0.05, 0.01, 0.02, -0.01, 0.01, 0.01)),
    ]
    expect_refusals(fn, calls, SMV_RAISES)
