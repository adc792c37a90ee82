"""The self-check runner: runs an exercise's public checks and explains what went wrong.

A public check is a function ``check_something(fn)`` that calls the student's function ``fn``
on a small case and raises :class:`Mismatch` (with the input, what was expected, what came
back and a hint) when the answer is wrong. Register it for an exercise with
:func:`public_check`. :func:`check` runs them all and prints a report such as::

    wrap_angle: 3 of 4 checks pass
      ✔ values already in [-pi, pi) are unchanged
      ✘ the half-open interval: pi maps to -pi
          input:    3.141592653589793
          expected: -3.141592653589793
          got:      3.141592653589793
          hint:     [-pi, pi) includes -pi but not pi ...

An exercise that calls the student's other exercises (the catalogue's ``uses``: ``build_map``
calls ``integrate_scan``) is checked after its helpers: :func:`run_checks` finds the helpers the
function calls in its own namespace (:mod:`labkit.checks.dependencies`), runs their checks
quietly, and a report whose helper fails says so first::

    build_map calls your integrate_scan, which fails 2 of 9 of its checks: fix integrate_scan
    first (check(integrate_scan)); the results below may be caused by it.
    build_map: 1 of 5 checks pass
    ...
"""

from __future__ import annotations

import contextlib
import io
import sysconfig
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from labkit.checks.dependencies import called_helpers
from labkit.exercises import get_exercise

__all__ = [
    "CheckReport",
    "CheckResult",
    "HelperNote",
    "KitError",
    "Mismatch",
    "check",
    "public_check",
    "registered",
    "run_checks",
]

PublicCheck = Callable[[Callable[..., Any]], None]
_REGISTRY: dict[str, list[tuple[str, PublicCheck]]] = {}


class Mismatch(AssertionError):
    """A public check's failure: what went in, what was expected, what came back, and a hint."""

    def __init__(self, input: Any, expected: Any, got: Any, hint: str = "") -> None:
        super().__init__(hint or "wrong answer")
        self.input, self.expected, self.got, self.hint = input, expected, got, hint


def public_check(exercise: str, title: str) -> Callable[[PublicCheck], PublicCheck]:
    """Register ``fn`` as a public check of ``exercise``, shown to students as ``title``."""
    get_exercise(exercise)  # fail early on a typo

    def register(fn: PublicCheck) -> PublicCheck:
        checks = _REGISTRY.setdefault(exercise, [])
        # re-registering a title (a reloaded module) replaces the old check instead of doubling
        checks[:] = [(t, f) for t, f in checks if t != title]
        checks.append((title, fn))
        return fn

    return register


