"""Public checks of ``prob_to_logodds`` and ``logodds_to_prob`` (notebook 02).

Known values, properties (increasing, odd about 0.5, each the other's inverse), shapes and
lists, no side effects, bad probabilities, and no overflow for huge log-odds. Also the result
validation that :mod:`~labkit.checks.occupancy_mapping.sensor_model` shares.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import Text, crash, quiet_call, returned_none
from labkit.checks.occupancy_mapping.cases import FloatArray, Fn, fixture, floats
from labkit.checks.recurring import expect_unchanged, expect_value_error


def _strict(fn: Fn, *args: Any) -> Any:
    """Call ``fn`` with numpy's floating-point warnings turned into errors."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            return fn(*args)


# ---------------------------------------------------------------------------- prob_to_logodds
LOG10_HINT = (
    "use the natural logarithm, np.log, not np.log10: log-odds are log(p / (1 - p)) with base "
    "e (0.9 gives log 9 = 2.197, not 0.954)"
)
LOGODDS_RULE = "log-odds are log(p / (1 - p)): 0.5 -> 0, 0.9 -> log 9 = 2.197, 0.1 -> -2.197"


def _p2l_hint(p: FloatArray, got: FloatArray) -> str:
    with np.errstate(all="ignore"):
        if np.allclose(got, np.log10(p / (1 - p)), atol=1e-9):
            return LOG10_HINT
        if np.allclose(got, np.log((1 - p) / p), atol=1e-9):
            return "the ratio is upside down: log(p / (1 - p)), not log((1 - p) / p)"
        if np.allclose(got, np.log(p), atol=1e-9):
            return "log(p) alone is not the log-odds: divide by 1 - p first, log(p / (1 - p))"
        if np.allclose(got, p / (1 - p), atol=1e-9):
            return "p / (1 - p) are the odds: take their natural logarithm"
    return LOGODDS_RULE


def array_result(got: Any, shown: Any, expected: FloatArray) -> FloatArray:
    """The returned array as float64 of ``expected``'s shape, or a Mismatch naming what is wrong."""
    returned_none(got, shown, expected)
    if not isinstance(got, np.ndarray):
        raise Mismatch(
            shown,
            expected,
            got,
            f"for an array input, return a numpy array (yours is a {type(got).__name__})",
        )
    if got.shape != expected.shape:
        raise Mismatch(
            shown,
            expected,
            got,
            f"return an array of the input's shape {expected.shape}, not {got.shape}",
        )
    return got.astype(np.float64)


def scalar_result(got: Any, shown: Any, expected: float) -> float:
    """The returned number as a float (a 0-d array will do), or a Mismatch."""
    returned_none(got, shown, expected)
    if isinstance(got, float | np.floating) or (isinstance(got, np.ndarray) and got.ndim == 0):
        return float(got)
    raise Mismatch(
        shown, expected, got, f"for one number, return one float, not a {type(got).__name__}"
    )


@public_check(
    "prob_to_logodds", "known values: 0.5 -> 0, 0.9 -> log 9, 0.1 -> -log 9, 0.4 -> log(2/3)"
)
def check_p2l_known(fn: Fn) -> None:
    """Six probabilities, one call each (floats in, floats out)."""
    case = fixture()["prob_to_logodds"]
    p, expected = floats(case["p"]), floats(case["expected"])
    got = np.array(
        [scalar_result(fn(float(x)), float(x), float(e)) for x, e in zip(p, expected, strict=True)]
    )
    if not np.allclose(got, expected, rtol=0, atol=1e-12):
        raise Mismatch(p, expected, got, _p2l_hint(p, got))


