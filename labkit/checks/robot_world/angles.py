"""Public checks of ``wrap_angle`` (notebook 00): known values, the interval, shapes, types.

Each check calls the student's function on a few angles and, when the answer is wrong,
:func:`_wrap_hint` names the likely mistake (the input returned unchanged, degrees, [0, 2 pi),
(-pi, pi], one turn removed where several were needed, ...).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import Fn, Text, call_or_hint, returned_none
from labkit.checks.recurring import expect_unchanged

PI = math.pi
TAU = 2.0 * math.pi
ATOL = 1e-9
"""Absolute tolerance of every comparison here, in radians."""


NUMPY_HINT = (
    "wrap_angle must work on arrays of any shape: use numpy operations, which work element by "
    "element on a whole array, not math.* or `if`, which take one number at a time"
)
LIST_HINT = (
    "array_like includes plain lists: convert the input first, e.g. a = np.asarray(angle, "
    "dtype=float)"
)
IN_PLACE_HINT = (
    "do not change the caller's array in place (a[...] = ..., a -= ..., out=a): compute a new "
    "array, or work on a copy (np.array(angle, dtype=float) copies, np.asarray does not)"
)


def _wrap_hint(a: NDArray[np.float64], got: NDArray[np.float64]) -> str:
    """Name the likely mistake behind wrapped values ``got`` of the angles ``a``."""
    if not np.all(np.isfinite(got)):
        return "your function returned nan or inf for a finite angle"
    outside = (a < -PI) | (a >= PI)
    if np.any(outside) and np.allclose(got, a, rtol=0, atol=ATOL):
        return (
            "your function returns its input unchanged: an angle outside [-pi, pi) must be "
            "moved into it by adding or subtracting whole turns (2 pi)"
        )
    if np.allclose(got, np.mod(a + 180.0, 360.0) - 180.0, rtol=0, atol=ATOL):
        return (
            "your function treats radians as degrees: a full turn is 2 pi radians, not 360, "
            "and half a turn is pi, not 180"
        )
    in_range = (got >= -PI) & (got < PI)
    congruent = np.isclose(np.cos(got), np.cos(a), rtol=0, atol=ATOL) & np.isclose(
        np.sin(got), np.sin(a), rtol=0, atol=ATOL
    )
    if np.any(a < 0) and np.all(got >= 0) and np.all(congruent):
        return (
            "wrap to [-pi, pi), not [0, 2 pi): negative inputs gave non-negative outputs; "
            "shift by pi before taking the remainder, and back after"
        )
    at_pi = np.isclose(got, PI, rtol=0, atol=ATOL)
    if np.any(at_pi & congruent) and np.all(in_range | at_pi):
        return (
            "[-pi, pi) includes -pi but not pi: pi must map to -pi. (np.arctan2(np.sin(a), "
            "np.cos(a)) returns +pi at pi: it wraps to (-pi, pi].)"
        )
    if not np.all(in_range):
        i = int(np.flatnonzero(~in_range)[0])
        if np.all(np.abs(a[~in_range]) > 3 * PI - ATOL) and np.all(congruent):
            return (
                "one +-2 pi is not enough for an angle more than one turn away (here "
                f"{a[i]:.6g} gave {got[i]:.6g}): a remainder (modulo) removes any number of turns"
            )
        return f"every output must lie in [-pi, pi): {a[i]:.6g} gave {got[i]:.6g}"
    if not np.all(congruent):
        i = int(np.flatnonzero(~congruent)[0])
        return (
            "each output must equal its input plus or minus whole turns (2 pi), the same "
            f"direction: {a[i]:.6g} gave {got[i]:.6g}, which points elsewhere"
        )
    return ""


def _wrap_each(fn: Fn, angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Call ``fn`` on each angle as a Python float; the results as a float array."""
    out = []
    for a in angles:
        got = fn(float(a))
        returned_none(got, float(a), Text("a float"))
        try:
            out.append(float(np.asarray(got, dtype=np.float64).reshape(())))
        except (TypeError, ValueError):
            raise Mismatch(
                float(a), Text("one float"), got, "for one angle, return one number (a float)"
            ) from None
    return np.array(out)


def _wrap_array(fn: Fn, a: Any, expected: NDArray[np.float64]) -> Any:
    """Call ``fn`` on an array (or list) ``a``, turning a scalar-only crash into a hint."""
    got = call_or_hint(fn, (a,), a, expected, LIST_HINT if isinstance(a, list) else NUMPY_HINT)
    returned_none(got, a, expected)
    return got


@public_check("wrap_angle", "angles already in [-pi, pi) come back unchanged")
def check_inside_unchanged(fn: Fn) -> None:
    """Values inside the interval, -pi included, are returned as they are."""
    a = np.array([0.0, 0.5, -0.5, 1.0, -2.0, 3.0, -3.0, 3.14159, -3.14159, -PI])
    got = _wrap_each(fn, a)
    if not np.allclose(got, a, rtol=0, atol=ATOL):
        raise Mismatch(a, a, got, _wrap_hint(a, got))


