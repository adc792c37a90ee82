"""Public checks of ``resampling_wheel`` and ``low_variance_resample`` (notebook 04).

Both return indices: :func:`_indices` validates them (and names weights returned instead, floats,
an off-by-one); the statistical checks pool the counts of many seeded calls (chi-square, the
multinomial's variance, the floor/ceil bounds of systematic resampling, its mean) or, for the
wheel's random start, the first draws of many calls with equal weights. The wheel's checks
accept every faithful wheel: the notebook's walk, Thrun's loop from a random particle,
``rng.choice``; they do not look at the order of the indices.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import FloatArray, Fn, Text, returned_none
from labkit.checks.particle_filter.common import P_MIN, quiet
from labkit.checks.recurring import expect_rejection, expect_uses_rng

INDICES_HINT = (
    "return the indices of the drawn particles (integers in [0, N)), not their weights: the "
    "filter then takes particles[indices]"
)


def _w_text(w: FloatArray) -> str:
    return np.array2string(w, precision=4, separator=", ", threshold=12).replace("\n", "")


def _indices(fn: Fn, w: FloatArray, seed: int) -> NDArray[np.int64]:
    """The student's indices for weights ``w`` and a generator seeded ``seed``, validated."""
    n = w.size
    shown = Text(f"weights={_w_text(w)}, rng=np.random.default_rng({seed})")
    expected = Text(f"{n} integer indices in [0, {n})")
    got = quiet(fn, w.copy(), np.random.default_rng(seed))
    returned_none(got, shown, expected)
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
            Text(f"shape {arr.shape}"),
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
            Text(f"weights={w.tolist()}, 30 calls"),
            Text("indices 0, 2 and 5 never drawn"),
            Text(f"counts per index {counts.tolist()}"),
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
                Text(f"weights={_w_text(w)}, 20 calls"),
                Text(f"index {i} drawn about {10 * n} times"),
                Text(f"counts per index {counts.tolist()}"),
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
        expect_rejection(
            fn, (w, rng), Text(f"weights={w.tolist()}, rng"), why, ignore=RuntimeWarning
        )


WHEEL_WEIGHTS = np.array([0.5, 0.2, 0.1, 0.1, 0.05, 0.05])
"""Weights of the wheel's distribution checks. The largest is 1/2: with it Thrun's loop (steps
``beta += uniform(0, 2 max w)``), which the checks accept besides the notebook's walk, draws
exactly independent, exactly multinomial indices too."""
WHEEL_RULE = (
    "particle i owns the arc [c_(i-1), c_i) of the wheel, c the cumulative normalised weights; "
    "the walk starts at a uniformly random position u (a position, not a particle index) and "
    "stops at the N pointers p_k = (u + g_1 + ... + g_k) mod 1, the gaps g_j = E_j / (E_1 + "
    "... + E_(N+1)) of N + 1 standard exponentials; draw k is the particle whose arc holds p_k"
)
"""The wheel as notebook 04's stub docstring defines it, for the hints."""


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
                f"the counts do not follow the weights (chi-square p = {pvalue:.2g}): {WHEEL_RULE}"
            )
        raise Mismatch(
            Text(f"weights={w.tolist()}, {calls} calls"),
            Text(f"counts about {np.round(expected).astype(int).tolist()}"),
            Text(f"counts {counts.tolist()}"),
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
            Text(f"weights: 0.5 on index 3, the rest equal, N = {n}; {calls} calls"),
            Text(f"variance of index 3's count about {want:.1f}"),
            Text(f"variance {var:.2f}"),
            hint,
        )


def _rng_check(fn: Fn) -> None:
    """Seeds 7, 7 and 8 on 30 random weights."""
    w = np.random.default_rng(6).dirichlet(np.ones(30))
    expect_uses_rng(lambda rng: quiet(fn, w.copy(), rng), Text(f"weights={_w_text(w)}"))


START_N, START_CALLS, START_SEED = 8, 240, 4000
"""The random-start check: 8 equal weights, the first draws of 240 calls (seeds 4000, ...)."""
START_HINT = (
    "with equal weights every particle is as likely as any other to be drawn first: the start "
    "is a uniformly random position on the wheel, not particle 0. The walk starts at a "
    "uniformly random position u (a position, not a particle index: u = rng.random()), and "
    "draw 1 is the particle whose arc holds p_1 = (u + g_1) mod 1 (in a loop that starts from "
    "a particle: index = rng.integers(N), not 0)"
)


