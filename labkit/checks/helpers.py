"""What the public checks of every notebook share: report texts, calling the student, results.

A check module builds on :mod:`labkit.checks.core` (``Mismatch``, ``public_check``), on this
module, on :mod:`labkit.checks.fixtures` (the stored cases) and on
:mod:`labkit.checks.recurring` (the checks that recur from notebook to notebook):

- the types every check module names: :data:`Fn`, :data:`FloatArray`, :data:`IntArray`;
- texts for reports: :class:`Text` (a value shown verbatim), :func:`crash` (an exception as
  ``"ValueError: message"``), :func:`angle_text` (``-pi/2`` rather than ``-1.5708``),
  :func:`cell_differences` (the cells where two maps differ, rather than two cut arrays);
- calling the student's function: :func:`quiet_call` (numpy's warnings silenced),
  :func:`strict_call` (numpy's warnings raised), :func:`call_or_hint` (a crash on an input
  of an unusual type or shape, explained);
- what came back: :func:`returned_none` (the forgotten ``return``), :func:`as_float_array`
  (anything numeric, as floats) and :func:`expect_array` (a numpy array of the right shape and
  kind of dtype, each mistake with its own hint).

Examples
--------
>>> from labkit.checks.core import Mismatch
>>> try:
...     returned_none(None, 1.5, 0.0)
... except Mismatch as m:
...     print(m.hint)
your function returned None: did you forget the `return`?
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch

__all__ = [
    "FloatArray",
    "Fn",
    "IntArray",
    "Text",
    "angle_text",
    "as_float_array",
    "call_or_hint",
    "cell_differences",
    "crash",
    "expect_array",
    "quiet_call",
    "returned_none",
    "strict_call",
]

Fn = Callable[..., Any]
"""A student's function, as the checks call it."""
FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


# ------------------------------------------------------------------------------ report texts
class Text:
    """A value shown verbatim in a report: its ``repr`` is the text itself.

    Parameters
    ----------
    text : str
        What the report shows, e.g. ``"an array of shape (n, 3)"`` as an expected value.

    Examples
    --------
    >>> Text("the input left as it was")
    the input left as it was
    """

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def crash(exc: BaseException) -> Text:
    """What a call raised, as a report shows it.

    Parameters
    ----------
    exc : BaseException

    Returns
    -------
    Text
        ``"TypeName: message"``.

    Examples
    --------
    >>> crash(ZeroDivisionError("division by zero"))
    ZeroDivisionError: division by zero
    """
    return Text(f"{type(exc).__name__}: {exc}")


def angle_text(v: float, denominators: tuple[int, ...] = (1, 2, 3, 4, 6, 8, 12)) -> str:
    """An angle as a student reads it: a multiple of pi when it is one, else a number.

    Parameters
    ----------
    v : float
        The angle, radians.
    denominators : tuple of int
        The fractions of pi to try, in order (``2`` tries ``k pi / 2``).

    Returns
    -------
    str
        ``"pi"``, ``"-pi/2"``, ``"2pi/3"``, ... or ``f"{v:g}"``; 0 is ``"0"``.

    Examples
    --------
    >>> import math
    >>> angle_text(-math.pi / 2), angle_text(2 * math.pi / 3), angle_text(0.5)
    ('-pi/2', '2pi/3', '0.5')
    """
    for q in denominators:
        k = round(v * q / math.pi)
        if k and abs(v - k * math.pi / q) < 1e-12:
            num = {1: "pi", -1: "-pi"}.get(k, f"{k}pi")
            return num if q == 1 else f"{num}/{q}"
    return f"{v:g}"