@public_check(
    "prob_to_logodds",
    "199 probabilities: increasing, odd about 0.5 (l(1 - p) = -l(p)), and exp(l) = p / (1 - p)",
)
def check_p2l_properties(fn: Fn) -> None:
    """Properties on an array input (one call)."""
    p = np.linspace(0.005, 0.995, 199)
    shown = Text("p = np.linspace(0.005, 0.995, 199)")
    got = array_result(fn(p.copy()), shown, p)
    with np.errstate(all="ignore"):
        odds_ok = np.allclose(np.exp(got), p / (1 - p), rtol=1e-9, atol=0)
    if not odds_ok or not np.all(np.diff(got) > 0) or not np.allclose(got, -got[::-1], atol=1e-9):
        raise Mismatch(shown, Text("log(p / (1 - p)) for each p"), got, _p2l_hint(p, got))


@public_check(
    "prob_to_logodds", "arrays of any shape and lists keep their shape; the input is not changed"
)
def check_p2l_shapes(fn: Fn) -> None:
    """A (2, 3) array and a list."""
    case = fixture()["prob_to_logodds"]
    p, expected = floats(case["p"]).reshape(2, 3), floats(case["expected"]).reshape(2, 3)
    before = p.copy()
    try:
        got = array_result(fn(p), p, expected)
        got_list = array_result(fn(before[0].tolist()), before[0].tolist(), expected[0])
    except (TypeError, ValueError) as exc:
        raise Mismatch(
            before,
            expected,
            crash(exc),
            "p may be a float, an array of any shape or a list: convert with "
            "np.asarray(p, dtype=float) and use numpy functions (np.log), not math.log",
        ) from None
    expect_unchanged(
        before,
        p,
        before,
        "p",
        got=f"p became {p.tolist()}",
        hint="do not change the caller's array in place: compute a new array",
    )
    for g, e in ((got, expected), (got_list, expected[0])):
        if not np.allclose(g, e, rtol=0, atol=1e-12):
            raise Mismatch(before, expected, got, _p2l_hint(before.ravel(), got.ravel()))


@public_check(
    "prob_to_logodds",
    "p = 0, 1, -0.1, 1.5 or nan raises ValueError naming p (the log-odds would be infinite or "
    "undefined)",
)
def check_p2l_bad_input(fn: Fn) -> None:
    """Probabilities outside (0, 1) are refused, as scalars and inside arrays."""
    for p in (0.0, 1.0, -0.1, 1.5, math.nan, np.array([0.2, 1.0, 0.5])):
        shown = p.tolist() if isinstance(p, np.ndarray) else p
        expect_value_error(fn, (p,), shown, "p")


# ---------------------------------------------------------------------------- logodds_to_prob
STABLE_HINT = (
    "np.exp overflows for large |l| (exp(1000) is inf, with a RuntimeWarning, and inf / inf is "
    "nan): compute with e = np.exp(-np.abs(l)), which is at most 1, and use 1 / (1 + e) where "
    "l >= 0 and e / (1 + e) where l < 0 (np.where)"
)
PROB_RULE = "p = 1 / (1 + exp(-l)): 0 -> 0.5, log 9 -> 0.9, -log 9 -> 0.1"


def _l2p_hint(lo: FloatArray, got: FloatArray) -> str:
    if not np.all(np.isfinite(got)):
        return STABLE_HINT
    with np.errstate(all="ignore"):
        if np.allclose(got, 1 / (1 + 10.0 ** (-lo)), atol=1e-9):
            return "log-odds use the natural logarithm: p = 1 / (1 + exp(-l)), not 10 ** -l"
        if np.allclose(got, 1 / (1 + np.exp(lo)), atol=1e-9):
            return "the sign is flipped: p = 1 / (1 + exp(-l)), so positive log-odds give p > 0.5"
        if np.allclose(got, np.exp(lo), atol=1e-9):
            return "exp(l) are the odds p / (1 - p), not the probability: p = odds / (1 + odds)"
    return PROB_RULE


