"""Small notebooks for the grader's tests: cells tagged as exercises, the reference's source.

Imported by the test modules next to it (pytest puts this folder on ``sys.path``). Besides the
notebook-00 cells, the helpers every ``test_hidden_*.py`` grades with: a tagged code cell, a
notebook graded from a file, the tests a result failed, the assertions of a reference that
scores full marks and of stubs that score 0 (and :class:`ReferenceAndStubs`, those tests for one
notebook), and the variants of a matrix batched into a few notebooks with what each variant
must lose.
"""

from __future__ import annotations

import csv
import inspect
import textwrap
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import nbformat
import pytest

import solutions.robot_world as ref
from autograder.grade import GradeResult, grade_notebook, hidden_points
from labkit.exercises import METADATA_KEY, exercises_in, get_exercise

NAME = "00_robot_world.ipynb"
"""The file name of a notebook-00 submission."""

WRAP_OK = inspect.getsource(ref.wrap_angle)
SCAN_OK = inspect.getsource(ref.scan_to_points)


def code(source: str, exercise: str | None = None, **kwargs: Any) -> nbformat.NotebookNode:
    """A code cell, tagged as ``exercise``'s cell when given."""
    cell = nbformat.v4.new_code_cell(source, **kwargs)
    if exercise:
        cell.metadata[METADATA_KEY] = {"exercise": exercise}
    return cell


