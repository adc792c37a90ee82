"""Public checks of augmented MCL (notebook 05): ``augmented_mcl_update``, ``sample_free_poses``.

``augmented_mcl_update`` against the hand-worked cases of ``lidar_localization.json`` (each with
the values its typical mistakes give: the rates swapped, the ratio inverted, averages started
from 0 instead of at the first likelihood, a negative probability); ``sample_free_poses`` by
properties, with fixed seeds: every pose inside a free cell of a map that is wider than high
(rows swapped or the origin forgotten put poses in walls), every free cell equally often
(chi-square), uniform inside its cell (not at its centre), headings uniform over [-pi, pi).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text, returned_none
from labkit.checks.lidar_localization.common import (
    P_MIN,
    PI,
    TAU,
    as_floats,
    grid_text,
    hand,
    quiet,
)
from labkit.checks.recurring import expect_refusals, expect_unchanged, expect_uses_rng, refusal
from labkit.grid import GridSpec

UPDATE_HINT = (
    "w_slow += alpha_slow (w_avg - w_slow), w_fast += alpha_fast (w_avg - w_fast) (an average "
    "still 0 is set to w_avg), then p_random = max(0, 1 - w_fast / w_slow)"
)
MISTAKE_HINTS = {
    "started_from_zero": (
        "an average that is 0 has not started: set it to w_avg (AMCL's rule). Started from 0, "
        "w_slow needs some 1 / alpha_slow = 1000 updates to reach the likelihood's scale"
    ),
    "rates_swapped": "alpha_slow goes with w_slow (the long-term average), alpha_fast with w_fast",
    "ratio_inverted": (
        "p_random = 1 - w_fast / w_slow, not w_slow / w_fast: random particles are needed when "
        "the short-term average w_fast falls below the long-term w_slow"
    ),
    "p_random_wrong": (
        "p_random = max(0, 1 - w_fast / w_slow) of the new averages: not w_slow / w_fast, and "
        "not the averages from before the update"
    ),
    "not_clamped": "p_random is a probability: max(0, 1 - w_fast / w_slow), never negative",
}


def _update_case(fn: Fn, name: str) -> None:
    case = hand("augmented_mcl_update", name)
    args = tuple(float(a) for a in case["args"])
    labels = ("w_slow", "w_fast", "w_avg", "alpha_slow", "alpha_fast")
    shown = Text(", ".join(f"{k}={v:g}" for k, v in zip(labels, args, strict=True)))
    want = stored_floats(case["expected"])
    expected = Text(f"(w_slow, w_fast, p_random) = {tuple(round(float(v), 6) for v in want)}")
    got = quiet(fn, *args)
    returned_none(got, shown, expected)
    if not isinstance(got, tuple | list) or len(got) != 3:
        raise Mismatch(
            shown, expected, got, "return three numbers: `return w_slow, w_fast, p_random`"
        )
    values = as_floats(list(got), shown, expected, "three numbers (w_slow, w_fast, p_random)")
    if np.allclose(values, want, rtol=0, atol=1e-12):
        return
    if np.allclose(values, want[[2, 0, 1]], rtol=0, atol=1e-12):
        hint = "return them in this order: w_slow, w_fast, p_random"
    else:
        hint = UPDATE_HINT
        for mistake, wrong in case.get("likely_mistakes", {}).items():
            if np.allclose(values, stored_floats(wrong), rtol=0, atol=1e-12):
                hint = MISTAKE_HINTS[mistake]
                break
    raise Mismatch(shown, expected, got, hint)


@public_check(
    "augmented_mcl_update",
    "the first update (averages 0: not started) sets w_slow and w_fast to w_avg, p_random 0",
)
def check_update_start(fn: Fn) -> None:
    """Both averages 0, then only w_fast 0."""
    _update_case(fn, "start")
    _update_case(fn, "fast_not_started")


@public_check(
    "augmented_mcl_update",
    "each average moves towards w_avg at its own rate; p_random = 1 - w_fast / w_slow of the new "
    "averages",
)
def check_update_rates(fn: Fn) -> None:
    """A scan that fits nowhere (rates 0.25, 0.5), then AMCL's rates 0.001 and 0.1."""
    _update_case(fn, "halfway")
    _update_case(fn, "amcl_rates")


@public_check(
    "augmented_mcl_update",
    "p_random is never negative: 0 when the scans fit better than the long-term average",
)
def check_update_clamped(fn: Fn) -> None:
    """w_avg above both averages."""
    _update_case(fn, "fits_better")


