"""Bad input raises ValueError: the public checks of a function's refusals.

Built on :func:`call_on_bad_input`: :func:`expect_value_error` (the message names the argument),
:func:`expect_some_value_error` and :func:`expect_rejection` (any ValueError will do). The three
word their feedback as the notebooks always have (the reports stay as they were); a common
wording would be a change of this one module. :func:`expect_refusals` runs a list of bad calls
(:data:`Refusal`, built with :func:`refusal`) through the first or the last, and ends the hint
with what the stub's docstring promises under Raises. :mod:`labkit.checks.recurring` exports
them with the other checks that recur from notebook to notebook.

Examples
--------
>>> from labkit.checks.core import Mismatch
>>> try:  # abs takes a negative number that a distance must refuse
...     expect_some_value_error(abs, (-1.0,), -1.0, "a distance is never negative")
... except Mismatch as m:
...     print(m.expected, "|", m.got, "|", m.hint)
ValueError | no error | a distance is never negative
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch
from labkit.checks.helpers import Fn, Text, crash, quiet_call

__all__ = [
    "Refusal",
    "Returned",
    "call_on_bad_input",
    "expect_refusals",
    "expect_rejection",
    "expect_some_value_error",
    "expect_value_error",
    "refusal",
]


@dataclass(frozen=True)
class Returned:
    """What a function returned instead of raising (see :func:`call_on_bad_input`)."""

    value: Any


def call_on_bad_input(
    fn: Fn, args: tuple[Any, ...], *, ignore: type[Warning] = Warning
) -> Exception | Returned:
    """Call ``fn(*args)`` quietly (:func:`quiet_call`); what it raised, or what it returned.

    Parameters
    ----------
    fn : callable
    args : tuple
        Arguments with something wrong in them.
    ignore : type of Warning
        The warnings to silence, as for :func:`quiet_call`.

    Returns
    -------
    Exception or Returned
        The exception ``fn`` raised (a ``ValueError`` is the right answer), or its return value
        wrapped in :class:`Returned`.
    """
    try:
        return Returned(quiet_call(fn, *args, ignore=ignore))
    except Exception as exc:
        return exc


def expect_value_error(fn: Fn, args: tuple[Any, ...], shown: Any, argument: str) -> None:
    """A Mismatch unless ``fn(*args)`` raises a ValueError whose message names ``argument``.

    Parameters
    ----------
    fn : callable
    args : tuple
        Arguments of which ``argument`` is wrong.
    shown : Any
        The call's input, as the report shows it.
    argument : str
        The argument's name, which the error message must contain.

    Raises
    ------
    Mismatch
        When ``fn`` returns, raises another exception, or says nothing of ``argument``.
    """
    expected = Text(f"ValueError naming {argument!r}")
    outcome = call_on_bad_input(fn, args)
    if isinstance(outcome, ValueError):
        if argument not in str(outcome):
            raise Mismatch(
                shown,
                expected,
                crash(outcome),
                f"say which argument is wrong: the message should name {argument!r}, e.g. "
                f'raise ValueError(f"{argument} must be ..., found {{{argument}!r}}")',
            )
        return
    if isinstance(outcome, Exception):  # the student's code crashed on its own
        raise Mismatch(
            shown,
            expected,
            crash(outcome),
            f"check {argument} first and raise ValueError with a clear message (found "
            f"{type(outcome).__name__}, which tells the caller nothing about {argument})",
        )
    raise Mismatch(
        shown,
        expected,
        Text(f"no error, it returned {outcome.value!r}"[:200]),
        f"bad input must not give an answer: check {argument} and raise ValueError naming it",
    )


def expect_some_value_error(fn: Fn, args: tuple[Any, ...], shown: Any, hint: str) -> None:
    """A Mismatch with ``hint`` unless ``fn(*args)`` raises a ValueError (any message).

    Parameters
    ----------
    fn : callable
    args : tuple
        Arguments with something wrong in them.
    shown : Any
        The call's input, as the report shows it.
    hint : str
        The hint when it returns (shown as "no error") or raises another exception.
    """
    _refused(fn, args, shown, (hint, hint), returned_shown=False)


def expect_rejection(
    fn: Fn, args: tuple[Any, ...], shown: Any, why: str, *, ignore: type[Warning] = Warning
) -> None:
    """A Mismatch unless ``fn(*args)`` raises a ValueError (any message) for a bad input.

    Unlike the other two, this one shows what came back, and lets a stub's
    ``NotImplementedError`` through to the runner.

    Parameters
    ----------
    fn, args, shown
        As for :func:`expect_some_value_error`.
    why : str
        What is wrong, to begin the hint: ``"a nan weight"``.
    ignore : type of Warning
        The warnings to silence, as for :func:`quiet_call`.
    """
    hints = (
        f"{why}: raise ValueError with a message naming the argument, what was expected "
        "and what was found, instead of letting another error escape",
        f'{why}: check the input first, e.g. `if ...: raise ValueError(f"... found {{...}}")`',
    )
    _refused(fn, args, shown, hints, returned_shown=True, stub_passes=True, ignore=ignore)


def _refused(
    fn: Fn,
    args: tuple[Any, ...],
    shown: Any,
    hints: tuple[str, str],
    *,
    returned_shown: bool,
    stub_passes: bool = False,
    ignore: type[Warning] = Warning,
) -> None:
    """The core of :func:`expect_some_value_error` and :func:`expect_rejection`.

    ``hints`` are the hint when ``fn`` raises another exception and when it returns; the
    report's ``got`` is what it returned (``returned_shown``) or ``"no error"``; with
    ``stub_passes`` a ``NotImplementedError`` goes up to the runner (the stub).
    """
    outcome = call_on_bad_input(fn, args, ignore=ignore)
    if isinstance(outcome, ValueError):
        return
    if stub_passes and isinstance(outcome, NotImplementedError):
        raise outcome
    if isinstance(outcome, Exception):
        raise Mismatch(shown, Text("ValueError"), crash(outcome), hints[0])
    got = outcome.value if returned_shown else Text("no error")
    raise Mismatch(shown, Text("ValueError"), got, hints[1])


Refusal = tuple[str, tuple[Any, ...], str]
"""One bad call a check expects refused: ``(the call as the report shows it, its arguments,
the argument the message must name)``; the name is ``""`` where any ValueError will do."""


def refusal(argument: str, call: dict[str, Any], **bad: Any) -> Refusal:
    """One bad call for :func:`expect_refusals`: ``call`` with the values of ``bad`` instead.

    Parameters
    ----------
    argument : str
        The argument the error message must name, or ``""`` (any ValueError will do).
    call : dict of str to Any
        A good call: each argument's name and value, in the function's order. The values are
        passed as they are (a fresh copy of each numpy array).
    **bad
        The arguments to replace, by name.

    Returns
    -------
    Refusal
        Shown as ``name=value, ...``: arrays of up to 12 numbers as lists (6 digits), larger
        ones by their shape, a generator as ``rng``.

    Examples
    --------
    >>> import numpy as np
    >>> good = {"points": np.array([[1 / 3, 0.5], [np.nan, 2.0]]), "resolution": 0.5}
    >>> shown, args, argument = refusal("resolution", good, resolution=-1.0)
    >>> shown, argument
    ('points=[[0.333333, 0.5], [nan, 2]], resolution=-1.0', 'resolution')
    """
    values = {**call, **bad}
    shown = ", ".join(f"{name}={_value_text(v)}" for name, v in values.items())
    args = tuple(v.copy() if isinstance(v, np.ndarray) else v for v in values.values())
    return shown, args, argument


def _value_text(value: Any) -> str:
    """An argument's value as a bad call's report shows it (numbers to 6 digits)."""
    if isinstance(value, np.random.Generator):
        return "rng"
    if isinstance(value, np.ndarray):
        return _nested(value.tolist()) if value.size <= 12 else f"<array of shape {value.shape}>"
    return repr(value)


def _nested(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_nested(v) for v in value) + "]"
    return f"{value:.6g}" if isinstance(value, float) else repr(value)


def expect_refusals(
    fn: Fn, calls: Sequence[Refusal], promise: str, *, ignore: type[Warning] = Warning
) -> None:
    """A Mismatch at the first of ``calls`` that ``fn`` does not refuse with a ValueError.

    A call that names an argument is checked with :func:`expect_value_error` (the message must
    name it), the others with :func:`expect_rejection` (any message will do). The hint of a
    failure ends with ``promise``: what the stub's docstring promises under Raises, so that the
    student reads the contract the grade holds the function to.

    Parameters
    ----------
    fn : callable
    calls : sequence of Refusal
        The bad calls, each ``(shown, args, argument)``, in the order they are tried.
    promise : str
        The stub's Raises section in a few words: ``"ValueError naming the argument, for a
        bad resolution"``.
    ignore : type of Warning
        The warnings to silence, as for :func:`quiet_call`.

    Raises
    ------
    Mismatch
        For the first call that returns, raises another exception or (where an argument is
        named) raises a ValueError that does not name it.

    Examples
    --------
    >>> def scale(x, factor):
    ...     if factor <= 0:
    ...         raise ValueError("bad input")
    ...     return x * factor
    >>> calls = [("x=2, factor=-1", (2.0, -1.0), "factor"), ("x=2, factor=0", (2.0, 0.0), "")]
    >>> try:
    ...     expect_refusals(scale, calls, "ValueError naming factor if factor <= 0")
    ... except Mismatch as m:
    ...     print(m.input, "|", m.got)
    ...     print(m.hint.split(" (")[-1])
    x=2, factor=-1 | ValueError: bad input
    the docstring promises, under Raises: ValueError naming factor if factor <= 0)
    """
    for shown, args, argument in calls:
        try:
            if argument:
                expect_value_error(fn, args, Text(shown), argument)
            else:
                expect_rejection(fn, args, Text(shown), "bad input", ignore=ignore)
        except Mismatch as m:
            hint = f"{m.hint} (the docstring promises, under Raises: {promise})"
            raise Mismatch(m.input, m.expected, m.got, hint) from None
