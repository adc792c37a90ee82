"""Public checks of ``normalize_log_weights`` and ``effective_sample_size`` (notebook 04).

The fixed cases are :data:`NORMALIZE_CASES` and :data:`ESS_CASES`; their weights and effective
sample sizes are stored in the derived fixture.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text, returned_none
from labkit.checks.particle_filter.common import as_floats, expect_shape, quiet, stored
from labkit.checks.recurring import expect_refusals, expect_rejection, expect_unchanged, refusal

NORMALIZE_CASES = {
    "small": np.log([1.0, 2.0, 3.0, 4.0]),
    "uniform": np.full(5, -2.5),
    "below_exp_range": np.array([-1000.0, -1001.0, -1002.0, -1005.0]),
    "above_exp_range": np.array([1000.0, 999.0, 1000.5]),
    "far_apart": np.array([-1e4, -1e4 - 3.0, -2e4]),
    "minus_inf": np.array([-np.inf, 0.0, math.log(3.0)]),
    "one": np.array([-7.25]),
}
"""The log-weights of ``normalize_log_weights``' checks, by case (their weights are stored)."""

ESS_CASES = {
    "uniform": np.full(8, 1 / 8),
    "one_particle": np.array([1.0, 0, 0, 0]),
    "two_halves": np.array([0.5, 0.5, 0, 0]),
    "tenths": np.array([0.1, 0.2, 0.3, 0.4]),
    "ones": np.ones(4),
    "twos": np.array([2.0, 2.0, 0.0, 0.0]),
    "unnormalised": np.array([3.0, 1.0, 1.0, 5.0]),
    "inputs": np.array([0.25, 0.25, 0.5]),
}
"""The weights of ``effective_sample_size``' checks, by case. Stored for each: ``normalised``,
the ESS of ``w / w.sum()``; ``reciprocal``, 1 / sum(w^2) (the ESS of weights that sum to 1);
``ratio``, (sum w)^2 / sum(w^2) (the ESS whatever the sum)."""

# ----------------------------------------------------------------------------- normalize
LOG_SPACE_HINT = (
    "normalise in log space: subtract the largest log-weight before np.exp (the log-sum-exp "
    "trick), w = np.exp(lw - lw.max()); w /= w.sum(). np.exp(-1000.0) underflows to 0 and "
    "0 / 0 is nan; np.exp(1000.0) overflows to inf"
)


def _normalize_hint(lw: FloatArray, g: FloatArray, want: FloatArray) -> str:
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


def _compare_weights(fn: Fn, name: str) -> None:
    lw = NORMALIZE_CASES[name]
    want = stored_floats(stored("normalize_log_weights", name, log_weights=lw)["weights"])
    shown = Text(f"log_weights={lw.tolist()}")
    n = lw.size
    got = quiet(fn, lw.copy())
    g = as_floats(got, shown, want, f"a float array of {n} weights")
    expect_shape(g, (n,), shown, want, got, "one weight per particle")
    if not np.allclose(g, want, rtol=1e-9, atol=1e-15):
        raise Mismatch(shown, want, got, _normalize_hint(lw, g, want))


@public_check("normalize_log_weights", "log([1, 2, 3, 4]) gives the weights [0.1, 0.2, 0.3, 0.4]")
def check_normalize_small(fn: Fn) -> None:
    """Exact small case, and a uniform one."""
    _compare_weights(fn, "small")
    _compare_weights(fn, "uniform")


@public_check(
    "normalize_log_weights",
    "log-weights of -1000 (and +1000) give proper weights, not nan: computed in log space",
)
def check_normalize_extreme(fn: Fn) -> None:
    """Exp underflows below about -745 and overflows above about 709."""
    for name in ("below_exp_range", "above_exp_range", "far_apart"):
        _compare_weights(fn, name)


@public_check(
    "normalize_log_weights", "a log-weight of -inf (an impossible particle) gets weight 0"
)
def check_normalize_minus_inf(fn: Fn) -> None:
    """[-inf, 0, log 3] -> [0, 0.25, 0.75]."""
    _compare_weights(fn, "minus_inf")