UPDATE_RAISES = (
    "ValueError naming the argument, for negative or non-finite values or rates out of order"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "augmented_mcl_update",
    "bad input raises ValueError naming the argument: w_avg = -1, w_slow = nan, alpha_slow = "
    "alpha_fast, alpha_fast = 2",
)
def check_update_bad_input(fn: Fn) -> None:
    """The errors of the docstring; the message names the argument."""
    good = {"w_slow": 1.0, "w_fast": 0.5, "w_avg": 0.3, "alpha_slow": 0.001, "alpha_fast": 0.1}
    calls = [
        refusal("w_avg", good, w_avg=-1.0),
        refusal("w_slow", good, w_slow=math.nan),
        refusal("alpha_slow", good, alpha_slow=0.1),
        refusal("alpha_fast", good, alpha_fast=2.0),
    ]
    expect_refusals(fn, calls, UPDATE_RAISES)


# ----------------------------------------------------------------------------- free poses
FREE_GRID = GridSpec(0.5, 6, 4, origin_x=-2.0, origin_y=1.0)
"""The free-pose map: 3 m x 2 m, its lower-left corner at (-2, 1)."""
FREE_CELLS = [[0, 0], [1, 0], [5, 0], [2, 1], [3, 2], [4, 3], [5, 3]]
"""Its free cells ``[ix, iy]``; none is free in the transposed map."""


def _free_mask() -> np.ndarray:
    mask = np.zeros(FREE_GRID.shape, dtype=bool)
    for ix, iy in FREE_CELLS:
        mask[iy, ix] = True
    return mask


def _free_shown(n: int) -> Text:
    return Text(f"n={n}, free=True in cells [ix, iy] {FREE_CELLS} of {grid_text(FREE_GRID)}, rng")


def _poses(fn: Fn, n: int, seed: int) -> tuple[FloatArray, Text]:
    shown = _free_shown(n)
    expected = Text(f"an array of shape ({n}, 3): one (x, y, theta) row per pose")
    got = quiet(fn, n, _free_mask(), FREE_GRID, np.random.default_rng(seed))
    arr = as_floats(got, shown, expected, f"a float array of poses, shape ({n}, 3)")
    if arr.shape != (n, 3):
        raise Mismatch(
            shown, expected, Text(f"shape {arr.shape}"), "one (x, y, theta) row per pose"
        )
    return arr, shown


def _cells_of(p: FloatArray) -> tuple[np.ndarray, np.ndarray]:
    ix = np.floor((p[:, 0] - FREE_GRID.origin_x) / FREE_GRID.resolution).astype(np.int64)
    iy = np.floor((p[:, 1] - FREE_GRID.origin_y) / FREE_GRID.resolution).astype(np.int64)
    return ix, iy


def _in_free(ix: np.ndarray, iy: np.ndarray, mask: np.ndarray) -> np.ndarray:
    inside = (ix >= 0) & (ix < mask.shape[1]) & (iy >= 0) & (iy < mask.shape[0])
    ok = np.zeros(ix.shape, dtype=bool)
    ok[inside] = mask[iy[inside], ix[inside]]
    return ok


def _expect_inside(p: FloatArray, shown: Text) -> tuple[np.ndarray, np.ndarray]:
    """The poses' cells ``(ix, iy)``; a Mismatch naming the mistake if one is not free."""
    ix, iy = _cells_of(p)
    mask = _free_mask()
    ok = _in_free(ix, iy, mask)
    if np.all(ok):
        return ix, iy
    i = int(np.flatnonzero(~ok)[0])
    got = Text(f"pose {i} at ({p[i, 0]:.3f}, {p[i, 1]:.3f}): cell [ix={ix[i]}, iy={iy[i]}]")
    origin = np.array([FREE_GRID.origin_x, FREE_GRID.origin_y, 0.0])
    jx, jy = _cells_of(p + origin)
    if np.all(_in_free(iy, ix, mask)):
        hint = "rows are y: free[iy, ix] is the cell (ix, iy); x comes from the column ix"
    elif np.all(_in_free(jx, jy, mask)):
        hint = "add the grid's origin: x = origin_x + (ix + u) * resolution"
    else:
        hint = (
            "draw a free cell (np.flatnonzero(free) gives their flat indices, np.divmod(k, "
            "width) their (iy, ix)), then a point inside it: origin + (index + u) * resolution"
        )
    raise Mismatch(shown, Text("every pose inside a free cell"), got, hint)


@public_check(
    "sample_free_poses",
    "poses (n, 3), each inside a free cell of the map, headings in [-pi, pi); n = 0 gives (0, 3)",
)
def check_free_inside(fn: Fn) -> None:
    """2000 poses on a 6 x 4 map with seven free cells; and none."""
    p, shown = _poses(fn, 2000, seed=21)
    _expect_inside(p, shown)
    bad = np.flatnonzero(~((p[:, 2] >= -PI) & (p[:, 2] < PI)))
    if bad.size:
        hint = "headings in [-pi, pi): -pi + 2 pi u"
        if np.all((p[:, 2] >= 0) & (p[:, 2] < TAU)):
            hint = "headings in [-pi, pi), not [0, 2 pi): -pi + 2 pi u"
        raise Mismatch(shown, Text("theta in [-pi, pi)"), Text(f"theta = {p[bad[0], 2]:.4f}"), hint)
    _poses(fn, 0, seed=22)


