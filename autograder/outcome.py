"""The typed record of one hidden test: what the plugin records and every report reads.

:class:`TestOutcome` is what :mod:`autograder.plugin` makes of a hidden test's run (points,
why it failed, the markers ``misconception``, ``hint`` and ``visibility``, the docstring's
title, the student's exception and where it was raised); ``record.json`` holds it as
``dataclasses.asdict`` and :meth:`TestOutcome.from_dict` reads it back for the reports
(:mod:`autograder.reports`, :mod:`autograder.reasons`, :mod:`autograder.analytics`).
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autograder.cells import Place
from autograder.jail.limits import Kind
from labkit.exercises import get_exercise

__all__ = ["NOT_IMPLEMENTED", "TITLE_LIMIT", "VISIBILITIES", "TestOutcome", "title_of"]

NOT_IMPLEMENTED = "not implemented yet"
"""The failure message of a test whose student function raised ``NotImplementedError``."""

VISIBILITIES = ("visible", "after_due_date", "after_published", "hidden")
"""Gradescope's visibilities of a test (``@pytest.mark.visibility``); ``"visible"`` is the default:
``hidden`` is never shown to students, ``after_due_date`` after the (late) due date,
``after_published`` once the grades are published."""

TITLE_LIMIT = 200
"""Longest title of a test, characters (a docstring's first sentence, cut)."""


def title_of(doc: str | None, name: str) -> str:
    """A hidden test's title for students: its docstring's first line, or first sentence.

    The first paragraph of the docstring, on one line, up to its first full stop; RST markup
    (````code````) dropped. Without a docstring, the test's name in words.

    Examples
    --------
    >>> title_of('''Points left of the origin get negative indices (floor).
    ...
    ...     More for the instructor.''', "test_x")
    'Points left of the origin get negative indices (floor).'
    >>> title_of("``f`` wraps\\n    to [-pi, pi). The rest.", "t")
    'f wraps to [-pi, pi).'
    >>> title_of(None, "test_world_to_cell_inside")
    'world to cell inside'
    """
    lines = []
    for line in inspect.cleandoc(doc or "").splitlines():
        if not line.strip():
            break
        lines.append(line.strip())
    text = " ".join(lines).replace("``", "")
    sentence = re.match(r"(.+?[.!?])(\s|$)", text)
    text = sentence.group(1) if sentence else text
    if not text:
        text = name.split("[", 1)[0].removeprefix("test_").replace("_", " ")
    return text if len(text) <= TITLE_LIMIT else text[: TITLE_LIMIT - 4] + " ..."


@dataclass(frozen=True)
class TestOutcome:
    """The result of one hidden test.

    Attributes
    ----------
    name : str
        The test's name, e.g. ``"test_wrap_range"`` (with parameters, if parametrised).
    exercise : str
        The exercise it grades.
    points : float
        Points earned: ``max_points`` if it passed, else 0.
    max_points : float
        What the test is worth.
    passed : bool
        Whether it passed.
    message : str
        Why it failed (first line, at most :data:`MESSAGE_LIMIT` characters); ``""`` if passed.
    nodeid : str
        The pytest node id, relative to the hidden tests' folder.
    kind : Kind
        :attr:`~autograder.jail.Kind.OK` (``""``) if passed; else why: ``"failed"`` (a wrong
        answer), ``"error"`` (the student's code raised), ``"not_implemented"``, ``"missing"``
        (no such function), ``"boundary"`` (a result that may not cross from the jail),
        ``"timeout"`` or ``"crash"`` (the jail). A :class:`~autograder.jail.Kind`, itself a
        string.
    carried_forward : str
        For a test of a dependent exercise that passed only given the student's own helpers
        (:mod:`autograder.carry_forward`): one line saying so and naming the helpers whose
        answers differed; ``""`` otherwise.
    title : str
        What the test checks, for students (:func:`title_of` its docstring).
    misconception : str
        The typical mistake a failure is the sign of (``@pytest.mark.misconception``), or ``""``.
    hint : str
        A hint for the student (``@pytest.mark.hint``), or ``""``.
    visibility : str
        Gradescope's visibility of the test (:data:`VISIBILITIES`).
    bonus : bool
        Whether it grades a bonus exercise (its points come on top of the maximum).
    function : str
        The student function whose call failed the test (kinds other than ``"failed"``), or
        ``""``.
    exc_type : str
        The class name of what the student's code raised (kind ``"error"``), or ``""``.
    exc_message : str
        Its message (first line, cut); instructors only: a hostile submission can put the
        hidden inputs it was called with into it.
    cell, line : int or None
        The notebook cell (index in the file, markdown cells count) and its line where the
        student's code raised, as the jail reported it.
    place : Place or None
        The same place as the student sees it (the code cell's ``[n]``, the exercise of the
        cell), checked against the notebook by :func:`autograder.grade.place_of`.
    """

    __test__ = False  # not a test class, whatever pytest thinks of the name

    name: str
    exercise: str
    points: float
    max_points: float
    passed: bool
    message: str = ""
    nodeid: str = ""
    kind: Kind = Kind.OK
    carried_forward: str = ""
    title: str = ""
    misconception: str = ""
    hint: str = ""
    visibility: str = "visible"
    bonus: bool = False
    function: str = ""
    exc_type: str = ""
    exc_message: str = ""
    cell: int | None = None
    line: int | None = None
    place: Place | None = None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TestOutcome:
        """A test outcome read back from a record (``dataclasses.asdict`` of one).

        Fields a record of an earlier version lacks take their defaults (``bonus`` the
        catalogue's); a kind or visibility that is not one of the known values becomes
        ``"failed"`` / ``"visible"``.
        """
        names = {f.name for f in dataclasses.fields(cls)} - {"kind", "place", "visibility"}
        values = {k: data[k] for k in names if k in data}
        if "bonus" not in values:
            try:
                values["bonus"] = get_exercise(str(data.get("exercise"))).bonus
            except KeyError:
                values["bonus"] = False
        try:
            kind = Kind(data.get("kind") or "")
        except ValueError:
            kind = Kind.FAILED
        visibility = data.get("visibility", "visible")
        return cls(
            **values,
            kind=kind,
            place=Place.from_dict(data.get("place")),
            visibility=visibility if visibility in VISIBILITIES else "visible",
        )
