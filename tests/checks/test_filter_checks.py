"""Tests of the public checks of notebook 04 (labkit.checks.particle_filter).

The reference and independent correct implementations written here pass every check; each
plausible wrong answer (the seed lab's mistakes among them) fails the check it should, with a
report that names its mistake (asserted on a distinctive substring of the hint).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from scipy.special import logsumexp

import solutions.particle_filter as ref
from labkit.checks.core import CheckReport, registered, run_checks
from labkit.exercises import exercises_in
from labkit.filtering import FilterParams
from solutions.motion_models import sample_motion_odometry

NAMES = [e.name for e in exercises_in("04_particle_filter")]
TAU = 2 * math.pi


def report_of(fn: Callable[..., Any], name: str) -> CheckReport:
    """Run the checks of exercise ``name`` on ``fn`` (renamed so that ``check`` finds them)."""
    fn.__name__ = name
    return run_checks(fn)


def failing(report: CheckReport) -> dict[str, str]:
    return {r.title: r.detail for r in report.results if not r.passed}


def assert_fails_with(fn: Callable[..., Any], name: str, title_part: str, hint_part: str) -> None:
    """``fn`` fails the check whose title contains ``title_part``, with ``hint_part`` shown."""
    report = report_of(fn, name)
    bad = failing(report)
    titles = [t for t in bad if title_part in t]
    assert titles, f"no failing check titled like {title_part!r}:\n{report}"
    assert hint_part in bad[titles[0]], str(report)


# ----------------------------------------------------------------------------- correct ones
def init_separate(n, bounds, rng):
    xmin, ymin, xmax, ymax = bounds
    if not isinstance(n, int) or n < 1 or not (xmin < xmax and ymin < ymax):
        raise ValueError(f"bad n={n!r} or bounds={bounds!r}")
    x = rng.uniform(xmin, xmax, n)
    y = rng.uniform(ymin, ymax, n)
    return np.column_stack([x, y, rng.uniform(-np.pi, np.pi, n)])


def careful_particles(particles):
    """The particle checks a careful student writes: a ValueError naming ``particles``."""
    p = np.asarray(particles, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.isfinite(p).all():
        raise ValueError(f"particles must be a non-empty finite (N, 3) array, found {p.shape}")
    return p


def careful_pose(name, pose):
    if np.shape(pose) != (3,) or not np.isfinite(pose).all():
        raise ValueError(f"{name} must be a finite pose (x, y, yaw), found {pose!r}")


def ips_loop(particles, ips_pose, sigma_xy, sigma_yaw):
    careful_particles(particles)
    careful_pose("ips_pose", ips_pose)
    for name, sigma in (("sigma_xy", sigma_xy), ("sigma_yaw", sigma_yaw)):
        if not (math.isfinite(sigma) and sigma > 0):
            raise ValueError(f"{name} must be a finite number > 0, found {sigma!r}")
    out = []
    for x, y, yaw in particles:
        d = math.remainder(yaw - ips_pose[2], TAU)
        d2 = (x - ips_pose[0]) ** 2 + (y - ips_pose[1]) ** 2
        out.append(-d2 / (2 * sigma_xy**2) - d * d / (2 * sigma_yaw**2) - math.log(sigma_xy))
    return np.array(out)


def normalize_scipy(log_weights):
    lw = np.asarray(log_weights, dtype=float)
    if lw.size == 0 or np.any(np.isnan(lw)) or np.all(lw == -np.inf):
        raise ValueError(f"log_weights must be non-empty, no nan, not all -inf: {lw}")
    return np.exp(lw - logsumexp(lw))


def ess_ratio(weights):
    w = np.asarray(weights, dtype=float)
    _validate(w)
    return float(w.sum() ** 2 / np.sum(w * w))


def ess_unchecked(weights):
    w = np.asarray(weights, dtype=float)
    return float(w.sum() ** 2 / np.sum(w * w))


def _validate(w):
    w = np.asarray(w, dtype=float)
    bad = w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w))
    if bad or np.any(w < 0) or w.sum() <= 0:
        raise ValueError(f"weights must be finite, >= 0, with a positive sum, found {w}")
    return w / w.sum()


def wheel_thrun(weights, rng):
    w = _validate(weights)
    n = len(w)
    index = int(rng.integers(n))
    beta, top, out = 0.0, w.max(), []
    for _ in range(n):
        beta += rng.uniform(0, 2 * top)
        while beta > w[index]:
            beta -= w[index]
            index = (index + 1) % n
        out.append(index)
    return np.array(out)


def wheel_choice(weights, rng):
    w = _validate(weights)
    return rng.choice(len(w), size=len(w), p=w)


def wheel_gaps(weights, rng, start=True):
    """The notebook's walk written out: a uniform start u, then the gaps of N + 1 exponentials."""
    w = _validate(weights)
    n = len(w)
    u = rng.random() if start else 0.0
    e = rng.standard_exponential(n + 1)
    pointers = (u + np.cumsum(e)[:n] / e.sum()) % 1.0
    c = np.cumsum(w)
    return np.minimum(np.searchsorted(c, pointers, side="right"), n - 1)


