"""Public checks of ``prob_to_logodds`` and ``logodds_to_prob`` (notebook 02).

Known values, properties (increasing, odd about 0.5, each the other's inverse), shapes and
lists, no side effects, bad probabilities, and no overflow for huge log-odds. The probabilities
of the two fixed arrays of log-odds (:data:`L2P_STABLE`, :data:`L2P_GRID`) are stored in the
derived fixture. Also the result validation that
:mod:`~labkit.checks.occupancy_mapping.sensor_model` shares.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import derived_case, stored_floats
from labkit.checks.helpers import (
    FloatArray,
    Fn,
    Text,
    crash,
    expect_array,
    quiet_call,
    returned_none,
    strict_call,
)
from labkit.checks.occupancy_mapping.cases import fixture
from labkit.checks.recurring import expect_unchanged, expect_value_error

L2P_STABLE = np.array([-1000.0, -800.0, -40.0, 40.0, 710.0, 1000.0, 1e300, -1e300])
"""Huge log-odds: np.exp overflows on some of them (their probabilities are stored)."""
L2P_GRID = np.linspace(-30.0, 30.0, 201)
"""201 log-odds of the properties check (their probabilities are stored)."""


def _stored_probabilities(name: str, **inputs: FloatArray) -> FloatArray:
    case = derived_case("occupancy_mapping", "logodds_to_prob", name, **inputs)
    return stored_floats(case["expected"])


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
    result: FloatArray = expect_array(
        got,
        shown,
        expected,
        not_array="for an array input, return a numpy array (yours is a {type})",
        shape=expected.shape,
        wrong_shape="return an array of the input's shape {shape}, not {found}",
        as_dtype=np.float64,
    )
    return result


def _known_values(
    fn: Fn,
    inputs: FloatArray,
    expected: FloatArray,
    hint_of: Callable[[FloatArray, FloatArray], str],
) -> None:
    """One call per value, a float in and a float out, each within 1e-12 of ``expected``."""
    got = np.array(
        [
            scalar_result(fn(float(x)), float(x), float(e))
            for x, e in zip(inputs, expected, strict=True)
        ]
    )
    if not np.allclose(got, expected, rtol=0, atol=1e-12):
        raise Mismatch(inputs, expected, got, hint_of(inputs, got))


def _any_shape(
    call: Callable[[Any], Any],
    values: FloatArray,
    expected: FloatArray,
    row: int,
    shown: tuple[Any, Any],
    name: str,
    texts: tuple[str, str],
    hint_of: Callable[[FloatArray, FloatArray], str],
) -> None:
    """A (2, n) array and its row ``row`` as a list keep their shapes; the array is unchanged.

    ``shown`` are the two calls' inputs as the report shows them; ``texts`` the hint when a
    call crashes and the report's ``got`` when ``values`` changed (``{now}``: its values).
    """
    before = values.copy()
    try:
        got = array_result(call(values), shown[0], expected)
        got_list = array_result(call(before[row].tolist()), shown[1], expected[row])
    except (TypeError, ValueError) as exc:
        raise Mismatch(before, expected, crash(exc), texts[0]) from None
    expect_unchanged(
        before,
        values,
        before,
        name,
        got=texts[1].format(now=values.tolist()),
        hint="do not change the caller's array in place: compute a new array",
    )
    for g, e in ((got, expected), (got_list, expected[row])):
        if not np.allclose(g, e, rtol=0, atol=1e-12):
            raise Mismatch(before, expected, got, hint_of(before.ravel(), got.ravel()))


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
    _known_values(fn, stored_floats(case["p"]), stored_floats(case["expected"]), _p2l_hint)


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
    p = stored_floats(case["p"]).reshape(2, 3)
    _any_shape(
        fn,
        p,
        stored_floats(case["expected"]).reshape(2, 3),
        0,
        (p, p[0].tolist()),
        "p",
        (
            "p may be a float, an array of any shape or a list: convert with "
            "np.asarray(p, dtype=float) and use numpy functions (np.log), not math.log",
            "p became {now}",
        ),
        _p2l_hint,
    )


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
    _known_values(fn, lo, np.array([0.5, 0.9, 0.1, 0.75, 0.4]), _l2p_hint)


@public_check(
    "logodds_to_prob",
    "huge log-odds: -1000, -800, 710, 1000 give 0 and 1 with no overflow warning and no nan; "
    "-inf and inf give 0 and 1",
)
def check_l2p_stable(fn: Fn) -> None:
    """The numerically stable formula (no RuntimeWarning, every output in [0, 1])."""
    lo = L2P_STABLE
    expected = _stored_probabilities("stable", logodds=lo)
    try:
        got = strict_call(fn, lo.copy())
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
    lo = L2P_GRID
    shown = Text("l = np.linspace(-30, 30, 201)")
    want = _stored_probabilities("grid")  # of L2P_GRID (201 values: not stored twice)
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
    before = lo.copy()
    _any_shape(
        lambda x: quiet_call(fn, x),
        lo,
        np.array([[0.5, 0.9], [0.1, 0.75]]),
        1,
        (before, before[1]),
        "logodds",
        (
            "logodds may be a float, an array of any shape or a list: convert with "
            "np.asarray(logodds, dtype=float) and use numpy functions (np.exp), not math.exp",
            "it became {now}",
        ),
        _l2p_hint,
    )