def registered(exercise: str) -> list[tuple[str, PublicCheck]]:
    """The public checks of an exercise, as ``(title, check)`` pairs in registration order."""
    return list(_REGISTRY.get(exercise, []))


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one public check."""

    title: str
    passed: bool
    detail: str = ""


@dataclass(frozen=True)
class HelperNote:
    """A helper the checked function calls (another exercise of the student's) that fails.

    Attributes
    ----------
    caller, helper : str
        The exercise checked, and the exercise it calls.
    implemented : bool
        Whether the helper is implemented (its stub raises NotImplementedError).
    failed, total : int
        How many of the helper's checks fail, of how many.
    """

    caller: str
    helper: str
    implemented: bool
    failed: int = 0
    total: int = 0

    def text(self, caller_passed: bool) -> str:
        """The report's line: the helper first, unless the caller passes all its checks."""
        if not self.implemented:
            what = "is not implemented yet"
            fix = f"fill in {self.helper} first"
        else:
            what = f"fails {self.failed} of {self.total} of its checks"
            fix = f"fix {self.helper} {'too' if caller_passed else 'first'}"
        line = f"{self.caller} calls your {self.helper}, which {what}: {fix} (check({self.helper}))"
        return line + ("." if caller_passed else "; the results below may be caused by it.")


@dataclass
class CheckReport:
    """All public checks of one exercise, run on one function.

    ``helpers`` are the notes on the student's other exercises that the function calls and
    that fail their own checks; the report shows them first.
    """

    exercise: str
    implemented: bool
    results: list[CheckResult] = field(default_factory=list)
    helpers: list[HelperNote] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Whether the function is implemented and passes every check (its helpers aside)."""
        return self.implemented and all(r.passed for r in self.results)

    def __str__(self) -> str:
        if not self.implemented:
            return f"{self.exercise} is not implemented yet: fill in its cell, then check again."
        n_ok = sum(r.passed for r in self.results)
        head = f"{self.exercise}: {n_ok} of {len(self.results)} checks pass"
        if self.passed:
            head += ". Well done!"
        lines = [note.text(self.passed) for note in self.helpers] + [head]
        for r in self.results:
            lines.append(f"  {'✔' if r.passed else '✘'} {r.title}")
            if r.detail:
                lines.extend("      " + line for line in r.detail.splitlines())
        return "\n".join(lines)

    def _repr_pretty_(self, p: Any, cycle: bool) -> None:  # IPython display
        p.text(str(self))


def _show(value: Any) -> str:
    with np.printoptions(precision=6, suppress=True, threshold=12, edgeitems=3):
        if isinstance(value, np.ndarray):
            text = f"array(shape={value.shape}, dtype={value.dtype}): " + np.array2string(value)
        else:
            text = repr(value)
    return text if len(text) < 400 else text[:400] + " ..."


def _labelled(label: str, value: Any) -> str:
    """``label: value`` with continuation lines aligned under the value."""
    return label + _show(value).replace("\n", "\n" + " " * len(label))


def _describe_mismatch(m: Mismatch) -> str:
    lines = [
        _labelled("input:    ", m.input),
        _labelled("expected: ", m.expected),
        _labelled("got:      ", m.got),
    ]
    if m.hint:
        lines.append(f"hint:     {m.hint}")
    return "\n".join(lines)


def _describe_exception(exc: BaseException) -> str:
    """Name the exception and the innermost line of the student's own code that raised it."""
    where = ""
    for frame in reversed(traceback.extract_tb(exc.__traceback__)):
        if not _is_library_file(frame.filename):
            where = f" (line {frame.lineno}: {frame.line})" if frame.line else ""
            break
    return f"your function raised {type(exc).__name__}: {exc}{where}"


def _is_library_file(filename: str) -> bool:
    """Whether a traceback frame belongs to labkit, an installed package or the standard library."""
    path = Path(filename).resolve() if not filename.startswith("<") else None
    if path is None:
        return False  # "<ipython-input-...>", "<string>": the student's cell
    return path.is_relative_to(_LABKIT_DIR) or any(path.is_relative_to(p) for p in _LIBRARY_DIRS)


_LABKIT_DIR = Path(__file__).resolve().parents[1]
_LIBRARY_DIRS = tuple(
    Path(p).resolve()
    for p in {sysconfig.get_paths()[k] for k in ("stdlib", "platstdlib", "purelib", "platlib")}
)


def _raised_by(exc: BaseException, fn: Callable[..., Any]) -> bool:
    """Whether ``fn``'s own code raised ``exc`` (not a helper it calls); True if unknown."""
    code = getattr(fn, "__code__", None)
    tb = exc.__traceback__
    if code is None or tb is None:
        return True
    while tb.tb_next is not None:
        tb = tb.tb_next
    return tb.tb_frame.f_code is code


class KitError(RuntimeError):
    """A problem of the kit itself (a missing fixture, say), not of the student's function."""


def run_checks(fn: Callable[..., Any], *, helpers: bool = True) -> CheckReport:
    """Run the public checks of the exercise named like ``fn``; return the report, print nothing.

    Parameters
    ----------
    fn : callable
        The student's function; its ``__name__`` says which exercise it is.
    helpers : bool
        Also check, quietly, the student's other exercises that ``fn`` calls (the catalogue's
        ``uses``, found in ``fn``'s namespace), and put a note at the top of the report for
        each one that fails (:class:`HelperNote`).

    Returns
    -------
    CheckReport

    Raises
    ------
    KitError
        When a check itself cannot run (the kit is broken, not the student's function).
    """
    name = getattr(fn, "__name__", None)
    if not callable(fn) or name is None:
        raise TypeError(f"check() takes your exercise function, found {type(fn).__name__}")
    exercise = get_exercise(name)
    report = _run(name, fn)
    if helpers and report.implemented:
        report.helpers = _helper_notes(name, called_helpers(fn, exercise.uses))
    return report


def _helper_notes(caller: str, found: dict[str, Callable[..., Any]]) -> list[HelperNote]:
    """Run each helper's checks quietly (its prints swallowed); a note for each that fails."""
    notes = []
    for helper, fn in found.items():
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            sub = _run(helper, fn)
        failed = sum(not r.passed for r in sub.results)
        if not sub.implemented or failed:
            notes.append(HelperNote(caller, helper, sub.implemented, failed, len(sub.results)))
    return notes


def _run(name: str, fn: Callable[..., Any]) -> CheckReport:
    """The report of exercise ``name``'s checks on ``fn`` (whatever ``fn`` is called)."""
    report = CheckReport(exercise=name, implemented=True)
    for i, (title, run) in enumerate(registered(name)):
        try:
            run(fn)
        except KitError:
            raise
        except NotImplementedError as exc:
            if i == 0 and _raised_by(exc, fn):  # the stub: nothing else to say
                report.implemented = False
                report.results.clear()
                break
            report.results.append(CheckResult(title, False, _describe_exception(exc)))
        except Mismatch as m:
            report.results.append(CheckResult(title, False, _describe_mismatch(m)))
        except Exception as exc:  # the student's code crashed: say where, keep going
            report.results.append(CheckResult(title, False, _describe_exception(exc)))
        else:
            report.results.append(CheckResult(title, True))
    return report


def check(fn: Callable[..., Any]) -> None:
    """Run the public checks of the exercise named like ``fn`` and print friendly feedback.

    Use it in a notebook right after an exercise cell: ``check(wrap_angle)``. It prints which
    checks pass, and for each failure the input, what was expected, what came back and a hint.
    (:func:`run_checks` returns the same report as an object.)
    """
    print(run_checks(fn))
