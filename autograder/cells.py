"""One model of a notebook run: how a cell is compiled and run, and what a cell error is.

Both runners use it: :func:`autograder.notebook.run_notebook` (trusted notebooks, in this
process) and the jail's worker (:mod:`autograder.jail.worker`, students' notebooks, in the
sandbox). So a cell gets the same file name (:func:`cell_filename`, which tracebacks and
:func:`where` read back), the same fresh namespace (:func:`new_namespace`, with a ``display``
that shows nothing) and the same :class:`CellError` (first line of the message, at most
:data:`MESSAGE_LIMIT` characters, the line when the error was raised in the cell itself) in
either runner. A cell error crosses the jail's boundary as a bare list (:meth:`CellError.wire`)
and is read back, checked and capped, by :meth:`CellError.from_wire`: one place builds it, one
parses it.

Standard library only, and no imports of the kit: the jail copies this file next to its
worker, where neither :mod:`autograder` nor :mod:`solutions` exist (the sandbox imports it as
``cells``).

Examples
--------
>>> namespace = new_namespace()
>>> try:
...     run_cell(namespace, 3, "x = 1\\n1 / 0")
... except ZeroDivisionError as exc:
...     err = cell_error(3, exc)
>>> err
CellError(index=3, exc_type='ZeroDivisionError', message='division by zero', line=2)
>>> CellError.from_wire(err.wire()) == err
True
"""

from __future__ import annotations

import builtins
import re
import traceback
from dataclasses import dataclass
from typing import Any

__all__ = [
    "MAX_CELL_ERRORS",
    "MESSAGE_LIMIT",
    "CellError",
    "Place",
    "capped",
    "cell_error",
    "cell_filename",
    "cell_index_of",
    "display",
    "exc_message",
    "first_line",
    "new_namespace",
    "parse_where",
    "run_cell",
    "where",
]

MESSAGE_LIMIT = 300
"""Longest message kept for one error (a cell's, a call's, a failed test's), characters."""

MAX_CELL_ERRORS = 200
"""Cell errors a run reports (of 10,000 raising cells, the first ones and a count of the rest)."""

_TYPE_LIMIT = 100
"""Longest exception class name read back from the jail, characters."""

_CELL_FILENAME = re.compile(r"^<notebook cell (\d+)>$")
_WHERE = re.compile(r"cell (\d{1,6}), line (\d{1,7})")


def cell_filename(index: int) -> str:
    """The file name under which cell ``index`` is compiled (it shows in tracebacks)."""
    return f"<notebook cell {index}>"


def cell_index_of(filename: str) -> int | None:
    """The cell index of a :func:`cell_filename`, or ``None`` for any other file name."""
    m = _CELL_FILENAME.match(filename)
    return int(m.group(1)) if m else None


def display(*objs: Any, **kwargs: Any) -> None:
    """Stand-in for IPython's ``display``: nothing is shown when grading."""


def new_namespace() -> dict[str, Any]:
    """A fresh namespace for a notebook's cells, as a kernel's ``__main__`` starts."""
    return {"__name__": "__main__", "__doc__": None, "__builtins__": builtins, "display": display}


def run_cell(namespace: dict[str, Any], index: int, source: str) -> None:
    """Compile cell ``index`` under its :func:`cell_filename` and run it in ``namespace``.

    Whatever the cell raises propagates (``SystemExit`` and ``KeyboardInterrupt`` too).
    """
    code = compile(source, cell_filename(index), "exec", dont_inherit=True)
    exec(code, namespace)


def first_line(text: str) -> str:
    """The first non-blank line of ``text``, stripped, cut at :data:`MESSAGE_LIMIT` characters."""
    line = text.strip().split("\n", 1)[0].strip() if text.strip() else ""
    return line if len(line) <= MESSAGE_LIMIT else line[: MESSAGE_LIMIT - 4] + " ..."


def exc_message(exc: BaseException) -> str:
    """The :func:`first_line` of an exception's message (its ``__str__`` may raise)."""
    try:
        return first_line(str(exc))
    except Exception:
        return "(unprintable message)"


def where(exc: BaseException) -> tuple[str, int | None, int | None]:
    """``("cell 5, line 3", 5, 3)``: the last notebook cell in ``exc``'s traceback, if any."""
    text, cell, line = "", None, None
    for frame in traceback.extract_tb(exc.__traceback__):
        index = cell_index_of(frame.filename)
        if index is not None:
            cell, line = index, frame.lineno
            text = f"cell {cell}, line {line}"
    return text, cell, line


