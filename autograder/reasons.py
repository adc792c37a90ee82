"""What a student is told about a hidden test: the feedback levels, ``reasons`` and ``full``.

A hidden test's failure message is written for the instructor: it quotes the hidden inputs and
the reference's answer ("point (39.0976, 16.2336) ... gave [274, 284], expected [273, 283]").
With fixed seeds, every resubmission would reveal more of them. So what a student sees is
composed here from the test's typed record (:class:`~autograder.plugin.TestOutcome`), at the
level the instructor picks (``labkit-grade --feedback reasons|full``):

``reasons`` (the default)
    the kind of failure in the grader's own words: a wrong answer; ``your f raised ValueError``
    with where (``in your bresenham cell ([12], line 7)``); not implemented; a timeout; a crash;
    a missing function; a result that cannot be graded. Never the assertion's message, and
    never the message of an exception the student's code raised: a hostile submission can
    ``raise ValueError(repr(points))`` and read the hidden inputs back from its feedback. For
    the same reason nothing else the submission controls after it has seen a hidden input is
    quoted: not the class name of an exception of its own (only Python's and numpy's are
    named), not an exit code, not a type name from a result, not a line number the jail
    reports beyond the cell's end (:class:`autograder.grade.CodeCells`).
``full``
    the same, then the message itself: its first line, cut at
    :data:`~autograder.cells.MESSAGE_LIMIT` characters, numpy scalars shown plainly
    (``np.float64(inf)`` -> ``inf``) and without the grader's paths (the repository, the hidden
    tests, the solutions, temporary folders, any other absolute path: only its last part is
    kept). For a course where seeing the hidden cases is part of the deal.

The instructor's record (``record.json``, ``--json``) keeps every message in full, whatever the
level. The renderers (:mod:`autograder.reports`, the command line) escape what these functions
return for where it goes.

Examples
--------
>>> from autograder.cells import Place
>>> from autograder.plugin import TestOutcome
>>> t = TestOutcome("test_x", "bresenham", 0, 1, False, kind="error", function="bresenham",
...                 exc_type="ValueError", exc_message="(39.0976, 16.2336)",
...                 message="bresenham raised ValueError: (39.0976, 16.2336) (cell 12, line 7)",
...                 place=Place(9, "bresenham", 7))
>>> student_text(t, "reasons")
'your bresenham raised ValueError in your bresenham cell ([9], line 7)'
>>> student_text(t, "full")
'your bresenham raised ValueError in your bresenham cell ([9], line 7): (39.0976, 16.2336)'
>>> clean_message("expected np.float64(inf), got np.int64(3) in /tmp/labkit-x/y/data.csv")
'expected inf, got 3 in data.csv'
"""

from __future__ import annotations

import builtins
import os
import re
import sys
import tempfile
from pathlib import Path

from autograder.cells import first_line
from autograder.jail.limits import Kind
from autograder.plugin import NOT_IMPLEMENTED, TestOutcome

__all__ = ["DEFAULT_LEVEL", "LEVELS", "check_level", "clean_message", "reason", "student_text"]

LEVELS = ("reasons", "full")
"""The feedback levels, least revealing first."""

DEFAULT_LEVEL = "reasons"
"""What students see unless the instructor says otherwise."""

_NAMED_EXCEPTIONS = frozenset(
    {
        name
        for name, value in vars(builtins).items()
        if isinstance(value, type) and issubclass(value, BaseException)
    }
    | {"LinAlgError", "AxisError", "ComplexWarning", "RankWarning"}
)
"""Exception classes whose names the ``reasons`` level repeats (Python's and numpy's): a class
of the student's own could be named after the hidden inputs it saw."""

_TRUSTED_MISSING = re.compile(
    r"the notebook defines no function named [A-Za-z_]\w{0,80}"
    r"|the notebook's [A-Za-z_]\w{0,80} is an? [A-Za-z_][\w.]{0,80}, not a function"
)
"""The grader's own words for a missing function (written before any hidden test ran)."""

_NUMPY_SCALAR = re.compile(
    r"\b(?:np|numpy)\.(?:float|int|uint|complex|longdouble|clongdouble|bool|str|bytes)"
    r"(?:\d+|_)?\(([^()]*)\)"
)
_NUMPY_BOOL = re.compile(r"\b(?:np|numpy)\.(True|False)_")
_ABSOLUTE_PATH = re.compile(r"(?<![\w.:/)\]])/(?:[^\s/'\"(),:;]+/)+([^\s/'\"(),:;]*)")