@public_check(
    "logodds_to_prob", "known values: 0 -> 0.5, log 9 -> 0.9, -log 9 -> 0.1, log 3 -> 0.75"
)
def check_l2p_known(fn: Fn) -> None:
    """One call per value, floats in and out."""
    lo = np.array([0.0, math.log(9), -math.log(9), math.log(3), math.log(2 / 3)])
    expected = np.array([0.5, 0.9, 0.1, 0.75, 0.4])
    got = np.array(
        [scalar_result(fn(float(x)), float(x), float(e)) for x, e in zip(lo, expected, strict=True)]
    )
    if not np.allclose(got, expected, rtol=0, atol=1e-12):
        raise Mismatch(lo, expected, got, _l2p_hint(lo, got))


@public_check(
    "logodds_to_prob",
    "huge log-odds: -1000, -800, 710, 1000 give 0 and 1 with no overflow warning and no nan; "
    "-inf and inf give 0 and 1",
)
def check_l2p_stable(fn: Fn) -> None:
    """The numerically stable formula (no RuntimeWarning, every output in [0, 1])."""
    lo = np.array([-1000.0, -800.0, -40.0, 40.0, 710.0, 1000.0, 1e300, -1e300])
    expected = 1.0 / (1.0 + np.exp(-np.clip(lo, -700, 700)))
    try:
        got = _strict(fn, lo.copy())
    except (FloatingPointError, RuntimeWarning) as exc:
        raise Mismatch(lo, expected, crash(exc), STABLE_HINT) from None
    got = array_result(got, lo, expected)
    if not np.allclose(got, expected, rtol=0, atol=1e-12):
        raise Mismatch(lo, expected, got, _l2p_hint(lo, got))
    inf = np.array([-np.inf, np.inf])
    got = array_result(quiet_call(fn, inf.copy()), inf, np.array([0.0, 1.0]))
    if not np.array_equal(got, [0.0, 1.0]):
        raise Mismatch(inf, np.array([0.0, 1.0]), got, STABLE_HINT)


@public_check(
    "logodds_to_prob",
    "201 log-odds in [-30, 30]: p / (1 - p) = exp(l), p(-l) = 1 - p(l), values in [0, 1]",
)
def check_l2p_properties(fn: Fn) -> None:
    """The inverse of the log-odds and its symmetry, on an array input."""
    lo = np.linspace(-30.0, 30.0, 201)
    shown = Text("l = np.linspace(-30, 30, 201)")
    want = 1.0 / (1.0 + np.exp(-lo))
    got = array_result(quiet_call(fn, lo.copy()), shown, want)
    ok = (
        np.all((got >= 0) & (got <= 1))
        and np.allclose(got, want, rtol=1e-9, atol=1e-15)
        and np.allclose(got + got[::-1], 1.0, rtol=0, atol=1e-12)
    )
    if not ok:
        raise Mismatch(shown, want, got, _l2p_hint(lo, got))


@public_check(
    "logodds_to_prob", "arrays of any shape and lists keep their shape; the input is not changed"
)
def check_l2p_shapes(fn: Fn) -> None:
    """A (2, 2) array and a list."""
    lo = np.array([[0.0, math.log(9)], [-math.log(9), math.log(3)]])
    expected = np.array([[0.5, 0.9], [0.1, 0.75]])
    before = lo.copy()
    try:
        got = array_result(quiet_call(fn, lo), before, expected)
        got_list = array_result(quiet_call(fn, before[1].tolist()), before[1], expected[1])
    except (TypeError, ValueError) as exc:
        raise Mismatch(
            before,
            expected,
            crash(exc),
            "logodds may be a float, an array of any shape or a list: convert with "
            "np.asarray(logodds, dtype=float) and use numpy functions (np.exp), not math.exp",
        ) from None
    expect_unchanged(
        before,
        lo,
        before,
        "logodds",
        got=f"it became {lo.tolist()}",
        hint="do not change the caller's array in place: compute a new array",
    )
    for g, e in ((got, expected), (got_list, expected[1])):
        if not np.allclose(g, e, rtol=0, atol=1e-12):
            raise Mismatch(before, expected, got, _l2p_hint(before.ravel(), got.ravel()))