# ---------------------------------------------------------------- calling the student's code
def cell_differences(
    expected: FloatArray, got: FloatArray, atol: float, most: int = 6
) -> tuple[Text, Text]:
    """The cells where two maps of the same shape differ, as a report's expected and got lines.

    Parameters
    ----------
    expected, got : ndarray of float, shape (height, width)
        Maps indexed ``[iy, ix]``.
    atol : float
        Values within ``atol`` of each other are equal (nan differs from everything).
    most : int
        The number of differing cells shown, in row-major order; the count says how many differ.

    Returns
    -------
    expected, got : Text
        ``"cell [ix=3, iy=3]: 2.197; [4, 3]: 0"`` and the same cells' values in ``got``,
        followed by ``"(2 of 49 cells differ)"``.

    Examples
    --------
    >>> want = np.zeros((2, 3))
    >>> got = want.copy()
    >>> got[1, 2], got[0, 1] = 2.1972, -0.4055
    >>> for line in cell_differences(want, got, 1e-9):
    ...     print(line)
    cell [ix=1, iy=0]: 0; [2, 1]: 0
    cell [ix=1, iy=0]: -0.4055; [2, 1]: 2.197 (2 of 6 cells differ)
    """
    differ = ~np.isclose(got, expected, rtol=0.0, atol=atol)
    cells = np.argwhere(differ)[:most]

    def values(m: FloatArray) -> str:
        parts = [f"{m[iy, ix]:.4g}" for iy, ix in cells]
        text = "; ".join(
            (f"cell [ix={ix}, iy={iy}]: " if k == 0 else f"[{ix}, {iy}]: ") + v
            for k, ((iy, ix), v) in enumerate(zip(cells, parts, strict=True))
        )
        return text + ("; ..." if int(differ.sum()) > most else "")

    count = f" ({int(differ.sum())} of {differ.size} cells differ)"
    return Text(values(expected)), Text(values(got) + count)


def quiet_call(fn: Fn, *args: Any, ignore: type[Warning] = Warning) -> Any:
    """``fn(*args)`` with numpy's floating-point warnings silenced: the check explains them.

    Parameters
    ----------
    fn : callable
        The student's function.
    *args
        Its arguments.
    ignore : type of Warning
        The warnings to silence as well (all of them by default; ``RuntimeWarning`` only
        lets others through).

    Returns
    -------
    Any
        What ``fn`` returned; what it raised propagates.
    """
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", ignore)
        return fn(*args)


def call_or_hint(
    fn: Fn,
    args: tuple[Any, ...],
    shown: Any,
    expected: Any,
    hint: str,
    errors: tuple[type[Exception], ...] = (TypeError, ValueError),
) -> Any:
    """``fn(*args)``; if it raises one of ``errors``, a Mismatch with ``hint`` instead.

    For inputs a function must take but a first attempt often does not (a list, one value, an
    array of another shape): the crash is the symptom, ``hint`` says what to change.

    Parameters
    ----------
    fn : callable
        The student's function.
    args : tuple
        Its arguments.
    shown, expected : Any
        The input and the expected value, as the report shows them.
    hint : str
        What to change.
    errors : tuple of exception types
        The crashes ``hint`` explains; any other exception propagates.

    Returns
    -------
    Any
        What ``fn`` returned.

    Examples
    --------
    >>> import math
    >>> try:
    ...     call_or_hint(math.sqrt, ([4.0],), "[4.0]", 2.0, "take a list too")
    ... except Mismatch as m:
    ...     print(m.got, "|", m.hint)
    TypeError: must be real number, not list | take a list too
    """
    try:
        return fn(*args)
    except errors as exc:
        raise Mismatch(shown, expected, crash(exc), hint) from None


def returned_none(got: Any, shown: Any, expected: Any) -> None:
    """A Mismatch naming the forgotten ``return`` when ``got`` is None.

    Parameters
    ----------
    got : Any
        What the student's function returned.
    shown, expected : Any
        The input and the expected value, as the report shows them.

    Raises
    ------
    Mismatch
        When ``got is None``.
    """
    if got is None:
        raise Mismatch(
            shown, expected, None, "your function returned None: did you forget the `return`?"
        )


