"""Public checks of ``init_particles`` (notebook 04): shape, the box, uniformity, rng, bad input."""

from __future__ import annotations

import math

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import FloatArray, Fn, Text
from labkit.checks.particle_filter.common import P_MIN, PI, TAU, as_floats, expect_shape, quiet
from labkit.checks.recurring import expect_rejection, expect_uses_rng

BOUNDS_TEXT = "bounds = (xmin, ymin, xmax, ymax)"
"""The layout of ``init_particles``' ``bounds``: that of ``labkit.world.World.bounds``."""

INIT_BOX = (1.0, -3.0, 4.0, 2.0)
"""The box (xmin, ymin, xmax, ymax) the init checks use, metres. Read as (xmin, xmax, ymin,
ymax) it would put every particle outside, so that mistake shows."""

Box = tuple[float, float, float, float]


def _init_shown(n: int, box: Box = INIT_BOX) -> Text:
    return Text(f"n={n}, bounds={box} ({BOUNDS_TEXT}), rng")


def _init_particles(fn: Fn, n: int, seed: int, box: Box = INIT_BOX) -> FloatArray:
    shown = _init_shown(n, box)
    got = quiet(fn, n, box, np.random.default_rng(seed))
    expected = Text(f"an array of shape ({n}, 3): one (x, y, yaw) row per particle")
    arr = as_floats(got, shown, expected, "a float array of particles, shape (n, 3)")
    if arr.shape == (3, n) and n != 3:
        raise Mismatch(
            shown,
            expected,
            Text(f"shape {arr.shape}"),
            "one row per particle: np.column_stack([x, y, yaw]) gives (n, 3); "
            "np.array([x, y, yaw]) gives (3, n)",
        )
    expect_shape(
        arr,
        (n, 3),
        shown,
        expected,
        Text(f"shape {arr.shape}"),
        "one (x, y, yaw) row per particle",
    )
    return arr


@public_check("init_particles", "returns n particles (x, y, yaw), an array of shape (n, 3)")
def check_init_shape(fn: Fn) -> None:
    """N = 500 and n = 1."""
    for n in (500, 1):
        _init_particles(fn, n, seed=11)


@public_check(
    "init_particles",
    "every particle lies in the box, and every yaw in [-pi, pi)",
)
def check_init_inside(fn: Fn) -> None:
    """All of 2000 particles inside the box; the yaws in the half-open interval."""
    p, shown = _init_particles(fn, 2000, seed=12), _init_shown(2000)
    x, y, yaw = p.T
    xmin, ymin, xmax, ymax = INIT_BOX
    expected = Text(f"x in [{xmin}, {xmax}], y in [{ymin}, {ymax}], yaw in [-pi, pi)")
    got = Text(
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
    p, shown = _init_particles(fn, n, seed=13), _init_shown(n)
    from scipy import stats  # here, not at the top: scipy.stats costs 0.5 s to import

    xmin, ymin, xmax, ymax = INIT_BOX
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
            raise Mismatch(shown, Text(f"{name} uniform: {want}"), Text(spread), hint)
    corr = np.atleast_2d(np.corrcoef(p.T))
    worst = np.max(np.abs(corr[np.triu_indices(3, 1)]))
    if worst > 5.0 / math.sqrt(n):
        raise Mismatch(
            shown,
            Text("x, y and yaw uncorrelated"),
            Text(f"correlation {worst:.3f}"),
            "x, y and yaw must be drawn independently: one rng.uniform(..., size=n) call each, "
            "not the same random numbers scaled three ways",
        )


@public_check("init_particles", "draws from rng: the same seed gives the same particles")
def check_init_rng(fn: Fn) -> None:
    """Seeds 7, 7 and 8."""
    expect_uses_rng(lambda rng: quiet(fn, 300, INIT_BOX, rng), _init_shown(300))


@public_check(
    "init_particles",
    "bad input: n = 0 or a negative n, and an empty box, raise ValueError",
)
def check_init_bad_input(fn: Fn) -> None:
    """N = 0, n = -5, xmax < xmin."""
    rng = np.random.default_rng(0)
    for n in (0, -5):
        expect_rejection(
            fn, (n, INIT_BOX, rng), _init_shown(n), f"n = {n} particles", ignore=RuntimeWarning
        )
    empty = (4.0, -3.0, 1.0, 2.0)
    expect_rejection(
        fn,
        (10, empty, rng),
        _init_shown(10, empty),
        "a box with xmax < xmin",
        ignore=RuntimeWarning,
    )


def _within(a: FloatArray, lo: float, hi: float) -> bool:
    """Whether every value lies between ``lo`` and ``hi``, whichever is smaller."""
    return bool(np.all((a >= min(lo, hi)) & (a <= max(lo, hi))))