def lv_loop(weights, rng):
    w = _validate(weights)
    n = len(w)
    r = rng.uniform(0, 1 / n)
    c, i, out = w[0], 0, []
    for m in range(n):
        u = r + m / n
        while u >= c and i < n - 1:
            i += 1
            c += w[i]
        out.append(i)
    return np.array(out)


def pose_loop(particles, weights):
    p, w = careful_particles(particles), _validate(weights)
    if len(w) != len(p):
        raise ValueError(f"weights must be one per particle: {len(p)} particles, {len(w)} weights")
    sx = sy = ss = sc = total = 0.0
    for (x, y, yaw), w in zip(particles, weights, strict=True):
        sx, sy, total = sx + w * x, sy + w * y, total + w
        ss, sc = ss + w * math.sin(yaw), sc + w * math.cos(yaw)
    return np.array([sx / total, sy / total, math.atan2(ss, sc)])


def make_step(
    *,
    predict: str = "model",
    prior: bool = True,
    weight_moved: bool = True,
    resample: str = "ess",
    reset_weights: bool = True,
    in_place: bool = False,
    global_rng: bool = False,
    none_ok: bool = True,
    validate: bool = True,
) -> Callable[..., Any]:
    """A filter step written as a student would, with the chosen mistakes."""

    def particle_filter_step(particles, weights, odom_prev, odom_now, ips_pose, params, rng):
        if validate:
            if not isinstance(params, FilterParams):
                raise ValueError(f"params must be a FilterParams, found {params!r}")
            if len(_validate(weights)) != len(careful_particles(particles)):
                raise ValueError("weights must be one per particle")
            careful_pose("odom_prev", odom_prev)
            careful_pose("odom_now", odom_now)
            if ips_pose is not None:
                careful_pose("ips_pose", ips_pose)
        if global_rng:
            rng = np.random.default_rng()
        p = np.asarray(particles, dtype=float)
        if predict == "model":
            moved = sample_motion_odometry(p, odom_prev, odom_now, params.alphas, rng)
        elif predict == "world":
            moved = p + (np.asarray(odom_now) - np.asarray(odom_prev))
        else:
            moved = p.copy()
        w = np.asarray(weights, dtype=float)
        if in_place:
            w /= w.sum()
            particles[:] = moved
        else:
            w = w / w.sum()
        if ips_pose is None and none_ok:
            return moved, w
        where = moved if weight_moved else p
        ll = ips_loop(where, ips_pose, params.sigma_xy, params.sigma_yaw)
        with np.errstate(divide="ignore"):
            lw = (np.log(w) if prior else 0.0) + ll
        w = normalize_scipy(lw)
        n = len(w)
        ess = ess_ratio(w)
        go = {
            "ess": ess < params.resample_threshold * n,
            "always": True,
            "never": False,
            "fraction": ess < params.resample_threshold,
        }[resample]
        if go:
            resampler = wheel_thrun if params.resampler == "wheel" else lv_loop
            idx = resampler(w, rng)
            moved = moved[idx]
            if reset_weights:
                w = np.full(n, 1.0 / n)
        return moved, w

    return particle_filter_step


