"""Solved notebooks: the student stubs with each exercise cell replaced by its reference solution.

Solved notebooks are generated, never committed (``build/`` is git-ignored)::

    python -m autograder.solve --out build/solved            # every notebook in notebooks/
    python -m autograder.solve --out /tmp/s notebooks/00_robot_world.ipynb

Every notebook is written, with its outputs stripped, so that the output folder is a complete
lecture set; those without exercise cells are copied unchanged otherwise. The output folder may
not be the notebooks folder, nor lie inside it, nor be the folder of an input notebook: the
stubs are never overwritten and solutions never land where students' files are released from.
"""

from __future__ import annotations

import argparse
import ast
import copy
import inspect
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

import nbformat

from autograder.grade import identify_notebook
from autograder.manifest import REPO
from autograder.notebook import NotebookError, exercise_cells, read_notebook
from autograder.plugin import solutions_module
from labkit.checks import registered
from labkit.exercises import METADATA_KEY, get_exercise

__all__ = ["NOTEBOOKS_DIR", "main", "solution_source", "solve_notebook", "strip_outputs"]

NOTEBOOKS_DIR = REPO / "notebooks"
"""The student notebooks (the stubs)."""


def strip_outputs(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Remove outputs and execution counts from every code cell, in place; ``nb``."""
    for cell in nb.cells:
        if cell.get("cell_type") == "code":
            cell.outputs = []
            cell.execution_count = None
    return nb


def _imports_solutions(node: ast.Import | ast.ImportFrom) -> bool:
    """Whether an import statement imports from the hidden ``solutions`` package."""
    if isinstance(node, ast.ImportFrom):
        return node.level == 0 and (node.module or "").split(".")[0] == "solutions"
    return any(a.name.split(".")[0] == "solutions" for a in node.names)


def solution_source(module: ModuleType, name: str) -> str:
    """The source of a reference solution, ready to stand alone in a notebook cell.

    The function's source (:func:`inspect.getsource`), preceded by the import lines of its module
    that it needs (``import numpy as np``) and by any module-level helper functions, classes or
    constants it uses, in module order. Imports from ``solutions`` itself are left out: a notebook
    gets functions of earlier notebooks from its carry-over cells (:func:`fill_carry_over`).

    Raises
    ------
    LookupError
        The module has no function ``name``.
    """
    fn = getattr(module, name, None)
    if not inspect.isfunction(fn):
        raise LookupError(f"{module.__name__} has no function {name!r}")
    module_source = inspect.getsource(module)
    tree = ast.parse(module_source)
    lines = module_source.splitlines()

    imports: list[tuple[ast.stmt, set[str]]] = []
    defs: dict[str, ast.stmt] = {}
    for node in tree.body:
        if isinstance(node, ast.Import | ast.ImportFrom):
            if isinstance(node, ast.ImportFrom) and node.module == "__future__":
                continue
            if _imports_solutions(node):  # those names come from the carry-over cells
                continue
            bound = {(a.asname or a.name).split(".")[0] for a in node.names}
            imports.append((node, bound))
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            defs[node.name] = node
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                for n in ast.walk(t):
                    if isinstance(n, ast.Name):
                        defs[n.id] = node

    def segment(node: ast.stmt) -> str:
        decorators = getattr(node, "decorator_list", [])
        start = min([node.lineno, *(d.lineno for d in decorators)])
        return "\n".join(lines[start - 1 : node.end_lineno])

    def used(node: ast.AST) -> set[str]:
        return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}

    fn_node = defs[name]
    included: list[ast.stmt] = []
    todo = [fn_node]
    while todo:
        node = todo.pop()
        for dep in sorted(used(node)):
            helper = defs.get(dep)
            if helper is not None and helper is not fn_node and helper not in included:
                included.append(helper)
                todo.append(helper)
    names = set().union(*(used(n) for n in [fn_node, *included]))
    import_lines = [segment(node) for node, bound in imports if bound & names]
    helpers = [segment(n) for n in tree.body if n in included]
    parts = ["\n".join(import_lines)] if import_lines else []
    parts += [*helpers, inspect.getsource(fn).rstrip()]
    return "\n\n\n".join(parts)


def solve_notebook(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """A solved copy of a stub notebook (``nb`` itself is left alone).

    Each exercise cell's source becomes its reference solution (:func:`solution_source`, from
    the notebook's module in :mod:`solutions`); its metadata is kept. Outputs are stripped.

    Raises
    ------
    NotebookError
        Two cells are tagged with the same exercise, or the notebook cannot be identified.
    LookupError
        The solutions module lacks one of the exercises.
    """
    solved = strip_outputs(copy.deepcopy(nb))
    cells = exercise_cells(solved)
    if not cells:
        return solved
    module = solutions_module(identify_notebook(solved))
    for name, cell in cells.items():
        cell.source = solution_source(module, name)
    checked = set(cells) | carried_over(solved)  # a pasted function is checked where it lands
    for cell in solved.cells:
        fill_carry_over(cell)
        expect_all_checks_pass(cell, checked)
    return solved


def carried_over(nb: nbformat.NotebookNode) -> set[str]:
    """The earlier notebooks' functions that ``nb``'s carry-over cells ask students to paste."""
    names: set[str] = set()
    for cell in nb.cells:
        names.update(cell.get("metadata", {}).get(METADATA_KEY, {}).get("carry_over") or ())
    return names


def fill_carry_over(cell: nbformat.NotebookNode) -> None:
    """Fill a carry-over cell with the reference versions of earlier notebooks' functions.

    A later notebook may need functions the student wrote in an earlier one (notebook 02 traces
    beams with notebook 01's ``bresenham``). Its carry-over cell is tagged
    ``{"labkit": {"carry_over": ["world_to_cell", "bresenham"]}}``: students paste their own
    versions there; the solved notebook gets the reference ones.
    """
    names = cell.get("metadata", {}).get(METADATA_KEY, {}).get("carry_over")
    if cell.cell_type != "code" or not names:
        return
    parts = []
    for name in names:
        module = solutions_module(get_exercise(name).notebook)
        parts.append(solution_source(module, name))
    cell.source = "\n\n\n".join(parts)


CHECK_OUTPUT_MARKER = "# NBVAL_CHECK_OUTPUT"


def expect_all_checks_pass(cell: nbformat.NotebookNode, exercises: set[str]) -> None:
    """Make a ``check(name)`` cell assert, under nbval, that the reference passes every check.

    The expected output is written from the public-check registry (how many checks, their
    titles), not by running anything, and the cell gets nbval's ``# NBVAL_CHECK_OUTPUT``
    marker, so ``pytest --nbval-lax`` compares what the solved cell prints with it.
    """
    if cell.cell_type != "code":
        return
    call = cell.source.strip().rstrip(";").strip()
    name = call[len("check(") : -1] if call.startswith("check(") and call.endswith(")") else ""
    if name not in exercises:
        return
    checks = registered(name)
    lines = [f"{name}: {len(checks)} of {len(checks)} checks pass. Well done!"]
    lines += [f"  ✔ {title}" for title, _ in checks]
    cell.source = f"{CHECK_OUTPUT_MARKER}\n{call}"
    cell.execution_count = 1  # nbval compares outputs only of cells that were run
    cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text="\n".join(lines) + "\n")]


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m autograder.solve [--out FOLDER] [NOTEBOOK ...]``; the exit code.

    0 on success, 2 for bad usage: an unreadable notebook, or an output folder that would
    overwrite the stubs.
    """
    parser = argparse.ArgumentParser(
        prog="python -m autograder.solve",
        description="Write solved copies of the notebooks (outputs stripped) to a folder.",
    )
    parser.add_argument(
        "notebooks",
        nargs="*",
        type=Path,
        help=f"notebooks to solve (default: all in {NOTEBOOKS_DIR})",
    )
    parser.add_argument(
        "--out", type=Path, default=REPO / "build" / "solved", help="output folder (build/solved)"
    )
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    sources = args.notebooks or sorted(NOTEBOOKS_DIR.glob("*.ipynb"))
    if not sources:
        print(f"solve: error: no notebooks found in {NOTEBOOKS_DIR}", file=sys.stderr)
        return 2
    out = Path(os.path.abspath(args.out)).resolve()
    notebooks_dir = NOTEBOOKS_DIR.resolve()
    problem = ""
    if _inside(out, notebooks_dir):
        where = "is" if out == notebooks_dir else "lies inside"
        problem = f"it {where} the student notebooks folder {notebooks_dir}"
    for path in sources:
        if out == path.resolve().parent:
            problem = problem or f"{path} is there and would be overwritten"
    if problem:
        print(
            f"solve: error: refusing to write solved notebooks to {args.out}: {problem}; "
            "choose another --out, e.g. build/solved",
            file=sys.stderr,
        )
        return 2
    solved: list[tuple[Path, nbformat.NotebookNode, int]] = []
    for path in sources:
        try:
            nb = read_notebook(path)
            n = len(exercise_cells(nb))
            solved.append((path, solve_notebook(nb) if n else strip_outputs(nb), n))
        except (NotebookError, LookupError) as exc:
            print(f"solve: error: {exc}", file=sys.stderr)
            return 2
    out.mkdir(parents=True, exist_ok=True)
    for path, nb, n in solved:
        target = out / path.name
        nbformat.write(nb, target)
        what = f"solved ({n} exercise{'s' if n != 1 else ''})" if n else "copied"
        print(f"{what:>22}: {path.name} -> {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
