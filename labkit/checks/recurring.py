"""The public checks that recur from notebook to notebook, each written once.

- :func:`expect_unchanged`: the function did not modify its input in place;
- :func:`expect_uses_rng` (and :func:`seeded_runs`, :func:`same_result` for stricter protocols):
  randomness comes from the ``rng`` argument, same seed same result, other seed other result;
- bad input raises ValueError: :func:`expect_value_error` (the message names the argument),
  :func:`expect_some_value_error` and :func:`expect_rejection` (any ValueError will do),
  :func:`expect_refusals` (a list of bad calls, :data:`Refusal`, built with :func:`refusal`;
  the hint quotes the stub's Raises section). They live in :mod:`labkit.checks.refusals` and
  are imported from here like the others.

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

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch
from labkit.checks.helpers import Text
from labkit.checks.refusals import (
    Refusal,
    Returned,
    call_on_bad_input,
    expect_refusals,
    expect_rejection,
    expect_some_value_error,
    expect_value_error,
    refusal,
)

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
