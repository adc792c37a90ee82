"""Public checks of ``ips_likelihood`` (notebook 04): the Gaussian log-likelihood of IPS readings.

:func:`_ips_mistake` names the likely mistake behind wrong log-likelihoods: the seed lab's
``1 / (|dyaw| + d)`` weight and ``|a| - pi`` angle wrap, a likelihood instead of its log, a
missing factor 1/2, standard deviations for variances, a component ignored.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text
from labkit.checks.particle_filter.common import as_floats, expect_shape, quiet, stored
from labkit.checks.recurring import expect_refusals, expect_unchanged, refusal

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
OTHER_SIGMAS = (0.5, 0.1)
"""The second pair of sigmas of the Gaussian check (a constant cannot hide a sigma)."""
PERFECT_OFFSETS = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, 0.2], [1.0, -1.0, 1.0]])
"""Particles minus the reading in the perfect-particle check: the first one is the reading."""
WRAP_IPS = np.array([0.0, 0.0, -3.1])
WRAP_YAWS = np.array([-3.1, 3.1, 2.9, -2.8, 0.0, 1.0])
"""The reading and the yaws of the particles (at its position) of the wrapped check."""
MISTAKE_HINTS = {
    "unwrapped": WRAP_HINT,
    "seed_wrapped": SEED_WRAP_HINT,
    "negated": (
        "a farther particle must get a smaller log-likelihood: mind the minus sign. " + GAUSS_HINT
    ),
    "doubled": (
        "your log-likelihoods are twice too steep: the Gaussian exponent has a factor 1/2, "
        "-d^2 / (2 sigma^2)"
    ),
    "sigmas_not_squared": (
        "divide the squared differences by the variances sigma^2, not by the standard "
        "deviations sigma"
    ),
    "yaw_ignored": (
        "your log-likelihood ignores the yaw: the IPS measures yaw too, add -dyaw^2 / (2 "
        "sigma_yaw^2) with dyaw wrapped"
    ),
    "position_ignored": (
        "your log-likelihood ignores the position: add -(dx^2 + dy^2) / (2 sigma_xy^2)"
    ),
    "sigma_xy_for_yaw": "use sigma_yaw for the yaw difference and sigma_xy for the position",
    "sigma_yaw_for_xy": "use sigma_xy for the position and sigma_yaw for the yaw difference",
}
"""The hints of the stored mistakes' log-likelihoods (``clues["candidates"]``), tried in order
(each up to an additive constant)."""


def _ips_case(
    name: str, offsets: FloatArray, sxy: float = SIGMA_XY, syaw: float = SIGMA_YAW
) -> dict[str, Any]:
    return stored("ips_likelihood", name, offsets=offsets, sigma_xy=sxy, sigma_yaw=syaw)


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


def _ips_mistake(g: FloatArray, clues: dict[str, Any]) -> str:
    """The likely mistake behind log-likelihoods ``g`` of a stored case, from its ``clues``.

    ``clues`` (stored): ``right``, the right log-likelihoods (without a constant); ``perfect``,
    which particles sit exactly at the reading; ``seed_weights``, the seed lab's weight with
    the yaw difference wrapped, wrapped its way and not wrapped; ``candidates``, the
    log-likelihoods of the mistakes of :data:`MISTAKE_HINTS`.
    """
    right = stored_floats(clues["right"])
    finite = np.isfinite(g)
    if not np.all(finite) or np.any(np.isnan(g)):
        perfect = np.array(clues["perfect"], dtype=bool)
        if np.any(np.isposinf(g) & perfect):
            return SEED_WEIGHT_HINT
        return "some log-likelihoods are nan or inf: " + GAUSS_HINT
    with np.errstate(all="ignore"):
        for seed in stored_floats(clues["seed_weights"]):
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
    for name, values in clues["candidates"].items():
        if _const_offset(g, stored_floats(values)):
            return MISTAKE_HINTS[name]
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
    clues = _ips_case("perfect_particle", PERFECT_OFFSETS)["clues"]
    particles = IPS_POSE + PERFECT_OFFSETS
    g, got, shown = _ips_call(fn, particles, IPS_POSE, SIGMA_XY, SIGMA_YAW)
    expected = Text("finite values, the first one the largest")
    if not np.all(np.isfinite(g)):
        raise Mismatch(shown, expected, got, _ips_mistake(g, clues))
    if not np.all(g[0] > g[1:]):
        hint = _ips_mistake(g, clues)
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
    # then another pair of sigmas, so that constants that hide a sigma cannot pass
    for name, (sxy, syaw) in (("gaussian", (SIGMA_XY, SIGMA_YAW)), ("other_sigmas", OTHER_SIGMAS)):
        case = _ips_case(name, IPS_OFFSETS, sxy, syaw)
        g, got, shown = _ips_call(fn, particles, IPS_POSE, sxy, syaw)
        want = stored_floats(case["want"])
        if not _const_offset(g, want):
            expected = Text(f"{np.round(want, 4).tolist()} + any constant")
            raise Mismatch(shown, expected, got, _ips_mistake(g, case["clues"]))


@public_check(
    "ips_likelihood",
    "the yaw difference is wrapped: yaw 3.1 is 0.083 rad from an IPS yaw of -3.1, not 6.2",
)
def check_ips_wrapped(fn: Fn) -> None:
    """Particles at the reading's position, yaws on both sides of +-pi."""
    particles = np.column_stack([np.zeros(6), np.zeros(6), WRAP_YAWS])
    g, got, shown = _ips_call(fn, particles, WRAP_IPS, SIGMA_XY, SIGMA_YAW)
    case = _ips_case("wrapped", particles - WRAP_IPS)
    want = stored_floats(case["want"])
    if not _const_offset(g, want):
        expected = Text(f"{np.round(want, 4).tolist()} + any constant")
        raise Mismatch(shown, expected, got, _ips_mistake(g, case["clues"]))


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


IPS_RAISES = (
    "ValueError naming the argument: particles not (N, 3) or empty or non-finite, a reading not "
    "(3,) or non-finite, a sigma that is not a finite number > 0"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "ips_likelihood",
    "bad input raises ValueError naming the argument: particles of shape (4, 2), no particles "
    "([]), a particle with inf, ips_pose of shape (4,) or with nan, sigma_xy = -0.4, "
    "sigma_yaw = 0",
)
def check_ips_bad_input(fn: Fn) -> None:
    """The errors of the docstring; the message names the argument."""
    good = {
        "particles": np.array([[0.0, 0.0, 0.0], [1.0, -0.5, 1.5], [0.4, -1.1, 2.2]]),
        "ips_pose": np.array([0.5, -1.0, 2.0]),
        "sigma_xy": 0.4,
        "sigma_yaw": 0.1,
    }
    calls = [
        refusal("particles", good, particles=np.zeros((4, 2))),
        refusal("particles", good, particles=np.array([])),
        refusal("particles", good, particles=np.array([[0.0, 0.0, 0.0], [math.inf, 1.0, 0.0]])),
        refusal("ips_pose", good, ips_pose=np.array([0.5, -1.0, 2.0, 1.0])),
        refusal("ips_pose", good, ips_pose=np.array([0.5, -1.0, math.nan])),
        refusal("sigma_xy", good, sigma_xy=-0.4),
        refusal("sigma_yaw", good, sigma_yaw=0.0),
    ]
    expect_refusals(fn, calls, IPS_RAISES)
