"""Public checks of ``ips_likelihood`` (notebook 04): the Gaussian log-likelihood of IPS readings.

:func:`_ips_mistake` names the likely mistake behind wrong log-likelihoods: the seed lab's
``1 / (|dyaw| + d)`` weight and ``|a| - pi`` angle wrap, a likelihood instead of its log, a
missing factor 1/2, standard deviations for variances, a component ignored.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import Text
from labkit.checks.particle_filter.common import (
    PI,
    FloatArray,
    Fn,
    as_floats,
    expect_shape,
    log_gauss,
    quiet,
    wrap_angles,
)
from labkit.checks.recurring import expect_unchanged

SEED_WEIGHT_HINT = (
    "that is the seed lab's weight 1 / (|dyaw| + d): it is not a likelihood (no probability "
    "density of the IPS noise) and it divides by zero for a particle exactly at the reading. "
    "Return the Gaussian log-likelihood -(dx^2 + dy^2) / (2 sigma_xy^2) - dyaw^2 / (2 "
    "sigma_yaw^2), plus any constant"
)
GAUSS_HINT = (
    "the log-likelihood of a particle is -(dx^2 + dy^2) / (2 sigma_xy^2) - dyaw^2 / (2 "
    "sigma_yaw^2) + a constant, with (dx, dy, dyaw) the particle minus the IPS reading and "
    "dyaw wrapped to [-pi, pi)"
)
WRAP_HINT = (
    "the yaw difference must be wrapped to [-pi, pi) before squaring: yaws 3.1 and -3.1 are "
    "0.083 rad apart, not 6.2"
)
SEED_WRAP_HINT = (
    "your yaw difference is wrapped like the seed lab's angDiff, |a| - pi for |a| >= pi: that "
    "is wrong by pi (6.2 rad gives 3.06, not 0.083). The distance the other way round the "
    "circle is 2 pi - |a|; simpler: wrap a to [-pi, pi) with your wrap_angle"
)
IPS_POSE = np.array([1.0, 2.0, 0.5])
SIGMA_XY, SIGMA_YAW = 0.3, 0.2
IPS_OFFSETS = np.array(
    [
        [0.0, 0.0, 0.0],
        [0.3, 0.0, 0.0],
        [0.0, -0.6, 0.0],
        [0.2, 0.1, 0.25],
        [-0.5, 0.4, -0.4],
        [0.0, 0.0, 0.6],
        [0.1, 0.1, -1.2],
    ]
)
"""Particles minus the IPS reading in the Gaussian check (no yaw crosses +-pi)."""


def _ips_shown(particles: FloatArray, ips: FloatArray, sxy: float, syaw: float) -> Text:
    with np.printoptions(precision=4, suppress=True):
        rows = np.array2string(particles, separator=", ").replace("\n", "")
    return Text(f"particles={rows}, ips_pose={ips.tolist()}, sigma_xy={sxy}, sigma_yaw={syaw}")


def _ips_call(
    fn: Fn, particles: FloatArray, ips: FloatArray, sxy: float, syaw: float
) -> tuple[FloatArray, Any, Text]:
    """The student's log-likelihoods as floats, shape (N,), and the raw result."""
    shown = _ips_shown(particles, ips, sxy, syaw)
    n = particles.shape[0]
    expected = Text(f"{n} log-likelihoods, shape ({n},)")
    try:
        got = quiet(fn, particles.copy(), ips.copy(), sxy, syaw)
    except ZeroDivisionError:
        raise Mismatch(shown, expected, Text("ZeroDivisionError"), SEED_WEIGHT_HINT) from None
    arr = as_floats(got, shown, expected, f"a float array of shape ({n},), one per particle")
    expect_shape(arr, (n,), shown, expected, got, "one log-likelihood per particle")
    return arr, got, shown


def _const_offset(a: FloatArray, b: FloatArray) -> bool:
    """Whether ``a - b`` is the same number everywhere (all finite)."""
    d = a - b
    return bool(np.all(np.isfinite(d))) and np.ptp(d) <= 1e-7 * (1.0 + np.max(np.abs(b)))