CORRECT = {
    "init_particles": [ref.init_particles, init_separate],
    "ips_likelihood": [ref.ips_likelihood, ips_loop],
    "normalize_log_weights": [ref.normalize_log_weights, normalize_scipy],
    "effective_sample_size": [ref.effective_sample_size, ess_ratio],
    "resampling_wheel": [ref.resampling_wheel, wheel_thrun, wheel_choice, wheel_gaps],
    "low_variance_resample": [ref.low_variance_resample, lv_loop],
    "estimate_pose": [ref.estimate_pose, pose_loop],
    "particle_filter_step": [ref.particle_filter_step, make_step()],
}


def test_every_exercise_of_notebook_04_has_checks() -> None:
    assert sorted(CORRECT) == sorted(NAMES)
    for name in NAMES:
        assert len(registered(name)) >= 3, name


@pytest.mark.parametrize(
    ("name", "k"),
    [(name, k) for name, fns in CORRECT.items() for k in range(len(fns))],
)
def test_correct_implementations_pass_every_check(name: str, k: int) -> None:
    fn = CORRECT[name][k]
    report = run_checks(fn) if fn.__name__ == name else report_of(fn, name)
    assert report.passed, str(report)
    assert str(report).startswith(f"{name}: {len(registered(name))} of ")


@pytest.mark.parametrize("name", NAMES)
def test_a_stub_is_not_implemented(name: str) -> None:
    def stub(*args):
        raise NotImplementedError

    report = report_of(stub, name)
    assert not report.implemented
    assert "not implemented yet" in str(report)


# ----------------------------------------------------------------------------- wrong ones
def init_variant(
    yaw="uniform",
    layout="ours",
    scale=True,
    same_u=False,
    dist="uniform",
    rng_use="rng",
    validate=True,
    transpose=False,
):
    def init_particles(n, bounds, rng):
        if validate and (n < 1 or bounds[0] >= bounds[2]):
            raise ValueError("bad input")
        if layout == "ours":
            xmin, ymin, xmax, ymax = bounds
        else:
            xmin, xmax, ymin, ymax = bounds
        g = {"rng": rng, "global": np.random, "fixed": np.random.default_rng(0)}[rng_use]
        u = g.random((n, 3))
        if same_u:
            u[:, 1] = u[:, 0]
        if dist == "normal":
            u = np.clip(0.5 + 0.15 * g.standard_normal((n, 3)), 0, 0.999)
        if not scale:
            return np.column_stack([u[:, 0], u[:, 1], -np.pi + TAU * u[:, 2]])
        x = xmin + (xmax - xmin) * u[:, 0]
        y = ymin + (ymax - ymin) * u[:, 1]
        th = TAU * u[:, 2] if yaw == "0_2pi" else -np.pi + TAU * u[:, 2]
        out = np.column_stack([x, y, th])
        return out.T if transpose else out

    return init_particles


INIT_WRONG = {
    "yaw in [0, 2pi)": (init_variant(yaw="0_2pi"), "lies in the box", "not [0, 2 pi)"),
    "bounds misread": (init_variant(layout="xxyy"), "lies in the box", "World.bounds"),
    "not scaled": (init_variant(scale=False), "lies in the box", "in [0, 1)"),
    "normal": (init_variant(dist="normal"), "uniform", "not uniform"),
    "same u for x and y": (init_variant(same_u=True), "uniform", "independently"),
    "np.random": (init_variant(rng_use="global"), "draws from rng", "same seed gave different"),
    "fixed seed": (init_variant(rng_use="fixed"), "draws from rng", "does not use the rng"),
    "no validation": (init_variant(validate=False), "bad input", "n = 0 particles"),
    "transposed": (init_variant(transpose=True), "shape (n, 3)", "np.column_stack"),
}


