"""What the checks of both motion samplers share: calling them, spreads, the rng, means, shapes."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from labkit.angles import normalize_angle
from labkit.checks.core import Mismatch
from labkit.checks.helpers import FloatArray, Fn, Text
from labkit.checks.motion_models.common import (
    EXACT,
    GLOBAL_HINT,
    IN_PLACE_HINT,
    NAN_STD_HINT,
    NOT_RNG_HINT,
    RECREATED_HINT,
    REL_TOL,
    SEED,
    SHARED_NOISE_HINT,
    STD_VS_VAR_HINT,
    ZERO_MEAN_HINT,
    as_poses,
    call_model,
    compare_poses,
    same_pose,
)
from labkit.checks.recurring import expect_unchanged, same_result, seeded_runs


def draw_samples(fn: Fn, args: tuple[Any, ...], shown: Text, n: int, expected: Any = None) -> Any:
    """Call a sampler on ``n`` particles; the returned (n, 3) poses (finite)."""
    want = expected if expected is not None else Text(f"{n} sampled poses, shape ({n}, 3)")
    got = as_poses(call_model(fn, args, shown, want), (n, 3), shown, want)
    if not np.all(np.isfinite(got)):
        raise Mismatch(shown, want, got, NAN_STD_HINT)
    return got


def spreads(samples: FloatArray, centre: FloatArray) -> FloatArray:
    """Standard deviations of x, y and of the heading's wrapped difference to ``centre``."""
    d = samples - centre
    d[:, 2] = normalize_angle(d[:, 2])
    return d.std(axis=0)


def expect_sampler_rng(
    fn: Fn, make_args: Callable[[int, np.random.Generator], tuple[Any, ...]], shown: Text
) -> None:
    """Same seed, same samples; successive calls differ; the rng is used; noise per particle."""
    n = 50
    runs = seeded_runs(
        lambda rng: draw_samples(fn, make_args(n, rng), shown, n), SEED, same_rng=True
    )
    if same_result(runs.first, runs.same_rng):
        raise Mismatch(
            shown,
            Text("different samples from the second call"),
            Text("the same samples twice"),
            RECREATED_HINT,
        )
    if not runs.used:
        raise Mismatch(
            shown,
            Text("samples drawn from rng"),
            Text("the rng's state did not change"),
            NOT_RNG_HINT,
        )
    if not same_result(runs.first, runs.same_seed):
        raise Mismatch(
            shown,
            Text("the same samples for the same seed"),
            Text("different samples"),
            GLOBAL_HINT,
        )
    if np.all(np.ptp(runs.first, axis=0) == 0):
        raise Mismatch(
            shown,
            Text("a different pose for each particle"),
            Text("the same pose for all"),
            SHARED_NOISE_HINT,
        )


def expect_spread(
    shown: Text,
    got: FloatArray,
    centre: FloatArray,
    expected: dict[int, float],
    exact: tuple[int, ...],
    what: str,
) -> None:
    """Compare the spreads of (x, y, theta) with hand-computed ones.

    ``expected`` maps a component (0, 1, 2) to its standard deviation; ``exact`` lists the
    components without any noise. ``what`` names the alpha under test in hints.
    """
    names = ("x", "y", "theta")
    s = spreads(got, centre)
    want = Text(
        ", ".join(
            [f"std {names[i]} {v:.4g}" for i, v in expected.items()]
            + [f"{names[i]} without noise" for i in exact]
        )
    )
    seen = Text(", ".join(f"std {names[i]} {s[i]:.4g}" for i in range(3)))
    for i in exact:
        if s[i] > EXACT:
            noisy = [names[j] for j in range(3) if s[j] > EXACT]
            raise Mismatch(
                shown,
                want,
                seen,
                f"with {what}, the model puts no noise on {names[i]}, yours did (noise "
                f"on {', '.join(noisy)}): are the alphas in the wrong order, or the "
                "noise added to the wrong quantity?",
            )
    for i, sd in expected.items():
        if abs(s[i] - sd) <= REL_TOL * sd:
            continue
        if s[i] <= EXACT:
            hint = (
                f"with {what}, {names[i]} must be noisy, yours is not: are the alphas in the "
                "wrong order?"
            )
        elif abs(s[i] - sd * sd) <= 0.3 * sd * sd:
            hint = STD_VS_VAR_HINT
        else:
            hint = f"with {what}, the spread of {names[i]} should be {sd:.4g}, yours is {s[i]:.4g}"
        raise Mismatch(shown, want, seen, hint)


def expect_mean(shown: Text, got: FloatArray, expected: FloatArray, tol: float) -> None:
    """The sample mean (circular for the heading) against the noiseless pose."""
    mean = got[:, :2].mean(axis=0)
    heading = math.atan2(np.sin(got[:, 2]).mean(), np.cos(got[:, 2]).mean())
    m = np.array([mean[0], mean[1], heading])
    if not same_pose(m, expected, tol):
        raise Mismatch(shown, expected, m, ZERO_MEAN_HINT)


def expect_sampler_shapes(
    fn: Fn, call: Callable[[Any], tuple[Any, ...]], shown: str, expected_one: FloatArray
) -> None:
    """(N, 3) -> (N, 3); (3,) -> (3,); no argument modified."""
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [-1.0, 0.5, -2.0]])
    args = call(poses)
    arrays = [a for a in args if isinstance(a, np.ndarray)]
    before = [a.copy() for a in arrays]
    text = Text(shown.format(poses="3 poses (3, 3)"))
    draw_samples(fn, args, text, 3)
    for a, b in zip(arrays, before, strict=True):
        expect_unchanged(
            b,
            a,
            text,
            "the input",
            expected=f"the input {b.tolist()} left as it was",
            got=f"it became {a.tolist()}",
            hint=IN_PLACE_HINT,
        )
    one = np.array([1.0, 2.0, 0.0])
    text = Text(shown.format(poses="one pose (1, 2, 0)"))
    got = as_poses(call_model(fn, call(one), text, expected_one), (3,), text, expected_one)
    compare_poses(got, expected_one, text)
