"""Public checks of ``particle_filter_step`` (notebook 04): predict, weight, resample when due.

The cases use noiseless motion (all alphas zero), so the moved particles are known exactly
(stored in the derived fixture, with the weights of the case that keeps its effective sample
size high), and readings chosen to keep or to collapse the effective sample size.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text, returned_none
from labkit.checks.particle_filter.common import as_floats, expect_shape, quiet, stored
from labkit.checks.recurring import expect_refusals, expect_unchanged, expect_uses_rng, refusal
from labkit.filtering import FilterParams

STEP_PARTICLES = np.array(
    [
        [1.0, 1.0, 0.0],
        [1.2, 0.9, 0.3],
        [0.8, 1.1, -0.2],
        [1.1, 1.3, 1.0],
        [0.9, 0.7, -1.0],
        [1.3, 1.2, 2.5],
    ]
)
STEP_WEIGHTS = np.array([0.1, 0.2, 0.15, 0.25, 0.2, 0.1])
ODOM_PREV = np.array([2.0, -1.0, 0.5])
ODOM_NOW = np.array([2.0 + 0.3 * math.cos(0.5), -1.0 + 0.3 * math.sin(0.5), 0.7])
"""0.3 m straight ahead of ODOM_PREV, then a 0.2 rad turn to the left."""

NOISELESS = (0.0, 0.0, 0.0, 0.0)
WEIGHTS_SIGMAS = (3.0, 3.0)
"""sigma_xy and sigma_yaw of the no-resampling case: the weights change a little."""
WEIGHTS_OFFSET = np.array([0.4, -0.3, 0.5])
"""Its IPS reading, relative to the first moved particle."""
PREDICT_HINT = (
    "predict first: move the particles with sample_motion_odometry(particles, odom_prev, "
    "odom_now, params.alphas, rng); with alphas 0 each particle moves exactly by the odometry "
    "displacement, expressed in its own frame"
)
NEVER_HINT = (
    "resample when the effective sample size of the new weights falls below "
    "params.resample_threshold * N (the threshold is a fraction of N), with params.resampler; "
    "then take particles[indices] and set every weight to 1 / N"
)
ALWAYS_HINT = (
    "you resample although the effective sample size is high: resample only when it falls "
    "below params.resample_threshold * N. Resampling at every step throws information away "
    "and thins out the particle set"
)


def _step_case() -> dict[str, Any]:
    """The stored moved particles (``moved``) and the case that does not resample."""
    return stored(
        "particle_filter_step",
        "noiseless",
        particles=STEP_PARTICLES,
        weights=STEP_WEIGHTS,
        odom_prev=ODOM_PREV,
        odom_now=ODOM_NOW,
    )


def _moved() -> FloatArray:
    """Every particle moved by the odometry displacement, expressed in its own frame."""
    return stored_floats(_step_case()["moved"])


def _step_shown(ips: Any, params: FilterParams) -> Text:
    reading = None if ips is None else np.round(ips, 4).tolist()
    return Text(
        f"6 particles around (1, 1) with weights {STEP_WEIGHTS.tolist()}, odometry 0.3 m ahead "
        f"and 0.2 rad left, ips_pose={reading}, params=FilterParams(alphas={params.alphas}, "
        f"sigma_xy={params.sigma_xy}, sigma_yaw={params.sigma_yaw}, resample_threshold="
        f"{params.resample_threshold}, resampler={params.resampler!r}), rng"
    )


def _step_call(
    fn: Fn, ips: Any, params: FilterParams, seed: int = 0
) -> tuple[FloatArray, FloatArray, Any, Text]:
    shown = _step_shown(ips, params)
    n = STEP_PARTICLES.shape[0]
    expected = Text(f"(particles of shape ({n}, 3), weights of shape ({n},))")
    got = quiet(
        fn,
        STEP_PARTICLES.copy(),
        STEP_WEIGHTS.copy(),
        ODOM_PREV.copy(),
        ODOM_NOW.copy(),
        None if ips is None else np.array(ips, dtype=float),
        params,
        np.random.default_rng(seed),
    )
    returned_none(got, shown, expected)
    if not isinstance(got, tuple | list) or len(got) != 2:
        raise Mismatch(shown, expected, got, "return two things, `return particles, weights`")
    p = as_floats(got[0], shown, expected, "the particles as a float array (N, 3)")
    w = as_floats(got[1], shown, expected, "the weights as a float array (N,)")
    expect_shape(
        p, (n, 3), shown, expected, Text(f"particles of shape {p.shape}"), "the particles first"
    )
    expect_shape(
        w,
        (n,),
        shown,
        expected,
        Text(f"weights of shape {w.shape}"),
        "the weights second, one per particle",
    )
    if not np.all(np.isfinite(w)) or abs(float(w.sum()) - 1.0) > 1e-9:
        raise Mismatch(
            shown,
            expected,
            got,
            "the weights must be finite and sum to 1: normalise them (in log space)",
        )
    return p, w, got, shown


def _check_moved(p: FloatArray, got: Any, shown: Text) -> None:
    """A Mismatch naming the mistake unless ``p`` are the noiselessly moved particles."""
    moved = _moved()
    if np.allclose(p, moved, rtol=0, atol=1e-6):
        return
    if np.allclose(p, STEP_PARTICLES, rtol=0, atol=1e-9):
        hint = "your particles did not move: " + PREDICT_HINT
    elif np.allclose(p, STEP_PARTICLES + (ODOM_NOW - ODOM_PREV), rtol=0, atol=1e-9):
        hint = (
            "you add the odometry difference in the odom frame to every particle: each particle "
            "moves by the displacement expressed in its own frame (sample_motion_odometry "
            "decomposes it into rot1, trans, rot2)"
        )
    elif all(np.any(np.all(np.abs(moved - row) <= 1e-6, axis=1)) for row in p):
        hint = ALWAYS_HINT
    else:
        hint = PREDICT_HINT + " (is your sample_motion_odometry from notebook 03 right?)"
    raise Mismatch(shown, moved, got, hint)


@public_check(
    "particle_filter_step",
    "returns (particles, weights); noiseless motion moves each particle by the odometry, in "
    "its own frame",
)
def check_step_predict(fn: Fn) -> None:
    """Alphas 0 and a vague reading (sigmas of 1000): the moved particles, in order."""
    params = FilterParams(alphas=NOISELESS, sigma_xy=1000.0, sigma_yaw=1000.0)
    p, _, got, shown = _step_call(fn, [1.3, 1.1, 0.2], params)
    _check_moved(p, got, shown)


@public_check(
    "particle_filter_step",
    "a high effective sample size: no resampling, the weights multiplied by the likelihood",
)
def check_step_weights(fn: Fn) -> None:
    """Sigmas of 3 m and 3 rad: the weights change a little, the ESS stays above N / 2."""
    sxy, syaw = WEIGHTS_SIGMAS
    params = FilterParams(alphas=NOISELESS, sigma_xy=sxy, sigma_yaw=syaw)
    case = _step_case()["no_resampling"]  # its ESS is above 0.8 N (the builder makes sure)
    ips = stored_floats(case["ips_pose"])
    want = stored_floats(case["expected"])
    p, w, got, shown = _step_call(fn, ips, params)
    if np.allclose(w, 1.0 / w.size, rtol=0, atol=1e-12):
        raise Mismatch(shown, want, got, ALWAYS_HINT)
    _check_moved(p, got, shown)
    if np.allclose(w, want, rtol=1e-7, atol=1e-12):
        return
    if np.allclose(w, stored_floats(case["old_weights_forgotten"]), rtol=1e-7, atol=1e-12):
        hint = (
            "your new weights forget the old ones: multiply them, log w += log-likelihood "
            "(a step without resampling keeps the evidence of the earlier readings)"
        )
    elif np.allclose(w, STEP_WEIGHTS / STEP_WEIGHTS.sum(), rtol=1e-9, atol=1e-12):
        hint = "your weights did not change: weight the particles with ips_likelihood"
    elif np.allclose(w, stored_floats(case["weighted_before_moving"]), rtol=1e-7, atol=1e-12):
        hint = (
            "you weight the particles before moving them: predict first, then weight the "
            "moved particles with the reading taken now"
        )
    else:
        hint = (
            "new weights = normalise(log(weights) + ips_likelihood(moved particles, ips_pose, "
            "params.sigma_xy, params.sigma_yaw))"
        )
    raise Mismatch(shown, want, got, hint)


@public_check(
    "particle_filter_step",
    "a low effective sample size: resampled with params.resampler, weights 1 / N",
)
def check_step_resamples(fn: Fn) -> None:
    """A sharp reading (sigmas 0.02) on particle 0: every particle becomes particle 0."""
    moved = _moved()
    n = moved.shape[0]
    for resampler in ("low_variance", "wheel"):
        params = FilterParams(alphas=NOISELESS, sigma_xy=0.02, sigma_yaw=0.02, resampler=resampler)
        p, w, got, shown = _step_call(fn, moved[0], params)
        want = Text(
            f"6 copies of particle 0 moved, {np.round(moved[0], 4).tolist()}, and weights [1/6] * 6"
        )
        all_first = np.allclose(p, moved[0], rtol=0, atol=1e-6)
        uniform = np.allclose(w, 1.0 / n, rtol=0, atol=1e-12)
        if all_first and uniform:
            continue
        if np.allclose(p, moved, rtol=0, atol=1e-6):
            hint = (
                NEVER_HINT
                if not uniform
                else (
                    "you reset the weights but kept the particles: after resampling take "
                    "particles[indices]"
                )
            )
        elif all_first:
            hint = "after resampling every particle has weight 1 / N: the weights are reset"
        else:
            hint = NEVER_HINT
        raise Mismatch(shown, want, got, hint)


@public_check(
    "particle_filter_step", "no IPS reading (ips_pose=None): predict only, nothing resampled"
)
def check_step_no_reading(fn: Fn) -> None:
    """Alphas 0 and no reading: the moved particles, the weights normalised."""
    params = FilterParams(alphas=NOISELESS)
    p, w, got, shown = _step_call(fn, None, params)
    _check_moved(p, got, shown)
    want = STEP_WEIGHTS / STEP_WEIGHTS.sum()
    if not np.allclose(w, want, rtol=1e-9, atol=1e-12):
        raise Mismatch(
            shown,
            want,
            got,
            "without a reading there is nothing to weight with: return the (normalised) "
            "weights as they were, and do not resample",
        )


@public_check(
    "particle_filter_step", "draws from rng (same seed, same result); the inputs are unchanged"
)
def check_step_rng_and_inputs(fn: Fn) -> None:
    """Seeds 7, 7 and 8; every array argument unchanged, with and without resampling."""
    params = FilterParams(sigma_xy=0.3, sigma_yaw=0.2)
    ips = np.array([1.4, 1.1, 0.3])
    shown = _step_shown(ips, params)
    args = (
        STEP_PARTICLES.copy(),
        STEP_WEIGHTS.copy(),
        ODOM_PREV.copy(),
        ODOM_NOW.copy(),
        ips.copy(),
        params,
    )
    expect_uses_rng(
        lambda rng: quiet(fn, *(np.copy(a) if isinstance(a, np.ndarray) else a for a in args), rng),
        shown,
    )
    for sxy in (0.3, 0.02):  # without and with resampling
        params = FilterParams(sigma_xy=sxy, sigma_yaw=0.2)
        p_in, w_in, prev, now, z = (np.copy(a) for a in args[:5])
        quiet(fn, p_in, w_in, prev, now, z, params, np.random.default_rng(1))
        for name, before, after in [
            ("particles", STEP_PARTICLES, p_in),
            ("weights", STEP_WEIGHTS, w_in),
            ("odom_prev", ODOM_PREV, prev),
            ("odom_now", ODOM_NOW, now),
            ("ips_pose", ips, z),
        ]:
            expect_unchanged(before, after, _step_shown(ips, params), name)


STEP_RAISES = (
    "ValueError naming the argument, on malformed or non-finite particles, odometry or reading, "
    "invalid weights, weights of another length than the particles, or params that is not a "
    "FilterParams"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "particle_filter_step",
    "bad input raises ValueError naming the argument: a particle with nan, 3 weights for 4 "
    "particles, weights all zero, odom_prev with inf, odom_now of shape (4,), ips_pose with "
    "nan, params=None",
)
def check_step_bad_input(fn: Fn) -> None:
    """The errors of the docstring, on four of the particles; the message names the argument."""
    particles = STEP_PARTICLES[:4]
    with_nan = particles.copy()
    with_nan[2, 1] = math.nan
    good = {
        "particles": particles,
        "weights": np.full(4, 0.25),
        "odom_prev": ODOM_PREV,
        "odom_now": ODOM_NOW,
        "ips_pose": np.array([1.1, 1.0, 0.1]),
        "params": FilterParams(),
        "rng": np.random.default_rng(0),
    }
    calls = [
        refusal("particles", good, particles=with_nan),
        refusal("weights", good, weights=np.full(3, 1 / 3)),
        refusal("weights", good, weights=np.zeros(4)),
        refusal("odom_prev", good, odom_prev=np.array([math.inf, -1.0, 0.5])),
        refusal("odom_now", good, odom_now=np.append(ODOM_NOW, 0.0)),
        refusal("ips_pose", good, ips_pose=np.array([1.1, math.nan, 0.1])),
        refusal("params", good, params=None),
    ]
    expect_refusals(fn, calls, STEP_RAISES)