def ips_variant(dyaw="wrap", form="gauss"):
    def ips_likelihood(particles, ips_pose, sigma_xy, sigma_yaw):
        p = np.asarray(particles, dtype=float)
        dx, dy, a = (p - np.asarray(ips_pose)).T
        d = {
            "wrap": (a + np.pi) % TAU - np.pi,
            "raw": a,
            "seed": np.where(np.abs(a) >= np.pi, np.abs(a) - np.pi, np.abs(a)),
        }[dyaw]
        d2 = dx**2 + dy**2
        return {
            "gauss": -d2 / (2 * sigma_xy**2) - d**2 / (2 * sigma_yaw**2),
            "seed": 1.0 / (np.sqrt(d2) + np.abs(d)),
            "linear": np.exp(-d2 / (2 * sigma_xy**2) - d**2 / (2 * sigma_yaw**2)),
            "std": -d2 / (2 * sigma_xy) - d**2 / (2 * sigma_yaw),
            "no_half": -d2 / sigma_xy**2 - d**2 / sigma_yaw**2,
            "no_yaw": -d2 / (2 * sigma_xy**2),
        }[form]

    return ips_likelihood


def ips_seed_python(particles, ips_pose, sigma_xy, sigma_yaw):
    """The seed's weight, per particle with Python floats: ZeroDivisionError."""
    out = []
    for x, y, yaw in particles:
        ang = yaw - ips_pose[2]
        ang = abs(ang) - math.pi if abs(ang) >= math.pi else abs(ang)
        out.append(1.0 / (math.hypot(x - ips_pose[0], y - ips_pose[1]) + ang))
    return np.array(out)


def ips_in_place(particles, ips_pose, sigma_xy, sigma_yaw):
    particles -= ips_pose
    particles[:, 2] = (particles[:, 2] + np.pi) % TAU - np.pi
    return -(particles[:, 0] ** 2 + particles[:, 1] ** 2) / (2 * sigma_xy**2) - particles[
        :, 2
    ] ** 2 / (2 * sigma_yaw**2)


IPS_WRONG = {
    "seed weight": (ips_variant(dyaw="seed", form="seed"), "exactly at the IPS", "seed lab's w"),
    "seed weight, floats": (ips_seed_python, "exactly at the IPS", "divides by zero"),
    "not wrapped": (ips_variant(dyaw="raw"), "wrapped", "must be wrapped"),
    "seed angDiff": (ips_variant(dyaw="seed"), "wrapped", "angDiff"),
    "linear": (ips_variant(form="linear"), "Gaussian", "not its log"),
    "std not variance": (ips_variant(form="std"), "Gaussian", "not by the standard dev"),
    "no factor 1/2": (ips_variant(form="no_half"), "Gaussian", "twice too steep"),
    "yaw ignored": (ips_variant(form="no_yaw"), "Gaussian", "ignores the yaw"),
    "in place": (ips_in_place, "unchanged", "changed the particles array"),
}


def norm_linear(log_weights):
    w = np.exp(log_weights)
    return w / w.sum()


def norm_returns_log(log_weights):
    return log_weights - logsumexp(log_weights)


def norm_divides_logs(log_weights):
    return log_weights / np.sum(log_weights)


def norm_not_divided(log_weights):
    return np.exp(log_weights)


def norm_in_place(log_weights):
    if np.any(np.isnan(log_weights)) or len(log_weights) == 0 or np.all(log_weights == -np.inf):
        raise ValueError("bad log_weights")
    log_weights -= log_weights.max()
    w = np.exp(log_weights)
    return w / w.sum()


def norm_no_validation(log_weights):
    w = np.exp(log_weights - np.max(log_weights))
    return w / w.sum()


NORM_WRONG = {
    "linear space": (norm_linear, "-1000", "log space"),
    "returns log-weights": (norm_returns_log, "[0.1, 0.2", "normalised log-weights"),
    "divides the logs": (norm_divides_logs, "[0.1, 0.2", "exponentiate"),
    "not divided": (norm_not_divided, "[0.1, 0.2", "divide the weights by their sum"),
    "in place": (norm_in_place, "unchanged", "changed the log_weights"),
    "no validation": (norm_no_validation, "bad input", "a nan log-weight"),
}

