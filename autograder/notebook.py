"""Read a submitted notebook, find its exercise cells and run it top to bottom into a namespace.

:func:`run_notebook` executes a notebook in *this* process and hands back its namespace: for
trusted notebooks (the kit's own tests, ``grade_notebook(..., isolation="inprocess")``).
Students' submissions run in :mod:`autograder.jail` instead, which reuses :func:`code_of` (the
magic neutralisation, :mod:`autograder.magics`) and the same model of a run
(:mod:`autograder.cells`: cell file names, namespace, :class:`CellError`) in a separate,
limited process.

Examples
--------
>>> import nbformat
>>> nb = nbformat.v4.new_notebook()
>>> nb.cells = [
...     nbformat.v4.new_code_cell("import math"),
...     nbformat.v4.new_code_cell("%matplotlib inline\\ndef half(x):\\n    return x / 2"),
...     nbformat.v4.new_code_cell("1 / 0"),
... ]
>>> run = run_notebook(nb)
>>> run.namespace["half"](3)
1.5
>>> run.errors
[CellError(index=2, exc_type='ZeroDivisionError', message='division by zero', line=1)]
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import nbformat
import numpy as np

from autograder.cells import (
    MESSAGE_LIMIT,
    CellError,
    capped,
    cell_error,
    cell_filename,
    cell_index_of,
    display,
    new_namespace,
    run_cell,
)
from autograder.magics import code_of
from labkit.exercises import METADATA_KEY

__all__ = [
    "MESSAGE_LIMIT",
    "CellError",
    "NotebookError",
    "RunResult",
    "cell_filename",
    "cell_index_of",
    "code_of",
    "exercise_cells",
    "parse_notebook",
    "read_notebook",
    "run_notebook",
]

OUTPUT_LIMIT = 10_000
"""Longest captured stdout/stderr kept for one run, characters (feedback only, never parsed)."""


class NotebookError(ValueError):
    """A file that is not a readable nbformat 4 notebook, or a malformed exercise layout."""


@dataclass
class RunResult:
    """What running a notebook left behind.

    Attributes
    ----------
    namespace : dict
        The final namespace, in which every code cell ran (``__name__ == "__main__"``).
    errors : list of CellError
        The cells that raised, in notebook order; execution went on with the next cell. As in
        the jail (:func:`autograder.cells.capped`): at most 200, then one that counts the rest.
    output : str
        Captured stdout and stderr, cut at :data:`OUTPUT_LIMIT` characters. For feedback only.
    """

    namespace: dict[str, Any]
    errors: list[CellError] = field(default_factory=list)
    output: str = ""


def read_notebook(path: str | os.PathLike[str]) -> nbformat.NotebookNode:
    """Read an ``.ipynb`` file as an nbformat 4 notebook, with errors that name the problem.

    For the kit's own notebooks; a student's file is read with
    :func:`autograder.intake.load_notebook`, which refuses links and special files first.

    Parameters
    ----------
    path : str or path-like
        The notebook file.

    Returns
    -------
    nbformat.NotebookNode
        The notebook, as :func:`parse_notebook` returns it.

    Raises
    ------
    NotebookError
        The file is missing or unreadable, or :func:`parse_notebook` refuses it. The message
        names the file and what was found instead.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise NotebookError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise NotebookError(f"{path} is a folder, not a notebook file") from None
    except OSError as exc:
        raise NotebookError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    return parse_notebook(raw, str(path))


def parse_notebook(raw: bytes, name: str, *, max_cells: int | None = None) -> nbformat.NotebookNode:
    """Parse the bytes of an ``.ipynb`` file as an nbformat 4 notebook.

    Parameters
    ----------
    raw : bytes
        The file's contents.
    name : str
        What to call the file in messages.
    max_cells : int, optional
        Refuse a notebook with more cells than this (before validating any of them).

    Returns
    -------
    nbformat.NotebookNode
        The notebook; cell sources are strings (never lists of lines).

    Raises
    ------
    NotebookError
        Not UTF-8, not JSON (nesting too deep included), not a notebook, not nbformat 4, too
        many cells, or malformed cells. The message names the file and what was found.
    """
    text = _decode(raw, name)
    data = _load_json(text, name)
    _check_layout(data, name, max_cells)
    return _validated(text, name)