@public_check(
    "normalize_log_weights", "returns a new float array of shape (N,); the input is unchanged"
)
def check_normalize_inputs(fn: Fn) -> None:
    """The caller's log-weights stay as they were (N = 1 works too)."""
    _compare_weights(fn, "one")
    lw = np.array([-1000.0, -1001.0, -999.5])
    before = lw.copy()
    quiet(fn, lw)
    expect_unchanged(before, lw, Text(f"log_weights={before.tolist()}"), "log_weights")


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
        expect_rejection(fn, (lw,), Text(f"log_weights={lw.tolist()}"), why, ignore=RuntimeWarning)


# ----------------------------------------------------------------------------- ESS
def _ess_case(name: str) -> tuple[FloatArray, dict[str, Any]]:
    w = ESS_CASES[name]
    return w, stored("effective_sample_size", name, weights=w)


def _ess_call(fn: Fn, name: str) -> tuple[float, Any, Text, FloatArray, dict[str, Any]]:
    w, case = _ess_case(name)
    shown = Text(f"weights={w.tolist()}")
    want = np.float64(case["normalised"])
    got = quiet(fn, w.copy())
    returned_none(got, shown, want)
    if np.ndim(got) != 0:
        raise Mismatch(
            shown,
            want,
            got,
            f"return one number, not an array of shape "
            f"{np.shape(got)}: np.sum adds up the whole array",
        )
    try:
        return float(got), got, shown, w, case
    except (TypeError, ValueError):
        raise Mismatch(shown, want, got, "return a float") from None


@public_check(
    "effective_sample_size",
    "uniform weights give N, one weight of 1 gives 1, [0.5, 0.5, 0, 0] gives 2",
)
def check_ess_known(fn: Fn) -> None:
    """Normalised weights; ESS = 1 / sum(w^2)."""
    for name in ("uniform", "one_particle", "two_halves", "tenths"):
        e, got, shown, w, case = _ess_call(fn, name)
        want = np.float64(case["reciprocal"])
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
    for name in ("ones", "twos", "unnormalised"):
        e, got, shown, _, case = _ess_call(fn, name)
        want = float(case["ratio"])
        if abs(e - want) > 1e-9 * want:
            hint = "normalise the weights first (w / w.sum()), then 1 / sum(w^2)"
            if abs(e - case["reciprocal"]) > 1e-9 * want:
                hint = "the effective sample size of w is (sum w)^2 / sum(w^2)"
            raise Mismatch(shown, want, got, hint)


@public_check("effective_sample_size", "returns one float; the weights are unchanged")
def check_ess_inputs(fn: Fn) -> None:
    """Weights [0.25, 0.25, 0.5], not modified; one float back."""
    before = ESS_CASES["inputs"]
    w = before.copy()
    quiet(fn, w)
    expect_unchanged(before, w, Text(f"weights={before.tolist()}"), "weights")
    _ess_call(fn, "inputs")


ESS_RAISES = "ValueError if the weights are empty, not 1-D, non-finite, negative or all zero"
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "effective_sample_size",
    "bad input raises ValueError: no weights ([]), weights of shape (3, 1), a negative, a nan or "
    "an infinite weight, seven zeros",
)
def check_ess_bad_input(fn: Fn) -> None:
    """The errors of the docstring (any message will do)."""
    good = {"weights": np.array([0.2, 0.3, 0.5])}
    calls = [
        refusal("", good, weights=np.array([])),
        refusal("", good, weights=np.full((3, 1), 1 / 3)),
        refusal("", good, weights=np.array([0.3, -0.2, 0.9])),
        refusal("", good, weights=np.array([0.2, 0.3, math.nan, 0.5])),
        refusal("", good, weights=np.array([2.0, math.inf])),
        refusal("", good, weights=np.zeros(7)),
    ]
    expect_refusals(fn, calls, ESS_RAISES, ignore=RuntimeWarning)
