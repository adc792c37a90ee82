"""The derived fixture of notebook 04's checks: expected values of the fixed cases, and mistakes.

The checks of notebook 04 (``labkit/checks/particle_filter/``) define their small cases in code
(particles around an IPS reading, log-weights, weights, a filter step with noiseless motion).
The values a right answer gives on them are the exercises' answers, so they are computed here,
on the instructors' side, with the formulas of the notebook (the Gaussian log-density up to a
constant, the log-sum-exp normalisation, Kish's effective sample size, a weighted and circular
mean, the rigid odometry displacement), and stored in ``particle_filter.derived.json`` with the
inputs they were computed from. The same goes for the log-likelihoods of typical mistakes,
which the hints of ``ips_likelihood`` name. ``tests/checks/test_filter_checks.py`` holds the
reference solutions to these values; ``tests/checks/test_fixture_builders.py`` rebuilds the file
and compares it with the committed one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from autograder.fixture_builders.encoding import floats_json
from labkit.angles import normalize_angle
from labkit.checks.particle_filter import estimate, likelihood, step, weights

__all__ = ["build"]

FloatArray = NDArray[np.float64]
PI = math.pi


# ------------------------------------------------------------------------------ the formulas
def log_gauss(d2: FloatArray, dyaw: FloatArray, sxy: float, syaw: float) -> FloatArray:
    """The IPS log-likelihood without its constant, from squared distances and yaw differences."""
    return -d2 / (2 * sxy**2) - dyaw**2 / (2 * syaw**2)


def softmax(lw: FloatArray) -> FloatArray:
    """Log-weights to weights that sum to 1, computed in log space."""
    w: FloatArray = np.exp(lw - np.max(lw))
    out: FloatArray = w / w.sum()
    return out


def noiseless_move(p: FloatArray, prev: FloatArray, now: FloatArray) -> FloatArray:
    """Every pose moved by the rigid odometry displacement, expressed in its own frame."""
    c, s = math.cos(prev[2]), math.sin(prev[2])
    dx, dy = now[0] - prev[0], now[1] - prev[1]
    fwd, left = c * dx + s * dy, -s * dx + c * dy
    ct, st = np.cos(p[:, 2]), np.sin(p[:, 2])
    return np.column_stack(
        [
            p[:, 0] + ct * fwd - st * left,
            p[:, 1] + st * fwd + ct * left,
            normalize_angle(p[:, 2] + now[2] - prev[2]),
        ]
    )


def moved_weights(
    moved: FloatArray, prior: FloatArray, ips: FloatArray, sxy: float, syaw: float
) -> FloatArray:
    """Normalised ``prior`` times the IPS likelihood of ``moved`` particles."""
    d2 = (moved[:, 0] - ips[0]) ** 2 + (moved[:, 1] - ips[1]) ** 2
    lw = np.log(prior) + log_gauss(d2, normalize_angle(moved[:, 2] - ips[2]), sxy, syaw)
    return softmax(lw)


# ---------------------------------------------------------------------------- ips_likelihood
def ips_clues(off: FloatArray, sxy: float, syaw: float) -> dict[str, Any]:
    """What the hints of ``ips_likelihood`` compare a wrong answer with, for offsets ``off``.

    Parameters
    ----------
    off : ndarray, shape (N, 3)
        Particles minus the IPS reading.
    sxy, syaw : float
        The standard deviations.

    Returns
    -------
    dict
        ``right``; ``perfect`` (particles at the reading); ``seed_weights``, the seed lab's
        ``1 / (d + |dyaw|)`` with dyaw wrapped, wrapped the seed's way (``|a| - pi``) and not
        wrapped; ``candidates``, the log-likelihoods of typical mistakes, in hint order.
    """
    dx, dy, dyaw_raw = off.T
    d2 = dx**2 + dy**2
    dyaw = normalize_angle(dyaw_raw)
    seed_dyaw = np.where(np.abs(dyaw_raw) >= PI, np.abs(dyaw_raw) - PI, np.abs(dyaw_raw))
    right = log_gauss(d2, dyaw, sxy, syaw)
    with np.errstate(all="ignore"):
        seeds = [1.0 / (np.sqrt(d2) + t) for t in (np.abs(dyaw), seed_dyaw, np.abs(dyaw_raw))]
    candidates = {
        "unwrapped": log_gauss(d2, dyaw_raw, sxy, syaw),
        "seed_wrapped": log_gauss(d2, seed_dyaw, sxy, syaw),
        "negated": -right,
        "doubled": 2 * right,
        "sigmas_not_squared": -d2 / (2 * sxy) - dyaw**2 / (2 * syaw),
        "yaw_ignored": -d2 / (2 * sxy**2),
        "position_ignored": -(dyaw**2) / (2 * syaw**2),
        "sigma_xy_for_yaw": -(d2 + dyaw**2) / (2 * sxy**2),
        "sigma_yaw_for_xy": -(dx**2 + dy**2 + dyaw**2) / (2 * syaw**2),
    }
    return {
        "right": floats_json(right),
        "perfect": [bool(v) for v in (d2 == 0) & (dyaw == 0)],
        "seed_weights": floats_json(np.array(seeds)),
        "candidates": {name: floats_json(v) for name, v in candidates.items()},
    }


def _ips_case(off: FloatArray, sxy: float, syaw: float, want: FloatArray | None) -> dict[str, Any]:
    case: dict[str, Any] = {
        "offsets": floats_json(off),
        "sigma_xy": sxy,
        "sigma_yaw": syaw,
    }
    if want is not None:
        case["want"] = floats_json(want)
    case["clues"] = ips_clues(off, sxy, syaw)
    return case


def ips_likelihood_cases() -> dict[str, Any]:
    """The stored cases of ``ips_likelihood``'s checks.

    Returns
    -------
    dict
        By case name (see ``labkit.checks.particle_filter.likelihood``): the inputs, ``want``
        (the log-likelihoods the check compares with, where it does) and ``clues``.
    """
    lk = likelihood
    off = lk.IPS_OFFSETS
    d2 = off[:, 0] ** 2 + off[:, 1] ** 2
    cases = {"perfect_particle": _ips_case(lk.PERFECT_OFFSETS, lk.SIGMA_XY, lk.SIGMA_YAW, None)}
    for name, (sxy, syaw) in (
        ("gaussian", (lk.SIGMA_XY, lk.SIGMA_YAW)),
        ("other_sigmas", lk.OTHER_SIGMAS),
    ):
        cases[name] = _ips_case(off, sxy, syaw, log_gauss(d2, off[:, 2], sxy, syaw))
    particles = np.column_stack([np.zeros(6), np.zeros(6), lk.WRAP_YAWS])
    wrapped = particles - lk.WRAP_IPS
    want = log_gauss(np.zeros(6), normalize_angle(wrapped[:, 2]), lk.SIGMA_XY, lk.SIGMA_YAW)
    cases["wrapped"] = _ips_case(wrapped, lk.SIGMA_XY, lk.SIGMA_YAW, want)
    return cases


# --------------------------------------------------------------------------- weights, ESS, pose
def normalize_cases() -> dict[str, Any]:
    """The weights of ``normalize_log_weights``' cases."""
    return {
        name: {"log_weights": floats_json(lw), "weights": floats_json(softmax(lw))}
        for name, lw in weights.NORMALIZE_CASES.items()
    }