IPS_WRONG["no validation"] = (ips_variant(), "bad input", "the message should name 'particles'")


ESS_WRONG = {
    "sum of squares": (lambda w: float(np.sum(np.square(w))), "uniform", "reciprocal"),
    "1 / sum(w)": (lambda w: float(1 / np.sum(w)), "uniform", "square each weight"),
    "not normalised": (lambda w: float(1 / np.sum(np.square(w))), "sum to 1", "normalise"),
    "an array": (lambda w: 1 / np.square(w).sum(keepdims=True), "uniform", "one number"),
    "no validation": (
        ess_unchecked,
        "bad input",
        "bad input: check the input first, e.g. `if ...: raise ValueError",
    ),
}


def wheel_variant(
    take="index", length=0, modulo=0, as_float=False, validate=True, rng_use="rng", start=True
):
    def resampling_wheel(weights, rng):
        w = _validate(weights) if validate else np.asarray(weights) / np.sum(weights)
        g = np.random.default_rng() if rng_use == "global" else rng
        n = len(w)
        index = int(g.integers(n - modulo)) if start else 0
        beta, top, out = 0.0, w.max(), []
        for _ in range(n - length):
            beta += g.uniform(0, 2 * top)
            while beta > w[index]:
                beta -= w[index]
                index = (index + 1) % (n - modulo)
            out.append(w[index] if take == "weight" else index)
        return np.array(out, dtype=float if as_float else None)

    return resampling_wheel


def wheel_leading_zero(weights, rng):
    w = _validate(weights)
    c = np.concatenate([[0.0], np.cumsum(w)])
    return np.searchsorted(c, rng.random(len(w)), side="right")


def wheel_uniform(weights, rng):
    return rng.integers(0, len(weights), len(weights))


def systematic(weights, rng):
    w = _validate(weights)
    n = len(w)
    c = np.cumsum(w)
    c[-1] = 1.0
    return np.searchsorted(c, (rng.random() + np.arange(n)) / n, side="right")


WHEEL_WRONG = {
    "returns weights": (wheel_variant(take="weight"), "integer indices", "not their weights"),
    "N - 1 draws": (wheel_variant(length=1), "integer indices", "draw exactly N"),
    "float indices": (wheel_variant(as_float=True), "integer indices", "not floats"),
    "modulo N - 1": (wheel_variant(modulo=1), "first and the last", "last particle"),
    "leading zero": (wheel_leading_zero, "integer indices", "does not exist"),
    "ignores weights": (wheel_uniform, "weight 0 is never", "weight 0 can never"),
    "systematic": (systematic, "varies between calls", "too little"),
    "np.random": (wheel_variant(rng_use="global"), "draws from rng", "same seed gave"),
    "no validation": (wheel_variant(validate=False), "bad input", "a negative weight"),
    "Thrun's loop from particle 0": (
        wheel_variant(start=False),
        "starts at a random position",
        "the start is a uniformly random position on the wheel, not particle 0",
    ),
    "the walk from position 0": (
        lambda w, rng: wheel_gaps(w, rng, start=False),
        "starts at a random position",
        "u = rng.random()",
    ),
    "systematic, first draw": (systematic, "starts at a random position", "(always particle 0)"),
}


def lv_variant(pointers="one", normalise=True):
    def low_variance_resample(weights, rng):
        w = np.asarray(weights, dtype=float)
        _validate(w)
        n = len(w)
        c = np.cumsum(w / w.sum() if normalise else w)
        u = {
            "one": (rng.random() + np.arange(n)) / n,
            "many": rng.random(n),
            "zero": np.arange(n) / n,
        }[pointers]
        return np.minimum(np.searchsorted(c, u, side="right"), n - 1)

    return low_variance_resample


