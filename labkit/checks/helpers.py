"""What the public checks of every notebook share: report texts, calling the student, fixtures.

A check module builds on :mod:`labkit.checks.core` (``Mismatch``, ``public_check``), on this
module and on :mod:`labkit.checks.recurring` (the checks that recur from notebook to notebook):

- texts for reports: :class:`Text` (a value shown verbatim), :func:`crash` (an exception as
  ``"ValueError: message"``), :func:`angle_text` (``-pi/2`` rather than ``-1.5708``);
- calling the student's function: :func:`quiet_call` (numpy's warnings silenced),
  :func:`returned_none` (the forgotten ``return``);
- the committed fixtures: :data:`FIXTURES_DIR`, :func:`load_fixture`, :class:`FixtureError`.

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

import json
import math
import warnings
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from labkit.checks.core import KitError, Mismatch
from labkit.data import FIXTURES_DIR

__all__ = [
    "FIXTURES_DIR",
    "FixtureError",
    "Text",
    "angle_text",
    "crash",
    "load_fixture",
    "quiet_call",
    "returned_none",
]

Fn = Callable[..., Any]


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


# ---------------------------------------------------------------------------------- fixtures
class FixtureError(KitError):
    """The committed fixture file of the public checks is missing or unreadable."""


def load_fixture(path: Path | str) -> dict[str, Any]:
    """The fixture cases in a JSON file of ``labkit/data/fixtures/``, read once per path.

    Parameters
    ----------
    path : Path or str
        The JSON file, e.g. ``FIXTURES_DIR / "robot_world.json"``.

    Returns
    -------
    dict
        The file's content as stored (cached: do not modify it).

    Raises
    ------
    FixtureError
        When the file is missing or not valid JSON; the message says where it was looked for.
    """
    return _load(Path(path))


@lru_cache(maxsize=4)
def _load(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FixtureError(
            f"the public checks' fixture file is missing: {path}. It is part of the kit "
            "(labkit/data/fixtures/); reinstall labkit or restore the file from the kit's "
            "repository."
        ) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FixtureError(f"the fixture file {path} is not valid JSON: {exc}") from None