def notebook(*cells: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """A notebook of ``import numpy as np`` and then ``cells``."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [code("import numpy as np"), *cells]
    return nb


def read_grades(out: Path) -> dict[str, dict[str, str]]:
    """The rows of ``out/grades.csv`` by student, as the text the gradebook holds."""
    with (out / "grades.csv").open(newline="") as f:
        return {row["student"]: row for row in csv.DictReader(f)}


def code_cell(
    source: str, exercise: str | None = None, *, carry_over: Iterable[str] | None = None
) -> nbformat.NotebookNode:
    """A code cell of ``source`` dedented, tagged as ``exercise``'s or as a carry-over cell."""
    cell = code(textwrap.dedent(source).strip("\n"), exercise)
    if carry_over is not None:
        cell.metadata[METADATA_KEY] = {"carry_over": list(carry_over)}
    return cell


def stub(name: str) -> str:
    """An exercise's stub as a student receives it: its signature, ``NotImplementedError``."""
    return f"def {name}{get_exercise(name).signature}:\n    raise NotImplementedError"


def grade(
    nb: nbformat.NotebookNode, folder: Path, name: str = "submission", isolation: str = "inprocess"
) -> GradeResult:
    """Grade ``nb`` written to ``folder/<name>.ipynb``: in-process by default, or jailed.

    The default name says nothing, so the notebook's metadata must identify it. The matrices
    test what the hidden tests tell apart; the jail is tested in test_jail.py.
    """
    path = folder / f"{name}.ipynb"
    nbformat.write(nb, path)
    return grade_notebook(path, isolation=isolation)


def failed(result: GradeResult, exercise: str | None = None) -> set[str]:
    """The names of the tests ``result`` failed (of ``exercise`` only, when given)."""
    return {t.name for t in result.tests if not t.passed and exercise in (None, t.exercise)}


def assert_full_marks(result: GradeResult, notebook: str, tests: set[str]) -> None:
    """``result`` is ``notebook``'s, ran exactly ``tests``, and passed them all: full marks."""
    assert result.notebook == notebook
    assert failed(result) == set(), [(t.name, t.message) for t in result.tests if not t.passed]
    assert {t.name for t in result.tests} == tests
    assert result.by_exercise() == {e.name: (e.points, e.points) for e in exercises_in(notebook)}


def assert_scores_zero(result: GradeResult) -> None:
    """``result`` earned nothing, every test failing as not implemented."""
    assert result.total == 0
    assert {t.message for t in result.tests} == {"not implemented yet"}


def batch_variants(
    variants: Mapping[str, tuple[str, str, set[str]]],
    exercises: Iterable[str],
    alone: Iterable[str] = (),
) -> list[dict[str, str]]:
    """Variants batched into notebooks, at most one per exercise in each: ``{exercise: name}``.

    A hidden test calls only its own exercise's function, so one grading serves several
    variants. The variants of an exercise in ``alone`` get notebooks of their own.
    """
    groups: list[dict[str, str]] = []
    for exercise in exercises:
        names = sorted(n for n, (ex, _, _) in variants.items() if ex == exercise)
        start = len(groups) if exercise in alone else 0
        for i, name in enumerate(names, start):
            if i == len(groups):
                groups.append({})
            groups[i][exercise] = name
    return groups


def grade_batches(
    groups: list[dict[str, str]],
    cells: Callable[[dict[str, str]], dict[str, str]],
    notebook: Callable[[dict[str, str]], nbformat.NotebookNode],
    name: str,
    tmp_path_factory: pytest.TempPathFactory,
) -> dict[str, GradeResult]:
    """Variant name -> the grade of the notebook that holds it, each group graded once.

    ``cells(group)`` gives a group's exercise cells, ``notebook(cells)`` the notebook of them,
    graded in-process as ``<name>.ipynb`` in a folder of its own.
    """
    out: dict[str, GradeResult] = {}
    for group in groups:
        result = grade(notebook(cells(group)), tmp_path_factory.mktemp("variants"), name)
        out.update(dict.fromkeys(group.values(), result))
    return out


def assert_loses_exactly(
    result: GradeResult, exercise: str, lost: set[str], points: Callable[[str], float]
) -> None:
    """``exercise`` failed exactly the tests ``lost``, each of ``points(test)``; short messages."""
    assert failed(result, exercise) == lost, [
        (t.name, t.message) for t in result.tests if t.exercise == exercise and not t.passed
    ]
    top = get_exercise(exercise).points
    assert result.by_exercise()[exercise] == (top - sum(points(t) for t in lost), top)
    for t in result.tests:  # short reasons that show one case, never the inputs in bulk
        assert len(t.message) <= 300 and "\n" not in t.message


class ReferenceAndStubs:
    """The tests every notebook's hidden tests pass, for the notebook a subclass names.

    The reference scores full marks (in the jail and in-process), the stubs score 0, each test
    saying "not implemented yet", and the hidden tests' points add up to the catalogue's. A
    test module subclasses it as ``Test...`` (this class's name keeps pytest from collecting
    it here), sets the class attributes and gives :meth:`notebook` and :meth:`reference_cell`
    (or the two submissions themselves).
    """

    NOTEBOOK: str
    """The notebook graded."""
    TESTS: set[str]
    """Every hidden test of the notebook."""
    MAX_TOTAL: float
    """The notebook's points (not counting a bonus), written out in the test module."""
    FILE = "submission"
    """The submission's file name, without ``.ipynb``."""

    def notebook(self, cells: dict[str, str]) -> nbformat.NotebookNode:
        """A submission of these exercise cells (exercise name -> source)."""
        raise NotImplementedError

    def reference_cell(self, name: str) -> str:
        """The reference's cell for exercise ``name``."""
        raise NotImplementedError

    def reference(self) -> nbformat.NotebookNode:
        """A submission whose exercise cells are the reference's."""
        names = [e.name for e in exercises_in(self.NOTEBOOK)]
        return self.notebook({name: self.reference_cell(name) for name in names})

    def stubs(self) -> nbformat.NotebookNode:
        """A submission whose exercise cells are the stubs as students receive them."""
        return self.notebook({e.name: stub(e.name) for e in exercises_in(self.NOTEBOOK)})

    @pytest.mark.parametrize("isolation", ["jail", "inprocess"])
    def test_reference_scores_full_marks(self, tmp_path: Path, isolation: str) -> None:
        result = grade(self.reference(), tmp_path, self.FILE, isolation)
        assert_full_marks(result, self.NOTEBOOK, self.TESTS)
        assert (result.total, result.max_total) == (self.MAX_TOTAL, self.MAX_TOTAL)
        assert result.cell_errors == []

    @pytest.mark.parametrize("isolation", ["jail", "inprocess"])
    def test_stubs_score_zero(self, tmp_path: Path, isolation: str) -> None:
        result = grade(self.stubs(), tmp_path, self.FILE, isolation)
        assert_scores_zero(result)
        assert result.max_total == self.MAX_TOTAL

    def test_hidden_points_equal_the_catalogue(self) -> None:
        catalogue = {e.name: e.points for e in exercises_in(self.NOTEBOOK)}
        assert hidden_points(self.NOTEBOOK) == catalogue