def _decode(raw: bytes, name: str) -> str:
    """The notebook's text (UTF-8, a byte-order mark allowed)."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        bad = raw[exc.start : exc.start + 1]
        raise NotebookError(
            f"{name} is not UTF-8 text (byte {bad!r} at offset {exc.start}); "
            "a notebook is a UTF-8 JSON file"
        ) from None


def _load_json(text: str, name: str) -> Any:
    """The notebook's JSON value, with errors that say where the syntax broke."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise NotebookError(
            f"{name} is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg}); "
            "is it really a Jupyter notebook (.ipynb)?"
        ) from None
    except RecursionError:
        raise NotebookError(
            f"{name} is JSON nested too deeply to be a notebook (brackets inside brackets past "
            "the reader's limit); is it really a Jupyter notebook (.ipynb)?"
        ) from None


def _check_layout(data: Any, name: str, max_cells: int | None) -> None:
    """Refuse JSON that is not an nbformat 4 notebook of at most ``max_cells`` plain cells."""
    if not isinstance(data, dict) or ("cells" not in data and "worksheets" not in data):
        if isinstance(data, dict):
            found = f"an object with keys {sorted(data)[:8]}"
        else:
            found = f"a JSON {type(data).__name__}"
        raise NotebookError(f"{name} is JSON but not a Jupyter notebook: found {found}")
    version = data.get("nbformat")
    if version != 4:
        raise NotebookError(
            f"{name} is not an nbformat 4 notebook (found nbformat = {version!r}); "
            "open it in JupyterLab or Notebook 7 and save it again"
        )
    if not isinstance(data["cells"], list):
        found = type(data["cells"]).__name__
        raise NotebookError(f"{name}: 'cells' should be a list, found a {found}")
    if max_cells is not None and len(data["cells"]) > max_cells:
        raise NotebookError(
            f"{name} has {len(data['cells'])} cells, more than the {max_cells} a graded "
            "notebook may have: refused"
        )
    for i, cell in enumerate(data["cells"]):
        if not isinstance(cell, dict) or "cell_type" not in cell or "source" not in cell:
            raise NotebookError(f"{name}: cell {i} is malformed (no cell_type or no source)")


def _validated(text: str, name: str) -> nbformat.NotebookNode:
    """The notebook read by nbformat, every cell with a string source and a metadata dict."""
    try:
        nb = nbformat.reads(text, as_version=4, capture_validation_error={})
    except RecursionError:
        raise NotebookError(
            f"{name}: its cells or metadata are nested too deeply to check: refused"
        ) from None
    for cell in nb.cells:  # reads() joins list sources; make sure of it
        if not isinstance(cell.source, str):
            cell.source = "".join(cell.source)
        if not isinstance(cell.get("metadata"), dict):
            cell.metadata = nbformat.NotebookNode()
    return nb


def exercise_cells(nb: nbformat.NotebookNode) -> dict[str, nbformat.NotebookNode]:
    """The exercise cells of a notebook, by exercise name, in notebook order.

    An exercise cell is a code cell whose metadata is ``{"labkit": {"exercise": NAME}}``
    (:data:`labkit.exercises.METADATA_KEY`). Other cell types are ignored even if tagged.

    Raises
    ------
    NotebookError
        Two cells are tagged with the same exercise name.
    """
    found: dict[str, nbformat.NotebookNode] = {}
    where: dict[str, int] = {}
    for index, cell in enumerate(nb.cells):
        tag = cell.get("metadata", {}).get(METADATA_KEY)
        name = tag.get("exercise") if isinstance(tag, dict) else None
        if cell.get("cell_type") != "code" or not isinstance(name, str):
            continue
        if name in found:
            raise NotebookError(
                f"cells {where[name]} and {index} are both tagged as exercise {name!r}; "
                "keep the tag on one of them only"
            )
        found[name], where[name] = cell, index
    return found