def check_level(level: str) -> str:
    """``level`` if it is one of :data:`LEVELS`.

    Raises
    ------
    ValueError
        Naming the argument, the levels and what was given.
    """
    if level not in LEVELS:
        raise ValueError(f"feedback must be one of {', '.join(LEVELS)}, found {level!r}")
    return level


def _grader_roots() -> list[str]:
    """Folders of the grader whose paths never reach a student, longest first."""
    from autograder.grade import HIDDEN_DIR
    from autograder.manifest import REPO

    roots = {
        str(HIDDEN_DIR),
        str(REPO),
        str(Path(REPO) / "solutions"),
        tempfile.gettempdir(),
        os.path.realpath(tempfile.gettempdir()),
        sys.prefix,
        sys.base_prefix,
        str(Path.home()),
    }
    return sorted((r for r in roots if len(r) > 1), key=len, reverse=True)


def clean_message(text: str) -> str:
    """A message as the ``full`` level shows it: one line, cut, numpy plain, no grader paths.

    A path in one of the grader's folders (``<repo>/autograder/hidden/test_01.py``), and then
    any other absolute path, keeps only its last part (``test_01.py``).
    """
    text = _NUMPY_BOOL.sub(r"\1", _NUMPY_SCALAR.sub(r"\1", str(text)))
    for root in _grader_roots():  # first: a root may hold spaces
        below = re.compile(re.escape(root) + r"((?:/[^\s/'\"(),:;]+)*)/?")
        text = below.sub(lambda m: m.group(1).rsplit("/", 1)[-1] or "...", text)
    text = _ABSOLUTE_PATH.sub(lambda m: m.group(1) or "...", text)
    return first_line(text)


def _exception_name(t: TestOutcome, level: str) -> str:
    name = t.exc_type.strip()
    if level == "full" or name in _NAMED_EXCEPTIONS:
        return name or "an exception"
    return "an exception of a class of its own"


def reason(t: TestOutcome, level: str = DEFAULT_LEVEL) -> str:
    """Why a test failed, in the grader's own words (the ``reasons`` level); ``""`` if passed.

    Nothing in it comes from what the student's code did after it saw a hidden input (at
    level ``"full"`` the class name of an exception of the student's own is named too).
    """
    if t.passed:
        return ""
    fn = t.function or t.exercise
    where = f" {t.place.describe()}" if t.place is not None else ""
    if t.kind == Kind.ERROR:
        return f"your {fn} raised {_exception_name(t, level)}{where}"
    if t.kind == Kind.NOT_IMPLEMENTED:
        return NOT_IMPLEMENTED
    if t.kind == Kind.MISSING:
        trusted = _TRUSTED_MISSING.fullmatch(t.message.strip())
        return "missing: " + (trusted.group(0) if trusted else f"no function named {fn}")
    if t.kind == Kind.BOUNDARY:
        return (
            f"your {fn} returned something that cannot be graded (return numbers, numpy arrays "
            "of bool, int or float, or lists, tuples or dicts of them)"
        )
    if t.kind == Kind.TIMEOUT:
        return f"timeout: {fn} ran longer than its time limit and was stopped"
    if t.kind == Kind.CRASH:
        return (
            f"crash: {fn} ended the notebook's process (it exited, was killed or used more "
            "memory than allowed)"
        )
    return "wrong answer"


def _detail(t: TestOutcome) -> str:
    """The message the ``full`` level adds to :func:`reason`, cleaned; ``""`` if none."""
    if t.passed or t.kind == Kind.NOT_IMPLEMENTED:
        return ""
    return clean_message(t.exc_message if t.kind == Kind.ERROR else t.message)


def student_text(t: TestOutcome, level: str = DEFAULT_LEVEL) -> str:
    """What the student reads about a failed test at ``level`` (:data:`LEVELS`); ``""`` if passed.

    One line of at most :data:`~autograder.cells.MESSAGE_LIMIT` characters, raw: the renderers
    escape it.
    """
    check_level(level)
    text = reason(t, level)
    detail = _detail(t) if level == "full" else ""
    return first_line(f"{text}: {detail}" if detail and detail != text else text)