def ess_cases() -> dict[str, Any]:
    """The effective sample sizes of ``effective_sample_size``' cases, three ways each."""
    return {
        name: {
            "weights": floats_json(w),
            "normalised": float(1.0 / np.sum((w / w.sum()) ** 2)),
            "reciprocal": float(1.0 / np.sum(w**2)),
            "ratio": float(np.sum(w) ** 2 / np.sum(w**2)),
        }
        for name, w in weights.ESS_CASES.items()
    }


def _circular_mean(yaw: FloatArray, w: FloatArray) -> float:
    return math.atan2(float(np.sum(w * np.sin(yaw))), float(np.sum(w * np.cos(yaw))))


def pose_cases() -> dict[str, Any]:
    """The weighted mean poses (circular mean of yaw) of ``estimate_pose``'s cases.

    Returns
    -------
    dict
        By case: the inputs, ``pose``, and three mistakes' values (the unweighted mean
        position, the weights not divided by their sum, the yaws' arithmetic mean).
    """
    out = {}
    for name, (p, w) in estimate.POSE_CASES.items():
        pose = [
            np.sum(w * p[:, 0]) / w.sum(),
            np.sum(w * p[:, 1]) / w.sum(),
            _circular_mean(p[:, 2], w),
        ]
        out[name] = {
            "particles": floats_json(p),
            "weights": floats_json(w),
            "pose": floats_json(np.array(pose)),
            "mistakes": {
                "unweighted": floats_json(p[:, :2].mean(axis=0)),
                "not_normalised": floats_json(w @ p[:, :2]),
                "arithmetic_yaw": float(np.sum(w * p[:, 2]) / w.sum()),
            },
        }
    return out


def step_cases() -> dict[str, Any]:
    """The noiseless filter step of ``particle_filter_step``'s checks.

    Returns
    -------
    dict
        ``{"noiseless": {inputs, "moved", "no_resampling": {...}}}``; ``no_resampling`` is the
        case that does not resample: its IPS reading, the expected weights, and the weights of two
        mistakes (the old weights forgotten, the particles weighted before they moved).

    Raises
    ------
    ValueError
        When that case's effective sample size is not above 0.8 N (it would resample).
    """
    p, w0 = step.STEP_PARTICLES, step.STEP_WEIGHTS
    moved = noiseless_move(p, step.ODOM_PREV, step.ODOM_NOW)
    ips = moved[0] + step.WEIGHTS_OFFSET
    sxy, syaw = step.WEIGHTS_SIGMAS
    want = moved_weights(moved, w0, ips, sxy, syaw)
    if 1.0 / np.sum(want**2) < 0.8 * want.size:
        raise ValueError("the filter step's weights case resamples: its ESS is too low")
    flat = np.full(w0.size, 1.0 / w0.size)
    return {
        "noiseless": {
            "particles": floats_json(p),
            "weights": floats_json(w0),
            "odom_prev": floats_json(step.ODOM_PREV),
            "odom_now": floats_json(step.ODOM_NOW),
            "moved": floats_json(moved),
            "no_resampling": {
                "ips_pose": floats_json(ips),
                "expected": floats_json(want),
                "old_weights_forgotten": floats_json(moved_weights(moved, flat, ips, sxy, syaw)),
                "weighted_before_moving": floats_json(moved_weights(p, w0, ips, sxy, syaw)),
            },
        }
    }


def build() -> dict[str, Any]:
    """The whole ``particle_filter.derived.json``.

    Returns
    -------
    dict
        ``comment`` and one section per exercise with stored values.
    """
    return {
        "comment": (
            "Derived from the cases of labkit/checks/particle_filter/ by autograder/"
            "fixture_builders/particle_filter.py (python -m autograder.fixture_builders): do "
            "not edit. Each case holds its inputs and what a right answer gives on them; "
            "ips_likelihood's clues are the log-likelihoods of typical mistakes."
        ),
        "ips_likelihood": ips_likelihood_cases(),
        "normalize_log_weights": normalize_cases(),
        "effective_sample_size": ess_cases(),
        "estimate_pose": pose_cases(),
        "particle_filter_step": step_cases(),
    }