def run_notebook(
    path_or_nb: str | os.PathLike[str] | nbformat.NotebookNode,
    *,
    cwd: str | os.PathLike[str] | None = None,
) -> RunResult:
    """Execute every code cell, top to bottom, in one fresh namespace.

    A cell that raises is recorded and execution continues with the next cell, so a broken
    helper cell only breaks what depends on it. Matplotlib is forced to the Agg backend and
    ``plt.show`` does nothing; figures are closed after each cell. stdout and stderr are
    captured (cut short, never parsed), stdin is empty. Global state the cells may change
    (working folder, ``sys.path``, warning filters, numpy error and print options, matplotlib
    rcParams) is restored afterwards.

    Parameters
    ----------
    path_or_nb : str, path-like or nbformat.NotebookNode
        The notebook file, or an already read notebook.
    cwd : str or path-like, optional
        Working folder while the cells run. Default: the notebook file's folder (students'
        notebooks find their data relative to it); for a notebook object, the current folder.

    Returns
    -------
    RunResult
        The final namespace, the cell errors and the captured output.

    Raises
    ------
    NotebookError
        ``path_or_nb`` is a path that :func:`read_notebook` cannot read.
    """
    if isinstance(path_or_nb, str | os.PathLike):
        path = Path(path_or_nb)
        nb = read_notebook(path)
        workdir: Path | None = path.resolve().parent
    else:
        nb = path_or_nb
        workdir = None
    if cwd is not None:
        workdir = Path(cwd)
    namespace = new_namespace()
    errors: list[CellError] = []
    output = _CappedText(OUTPUT_LIMIT)
    with _isolated(workdir, output) as plt:
        for index, cell in enumerate(nb.cells):
            if cell.get("cell_type") != "code":
                continue
            source = code_of(cell)
            if not source.strip():
                continue
            try:
                run_cell(namespace, index, source)
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # SystemExit too: a cell must not end the grader
                errors.append(cell_error(index, exc))
            finally:
                plt.close("all")
    return RunResult(namespace=namespace, errors=capped(errors), output=output.getvalue())


class _CappedText(io.TextIOBase):
    """A text sink that keeps the first ``limit`` characters and counts the rest."""

    def __init__(self, limit: int) -> None:
        self._parts: list[str] = []
        self._limit, self._kept, self._dropped = limit, 0, 0

    def writable(self) -> bool:
        return True

    def write(self, s: str) -> int:
        room = self._limit - self._kept
        if room > 0:
            self._parts.append(s[:room])
            self._kept += min(room, len(s))
        self._dropped += max(0, len(s) - max(room, 0))
        return len(s)

    def getvalue(self) -> str:
        text = "".join(self._parts)
        return text + (f"\n[... {self._dropped} more characters]" if self._dropped else "")


@contextlib.contextmanager
def _isolated(workdir: Path | None, output: _CappedText) -> Iterator[Any]:
    """Run the cells with captured I/O, Agg plots, and global state restored afterwards."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    old_cwd, old_path = os.getcwd(), list(sys.path)
    old_stdin, old_show = sys.stdin, plt.show
    try:
        with contextlib.ExitStack() as stack:
            stack.enter_context(matplotlib.rc_context())
            stack.enter_context(warnings.catch_warnings())
            stack.enter_context(np.errstate())
            stack.enter_context(np.printoptions())
            stack.enter_context(contextlib.redirect_stdout(output))
            stack.enter_context(contextlib.redirect_stderr(output))
            sys.stdin = io.StringIO("")
            plt.show = display
            if workdir is not None:
                os.chdir(workdir)
            yield plt
    finally:
        plt.show, sys.stdin = old_show, old_stdin
        sys.path[:] = old_path
        os.chdir(old_cwd)
        plt.close("all")