@public_check(
    "wrap_angle",
    "known values: 3 pi / 2 -> -pi / 2, -3 pi / 2 -> pi / 2, 7 -> 7 - 2 pi, 400 -> 400 - 128 pi",
)
def check_known_values(fn: Fn) -> None:
    """Angles one or many turns outside the interval."""
    cases = [
        (3 * PI / 2, -PI / 2),
        (-3 * PI / 2, PI / 2),
        (7.0, 7.0 - TAU),
        (-7.0, -7.0 + TAU),
        (20 * PI + 0.5, 0.5),  # ten turns and a half radian
        (400.0, 400.0 - 64 * TAU),  # 64 turns are 402.12 rad
    ]
    a = np.array([c[0] for c in cases])
    expected = np.array([c[1] for c in cases])
    got = _wrap_each(fn, a)
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        raise Mismatch(a, expected, got, _wrap_hint(a, got))


@public_check("wrap_angle", "the half-open interval: pi -> -pi (and -pi, 3 pi -> -pi)")
def check_half_open(fn: Fn) -> None:
    """The boundary belongs to the low end: [-pi, pi) contains -pi, not pi."""
    a = np.array([PI, -PI, 3 * PI])
    expected = np.full(3, -PI)
    got = _wrap_each(fn, a)
    if not np.allclose(got, expected, rtol=0, atol=ATOL):
        raise Mismatch(a, expected, got, _wrap_hint(a, got))


@public_check(
    "wrap_angle",
    "623 angles (-30 rad to 30 rad, multiples of pi, 400 rad): each output is in [-pi, pi) and "
    "equal to its input modulo 2 pi",
)
def check_range_and_congruence(fn: Fn) -> None:
    """The two defining properties, on many angles (one call per angle)."""
    a = np.concatenate(
        [np.linspace(-30.0, 30.0, 601), PI * np.arange(-9, 10), [400.0, -400.0, 1000.5]]
    )
    got = _wrap_each(fn, a)
    in_range = (got >= -PI) & (got < PI)
    congruent = np.isclose(np.cos(got), np.cos(a), rtol=0, atol=ATOL) & np.isclose(
        np.sin(got), np.sin(a), rtol=0, atol=ATOL
    )
    bad = ~(in_range & congruent)
    if np.any(bad):
        raise Mismatch(
            Text(f"{int(bad.sum())} of {a.size} angles wrong, the first: {a[bad][:5]}"),
            Text("values in [-pi, pi), each equal to its input modulo 2 pi"),
            got[bad][:5],
            _wrap_hint(a, got),
        )


@public_check("wrap_angle", "arrays of any shape (and lists) are wrapped element-wise, same shape")
def check_arrays(fn: Fn) -> None:
    """A (2, 3) array and a list, wrapped in one call each."""
    grid = np.array([[0.0, 3 * PI / 2, -3 * PI / 2], [7.0, PI, -7.0]])
    cases: list[tuple[Any, NDArray[np.float64]]] = [
        (grid, np.array([[0.0, -PI / 2, PI / 2], [7.0 - TAU, -PI, TAU - 7.0]])),
        ([3 * PI / 2, 0.5, -7.0], np.array([-PI / 2, 0.5, TAU - 7.0])),
    ]
    for a, expected in cases:
        got = _wrap_array(fn, a, expected)
        if not isinstance(got, np.ndarray):
            raise Mismatch(
                a,
                expected,
                got,
                f"for an array input, return a numpy array (your function returned a "
                f"{type(got).__name__})",
            )
        if got.shape != expected.shape:
            raise Mismatch(
                a,
                expected,
                got,
                f"return an array of the input's shape {expected.shape}, not {got.shape}: "
                "no flattening, no extra dimensions",
            )
        if not np.allclose(got, expected, rtol=0, atol=ATOL):
            flat = np.asarray(got, dtype=np.float64).ravel()
            raise Mismatch(a, expected, got, _wrap_hint(np.asarray(a).ravel(), flat))


@public_check("wrap_angle", "the input array is not modified in place")
def check_no_side_effect(fn: Fn) -> None:
    """The caller's array holds the same values after the call."""
    a = np.array([3 * PI / 2, -3 * PI / 2, 7.0, 0.5, PI])
    before = a.copy()
    expected = np.array([-PI / 2, PI / 2, 7.0 - TAU, 0.5, -PI])
    call_or_hint(
        fn, (a,), before, expected, "this check needs arrays to work: see the arrays check"
    )
    expect_unchanged(
        before,
        a,
        before,
        "angle",
        expected="the input array left as it was",
        got=f"it became {a}",
        hint=IN_PLACE_HINT,
    )


@public_check("wrap_angle", "one number in (a float or an int) gives one float (or 0-d array) out")
def check_scalar_type(fn: Fn) -> None:
    """A scalar input gives a scalar output, with the right value."""
    a = [1.0, 7.0, 4, -2]
    expected = np.array([1.0, 7.0 - TAU, 4.0 - TAU, -2.0])
    values = []
    for x, want in zip(a, expected, strict=True):
        got = fn(x)
        returned_none(got, x, want)
        scalar = isinstance(got, float | np.floating) or (
            isinstance(got, np.ndarray) and got.ndim == 0
        )
        if not scalar:
            if isinstance(got, np.ndarray):
                hint = (
                    f"for one number, return one number, not an array of shape {got.shape}: "
                    "np.asarray(angle) keeps a float 0-dimensional (np.array([angle]) does not), "
                    "and float(result) turns a 0-d result into a float"
                )
            else:
                hint = f"for one number, return a float, not a {type(got).__name__}"
            raise Mismatch(x, want, got, hint)
        values.append(float(got))
    got_values = np.array(values)
    if not np.allclose(got_values, expected, rtol=0, atol=ATOL):
        a_values = np.array(a, dtype=np.float64)
        raise Mismatch(a_values, expected, got_values, _wrap_hint(a_values, got_values))
