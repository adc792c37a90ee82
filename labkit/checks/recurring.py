"""The public checks that recur from notebook to notebook, each written once.

- :func:`expect_unchanged`: the function did not modify its input in place;
- :func:`expect_uses_rng` (and :func:`seeded_runs`, :func:`same_result` for stricter protocols):
  randomness comes from the ``rng`` argument, same seed same result, other seed other result;
- bad input raises ValueError, built on :func:`call_on_bad_input`: :func:`expect_value_error`
  (the message names the argument), :func:`expect_some_value_error` and :func:`expect_rejection`
  (any ValueError will do). The three word their feedback as the notebooks always have (the
  reports stay as they were); a common wording would be a change of this one module.
  :func:`expect_refusals` runs a list of bad calls (:data:`Refusal`, built with
  :func:`refusal`) through the first or the last, and ends the hint with what the stub's
  docstring promises under Raises.

Each raises :class:`~labkit.checks.core.Mismatch`, which the runner turns into the input /
expected / got / hint lines of a report.

Examples
--------
>>> from labkit.checks.core import Mismatch
>>> def no_checks(p):
...     return 0.0
>>> try:
...     expect_value_error(no_checks, (1.5,), 1.5, "p")
... except Mismatch as m:
...     print(m.got)
no error, it returned 0.0
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch
from labkit.checks.helpers import Fn, Text, crash, quiet_call

__all__ = [
    "RNG_DIFFERENT_HINT",
    "RNG_SAME_HINT",
    "Refusal",
    "Returned",
    "SeededRuns",
    "call_on_bad_input",
    "expect_refusals",
    "expect_rejection",
    "expect_some_value_error",
    "expect_unchanged",
    "expect_uses_rng",
    "expect_value_error",
    "refusal",
    "same_result",
    "seeded_runs",
]


# -------------------------------------------------------------------- the input is unchanged
def expect_unchanged(
    before: Any,
    after: Any,
    shown: Any,
    name: str,
    *,
    returned: Any = None,
    expected: str | None = None,
    got: str | None = None,
    hint: str | None = None,
) -> None:
    """A Mismatch when the function changed an argument in place (nan equals nan here).

    Parameters
    ----------
    before : array_like
        A copy of the argument, taken before the call.
    after : array_like
        The argument itself, after the call.
    shown : Any
        The call's input, as the report shows it.
    name : str
        The argument's name, for the default texts.
    returned : Any, optional
        What the function returned: the argument itself counts as changed (the caller's
        array became the result).
    expected, got, hint : str, optional
        The report's texts; by default ``"{name} left as it was"``, ``"{name} became
        {after!r}"`` and a hint on copying instead of writing in place.

    Raises
    ------
    Mismatch
        When ``after`` differs from ``before``, or is ``returned``.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([1.0, 2.0])
    >>> before = a.copy()
    >>> a -= 1.0
    >>> try:
    ...     expect_unchanged(before, a, "a=[1.0, 2.0]", "a")
    ... except Mismatch as m:
    ...     print(m.got)
    a became array([0., 1.])
    """
    same = np.array_equal(np.asarray(before), np.asarray(after), equal_nan=True)
    if same and (returned is None or returned is not after):
        return
    raise Mismatch(
        shown,
        Text(f"{name} left as it was" if expected is None else expected),
        Text(f"{name} became {np.asarray(after)!r}" if got is None else got),
        (
            f"your function changed the {name} array it was given (in place: {name}[...] = "
            f"..., {name} -= ..., {name} /= ...): compute a new array, or work on a copy "
            f"(np.array({name}, dtype=float) copies, np.asarray does not)"
        )
        if hint is None
        else hint,
    )


# ------------------------------------------------------------------------ uses its rng
RNG_SAME_HINT = (
    "two generators with the same seed gave different results: draw every random number from "
    "the rng argument (rng.random, rng.uniform, rng.normal), never from np.random.* or random.*"
)
RNG_DIFFERENT_HINT = (
    "generators with different seeds gave the same result: your function does not use the rng "
    "it is given (a fixed seed inside, or np.random.seed?): draw from rng"
)


@dataclass(frozen=True)
class SeededRuns:
    """The results of one function called with seeded generators (see :func:`seeded_runs`).

    Attributes
    ----------
    first : Any
        The result with ``np.random.default_rng(seed)``.
    used : bool
        Whether that call changed its generator's state (drew from it).
    same_rng : Any
        The result of a second call with that same generator (None unless asked for).
    same_seed : Any
        The result with a new ``np.random.default_rng(seed)``.
    other_seed : Any
        The result with ``np.random.default_rng(other_seed)`` (None unless asked for).
    """

    first: Any
    used: bool
    same_rng: Any
    same_seed: Any
    other_seed: Any


def seeded_runs(
    call: Callable[[np.random.Generator], Any],
    seed: int,
    *,
    same_rng: bool = False,
    other_seed: int | None = None,
) -> SeededRuns:
    """Call ``call(rng)`` with seeded generators, in a fixed order, for the rng checks.

    The calls: ``default_rng(seed)``; then, if ``same_rng``, that generator again; then a new
    ``default_rng(seed)``; then, if given, ``default_rng(other_seed)``.

    Parameters
    ----------
    call : callable
        Calls the student's function with fresh arguments and the generator it is given.
    seed : int
    same_rng : bool
        Also call it a second time with the first generator (which has moved on).
    other_seed : int, optional

    Returns
    -------
    SeededRuns
    """
    rng = np.random.default_rng(seed)
    state = rng.bit_generator.state
    first = call(rng)
    used = rng.bit_generator.state != state
    again = call(rng) if same_rng else None
    same_seed = call(np.random.default_rng(seed))
    other = None if other_seed is None else call(np.random.default_rng(other_seed))
    return SeededRuns(first, used, again, same_seed, other)


def same_result(a: Any, b: Any) -> bool:
    """Whether two results are equal: arrays (or tuples of up to 3 of them), nan equal to nan.

    Examples
    --------
    >>> import numpy as np
    >>> same_result((np.ones(2), 1.0), (np.ones(2), 1.0)), same_result(np.ones(2), np.ones(3))
    (True, False)
    """
    x, y = _flatten(a), _flatten(b)
    return len(x) == len(y) and all(
        p.shape == q.shape and np.array_equal(p, q, equal_nan=True)
        for p, q in zip(x, y, strict=True)
    )


def _flatten(result: Any) -> list[np.ndarray]:
    parts = result if isinstance(result, tuple | list) and len(result) <= 3 else (result,)
    out = []
    for p in parts:
        try:
            out.append(np.asarray(p, dtype=np.float64))
        except (TypeError, ValueError):
            out.append(np.asarray([np.nan]))
    return out


def expect_uses_rng(
    call: Callable[[np.random.Generator], Any], shown: Any, *, seed: int = 7, other_seed: int = 8
) -> None:
    """Same seed, same result; another seed, another result.

    Parameters
    ----------
    call : callable
        Calls the student's function with fresh arguments and the generator it is given.
    shown : Any
        The call's input, as the report shows it.
    seed, other_seed : int

    Raises
    ------
    Mismatch
        With :data:`RNG_SAME_HINT` or :data:`RNG_DIFFERENT_HINT`.

    Examples
    --------
    >>> import numpy as np
    >>> def draw(n, rng):
    ...     return np.random.default_rng(0).random(n)  # ignores its rng
    >>> try:
    ...     expect_uses_rng(lambda rng: draw(3, rng), "n=3, rng")
    ... except Mismatch as m:
    ...     print(m.expected, "|", m.got)
    different results for seeds 7 and 8 | equal
    """
    runs = seeded_runs(call, seed, other_seed=other_seed)
    if not same_result(runs.first, runs.same_seed):
        raise Mismatch(
            shown, Text(f"equal results for seed {seed} twice"), Text("different"), RNG_SAME_HINT
        )
    if same_result(runs.first, runs.other_seed):
        raise Mismatch(
            shown,
            Text(f"different results for seeds {seed} and {other_seed}"),
            Text("equal"),
            RNG_DIFFERENT_HINT,
        )


# ------------------------------------------------------------- bad input raises ValueError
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
        Shown as ``name=value, ...``: arrays of up to 12 numbers as lists, larger ones by
        their shape, a generator as ``rng``.

    Examples
    --------
    >>> import numpy as np
    >>> good = {"points": np.zeros((2, 2)), "resolution": 0.5}
    >>> shown, args, argument = refusal("resolution", good, resolution=-1.0)
    >>> shown, argument
    ('points=[[0.0, 0.0], [0.0, 0.0]], resolution=-1.0', 'resolution')
    """
    values = {**call, **bad}
    shown = ", ".join(f"{name}={_value_text(v)}" for name, v in values.items())
    args = tuple(v.copy() if isinstance(v, np.ndarray) else v for v in values.values())
    return shown, args, argument


def _value_text(value: Any) -> str:
    """An argument's value as a bad call's report shows it."""
    if isinstance(value, np.random.Generator):
        return "rng"
    if isinstance(value, np.ndarray):
        return repr(value.tolist()) if value.size <= 12 else f"<array of shape {value.shape}>"
    return repr(value)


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
