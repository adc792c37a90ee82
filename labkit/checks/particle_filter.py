"""Public checks of notebook 04 (the particle filter).

Each check runs the student's function on a small case built here from first principles (the
Gaussian formula, the weights' multinomial expectation, the floor/ceil bounds of systematic
resampling, a circular mean worked out by hand) and, when the answer is wrong, names the likely
mistake: the seed lab's ``1 / (|dyaw| + d)`` weight, its ``|a| - pi`` angle wrap, weights
normalised in linear space (``0 / 0`` for log-weights of -1000), resamplers returning weights
instead of indices or starting one slot off, low-variance resampling with N random numbers, a
yaw averaged arithmetically (or not at all, as in the seed), a filter step that resamples always
or never, inputs changed in place, ``np.random`` instead of the ``rng`` argument.

Nothing here uses the hidden solutions, and the hidden tests use other cases. Statistical checks
use fixed seeds, so a given function always gets the same report.

Examples
--------
>>> from labkit.checks import run_checks
>>> def effective_sample_size(weights):
...     return float(np.sum(np.asarray(weights) ** 2))
>>> report = run_checks(effective_sample_size)
>>> report.passed
False
>>> "reciprocal" in str(report)
True
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import KitError, Mismatch, public_check
from labkit.filtering import FilterParams

__all__ = ["BOUNDS_TEXT", "P_MIN"]

PI = math.pi
TAU = 2.0 * math.pi
ATOL = 1e-9
"""Absolute tolerance of the exact comparisons, in the units of the values compared."""

P_MIN = 1e-4
"""A statistical check fails when its p-value is below this (fixed seeds: always the same)."""

Fn = Callable[..., Any]
FloatArray = NDArray[np.float64]


# ----------------------------------------------------------------------------- helpers
class _Text:
    """A value shown verbatim in a report: its ``repr`` is the text itself."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _quiet(fn: Fn, *args: Any) -> Any:
    """``fn(*args)`` with numpy's floating-point warnings silenced: the check explains them."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return fn(*args)


def _wrap(a: Any) -> FloatArray:
    """Angles wrapped to [-pi, pi)."""
    w = np.mod(np.asarray(a, dtype=np.float64) + PI, TAU) - PI
    return np.where(w >= PI, w - TAU, w)


def _floats(got: Any, shown: Any, expected: Any, what: str) -> FloatArray:
    """``got`` as a float array, or a Mismatch saying what came back instead."""
    if got is None:
        raise Mismatch(
            shown, expected, None, "your function returned None: did you forget the `return`?"
        )
    try:
        return np.asarray(got, dtype=np.float64)
    except (TypeError, ValueError):
        raise Mismatch(shown, expected, got, f"return {what}") from None


def _same_shape(
    arr: FloatArray, shape: tuple[int, ...], shown: Any, expected: Any, got: Any, what: str
) -> None:
    if arr.shape != shape:
        raise Mismatch(
            shown, expected, got, f"return {what}, shape {shape}; yours has shape {arr.shape}"
        )


def _unchanged(before: Any, after: Any, name: str, shown: Any) -> None:
    """A Mismatch when the function changed its argument ``name`` in place."""
    if not np.array_equal(np.asarray(before), np.asarray(after), equal_nan=True):
        raise Mismatch(
            shown,
            _Text(f"{name} left as it was"),
            _Text(f"{name} became {np.asarray(after)!r}"),
            f"your function changed the {name} array it was given (in place: {name}[...] = "
            f"..., {name} -= ..., {name} /= ...): compute a new array, or work on a copy "
            f"(np.array({name}, dtype=float) copies, np.asarray does not)",
        )


RNG_SAME_HINT = (
    "two generators with the same seed gave different results: draw every random number from "
    "the rng argument (rng.random, rng.uniform, rng.normal), never from np.random.* or random.*"
)
RNG_DIFFERENT_HINT = (
    "generators with different seeds gave the same result: your function does not use the rng "
    "it is given (a fixed seed inside, or np.random.seed?): draw from rng"
)


def _check_uses_rng(fn: Fn, args: Callable[[], tuple[Any, ...]], shown: Any) -> None:
    """Same seed, same result; other seed, other result (``args()`` gives fresh arguments)."""
    runs = [_quiet(fn, *args(), np.random.default_rng(seed)) for seed in (7, 7, 8)]
    flat = [_flatten(r) for r in runs]
    if not _equal(flat[0], flat[1]):
        raise Mismatch(
            shown, _Text("equal results for seed 7 twice"), _Text("different"), RNG_SAME_HINT
        )
    if _equal(flat[0], flat[2]):
        raise Mismatch(
            shown, _Text("different results for seeds 7 and 8"), _Text("equal"), RNG_DIFFERENT_HINT
        )


def _flatten(result: Any) -> list[FloatArray]:
    parts = result if isinstance(result, tuple | list) and len(result) <= 3 else (result,)
    out = []
    for p in parts:
        try:
            out.append(np.asarray(p, dtype=np.float64))
        except (TypeError, ValueError):
            out.append(np.asarray([np.nan]))
    return out


def _equal(a: list[FloatArray], b: list[FloatArray]) -> bool:
    return len(a) == len(b) and all(
        x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
        for x, y in zip(a, b, strict=True)
    )


def _raises_value_error(fn: Fn, args: tuple[Any, ...], shown: Any, why: str) -> None:
    """A Mismatch unless ``fn(*args)`` raises ValueError (the kit's error for bad input)."""
    try:
        got = _quiet(fn, *args)
    except ValueError:
        return
    except NotImplementedError:
        raise
    except Exception as exc:
        raise Mismatch(
            shown,
            _Text("ValueError"),
            _Text(f"{type(exc).__name__}: {exc}"),
            f"{why}: raise ValueError with a message naming the argument, what was expected "
            "and what was found, instead of letting another error escape",
        ) from None
    raise Mismatch(
        shown,
        _Text("ValueError"),
        got,
        f'{why}: check the input first, e.g. `if ...: raise ValueError(f"... found {{...}}")`',
    )


# ----------------------------------------------------------------------------- init_particles
BOUNDS_TEXT = "bounds = (xmin, ymin, xmax, ymax)"
"""The layout of ``init_particles``' ``bounds``: that of ``labkit.world.World.bounds``."""

INIT_BOX = (1.0, -3.0, 4.0, 2.0)
"""The box (xmin, ymin, xmax, ymax) the init checks use, metres. Read as (xmin, xmax, ymin,
ymax) it would put every particle outside, so that mistake shows."""

Box = tuple[float, float, float, float]


def _init_shown(n: int, box: Box = INIT_BOX) -> _Text:
    return _Text(f"n={n}, bounds={box} ({BOUNDS_TEXT}), rng")


def _init_particles(fn: Fn, n: int, seed: int, box: Box = INIT_BOX) -> FloatArray:
    shown = _init_shown(n, box)
    got = _quiet(fn, n, box, np.random.default_rng(seed))
    expected = _Text(f"an array of shape ({n}, 3): one (x, y, yaw) row per particle")
    arr = _floats(got, shown, expected, "a float array of particles, shape (n, 3)")
    if arr.shape == (3, n) and n != 3:
        raise Mismatch(
            shown,
            expected,
            _Text(f"shape {arr.shape}"),
            "one row per particle: np.column_stack([x, y, yaw]) gives (n, 3); "
            "np.array([x, y, yaw]) gives (3, n)",
        )
    _same_shape(
        arr,
        (n, 3),
        shown,
        expected,
        _Text(f"shape {arr.shape}"),
        "one (x, y, yaw) row per particle",
    )
    return arr


@public_check("init_particles", "returns n particles (x, y, yaw), an array of shape (n, 3)")
def check_init_shape(fn: Fn) -> None:
    """n = 500 and n = 1."""
    for n in (500, 1):
        _init_particles(fn, n, seed=11)


@public_check(
    "init_particles",
    "every particle lies in the box, and every yaw in [-pi, pi)",
)
def check_init_inside(fn: Fn) -> None:
    """All of 2000 particles inside the box; the yaws in the half-open interval."""
    n = 2000
    xmin, ymin, xmax, ymax = INIT_BOX
    p = _init_particles(fn, n, seed=12)
    shown = _init_shown(n)
    x, y, yaw = p.T
    expected = _Text(f"x in [{xmin}, {xmax}], y in [{ymin}, {ymax}], yaw in [-pi, pi)")
    got = _Text(
        f"x in [{x.min():.3f}, {x.max():.3f}], y in [{y.min():.3f}, {y.max():.3f}], "
        f"yaw in [{yaw.min():.3f}, {yaw.max():.3f}]"
    )
    if not np.all(np.isfinite(p)):
        raise Mismatch(shown, expected, got, "some particles are nan or inf")
    x_ok = np.all((x >= xmin) & (x <= xmax))
    y_ok = np.all((y >= ymin) & (y <= ymax))
    if not (x_ok and y_ok):
        b = INIT_BOX
        if _within(x, b[0], b[1]) and _within(y, b[2], b[3]):
            hint = (
                f"{BOUNDS_TEXT}, the order of World.bounds, not (xmin, xmax, ymin, ymax): x is "
                "uniform in [bounds[0], bounds[2]] and y in [bounds[1], bounds[3]]"
            )
        elif _within(x, ymin, ymax) and _within(y, xmin, xmax):
            hint = "x and y are swapped: x lies in [xmin, xmax], y in [ymin, ymax]"
        elif np.all((p[:, :2] >= 0) & (p[:, :2] < 1)):
            hint = (
                "your positions are in [0, 1): scale them to the box, x = xmin + (xmax - xmin) "
                "* u, or draw rng.uniform(xmin, xmax, size=n)"
            )
        else:
            hint = (
                f"positions must lie in the box, {BOUNDS_TEXT}: x uniform in [xmin, xmax], y "
                "uniform in [ymin, ymax]"
            )
        raise Mismatch(shown, expected, got, hint)
    if not np.all((yaw >= -PI) & (yaw < PI)):
        if np.all((yaw >= 0) & (yaw < TAU)):
            hint = "yaw must lie in [-pi, pi), not [0, 2 pi): rng.uniform(-np.pi, np.pi, size=n)"
        elif yaw.max() > 2 * TAU:
            hint = "yaw is in radians, not degrees: rng.uniform(-np.pi, np.pi, size=n)"
        else:
            hint = "every yaw must lie in [-pi, pi): rng.uniform(-np.pi, np.pi, size=n)"
        raise Mismatch(shown, expected, got, hint)


@public_check(
    "init_particles",
    "uniform: x, y and yaw each pass a Kolmogorov-Smirnov test, and are independent",
)
def check_init_uniform(fn: Fn) -> None:
    """4000 particles: KS against the uniform law of each coordinate, and no correlation."""
    n = 4000
    xmin, ymin, xmax, ymax = INIT_BOX
    p = _init_particles(fn, n, seed=13)
    shown = _init_shown(n)
    from scipy import stats  # here, not at the top: scipy.stats costs 0.5 s to import

    for k, (name, lo, hi) in enumerate([("x", xmin, xmax), ("y", ymin, ymax), ("yaw", -PI, PI)]):
        col = p[:, k]
        pvalue = stats.kstest(col, stats.uniform(loc=lo, scale=hi - lo).cdf).pvalue
        if pvalue < P_MIN:
            spread = f"mean {col.mean():.3f}, std {col.std():.3f}"
            want = f"mean {(lo + hi) / 2:.3f}, std {(hi - lo) / math.sqrt(12):.3f}"
            if np.ptp(col) == 0:
                hint = f"every particle has the same {name}: draw one value per particle, size=n"
            else:
                hint = (
                    f"{name} is not uniform over [{lo:.4g}, {hi:.4g}] (KS p = {pvalue:.2g}): "
                    "use rng.uniform(low, high, size=n), not rng.normal or a grid"
                )
            raise Mismatch(shown, _Text(f"{name} uniform: {want}"), _Text(spread), hint)
    corr = np.corrcoef(p.T)
    worst = np.max(np.abs(corr[np.triu_indices(3, 1)]))
    if worst > 5.0 / math.sqrt(n):
        raise Mismatch(
            shown,
            _Text("x, y and yaw uncorrelated"),
            _Text(f"correlation {worst:.3f}"),
            "x, y and yaw must be drawn independently: one rng.uniform(..., size=n) call each, "
            "not the same random numbers scaled three ways",
        )


@public_check("init_particles", "draws from rng: the same seed gives the same particles")
def check_init_rng(fn: Fn) -> None:
    """Seeds 7, 7 and 8."""
    _check_uses_rng(fn, lambda: (300, INIT_BOX), _init_shown(300))


@public_check(
    "init_particles",
    "bad input: n = 0 or a negative n, and an empty box, raise ValueError",
)
def check_init_bad_input(fn: Fn) -> None:
    """n = 0, n = -5, xmax < xmin."""
    rng = np.random.default_rng(0)
    for n in (0, -5):
        _raises_value_error(fn, (n, INIT_BOX, rng), _init_shown(n), f"n = {n} particles")
    empty = (4.0, -3.0, 1.0, 2.0)
    _raises_value_error(fn, (10, empty, rng), _init_shown(10, empty), "a box with xmax < xmin")


def _within(a: FloatArray, lo: float, hi: float) -> bool:
    """Whether every value lies between ``lo`` and ``hi``, whichever is smaller."""
    return bool(np.all((a >= min(lo, hi)) & (a <= max(lo, hi))))


# ----------------------------------------------------------------------------- ips_likelihood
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


def _ips_shown(particles: FloatArray, ips: FloatArray, sxy: float, syaw: float) -> _Text:
    with np.printoptions(precision=4, suppress=True):
        rows = np.array2string(particles, separator=", ").replace("\n", "")
    return _Text(f"particles={rows}, ips_pose={ips.tolist()}, sigma_xy={sxy}, sigma_yaw={syaw}")


def _log_gauss(d2: FloatArray, dyaw: FloatArray, sxy: float, syaw: float) -> FloatArray:
    """The log-likelihood without its constant, from squared distances and yaw differences."""
    return -d2 / (2 * sxy**2) - dyaw**2 / (2 * syaw**2)


def _ips_call(
    fn: Fn, particles: FloatArray, ips: FloatArray, sxy: float, syaw: float
) -> tuple[FloatArray, Any, _Text]:
    """The student's log-likelihoods as floats, shape (N,), and the raw result."""
    shown = _ips_shown(particles, ips, sxy, syaw)
    n = particles.shape[0]
    expected = _Text(f"{n} log-likelihoods, shape ({n},)")
    try:
        got = _quiet(fn, particles.copy(), ips.copy(), sxy, syaw)
    except ZeroDivisionError:
        raise Mismatch(shown, expected, _Text("ZeroDivisionError"), SEED_WEIGHT_HINT) from None
    arr = _floats(got, shown, expected, f"a float array of shape ({n},), one per particle")
    _same_shape(arr, (n,), shown, expected, got, "one log-likelihood per particle")
    return arr, got, shown


def _const_offset(a: FloatArray, b: FloatArray) -> bool:
    """Whether ``a - b`` is the same number everywhere (all finite)."""
    d = a - b
    return bool(np.all(np.isfinite(d))) and np.ptp(d) <= 1e-7 * (1.0 + np.max(np.abs(b)))


def _ips_mistake(g: FloatArray, off: FloatArray, sxy: float, syaw: float) -> str:
    """The likely mistake behind log-likelihoods ``g`` of particles at offsets ``off``."""
    dx, dy, dyaw_raw = off.T
    d2 = dx**2 + dy**2
    dyaw = _wrap(dyaw_raw)
    seed_dyaw = np.where(np.abs(dyaw_raw) >= PI, np.abs(dyaw_raw) - PI, np.abs(dyaw_raw))
    right = _log_gauss(d2, dyaw, sxy, syaw)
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
        (_log_gauss(d2, dyaw_raw, sxy, syaw), WRAP_HINT),
        (_log_gauss(d2, seed_dyaw, sxy, syaw), SEED_WRAP_HINT),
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
    expected = _Text("finite values, the first one the largest")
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
    want = _log_gauss(d2, IPS_OFFSETS[:, 2], SIGMA_XY, SIGMA_YAW)
    if not _const_offset(g, want):
        expected = _Text(f"{np.round(want, 4).tolist()} + any constant")
        raise Mismatch(shown, expected, got, _ips_mistake(g, IPS_OFFSETS, SIGMA_XY, SIGMA_YAW))
    # another pair of sigmas, so that constants that hide a sigma cannot pass
    g2, got2, shown2 = _ips_call(fn, particles, IPS_POSE, 0.5, 0.1)
    want2 = _log_gauss(d2, IPS_OFFSETS[:, 2], 0.5, 0.1)
    if not _const_offset(g2, want2):
        expected = _Text(f"{np.round(want2, 4).tolist()} + any constant")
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
    want = _log_gauss(np.zeros(6), _wrap(off[:, 2]), SIGMA_XY, SIGMA_YAW)
    if not _const_offset(g, want):
        expected = _Text(f"{np.round(want, 4).tolist()} + any constant")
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
    _quiet(fn, p_in, ips_in, SIGMA_XY, SIGMA_YAW)
    _unchanged(particles, p_in, "particles", shown)
    _unchanged(ips, ips_in, "ips_pose", shown)


# ----------------------------------------------------------------------------- normalize
LOG_SPACE_HINT = (
    "normalise in log space: subtract the largest log-weight before np.exp (the log-sum-exp "
    "trick), w = np.exp(lw - lw.max()); w /= w.sum(). np.exp(-1000.0) underflows to 0 and "
    "0 / 0 is nan; np.exp(1000.0) overflows to inf"
)


def _normalize_call(fn: Fn, lw: FloatArray) -> tuple[FloatArray, Any, _Text]:
    shown = _Text(f"log_weights={lw.tolist()}")
    n = lw.size
    expected = _softmax(lw)
    got = _quiet(fn, lw.copy())
    arr = _floats(got, shown, expected, f"a float array of {n} weights")
    _same_shape(arr, (n,), shown, expected, got, "one weight per particle")
    return arr, got, shown


def _softmax(lw: FloatArray) -> FloatArray:
    w = np.exp(lw - np.max(lw))
    return w / w.sum()


def _normalize_hint(lw: FloatArray, g: FloatArray) -> str:
    want = _softmax(lw)
    with np.errstate(all="ignore"):
        if np.any(np.isnan(g)) or np.any(np.isinf(g)):
            return LOG_SPACE_HINT
        if np.allclose(np.exp(g), want, rtol=1e-9, atol=1e-12):
            return (
                "you return the normalised log-weights: return the weights themselves, "
                "np.exp of them (they sum to 1)"
            )
        if np.allclose(g, lw / lw.sum(), rtol=1e-9, atol=1e-12):
            return "log-weights are logarithms: exponentiate them, then divide by the sum"
        if np.allclose(g, np.exp(lw), rtol=1e-9, atol=1e-300):
            return "divide the weights by their sum, so that they add up to 1"
        if np.allclose(g * g.sum() if g.sum() else g, want, rtol=1e-6):
            return "the weights must sum to 1"
    return "weights are exp(log_weights) / sum(exp(log_weights)), computed in log space"


def _compare_weights(fn: Fn, lw: FloatArray) -> None:
    g, got, shown = _normalize_call(fn, lw)
    want = _softmax(lw)
    if not np.allclose(g, want, rtol=1e-9, atol=1e-15):
        raise Mismatch(shown, want, got, _normalize_hint(lw, g))


@public_check("normalize_log_weights", "log([1, 2, 3, 4]) gives the weights [0.1, 0.2, 0.3, 0.4]")
def check_normalize_small(fn: Fn) -> None:
    """Exact small case, and a uniform one."""
    _compare_weights(fn, np.log([1.0, 2.0, 3.0, 4.0]))
    _compare_weights(fn, np.full(5, -2.5))


@public_check(
    "normalize_log_weights",
    "log-weights of -1000 (and +1000) give proper weights, not nan: computed in log space",
)
def check_normalize_extreme(fn: Fn) -> None:
    """exp underflows below about -745 and overflows above about 709."""
    _compare_weights(fn, np.array([-1000.0, -1001.0, -1002.0, -1005.0]))
    _compare_weights(fn, np.array([1000.0, 999.0, 1000.5]))
    _compare_weights(fn, np.array([-1e4, -1e4 - 3.0, -2e4]))


@public_check(
    "normalize_log_weights", "a log-weight of -inf (an impossible particle) gets weight 0"
)
def check_normalize_minus_inf(fn: Fn) -> None:
    """[-inf, 0, log 3] -> [0, 0.25, 0.75]."""
    _compare_weights(fn, np.array([-np.inf, 0.0, math.log(3.0)]))


@public_check(
    "normalize_log_weights", "returns a new float array of shape (N,); the input is unchanged"
)
def check_normalize_inputs(fn: Fn) -> None:
    """The caller's log-weights stay as they were (N = 1 works too)."""
    _compare_weights(fn, np.array([-7.25]))
    lw = np.array([-1000.0, -1001.0, -999.5])
    before = lw.copy()
    _quiet(fn, lw)
    _unchanged(before, lw, "log_weights", _Text(f"log_weights={before.tolist()}"))


@public_check(
    "normalize_log_weights",
    "bad input: a nan log-weight, all -inf, or no log-weight at all raise ValueError",
)
def check_normalize_bad_input(fn: Fn) -> None:
    """nan, all -inf, empty."""
    for lw, why in [
        (np.array([0.0, np.nan, -1.0]), "a nan log-weight"),
        (np.array([-np.inf, -np.inf]), "every log-weight -inf (no particle is possible)"),
        (np.array([], dtype=float), "an empty array of log-weights"),
    ]:
        _raises_value_error(fn, (lw,), _Text(f"log_weights={lw.tolist()}"), why)


# ----------------------------------------------------------------------------- ESS
def _ess_call(fn: Fn, w: FloatArray) -> tuple[float, Any, _Text]:
    shown = _Text(f"weights={w.tolist()}")
    want = 1.0 / np.sum((w / w.sum()) ** 2)
    got = _quiet(fn, w.copy())
    if got is None:
        raise Mismatch(
            shown, want, None, "your function returned None: did you forget the `return`?"
        )
    if np.ndim(got) != 0:
        raise Mismatch(
            shown,
            want,
            got,
            f"return one number, not an array of shape "
            f"{np.shape(got)}: np.sum adds up the whole array",
        )
    try:
        return float(got), got, shown
    except (TypeError, ValueError):
        raise Mismatch(shown, want, got, "return a float") from None


@public_check(
    "effective_sample_size",
    "uniform weights give N, one weight of 1 gives 1, [0.5, 0.5, 0, 0] gives 2",
)
def check_ess_known(fn: Fn) -> None:
    """Normalised weights; ESS = 1 / sum(w^2)."""
    for w in (
        np.full(8, 1 / 8),
        np.array([1.0, 0, 0, 0]),
        np.array([0.5, 0.5, 0, 0]),
        np.array([0.1, 0.2, 0.3, 0.4]),
    ):
        e, got, shown = _ess_call(fn, w)
        want = 1.0 / np.sum(w**2)
        if abs(e - want) <= 1e-9 * want:
            continue
        if abs(e - np.sum(w**2)) <= 1e-12:
            hint = "that is sum(w^2): the effective sample size is its reciprocal, 1 / sum(w^2)"
        elif abs(e - 1.0 / np.sum(w)) <= 1e-12:
            hint = "1 / sum(w) is 1 for normalised weights: square each weight, 1 / sum(w^2)"
        elif abs(e - w.size / np.sum(w**2)) <= 1e-9 * e:
            hint = "no factor N: the effective sample size is 1 / sum(w^2), at most N"
        else:
            hint = "the effective sample size is 1 / sum(w^2): N for equal weights, 1 when one "
            hint += "particle has all the weight"
        raise Mismatch(shown, want, got, hint)


@public_check(
    "effective_sample_size",
    "weights that do not sum to 1 are normalised first: [1, 1, 1, 1] gives 4, [2, 2, 0, 0] 2",
)
def check_ess_unnormalised(fn: Fn) -> None:
    """(sum w)^2 / sum(w^2): the ESS of the normalised weights."""
    for w in (np.ones(4), np.array([2.0, 2.0, 0.0, 0.0]), np.array([3.0, 1.0, 1.0, 5.0])):
        e, got, shown = _ess_call(fn, w)
        want = float(np.sum(w) ** 2 / np.sum(w**2))
        if abs(e - want) > 1e-9 * want:
            hint = "normalise the weights first (w / w.sum()), then 1 / sum(w^2)"
            if abs(e - 1.0 / np.sum(w**2)) > 1e-9 * want:
                hint = "the effective sample size of w is (sum w)^2 / sum(w^2)"
            raise Mismatch(shown, want, got, hint)


@public_check("effective_sample_size", "returns one float; the weights are unchanged")
def check_ess_inputs(fn: Fn) -> None:
    w = np.array([0.25, 0.25, 0.5])
    before = w.copy()
    _quiet(fn, w)
    _unchanged(before, w, "weights", _Text(f"weights={before.tolist()}"))
    _ess_call(fn, before)


# ----------------------------------------------------------------------------- resampling
INDICES_HINT = (
    "return the indices of the drawn particles (integers in [0, N)), not their weights: the "
    "filter then takes particles[indices]"
)


def _w_text(w: FloatArray) -> str:
    return np.array2string(w, precision=4, separator=", ", threshold=12).replace("\n", "")


def _indices(fn: Fn, w: FloatArray, seed: int) -> NDArray[np.int64]:
    """The student's indices for weights ``w`` and a generator seeded ``seed``, validated."""
    n = w.size
    shown = _Text(f"weights={_w_text(w)}, rng=np.random.default_rng({seed})")
    expected = _Text(f"{n} integer indices in [0, {n})")
    got = _quiet(fn, w.copy(), np.random.default_rng(seed))
    if got is None:
        raise Mismatch(
            shown, expected, None, "your function returned None: did you forget the `return`?"
        )
    try:
        arr = np.asarray(got)
        numeric = arr.dtype.kind in "biuf"
    except (TypeError, ValueError):
        numeric = False
    if not numeric:
        raise Mismatch(shown, expected, got, "return a numpy array of integer indices")
    if arr.ndim == 2 and arr.shape[0] == n:
        raise Mismatch(
            shown,
            expected,
            got,
            f"return one index per draw, shape ({n},), not rows: " + INDICES_HINT,
        )
    if arr.shape != (n,):
        raise Mismatch(
            shown,
            expected,
            _Text(f"shape {arr.shape}"),
            f"draw exactly N = len(weights) = {n} indices, shape ({n},): the filter keeps its "
            "number of particles",
        )
    if arr.dtype.kind == "f":
        whole = np.all(np.isfinite(arr)) and np.array_equal(arr, np.round(arr))
        if not whole and np.all(np.isin(arr, w)):
            raise Mismatch(shown, expected, got, INDICES_HINT)
        if whole:
            raise Mismatch(
                shown,
                expected,
                got,
                "return integer indices (dtype int64), not floats: a float array cannot index "
                "particles; e.g. np.searchsorted returns integers, or use .astype(np.int64)",
            )
        raise Mismatch(shown, expected, got, INDICES_HINT)
    if arr.dtype.kind == "b":
        raise Mismatch(shown, expected, got, INDICES_HINT)
    if arr.min() < 0:
        raise Mismatch(
            shown,
            expected,
            got,
            "negative indices: they count from the end in numpy, so the draw is shifted by one "
            "(np.digitize(...) - 1 or a cumulative sum that starts with 0?)",
        )
    if arr.max() >= n:
        raise Mismatch(
            shown,
            expected,
            got,
            f"index {int(arr.max())} does not exist for {n} particles (the last one is {n - 1}): "
            "an off-by-one, e.g. a cumulative sum with a leading 0 or a + 1 too many",
        )
    return arr.astype(np.int64)


def _indices_cases(fn: Fn) -> None:
    """Valid indices for random weights and for weights heavy on the last particle."""
    last = np.full(40, 0.5 / 39)
    last[-1] = 0.5
    for w in (np.random.default_rng(5).dirichlet(np.ones(40)), last):
        for seed in range(1, 6):
            _indices(fn, w, seed)


def _counts(fn: Fn, w: FloatArray, seeds: range) -> NDArray[np.int64]:
    """Counts (len(seeds), N) of each index, one row per call."""
    return np.array([np.bincount(_indices(fn, w, s), minlength=w.size) for s in seeds])


def _zero_weight_check(fn: Fn) -> None:
    w = np.array([0.0, 0.5, 0.0, 0.25, 0.25, 0.0])
    counts = _counts(fn, w, range(200, 230)).sum(axis=0)
    if np.any(counts[w == 0] > 0):
        raise Mismatch(
            _Text(f"weights={w.tolist()}, 30 calls"),
            _Text("indices 0, 2 and 5 never drawn"),
            _Text(f"counts per index {counts.tolist()}"),
            "a particle of weight 0 can never be drawn: compare with the cumulative weights "
            "strictly (a pointer u selects i when c[i-1] <= u < c[i]; np.searchsorted(c, u, "
            "side='right'))",
        )


def _first_last_check(fn: Fn) -> None:
    n = 6
    for where, i in (("first", 0), ("last", n - 1)):
        w = np.full(n, 0.5 / (n - 1))
        w[i] = 0.5
        counts = _counts(fn, w, range(300, 320)).sum(axis=0)
        if counts[i] == 0:
            raise Mismatch(
                _Text(f"weights={_w_text(w)}, 20 calls"),
                _Text(f"index {i} drawn about {10 * n} times"),
                _Text(f"counts per index {counts.tolist()}"),
                f"the {where} particle (index {i}) is never drawn although it has half the "
                "weight: an off-by-one in your indices (a start or a modulo of N - 1, or a "
                "shifted cumulative sum?)",
            )


def _bad_weights_check(fn: Fn) -> None:
    rng = np.random.default_rng(0)
    for w, why in [
        (np.array([0.5, -0.1, 0.6]), "a negative weight"),
        (np.array([0.5, np.nan, 0.5]), "a nan weight"),
        (np.zeros(4), "weights that are all zero"),
        (np.array([], dtype=float), "no weights at all"),
    ]:
        _raises_value_error(fn, (w, rng), _Text(f"weights={w.tolist()}, rng"), why)


WHEEL_WEIGHTS = np.array([0.5, 0.2, 0.1, 0.1, 0.05, 0.05])
"""Weights of the wheel's distribution checks (largest weight 1/2: with it the resampling wheel,
beta += uniform(0, 2 max w), draws exactly independent, exactly multinomial indices)."""


@public_check("resampling_wheel", "returns N integer indices in [0, N), one per draw")
def check_wheel_indices(fn: Fn) -> None:
    """Weights of 40 particles, and half the weight on the last one; five seeds each."""
    _indices_cases(fn)


@public_check(
    "resampling_wheel", "the first and the last particle can be drawn; weight 0 is never drawn"
)
def check_wheel_ends_and_zeros(fn: Fn) -> None:
    """Half the weight on index 0, then on index N-1; zero weights."""
    _first_last_check(fn)
    _zero_weight_check(fn)


@public_check(
    "resampling_wheel",
    "each index is drawn with probability equal to its weight (chi-square over 300 calls)",
)
def check_wheel_distribution(fn: Fn) -> None:
    """Pooled counts of 300 calls (1800 draws) against the multinomial expectation."""
    w = WHEEL_WEIGHTS
    calls = 300
    counts = _counts(fn, w, range(1000, 1000 + calls)).sum(axis=0)
    expected = calls * w.size * w
    from scipy import stats  # here, not at the top: scipy.stats costs 0.5 s to import

    pvalue = stats.chisquare(counts, expected).pvalue
    if pvalue < P_MIN:
        if np.all(np.abs(counts - counts.mean()) < 0.2 * counts.mean()):
            hint = (
                "your indices are drawn about equally often whatever their weights: each draw "
                "must pick index i with probability w[i]"
            )
        else:
            hint = (
                f"the counts do not follow the weights (chi-square p = {pvalue:.2g}): on the "
                "wheel, beta grows by uniform(0, 2 max(w)) per draw and walks on while beta > "
                "w[index], subtracting w[index] and moving to the next index"
            )
        raise Mismatch(
            _Text(f"weights={w.tolist()}, {calls} calls"),
            _Text(f"counts about {np.round(expected).astype(int).tolist()}"),
            _Text(f"counts {counts.tolist()}"),
            hint,
        )


@public_check(
    "resampling_wheel",
    "the count of a particle varies between calls like a multinomial's, N w (1 - w)",
)
def check_wheel_spread(fn: Fn) -> None:
    """400 calls with 20 particles, half the weight on one: its count has variance 5."""
    n, calls = 20, 400
    w = np.full(n, 0.5 / (n - 1))
    w[3] = 0.5
    c = _counts(fn, w, range(2000, 2000 + calls))[:, 3]
    var = float(c.var(ddof=1))
    want = n * 0.5 * 0.5
    if not 0.7 * want <= var <= 1.4 * want:
        hint = (
            "your counts vary too little between calls for independent draws: that is "
            "systematic (low-variance) resampling, the next exercise; the wheel draws each "
            "index on its own"
            if var < 0.7 * want
            else "your counts vary too much between calls: are all N indices drawn in one "
            "pass with the same weights?"
        )
        raise Mismatch(
            _Text(f"weights: 0.5 on index 3, the rest equal, N = {n}; {calls} calls"),
            _Text(f"variance of index 3's count about {want:.1f}"),
            _Text(f"variance {var:.2f}"),
            hint,
        )


@public_check("resampling_wheel", "draws from rng: the same seed gives the same indices")
def check_wheel_rng(fn: Fn) -> None:
    w = np.random.default_rng(6).dirichlet(np.ones(30))
    _check_uses_rng(fn, lambda: (w.copy(),), _Text(f"weights={_w_text(w)}"))


@public_check(
    "resampling_wheel",
    "bad input: negative, nan or all-zero weights, and no weights, raise ValueError",
)
def check_wheel_bad_input(fn: Fn) -> None:
    _bad_weights_check(fn)


def _lv_bounds_check(fn: Fn, w: FloatArray, seeds: range) -> None:
    n = w.size
    nw = n * w / w.sum()
    lo, hi = np.floor(nw + 1e-9), np.ceil(nw - 1e-9)
    for s in seeds:
        c = np.bincount(_indices(fn, w, s), minlength=n)
        bad = np.flatnonzero((c < lo) | (c > hi))
        if bad.size:
            i = int(bad[0])
            hint = (
                "systematic resampling draws ONE random number r in [0, 1/N) and takes the N "
                "equally spaced pointers r + m / N, m = 0 .. N-1: each particle is then drawn "
                "floor(N w) or ceil(N w) times. N independent random numbers make it "
                "multinomial resampling"
            )
            if not math.isclose(float(w.sum()), 1.0):
                hint = (
                    f"these weights sum to {w.sum():g}, not 1: normalise them first (w / "
                    "w.sum()), or compare the pointers with the cumulative sum scaled to 1"
                )
            raise Mismatch(
                _Text(f"weights={_w_text(w)}, rng=np.random.default_rng({s})"),
                _Text(
                    f"index {i} drawn between {int(lo[i])} and {int(hi[i])} times "
                    f"(N w = {nw[i]:.3f})"
                ),
                _Text(f"{int(c[i])} times"),
                hint,
            )


@public_check("low_variance_resample", "returns N integer indices in [0, N), one per draw")
def check_lv_indices(fn: Fn) -> None:
    """Weights of 40 particles, and half the weight on the last one; five seeds each."""
    _indices_cases(fn)


@public_check("low_variance_resample", "equal weights: every particle is drawn exactly once")
def check_lv_uniform(fn: Fn) -> None:
    n = 7
    w = np.full(n, 1.0 / n)
    for s in range(10):
        idx = _indices(fn, w, s)
        if not np.array_equal(np.sort(idx), np.arange(n)):
            raise Mismatch(
                _Text(f"weights=[1/7] * 7, rng=np.random.default_rng({s})"),
                _Text("each index 0..6 once"),
                idx,
                "with equal weights the N pointers r + m / N fall one in each particle's "
                "slice: one random number r in [0, 1/N), not N of them",
            )


@public_check(
    "low_variance_resample",
    "each particle is drawn floor(N w) or ceil(N w) times (30 seeds)",
)
def check_lv_bounds(fn: Fn) -> None:
    w = np.random.default_rng(8).dirichlet(np.full(25, 0.7))
    _lv_bounds_check(fn, w, range(30))
    _lv_bounds_check(fn, np.array([0.55, 0.3, 0.1, 0.05]), range(30, 60))
    _lv_bounds_check(fn, np.array([5.5, 3.0, 1.0, 0.5]), range(60, 70))  # not normalised


@public_check(
    "low_variance_resample",
    "on average each particle is drawn N w times (400 calls); weight 0 is never drawn",
)
def check_lv_unbiased(fn: Fn) -> None:
    w = np.array([0.05, 0.33, 0.07, 0.25, 0.18, 0.12])
    calls = 400
    counts = _counts(fn, w, range(3000, 3000 + calls))
    mean = counts.mean(axis=0)
    want = w.size * w
    # a z-test with the counts' own spread (systematic: variance <= 1/4; none if r is fixed)
    tol = 5 * counts.std(axis=0, ddof=1) / math.sqrt(calls) + 1e-9
    if np.any(np.abs(mean - want) > tol):
        raise Mismatch(
            _Text(f"weights={w.tolist()}, {calls} calls"),
            _Text(f"mean counts {np.round(want, 3).tolist()}"),
            _Text(f"mean counts {np.round(mean, 3).tolist()}"),
            "the pointers are biased: r must be uniform in [0, 1/N) (rng.uniform(0, 1 / N)), "
            "drawn anew at every call",
        )
    _zero_weight_check(fn)
    _first_last_check(fn)


@public_check("low_variance_resample", "draws from rng: the same seed gives the same indices")
def check_lv_rng(fn: Fn) -> None:
    w = np.random.default_rng(6).dirichlet(np.ones(30))
    _check_uses_rng(fn, lambda: (w.copy(),), _Text(f"weights={_w_text(w)}"))


@public_check(
    "low_variance_resample",
    "bad input: negative, nan or all-zero weights, and no weights, raise ValueError",
)
def check_lv_bad_input(fn: Fn) -> None:
    _bad_weights_check(fn)


# ----------------------------------------------------------------------------- estimate_pose
def _pose_call(fn: Fn, particles: FloatArray, w: FloatArray) -> tuple[FloatArray, Any, _Text]:
    with np.printoptions(precision=4, suppress=True):
        rows = np.array2string(particles, separator=", ").replace("\n", "")
    shown = _Text(f"particles={rows}, weights={w.tolist()}")
    expected = _Text("a pose (x, y, yaw), shape (3,)")
    got = _quiet(fn, particles.copy(), w.copy())
    arr = _floats(got, shown, expected, "a float array (x, y, yaw), shape (3,)")
    if arr.shape == (2,):
        raise Mismatch(
            shown,
            expected,
            got,
            "your estimate has no yaw (the seed lab never estimated it): return (x, y, yaw), "
            "with the circular mean of the yaws",
        )
    _same_shape(arr, (3,), shown, expected, got, "one pose (x, y, yaw)")
    return arr, got, shown


def _circular_mean(yaw: FloatArray, w: FloatArray) -> float:
    return math.atan2(float(np.sum(w * np.sin(yaw))), float(np.sum(w * np.cos(yaw))))


def _compare_pose(fn: Fn, particles: FloatArray, w: FloatArray) -> None:
    g, got, shown = _pose_call(fn, particles, w)
    want = np.array(
        [
            np.sum(w * particles[:, 0]) / w.sum(),
            np.sum(w * particles[:, 1]) / w.sum(),
            _circular_mean(particles[:, 2], w),
        ]
    )
    if not np.allclose(g[:2], want[:2], rtol=0, atol=1e-9):
        if np.allclose(g[:2], particles[:, :2].mean(axis=0), rtol=0, atol=1e-9):
            hint = (
                "you average the particles without their weights (as the seed lab did): "
                "x = sum(w * x) / sum(w), likewise y"
            )
        elif np.allclose(g[:2], w @ particles[:, :2], rtol=0, atol=1e-9):
            hint = "these weights do not sum to 1: divide by their sum, x = sum(w * x) / sum(w)"
        else:
            hint = "x and y are the weighted means sum(w * x) / sum(w), sum(w * y) / sum(w)"
        raise Mismatch(shown, want, got, hint)
    if not abs(float(_wrap(g[2] - want[2]))) <= 1e-9:
        yaw = particles[:, 2]
        if abs(g[2] - np.sum(w * yaw) / w.sum()) <= 1e-9:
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
    particles = np.array([[0.0, 0.0, 0.1], [2.0, 0.0, 0.1], [0.0, 4.0, 0.1]])
    _compare_pose(fn, particles, np.array([0.5, 0.25, 0.25]))
    _compare_pose(fn, particles, np.array([2.0, 1.0, 1.0]))  # not normalised: same pose


@public_check(
    "estimate_pose",
    "the yaw is a circular mean: yaws 3.04 and -3.04 average to about 3.12, not to 0",
)
def check_pose_circular(fn: Fn) -> None:
    """Yaws on both sides of +-pi, and an ordinary case."""
    particles = np.array([[1.0, 1.0, PI - 0.1], [1.0, 1.0, -PI + 0.1]])
    _compare_pose(fn, particles, np.array([0.6, 0.4]))
    particles = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5], [0.0, 0.0, -0.3], [0.0, 0.0, 2.9]])
    _compare_pose(fn, particles, np.array([0.4, 0.3, 0.2, 0.1]))