LV_WRONG = {
    "N random numbers": (lv_variant(pointers="many"), "exactly once", "not N of them"),
    "N random numbers, bounds": (lv_variant(pointers="many"), "floor(N w)", "ONE random"),
    "not normalised": (lv_variant(normalise=False), "floor(N w)", "normalise them first"),
    "r = 0": (lv_variant(pointers="zero"), "on average", "biased"),
    "r = 0, rng": (lv_variant(pointers="zero"), "draws from rng", "does not use the rng"),
}


def pose_variant(xy="weighted", yaw="circular"):
    def estimate_pose(particles, weights):
        p, w = np.asarray(particles), np.asarray(weights, dtype=float)
        wn = w / w.sum()
        x, y = {"weighted": wn @ p[:, :2], "mean": p[:, :2].mean(axis=0), "raw": w @ p[:, :2]}[xy]
        if yaw == "none":
            return np.array([x, y])
        th = {
            "circular": math.atan2(wn @ np.sin(p[:, 2]), wn @ np.cos(p[:, 2])),
            "arithmetic": wn @ p[:, 2],
            "zero": 0.0,
        }[yaw]
        return np.array([x, y, th])

    return estimate_pose


POSE_WRONG = {
    "arithmetic yaw": (pose_variant(yaw="arithmetic"), "circular", "arithmetic mean"),
    "no yaw (seed)": (pose_variant(yaw="none"), "weighted means", "never estimated"),
    "yaw 0": (pose_variant(yaw="zero"), "circular", "your yaw is 0"),
    "unweighted (seed)": (pose_variant(xy="mean"), "weighted means", "without their weights"),
    "not divided by sum": (pose_variant(xy="raw"), "weighted means", "do not sum to 1"),
    "no validation": (pose_variant(), "bad input", "instead of letting another error escape"),
}


STEP_WRONG = {
    "resamples always": (make_step(resample="always"), "high effective", "although the eff"),
    "resamples always, predict": (make_step(resample="always"), "noiseless", "although the eff"),
    "never resamples": (make_step(resample="never"), "low effective", "resample when the eff"),
    "threshold not times N": (make_step(resample="fraction"), "low effective", "fraction of N"),
    "weights not reset": (make_step(reset_weights=False), "low effective", "weights are reset"),
    "no prediction": (make_step(predict="none"), "noiseless", "did not move"),
    "odom frame added": (make_step(predict="world"), "noiseless", "in its own frame"),
    "prior forgotten": (make_step(prior=False), "high effective", "forget the old ones"),
    "weights before moving": (make_step(weight_moved=False), "high effective", "before moving"),
    "no None": (make_step(none_ok=False), "ips_pose=None", "raised"),
    "in place": (make_step(in_place=True), "inputs are unchanged", "changed the particles"),
    "np.random": (make_step(global_rng=True), "draws from rng", "same seed gave different"),
    "no validation": (make_step(validate=False), "bad input", "the message should name"),
}


WRONG = {
    "init_particles": INIT_WRONG,
    "ips_likelihood": IPS_WRONG,
    "normalize_log_weights": NORM_WRONG,
    "effective_sample_size": ESS_WRONG,
    "resampling_wheel": WHEEL_WRONG,
    "low_variance_resample": LV_WRONG,
    "estimate_pose": POSE_WRONG,
    "particle_filter_step": STEP_WRONG,
}
"""Each exercise's wrong answers: variant -> (function, part of the check's title, of the hint)."""


@pytest.mark.parametrize(
    ("name", "variant"), [(name, v) for name, table in WRONG.items() for v in sorted(table)]
)
def test_a_wrong_answer_fails_its_check_with_its_hint(name: str, variant: str) -> None:
    fn, title, hint = WRONG[name][variant]
    assert_fails_with(fn, name, title, hint)


def test_reports_show_input_expected_got_and_hint() -> None:
    report = report_of(ips_variant(dyaw="seed", form="seed"), "ips_likelihood")
    detail = next(r.detail for r in report.results if not r.passed)
    lines = detail.splitlines()
    assert [line.split(":")[0] for line in lines[:4]] == ["input", "expected", "got", "hint"]
    assert "ips_pose=[1.0, 2.0, 0.5]" in lines[0]
