"""Which exercises a notebook's cells define, and where a cell is as its student sees it.

:class:`CodeCells` turns the index of a cell in the file (what the jail reports) into a
:class:`~autograder.cells.Place`: the ``[n]`` JupyterLab shows after *Restart Kernel and Run
All Cells* and the exercise of the cell; :func:`defined_exercises` finds the catalogue's
functions a notebook defines (how :func:`autograder.grade.identify_notebook` recognises an
untagged notebook). Both read the notebook on the trusted side; nothing here runs its code.
"""

from __future__ import annotations

import ast
import dataclasses

import nbformat

from autograder.cells import CellError, Place
from autograder.magics import code_of
from autograder.outcome import TestOutcome
from labkit.exercises import CATALOGUE, METADATA_KEY

__all__ = ["CodeCells", "defined_exercises"]


def defined_exercises(nb: nbformat.NotebookNode) -> list[str]:
    """Catalogue exercise names defined at top level by the notebook's code cells."""
    found: list[str] = []
    for cell in nb.cells:
        if cell.get("cell_type") == "code":
            found += _cell_defines(cell)
    return list(dict.fromkeys(found))


def _cell_defines(cell: nbformat.NotebookNode) -> list[str]:
    """Catalogue exercise names one code cell defines at top level."""
    names = {e.name for e in CATALOGUE}
    try:
        tree = ast.parse(code_of(cell))
    except (SyntaxError, ValueError):
        return []
    return [
        node.name
        for node in tree.body
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name in names
    ]


class CodeCells:
    """A notebook's code cells as its student sees them: ``[n]`` and the exercise of each.

    ``[n]`` is what JupyterLab shows next to a code cell after *Restart Kernel and Run All
    Cells*: its position among the non-blank code cells, from 1 (JupyterLab does not run a blank
    cell, and it gets no number). Places reported from the jail are checked against the
    notebook: a cell that is not a code cell of it, or a line beyond the cell's last, is no
    place (so a submission cannot make the feedback quote a number of its choosing).

    Examples
    --------
    >>> nb = nbformat.v4.new_notebook()
    >>> new = nbformat.v4
    >>> nb.cells = [new.new_markdown_cell("# 01"), new.new_code_cell("import math"),
    ...             new.new_code_cell("  "), new.new_code_cell("def f():\\n    1 / 0")]
    >>> nb.cells[3].metadata["labkit"] = {"exercise": "bresenham"}
    >>> cells = CodeCells(nb)
    >>> cells.place(3, 2)
    Place(number=2, exercise='bresenham', line=2)
    >>> cells.place(3, 9) is None, cells.place(0, 1) is None, cells.place(1, None)
    (True, True, Place(number=1, exercise='', line=None))
    """

    def __init__(self, nb: nbformat.NotebookNode) -> None:
        self._nb = nb
        self._numbers: dict[int, tuple[int, int]] = {}  # index -> ([n], lines)
        for index, cell in enumerate(nb.cells):
            if cell.get("cell_type") != "code":
                continue
            source = cell.get("source", "")
            source = "".join(source) if isinstance(source, list) else str(source)
            if source.strip():
                self._numbers[index] = (len(self._numbers) + 1, source.count("\n") + 1)

    def _exercise(self, index: int) -> str:
        cell = self._nb.cells[index]
        tag = cell.get("metadata", {}).get(METADATA_KEY)
        name = tag.get("exercise") if isinstance(tag, dict) else None
        if isinstance(name, str) and name in {e.name for e in CATALOGUE}:
            return name
        defined = _cell_defines(cell)
        return defined[0] if len(defined) == 1 else ""

    def place(self, index: int | None, line: int | None) -> Place | None:
        """The :class:`~autograder.cells.Place` of cell ``index`` (of the file), line ``line``."""
        if index is None or index not in self._numbers:
            return None
        number, lines = self._numbers[index]
        if line is not None and not 1 <= line <= lines:
            return None
        return Place(number, self._exercise(index), line)

    def locate(
        self, tests: list[TestOutcome], errors: list[CellError]
    ) -> tuple[list[TestOutcome], dict[int, Place]]:
        """``tests`` with their :class:`~autograder.cells.Place` filled in; the errors' places."""
        located = [
            dataclasses.replace(t, place=self.place(t.cell, t.line)) if t.cell is not None else t
            for t in tests
        ]
        places = {}
        for e in errors:
            place = self.place(e.index, e.line) or self.place(e.index, None)
            if place is not None:
                places[e.index] = place
        return located, places