def _ips_mistake(g: FloatArray, off: FloatArray, sxy: float, syaw: float) -> str:
    """The likely mistake behind log-likelihoods ``g`` of particles at offsets ``off``."""
    dx, dy, dyaw_raw = off.T
    d2 = dx**2 + dy**2
    dyaw = wrap_angles(dyaw_raw)
    seed_dyaw = np.where(np.abs(dyaw_raw) >= PI, np.abs(dyaw_raw) - PI, np.abs(dyaw_raw))
    right = log_gauss(d2, dyaw, sxy, syaw)
    finite = np.isfinite(g)
    if not np.all(finite) or np.any(np.isnan(g)):
        perfect = (d2 == 0) & (dyaw == 0)
        if np.any(np.isposinf(g) & perfect):
            return SEED_WEIGHT_HINT
        return "some log-likelihoods are nan or inf: " + GAUSS_HINT
    with np.errstate(all="ignore"):
        for dyaw_try in (np.abs(dyaw), seed_dyaw, np.abs(dyaw_raw)):
            seed = 1.0 / (np.sqrt(d2) + dyaw_try)
            ok = np.isfinite(seed)
            if np.any(ok) and (
                _ratio_const(g[ok], seed[ok]) or _const_offset(g[ok], np.log(seed[ok]))
            ):
                return SEED_WEIGHT_HINT
        if np.all(g > 0) and _const_offset(np.log(g), right):
            return (
                "you return the likelihood, not its log: return the exponent itself "
                "(-d^2 / (2 sigma^2) ...), without np.exp; logs add where likelihoods multiply, "
                "and they do not underflow to 0"
            )
    candidates = [
        (log_gauss(d2, dyaw_raw, sxy, syaw), WRAP_HINT),
        (log_gauss(d2, seed_dyaw, sxy, syaw), SEED_WRAP_HINT),
        (
            -right,
            "a farther particle must get a smaller log-likelihood: mind the minus sign. "
            + GAUSS_HINT,
        ),
        (
            2 * right,
            "your log-likelihoods are twice too steep: the Gaussian exponent has a "
            "factor 1/2, -d^2 / (2 sigma^2)",
        ),
        (
            -d2 / (2 * sxy) - dyaw**2 / (2 * syaw),
            "divide the squared differences by the "
            "variances sigma^2, not by the standard deviations sigma",
        ),
        (
            -d2 / (2 * sxy**2),
            "your log-likelihood ignores the yaw: the IPS measures yaw too, "
            "add -dyaw^2 / (2 sigma_yaw^2) with dyaw wrapped",
        ),
        (
            -(dyaw**2) / (2 * syaw**2),
            "your log-likelihood ignores the position: add -(dx^2 + dy^2) / (2 sigma_xy^2)",
        ),
        (
            -(d2 + dyaw**2) / (2 * sxy**2),
            "use sigma_yaw for the yaw difference and sigma_xy for the position",
        ),
        (
            -(dx**2 + dy**2 + dyaw**2) / (2 * syaw**2),
            "use sigma_xy for the position and sigma_yaw for the yaw difference",
        ),
    ]
    for values, hint in candidates:
        if _const_offset(g, values):
            return hint
    return GAUSS_HINT


def _ratio_const(a: FloatArray, b: FloatArray) -> bool:
    """Whether ``a`` is a positive multiple of ``b`` (both finite and non-zero)."""
    if np.any(b == 0) or not np.all(np.isfinite(a / b)):
        return False
    r = a / b
    return bool(np.all(r > 0)) and np.ptp(r) <= 1e-7 * np.max(np.abs(r))


