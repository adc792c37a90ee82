"""Small notebooks for the grader's tests: cells tagged as exercises, the reference's source.

Imported by the test modules next to it (pytest puts this folder on ``sys.path``).
"""

from __future__ import annotations

import csv
import inspect
from pathlib import Path
from typing import Any

import nbformat

import solutions.robot_world as ref
from labkit.exercises import METADATA_KEY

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