@public_check("estimate_pose", "returns (x, y, yaw) with yaw in [-pi, pi); inputs unchanged")
def check_pose_inputs(fn: Fn) -> None:
    particles = np.array([[0.5, -1.0, 3.0], [0.7, -1.2, -3.0], [0.6, -0.8, 2.8]])
    w = np.array([0.2, 0.7, 0.1])
    p_in, w_in = particles.copy(), w.copy()
    g, got, shown = _pose_call(fn, particles, w)
    if not -PI <= g[2] < PI:
        raise Mismatch(shown, _Text("yaw in [-pi, pi)"), got, "wrap the yaw to [-pi, pi)")
    _quiet(fn, p_in, w_in)
    _unchanged(particles, p_in, "particles", shown)
    _unchanged(w, w_in, "weights", shown)


# ----------------------------------------------------------------------------- filter step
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


def _noiseless_move(p: FloatArray, prev: FloatArray, now: FloatArray) -> FloatArray:
    """Every pose moved by the rigid odometry displacement, expressed in its own frame."""
    c, s = math.cos(prev[2]), math.sin(prev[2])
    dx, dy = now[0] - prev[0], now[1] - prev[1]
    fwd, left = c * dx + s * dy, -s * dx + c * dy
    ct, st = np.cos(p[:, 2]), np.sin(p[:, 2])
    return np.column_stack(
        [
            p[:, 0] + ct * fwd - st * left,
            p[:, 1] + st * fwd + ct * left,
            _wrap(p[:, 2] + now[2] - prev[2]),
        ]
    )