def strict_call(fn: Fn, *args: Any) -> Any:
    """``fn(*args)`` with numpy's floating-point warnings raised (underflow aside).

    Parameters
    ----------
    fn : callable
        The student's function.
    *args
        Its arguments.

    Returns
    -------
    Any
        What ``fn`` returned.

    Raises
    ------
    FloatingPointError or RuntimeWarning
        When ``fn`` overflows, divides by zero or computes an invalid value (a check names it).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            return fn(*args)


# ------------------------------------------------------------------------- what came back
def as_float_array(got: Any, shown: Any, expected: Any, hint: str) -> FloatArray:
    """``got`` as a float64 array (lists and numbers too), or a Mismatch with ``hint``.

    Parameters
    ----------
    got, shown, expected : Any
        What came back, and the input and the expected value as the report shows them (as
        for :func:`returned_none`).
    hint : str
        The hint when ``got`` is not numeric (``"return a numpy array of floats"``).

    Returns
    -------
    ndarray of float64

    Examples
    --------
    >>> as_float_array([1, 2], "x", None, "return numbers").tolist()
    [1.0, 2.0]
    """
    try:
        return np.asarray(got, dtype=np.float64)
    except (TypeError, ValueError):
        raise Mismatch(shown, expected, got, hint) from None


def expect_array(
    got: Any,
    shown: Any,
    expected: Any,
    *,
    not_array: str = "return a numpy array, not a {type}",
    shape: tuple[int, ...] | None = None,
    wrong_shape: str | Callable[[tuple[int, ...]], str] = "return shape {shape}, not {found}",
    kind: type[np.generic] | None = None,
    wrong_kind: str = "return {kind} values, not {dtype}",
    kind_first: bool = False,
    as_dtype: type[np.generic] | None = None,
) -> NDArray[Any]:
    """``got`` if it is a numpy array of ``shape`` and of a ``kind`` of dtype; else a Mismatch.

    The checks, in order: ``got`` is not None (:func:`returned_none`), it is an
    ``np.ndarray``, its shape (when ``shape`` is given), its dtype (when ``kind`` is given;
    before the shape with ``kind_first``). Each hint is a ``str.format`` template with the
    fields ``type`` (``got``'s type name), ``shape`` (the expected one), ``found`` (``got``'s
    shape) and ``dtype`` (``got``'s).

    Parameters
    ----------
    got, shown, expected : Any
        As for :func:`returned_none`.
    not_array : str
        The hint when ``got`` is not a numpy array.
    shape : tuple of int, optional
        The shape ``got`` must have.
    wrong_shape : str or callable
        The hint when it has another shape; a callable gets ``got``'s shape and returns the
        hint (not formatted).
    kind : numpy scalar type, optional
        ``np.integer`` or ``np.floating``: what ``got``'s dtype must be a kind of.
    wrong_kind : str
        The hint when it is not (``{kind}`` is ``"integer"`` or ``"floating"``).
    kind_first : bool
        Check the dtype before the shape.
    as_dtype : numpy scalar type, optional
        Return ``got.astype(as_dtype)`` (a copy) instead of ``got`` itself.

    Returns
    -------
    ndarray

    Raises
    ------
    Mismatch
        At the first check that fails, with its hint.

    Examples
    --------
    >>> try:
    ...     expect_array([1, 2], "x", None)
    ... except Mismatch as m:
    ...     print(m.hint)
    return a numpy array, not a list
    >>> try:
    ...     expect_array(np.zeros(3), "x", None, shape=(2,), kind=np.integer)
    ... except Mismatch as m:
    ...     print(m.hint)
    return shape (2,), not (3,)
    """
    returned_none(got, shown, expected)
    fields: dict[str, Any] = {"type": type(got).__name__, "shape": shape}
    if not isinstance(got, np.ndarray):
        raise Mismatch(shown, expected, got, not_array.format(**fields))
    fields.update(found=got.shape, dtype=got.dtype, kind=kind.__name__ if kind else "")

    def check_shape() -> None:
        if shape is not None and got.shape != shape:
            hint = wrong_shape(got.shape) if callable(wrong_shape) else wrong_shape.format(**fields)
            raise Mismatch(shown, expected, got, hint)

    def check_kind() -> None:
        if kind is not None and not np.issubdtype(got.dtype, kind):
            raise Mismatch(shown, expected, got, wrong_kind.format(**fields))

    for step in (check_kind, check_shape) if kind_first else (check_shape, check_kind):
        step()
    return got if as_dtype is None else got.astype(as_dtype)