@public_check(
    "ips_likelihood",
    "a particle exactly at the IPS reading gets a finite log-likelihood, the highest",
)
def check_ips_perfect_particle(fn: Fn) -> None:
    """The seed's 1 / (|dyaw| + d) divides by zero here."""
    off = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, 0.2], [1.0, -1.0, 1.0]])
    particles = IPS_POSE + off
    g, got, shown = _ips_call(fn, particles, IPS_POSE, SIGMA_XY, SIGMA_YAW)
    expected = Text("finite values, the first one the largest")
    if not np.all(np.isfinite(g)):
        raise Mismatch(shown, expected, got, _ips_mistake(g, off, SIGMA_XY, SIGMA_YAW))
    if not np.all(g[0] > g[1:]):
        hint = _ips_mistake(g, off, SIGMA_XY, SIGMA_YAW)
        if hint == GAUSS_HINT:
            hint = "the particle at the reading must be the most likely one: " + GAUSS_HINT
        raise Mismatch(shown, expected, got, hint)


@public_check(
    "ips_likelihood",
    "differences of log-likelihoods match the Gaussian -(dx^2 + dy^2) / (2 sigma_xy^2) - "
    "dyaw^2 / (2 sigma_yaw^2)",
)
def check_ips_gaussian(fn: Fn) -> None:
    """Seven particles around the reading; any additive constant is fine."""
    particles = IPS_POSE + IPS_OFFSETS
    g, got, shown = _ips_call(fn, particles, IPS_POSE, SIGMA_XY, SIGMA_YAW)
    d2 = IPS_OFFSETS[:, 0] ** 2 + IPS_OFFSETS[:, 1] ** 2
    want = log_gauss(d2, IPS_OFFSETS[:, 2], SIGMA_XY, SIGMA_YAW)
    if not _const_offset(g, want):
        expected = Text(f"{np.round(want, 4).tolist()} + any constant")
        raise Mismatch(shown, expected, got, _ips_mistake(g, IPS_OFFSETS, SIGMA_XY, SIGMA_YAW))
    # another pair of sigmas, so that constants that hide a sigma cannot pass
    g2, got2, shown2 = _ips_call(fn, particles, IPS_POSE, 0.5, 0.1)
    want2 = log_gauss(d2, IPS_OFFSETS[:, 2], 0.5, 0.1)
    if not _const_offset(g2, want2):
        expected = Text(f"{np.round(want2, 4).tolist()} + any constant")
        raise Mismatch(shown2, expected, got2, _ips_mistake(g2, IPS_OFFSETS, 0.5, 0.1))


@public_check(
    "ips_likelihood",
    "the yaw difference is wrapped: yaw 3.1 is 0.083 rad from an IPS yaw of -3.1, not 6.2",
)
def check_ips_wrapped(fn: Fn) -> None:
    """Particles at the reading's position, yaws on both sides of +-pi."""
    ips = np.array([0.0, 0.0, -3.1])
    yaws = np.array([-3.1, 3.1, 2.9, -2.8, 0.0, 1.0])
    particles = np.column_stack([np.zeros(6), np.zeros(6), yaws])
    g, got, shown = _ips_call(fn, particles, ips, SIGMA_XY, SIGMA_YAW)
    off = particles - ips
    want = log_gauss(np.zeros(6), wrap_angles(off[:, 2]), SIGMA_XY, SIGMA_YAW)
    if not _const_offset(g, want):
        expected = Text(f"{np.round(want, 4).tolist()} + any constant")
        raise Mismatch(shown, expected, got, _ips_mistake(g, off, SIGMA_XY, SIGMA_YAW))


@public_check(
    "ips_likelihood", "one value per particle (also for one particle); the inputs are unchanged"
)
def check_ips_shape_and_inputs(fn: Fn) -> None:
    """N = 1, and the particles and the reading are not modified."""
    one = (IPS_POSE + IPS_OFFSETS[3]).reshape(1, 3)
    _ips_call(fn, one, IPS_POSE, SIGMA_XY, SIGMA_YAW)
    particles = IPS_POSE + IPS_OFFSETS
    ips = IPS_POSE + 0.0
    p_in, ips_in = particles.copy(), ips.copy()
    shown = _ips_shown(particles, ips, SIGMA_XY, SIGMA_YAW)
    quiet(fn, p_in, ips_in, SIGMA_XY, SIGMA_YAW)
    expect_unchanged(particles, p_in, shown, "particles")
    expect_unchanged(ips, ips_in, shown, "ips_pose")