@public_check(
    "sample_free_poses",
    "every free cell equally likely (chi-square), each pose uniform inside its cell, headings "
    "uniform, all independent",
)
def check_free_uniform(fn: Fn) -> None:
    """7000 poses: counts per free cell, the positions within the cells, the headings."""
    from scipy import stats  # here, not at the top: scipy.stats costs 0.5 s to import

    n = 7000
    p, shown = _poses(fn, n, seed=23)
    ix, iy = _expect_inside(p, shown)
    counts = np.array([np.sum((ix == cx) & (iy == cy)) for cx, cy in FREE_CELLS])
    pvalue = stats.chisquare(counts).pvalue
    if pvalue < P_MIN:
        raise Mismatch(
            shown,
            Text(f"about {n / len(FREE_CELLS):.0f} poses in each of the 7 free cells"),
            Text(f"counts {counts.tolist()} (chi-square p = {pvalue:.2g})"),
            "choose the free cell uniformly, every free cell with the same probability: "
            "cells[rng.integers(len(cells), size=n)]",
        )
    res = FREE_GRID.resolution
    u = np.column_stack(
        [
            (p[:, 0] - FREE_GRID.origin_x) / res - ix,
            (p[:, 1] - FREE_GRID.origin_y) / res - iy,
        ]
    )
    for k, name in enumerate(("x", "y")):
        _uniform(u[:, k], 0.0, 1.0, shown, f"{name} inside its cell (as a fraction of the cell)")
    _uniform(p[:, 2], -PI, PI, shown, "the heading")
    corr = np.corrcoef(np.column_stack([u, p[:, 2]]).T)[np.triu_indices(3, 1)]
    if np.max(np.abs(corr)) > 5.0 / math.sqrt(n):
        raise Mismatch(
            shown,
            Text("x and y inside the cell and the heading independent"),
            Text(f"correlation {np.max(np.abs(corr)):.3f}"),
            "draw x, y and the heading independently: three random numbers per pose "
            "(rng.random((n, 3))), not one used twice",
        )


def _uniform(values: FloatArray, lo: float, hi: float, shown: Text, what: str) -> None:
    from scipy import stats

    pvalue = stats.kstest(values, stats.uniform(loc=lo, scale=hi - lo).cdf).pvalue
    if pvalue >= P_MIN:
        return
    hint = f"{what} must be uniform over [{lo:g}, {hi:.4g}): draw it with rng.random"
    if np.ptp(values) < 1e-9:
        at = float(values[0])
        place = {0.5: "the centre", 0.0: "the lower-left corner"}.get(round(at, 9), f"{at:g}")
        hint = (
            f"every pose sits at {place} of its cell: add a uniform offset, origin + (index + u) "
            "* resolution with u = rng.random(n)"
        )
    raise Mismatch(
        shown,
        Text(f"{what} uniform (Kolmogorov-Smirnov p >= {P_MIN:g})"),
        Text(f"p = {pvalue:.2g}, mean {values.mean():.3f}, std {values.std():.3f}"),
        hint,
    )


@public_check("sample_free_poses", "draws from rng (same seed, same poses); free is unchanged")
def check_free_rng_and_inputs(fn: Fn) -> None:
    """Seeds 7, 7 and 8; the mask as it was."""
    mask = _free_mask()
    shown = _free_shown(50)
    expect_uses_rng(lambda rng: quiet(fn, 50, mask.copy(), FREE_GRID, rng), shown)
    given = mask.copy()
    quiet(fn, 50, given, FREE_GRID, np.random.default_rng(3))
    expect_unchanged(mask, given, shown, "free")


FREE_RAISES = (
    "ValueError naming the argument, for a negative count, a mask that is not boolean or not of "
    "the grid's shape or has no free cell, or an rng that is not a Generator"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "sample_free_poses",
    "bad input raises ValueError naming the argument: n = -1, a float mask, a transposed mask, "
    "no free cell, rng=None",
)
def check_free_bad_input(fn: Fn) -> None:
    """The errors of the docstring; the message names the argument."""
    mask = _free_mask()
    good: dict[str, Any] = {
        "n": 10,
        "free": mask,
        "grid": FREE_GRID,
        "rng": np.random.default_rng(0),
    }
    calls = [
        refusal("n", good, n=-1),
        refusal("free", good, free=mask.astype(float)),
        refusal("free", good, free=mask.T.copy()),
        refusal("free", good, free=np.zeros_like(mask)),
        refusal("rng", good, rng=None),
    ]
    expect_refusals(fn, calls, FREE_RAISES)