@public_check(
    "resampling_wheel",
    "the walk starts at a random position: with equal weights each particle is drawn first "
    "about equally often (240 calls)",
)
def check_wheel_random_start(fn: Fn) -> None:
    """The first draw of 240 calls with 8 equal weights, chi-square against the uniform law."""
    n, calls = START_N, START_CALLS
    w = np.full(n, 1.0 / n)
    seeds = range(START_SEED, START_SEED + calls)
    first = np.bincount([_indices(fn, w, s)[0] for s in seeds], minlength=n)
    from scipy import stats  # here, not at the top: scipy.stats costs 0.5 s to import

    pvalue = float(stats.chisquare(first).pvalue)
    if pvalue < P_MIN:
        top = int(np.argmax(first))
        always = f"always particle {top}" if first[top] == calls else f"p = {pvalue:.2g}"
        raise Mismatch(
            Text(f"weights=[1/{n}] * {n}, {calls} calls, rng seeds {seeds[0]} to {seeds[-1]}"),
            Text(f"each particle drawn first about {calls // n} times"),
            Text(f"first draws per particle {first.tolist()} ({always})"),
            START_HINT,
        )


@public_check("resampling_wheel", "draws from rng: the same seed gives the same indices")
def check_wheel_rng(fn: Fn) -> None:
    """Seeds 7, 7 and 8 on 30 random weights."""
    _rng_check(fn)


@public_check(
    "resampling_wheel",
    "bad input: negative, nan or all-zero weights, and no weights, raise ValueError",
)
def check_wheel_bad_input(fn: Fn) -> None:
    """Negative, nan, all-zero and no weights."""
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
                Text(f"weights={_w_text(w)}, rng=np.random.default_rng({s})"),
                Text(
                    f"index {i} drawn between {int(lo[i])} and {int(hi[i])} times "
                    f"(N w = {nw[i]:.3f})"
                ),
                Text(f"{int(c[i])} times"),
                hint,
            )


@public_check("low_variance_resample", "returns N integer indices in [0, N), one per draw")
def check_lv_indices(fn: Fn) -> None:
    """Weights of 40 particles, and half the weight on the last one; five seeds each."""
    _indices_cases(fn)


@public_check("low_variance_resample", "equal weights: every particle is drawn exactly once")
def check_lv_uniform(fn: Fn) -> None:
    """Seven equal weights, ten seeds: a permutation of 0..6 each time."""
    n = 7
    w = np.full(n, 1.0 / n)
    for s in range(10):
        idx = _indices(fn, w, s)
        if not np.array_equal(np.sort(idx), np.arange(n)):
            raise Mismatch(
                Text(f"weights=[1/7] * 7, rng=np.random.default_rng({s})"),
                Text("each index 0..6 once"),
                idx,
                "with equal weights the N pointers r + m / N fall one in each particle's "
                "slice: one random number r in [0, 1/N), not N of them",
            )


@public_check(
    "low_variance_resample",
    "each particle is drawn floor(N w) or ceil(N w) times (30 seeds)",
)
def check_lv_bounds(fn: Fn) -> None:
    """Random weights of 25 particles, four weights, and four that do not sum to 1."""
    w = np.random.default_rng(8).dirichlet(np.full(25, 0.7))
    _lv_bounds_check(fn, w, range(30))
    _lv_bounds_check(fn, np.array([0.55, 0.3, 0.1, 0.05]), range(30, 60))
    _lv_bounds_check(fn, np.array([5.5, 3.0, 1.0, 0.5]), range(60, 70))  # not normalised


@public_check(
    "low_variance_resample",
    "on average each particle is drawn N w times (400 calls); weight 0 is never drawn",
)
def check_lv_unbiased(fn: Fn) -> None:
    """Mean counts of 400 calls within 5 standard errors of N w; zeros, first and last."""
    w = np.array([0.05, 0.33, 0.07, 0.25, 0.18, 0.12])
    calls = 400
    counts = _counts(fn, w, range(3000, 3000 + calls))
    mean = counts.mean(axis=0)
    want = w.size * w
    # a z-test with the counts' own spread (systematic: variance <= 1/4; none if r is fixed)
    tol = 5 * counts.std(axis=0, ddof=1) / math.sqrt(calls) + 1e-9
    if np.any(np.abs(mean - want) > tol):
        raise Mismatch(
            Text(f"weights={w.tolist()}, {calls} calls"),
            Text(f"mean counts {np.round(want, 3).tolist()}"),
            Text(f"mean counts {np.round(mean, 3).tolist()}"),
            "the pointers are biased: r must be uniform in [0, 1/N) (rng.uniform(0, 1 / N)), "
            "drawn anew at every call",
        )
    _zero_weight_check(fn)
    _first_last_check(fn)


@public_check("low_variance_resample", "draws from rng: the same seed gives the same indices")
def check_lv_rng(fn: Fn) -> None:
    """Seeds 7, 7 and 8 on 30 random weights."""
    _rng_check(fn)


@public_check(
    "low_variance_resample",
    "bad input: negative, nan or all-zero weights, and no weights, raise ValueError",
)
def check_lv_bad_input(fn: Fn) -> None:
    """Negative, nan, all-zero and no weights."""
    _bad_weights_check(fn)