def _step_shown(ips: Any, params: FilterParams) -> _Text:
    reading = None if ips is None else np.round(ips, 4).tolist()
    return _Text(
        f"6 particles around (1, 1) with weights {STEP_WEIGHTS.tolist()}, odometry 0.3 m ahead "
        f"and 0.2 rad left, ips_pose={reading}, params=FilterParams(alphas={params.alphas}, "
        f"sigma_xy={params.sigma_xy}, sigma_yaw={params.sigma_yaw}, resample_threshold="
        f"{params.resample_threshold}, resampler={params.resampler!r}), rng"
    )


def _step_call(
    fn: Fn, ips: Any, params: FilterParams, seed: int = 0
) -> tuple[FloatArray, FloatArray, Any, _Text]:
    shown = _step_shown(ips, params)
    n = STEP_PARTICLES.shape[0]
    expected = _Text(f"(particles of shape ({n}, 3), weights of shape ({n},))")
    got = _quiet(
        fn,
        STEP_PARTICLES.copy(),
        STEP_WEIGHTS.copy(),
        ODOM_PREV.copy(),
        ODOM_NOW.copy(),
        None if ips is None else np.array(ips, dtype=float),
        params,
        np.random.default_rng(seed),
    )
    if got is None:
        raise Mismatch(
            shown, expected, None, "your function returned None: did you forget the `return`?"
        )
    if not isinstance(got, tuple | list) or len(got) != 2:
        raise Mismatch(shown, expected, got, "return two things, `return particles, weights`")
    p = _floats(got[0], shown, expected, "the particles as a float array (N, 3)")
    w = _floats(got[1], shown, expected, "the weights as a float array (N,)")
    _same_shape(
        p, (n, 3), shown, expected, _Text(f"particles of shape {p.shape}"), "the particles first"
    )
    _same_shape(
        w,
        (n,),
        shown,
        expected,
        _Text(f"weights of shape {w.shape}"),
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


def _moved_weights(
    moved: FloatArray, prior: FloatArray, ips: FloatArray, sxy: float, syaw: float
) -> FloatArray:
    d2 = (moved[:, 0] - ips[0]) ** 2 + (moved[:, 1] - ips[1]) ** 2
    lw = np.log(prior) + _log_gauss(d2, _wrap(moved[:, 2] - ips[2]), sxy, syaw)
    return _softmax(lw)


def _check_moved(p: FloatArray, got: Any, shown: _Text) -> None:
    """A Mismatch naming the mistake unless ``p`` are the noiselessly moved particles."""
    moved = _noiseless_move(STEP_PARTICLES, ODOM_PREV, ODOM_NOW)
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
    """alphas 0 and a vague reading (sigmas of 1000): the moved particles, in order."""
    params = FilterParams(alphas=NOISELESS, sigma_xy=1000.0, sigma_yaw=1000.0)
    p, _, got, shown = _step_call(fn, [1.3, 1.1, 0.2], params)
    _check_moved(p, got, shown)


@public_check(
    "particle_filter_step",
    "a high effective sample size: no resampling, the weights multiplied by the likelihood",
)
def check_step_weights(fn: Fn) -> None:
    """Sigmas of 3 m and 3 rad: the weights change a little, the ESS stays above N / 2."""
    params = FilterParams(alphas=NOISELESS, sigma_xy=3.0, sigma_yaw=3.0)
    moved = _noiseless_move(STEP_PARTICLES, ODOM_PREV, ODOM_NOW)
    ips = moved[0] + np.array([0.4, -0.3, 0.5])
    want = _moved_weights(moved, STEP_WEIGHTS, ips, params.sigma_xy, params.sigma_yaw)
    if 1.0 / np.sum(want**2) < 0.8 * want.size:
        raise KitError("check_step_weights: the case's ESS is too low; fix the case")
    p, w, got, shown = _step_call(fn, ips, params)
    if np.allclose(w, 1.0 / w.size, rtol=0, atol=1e-12):
        raise Mismatch(shown, want, got, ALWAYS_HINT)
    _check_moved(p, got, shown)
    if np.allclose(w, want, rtol=1e-7, atol=1e-12):
        return
    flat = np.full(w.size, 1.0 / w.size)
    if np.allclose(w, _moved_weights(moved, flat, ips, 3.0, 3.0), rtol=1e-7, atol=1e-12):
        hint = (
            "your new weights forget the old ones: multiply them, log w += log-likelihood "
            "(a step without resampling keeps the evidence of the earlier readings)"
        )
    elif np.allclose(w, STEP_WEIGHTS / STEP_WEIGHTS.sum(), rtol=1e-9, atol=1e-12):
        hint = "your weights did not change: weight the particles with ips_likelihood"
    elif np.allclose(
        w, _moved_weights(STEP_PARTICLES, STEP_WEIGHTS, ips, 3.0, 3.0), rtol=1e-7, atol=1e-12
    ):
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
    moved = _noiseless_move(STEP_PARTICLES, ODOM_PREV, ODOM_NOW)
    n = moved.shape[0]
    for resampler in ("low_variance", "wheel"):
        params = FilterParams(alphas=NOISELESS, sigma_xy=0.02, sigma_yaw=0.02, resampler=resampler)
        p, w, got, shown = _step_call(fn, moved[0], params)
        want = _Text(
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
    _check_uses_rng(
        fn, lambda: tuple(np.copy(a) if isinstance(a, np.ndarray) else a for a in args), shown
    )
    for sxy in (0.3, 0.02):  # without and with resampling
        params = FilterParams(sigma_xy=sxy, sigma_yaw=0.2)
        p_in, w_in, prev, now, z = (np.copy(a) for a in args[:5])
        _quiet(fn, p_in, w_in, prev, now, z, params, np.random.default_rng(1))
        for name, before, after in [
            ("particles", STEP_PARTICLES, p_in),
            ("weights", STEP_WEIGHTS, w_in),
            ("odom_prev", ODOM_PREV, prev),
            ("odom_now", ODOM_NOW, now),
            ("ips_pose", ips, z),
        ]:
            _unchanged(before, after, name, _step_shown(ips, params))