def parse_where(text: str) -> tuple[int | None, int | None]:
    """``(cell, line)`` of a :func:`where` text, ``(None, None)`` for anything else.

    The text may come from the jail (where the student's code could forge it): only the exact
    form :func:`where` writes is read, and the numbers are checked against the notebook later
    (:func:`autograder.grade.place_of`).

    Examples
    --------
    >>> parse_where("cell 5, line 3"), parse_where("cell 5, line 3; rm -rf"), parse_where("")
    ((5, 3), (None, None), (None, None))
    """
    m = _WHERE.fullmatch(text.strip()) if isinstance(text, str) else None
    return (int(m.group(1)), int(m.group(2))) if m else (None, None)


@dataclass(frozen=True)
class Place:
    """A place in a notebook as its student sees it: the code cell's ``[n]`` and a line.

    Attributes
    ----------
    number : int
        The ``[n]`` JupyterLab shows next to the code cell after *Restart Kernel and Run All
        Cells*: its position among the notebook's non-blank code cells, from 1 (a blank cell
        is not run and gets no number).
    exercise : str
        The exercise whose cell it is (its tag, or the one exercise function it defines), or
        ``""``.
    line : int or None
        The line in that cell, from 1, when known.

    Examples
    --------
    >>> Place(23, "particle_filter_step", 7).describe()
    'in your particle_filter_step cell ([23], line 7)'
    >>> Place(4).describe()
    'in cell [4]'
    """

    number: int
    exercise: str = ""
    line: int | None = None

    def describe(self) -> str:
        """``in your <exercise> cell ([n], line k)``, or ``in cell [n], line k``."""
        at = f"[{self.number}]" + (f", line {self.line}" if self.line else "")
        return f"in your {self.exercise} cell ({at})" if self.exercise else f"in cell {at}"

    @classmethod
    def from_dict(cls, data: Any) -> Place | None:
        """A place read back from a record (``dataclasses.asdict``), or ``None``."""
        if not isinstance(data, dict) or type(data.get("number")) is not int:
            return None
        line = data.get("line")
        exercise = str(data.get("exercise") or "")
        return cls(data["number"], exercise, line if type(line) is int else None)


@dataclass(frozen=True)
class CellError:
    """A code cell that raised while the notebook ran.

    Attributes
    ----------
    index : int
        Position of the cell in ``nb.cells`` (markdown cells count), from 0.
    exc_type : str
        Name of the exception's class, e.g. ``"NameError"``.
    message : str
        The first line of the exception's message, at most :data:`MESSAGE_LIMIT` characters.
    line : int or None
        Line of the cell where it was raised, from 1, when known (``None`` when the last
        notebook frame of the traceback is another cell's, e.g. a helper defined earlier).

    Where the student sees the cell (its ``[n]``, its exercise) is a :class:`Place`, found on
    the trusted side once the notebook is known (:class:`autograder.grade.CodeCells`).
    """

    index: int
    exc_type: str
    message: str
    line: int | None = None

    def __str__(self) -> str:
        at = f"cell {self.index}" + (f", line {self.line}" if self.line else "")
        return f"{at}: {self.exc_type}: {self.message}"

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CellError:
        """A cell error read back from a record (``dataclasses.asdict``), fields checked."""
        return cls.from_wire(
            [data.get("index"), data.get("exc_type", ""), data.get("message", ""), data.get("line")]
        )

    def wire(self) -> list[Any]:
        """The error as it crosses the jail's boundary: ``[index, exc_type, message, line]``."""
        return [self.index, self.exc_type, self.message, self.line]

    @classmethod
    def from_wire(cls, item: Any) -> CellError:
        """A :meth:`wire` list read back on the trusted side, each field checked and capped."""
        if not (isinstance(item, list) and len(item) == 4):
            return cls(-1, "Error", "a malformed cell error", None)
        index, exc_type, message, line = item
        return cls(
            int(index) if type(index) is int else -1,
            str(exc_type)[:_TYPE_LIMIT],
            str(message)[:MESSAGE_LIMIT],
            line if type(line) is int else None,
        )


def cell_error(index: int, exc: BaseException) -> CellError:
    """What cell ``index`` raising ``exc`` is reported as (the same in both runners)."""
    if isinstance(exc, SyntaxError) and exc.filename == cell_filename(index):
        return CellError(index, type(exc).__name__, first_line(exc.msg or ""), exc.lineno)
    _, cell, line = where(exc)
    return CellError(index, type(exc).__name__, exc_message(exc), line if cell == index else None)


def capped(errors: list[CellError]) -> list[CellError]:
    """At most :data:`MAX_CELL_ERRORS` errors, and one more that counts the rest."""
    if len(errors) <= MAX_CELL_ERRORS:
        return errors
    more = len(errors) - MAX_CELL_ERRORS
    kept = errors[:MAX_CELL_ERRORS]
    return [*kept, CellError(kept[-1].index, "Error", f"... and {more} more cells raised", None)]
