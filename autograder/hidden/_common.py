"""Helpers shared by the hidden tests of every notebook (instructors only).

Imported by the test modules as ``autograder.hidden._common``: the grader runs pytest on one
``test_<notebook>.py`` at a time with ``--import-mode=importlib`` (nothing is added to
``sys.path``), and collects only the file it is given, so this module is never collected as
a test file; its name does not start with ``test``. Like the tests, it ships in the Gradescope
bundle and never in the student release (:mod:`autograder.release`, :mod:`autograder.leaks`).

Each helper turns a student's return value into what a test compares, or fails the test with a
one-line message that names the call and what came back, never the inputs in bulk.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pytest

from autograder.jail.limits import Kind
from autograder.plugin import NotImplementedByStudent, StudentError

__all__ = [
    "HINT",
    "MISTAKE",
    "TWO_PI",
    "Refusal",
    "as_array",
    "as_scalar",
    "assert_refuses",
    "show",
    "wrap",
]

TWO_PI = 2.0 * math.pi

MISTAKE = pytest.mark.misconception
"""``@MISTAKE("round() instead of floor()")``: the typical mistake a test catches, in an
instructor's words (counted in the class summary)."""
HINT = pytest.mark.hint
"""``@HINT("...")``: a hint shown to a student whose submission fails the test; no hidden values."""


def wrap(angle: Any) -> np.ndarray:
    """Angles wrapped to ``[-pi, pi)``: ``np.mod`` and a correction of the rounding to ``pi``."""
    w = np.mod(np.asarray(angle, dtype=np.float64) + math.pi, TWO_PI) - math.pi
    return np.where(w >= math.pi, w - TWO_PI, w)


def as_array(
    value: Any,
    call: str,
    shape: tuple[int, ...] | None = None,
    *,
    dtype: Any = np.float64,
    finite: bool = False,
) -> np.ndarray:
    """``value`` as an array of ``dtype`` (``None``: its own), or fail saying what came back.

    Fails on ``None`` (a forgotten ``return``), on what does not convert, on another ``shape``
    than the one given and, with ``finite``, on nan or inf.
    """
    if value is None:
        pytest.fail(f"{call} returned None: did you forget the `return`?")
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        what = "floats" if dtype is np.float64 else "numbers"
        pytest.fail(f"{call} returned a {type(value).__name__}, expected an array of {what}")
    if shape is not None and arr.shape != shape:
        pytest.fail(f"{call} returned shape {arr.shape}, expected {shape}")
    if finite and not np.all(np.isfinite(arr)):
        pytest.fail(f"{call} returned nan or inf")
    return arr


def as_scalar(value: Any, call: str) -> float:
    """``value`` as one float, or fail saying what came back instead."""
    if value is None:
        pytest.fail(f"{call} returned None: did you forget the `return`?")
    if np.ndim(value) != 0:
        pytest.fail(f"{call} returned shape {np.shape(value)}, expected a single float")
    try:
        return float(value)
    except (TypeError, ValueError):
        pytest.fail(f"{call} returned a {type(value).__name__}, expected a float")


def show(values: Any, fmt: str = ".6g") -> str:
    """Numbers as a short tuple for a message: ``(1.5, -2)``."""
    return "(" + ", ".join(f"{v:{fmt}}" for v in np.ravel(values)) + ")"


Refusal = tuple[str, tuple[Any, ...], str]
"""One bad call a function must refuse: ``(what is wrong, arguments, argument named)``.

The argument named is ``""`` where the contract asks for a ValueError with any message."""


def assert_refuses(fn: Callable[..., Any], name: str, cases: Sequence[Refusal]) -> None:
    """Fail unless the student's ``fn`` raises ValueError on each bad call of ``cases``.

    The message must name the argument where the case gives one (the contracts say "naming the
    argument"). A function that is not implemented, or that timed out or crashed, fails the
    test with the grader's own reason; any other exception, or a value returned, fails it with
    the case that was not refused.
    """
    for label, args, argument in cases:
        try:
            value = fn(*args)
        except NotImplementedByStudent:
            raise
        except StudentError as exc:
            if exc.kind != Kind.ERROR:
                raise  # a timeout, a crash, a result that cannot cross: the grader's own words
            if exc.exc_type != "ValueError":
                pytest.fail(
                    f"{name} with {label} raised {exc.exc_type}, expected a ValueError: check "
                    "the input first and raise ValueError with a message that says what is wrong"
                )
            if argument and argument not in exc.message:
                pytest.fail(
                    f"{name} with {label} raised ValueError, but its message does not name "
                    f"{argument!r}: say which argument is wrong, what was expected and what was "
                    "found"
                )
            continue
        pytest.fail(
            f"{name} with {label} returned a result ({_kind(value)}) instead of raising ValueError"
            + (f" naming {argument!r}" if argument else "")
        )


def _kind(value: Any) -> str:
    """What a returned value is, in a few words: ``array of shape (3, 2)``, ``float``."""
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape}"
    return type(value).__name__
