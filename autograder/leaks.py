"""Find anything of ``solutions/`` or ``autograder/`` inside a student release.

A student release (:mod:`autograder.release`) must hold nothing that tells a student the answers
or the hidden tests. :func:`find_leaks` compares a release folder with the instructor-only
folders of the repository and reports every trace it finds, as a :class:`Leak`:

``private-path``
    A file or folder named like instructor material: a ``solutions`` or ``autograder`` folder,
    a name containing ``solution``, ``solved`` or ``autograd``, or the name of a file of
    ``solutions/`` or ``autograder/`` at a place where the public kit has no such file (a copy of
    ``solutions/robot_world.py`` dropped into ``labkit/``, ``test_00_robot_world.py``).
``build-artifact``
    Bytecode (``.pyc``, ``__pycache__``: it carries the code it was compiled from), ``.egg-info``
    folders (they list the packaged files) and symbolic links.
``copied-file``
    A file whose bytes equal those of a file of ``solutions/`` or ``autograder/``, whatever its
    name.
``solution-body``
    A function (in a ``.py`` file or a notebook code cell, under any name) whose body, without
    its docstring, is the body of a function of ``solutions/``. Bodies are compared after
    ``ast.unparse`` with whitespace collapsed, so reformatting or renaming the function does not
    hide one.
``solution-fragment`` and ``hidden-fragment``
    Three consecutive non-trivial source lines of ``solutions/`` (docstrings left out) or of the
    hidden tests appearing consecutively in any text of the release: a pasted fragment.
``hidden-test``
    The name of a hidden test function or class, or a distinctive string of the hidden tests
    (a string literal of at least 30 characters that the public kit does not already contain).
``forbidden-import``
    ``import solutions``, ``from autograder... import`` and the like, anywhere (found with
    ``ast`` in code and textually everywhere else, markdown and strings included).
``notebook-output``
    A notebook cell that still carries outputs (a solved run could show results).
``unstubbed-exercise``
    An exercise cell (metadata ``{"labkit": {"exercise": name}}``) whose function is not a stub:
    its body, docstring aside, must be ``raise NotImplementedError`` (or ``pass`` / ``...``).

What counts as instructor material is gathered once per scan by
:func:`autograder.secret_index.gather_secrets`; this module reads the release and matches it.

Run ``python -m autograder.leaks DIR``: it prints the leaks and exits 1 when there is any.

Examples
--------
>>> from pathlib import Path
>>> leaks = find_leaks(Path("dist/student"))  # doctest: +SKIP
>>> [str(leak) for leak in leaks]  # doctest: +SKIP
['labkit/robot_world.py: private-path: name of solutions/robot_world.py']
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import os
import re
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from autograder.manifest import REPO
from autograder.secret_index import (
    PRIVATE_DIRS,
    Secrets,
    collapse,
    functions,
    gather_secrets,
    line_windows,
    normalised_body,
    read_text,
    significant,
    strip_docstring,
    walk_files,
)

__all__ = ["PRIVATE_DIRS", "REPO", "Leak", "find_leaks", "main"]

_PRIVATE_NAME = re.compile(r"solution|solved|autograd", re.IGNORECASE)
_GENERIC_NAMES = frozenset({"__init__.py", "README.md", "conftest.py"})
_IMPORT_TEXT = re.compile(
    r"(?:\bfrom\s+(?P<a>solutions|autograder)\b[\w.]*\s+import\b"
    r"|\bimport\s+(?:[\w.]+\s*,\s*)*(?P<b>solutions|autograder)\b"
    r"|\b(?:import_module|__import__)\(\s*['\"](?P<c>solutions|autograder)\b)"
)


@dataclass(frozen=True, order=True)
class Leak:
    """One trace of instructor material found in a release.

    Attributes
    ----------
    path : Path
        The file (or folder) of the release, relative to the release folder.
    kind : str
        What was found: ``private-path``, ``build-artifact``, ``copied-file``, ``solution-body``,
        ``solution-fragment``, ``hidden-fragment``, ``hidden-test``, ``forbidden-import``,
        ``notebook-output`` or ``unstubbed-exercise`` (see the module docstring).
    detail : str
        Where in the file and what it matches, for a person to act on.
    """

    path: Path
    kind: str
    detail: str

    def __str__(self) -> str:
        return f"{self.path.as_posix()}: {self.kind}: {self.detail}"


# --------------------------------------------------------------------------------------------
# What a release holds: its files, their code units and their texts.


@dataclass
class _Unit:
    """A piece of Python code of the release: a module, or one notebook code cell."""

    where: str  # "" for a module, "cell 3" for a cell
    source: str
    tree: ast.AST | None
    exercise: str | None = None  # the exercise a notebook cell is tagged with


def _parse(source: str) -> ast.AST | None:
    """Parse Python source; IPython magics and shell escapes are blanked first."""
    try:
        return ast.parse(source)
    except SyntaxError:
        pass
    cleaned = "\n".join(
        "" if line.lstrip().startswith(("%", "!", "?")) else line for line in source.splitlines()
    )
    try:
        return ast.parse(cleaned)
    except SyntaxError:
        return None


def _cell_source(cell: dict) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else str(source)


def _output_text(output: dict) -> str:
    parts = []
    for key in ("text", "traceback"):
        value = output.get(key)
        if value:
            parts.append("".join(value) if isinstance(value, list) else str(value))
    for value in (output.get("data") or {}).values():
        if isinstance(value, str | list):
            parts.append("".join(value) if isinstance(value, list) else value)
    return "\n".join(parts)


def _notebook(path: Path, text: str) -> tuple[list[_Unit], list[tuple[str, str]], list[Leak]]:
    """The code units, the texts (where, text) and the output leaks of a notebook."""
    rel_leaks: list[Leak] = []
    try:
        nb = json.loads(text)
    except json.JSONDecodeError:
        return [], [("", text)], []
    units, texts = [], []
    for i, cell in enumerate(nb.get("cells", [])):
        where = f"cell {i}"
        source = _cell_source(cell)
        texts.append((where, source))
        if cell.get("cell_type") == "code":
            meta = (cell.get("metadata") or {}).get("labkit") or {}
            exercise = meta.get("exercise") if isinstance(meta, dict) else None
            units.append(_Unit(where, source, _parse(source), exercise))
            outputs = cell.get("outputs") or []
            if outputs:
                rel_leaks.append(
                    Leak(path, "notebook-output", f"{where} has {len(outputs)} output(s)")
                )
            for output in outputs:
                texts.append((f"{where} output", _output_text(output)))
    return units, texts, rel_leaks


def _is_stub(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    body = strip_docstring(fn.body)
    if len(body) != 1:
        return not body
    stmt = body[0]
    if isinstance(stmt, ast.Pass):
        return True
    if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant):
        return stmt.value.value is Ellipsis
    if isinstance(stmt, ast.Raise) and stmt.exc is not None:
        exc = stmt.exc.func if isinstance(stmt.exc, ast.Call) else stmt.exc
        return isinstance(exc, ast.Name) and exc.id == "NotImplementedError"
    return False


def _at(where: str, line: int | None) -> str:
    place = f"line {line}" if line is not None else ""
    return ", ".join(p for p in (where, place) if p)


def _check_unit(rel: Path, unit: _Unit, secrets: Secrets) -> Iterator[Leak]:
    if unit.tree is None:
        return
    for fn in functions(unit.tree):
        body = normalised_body(fn)
        if body in secrets.bodies:
            yield Leak(
                rel,
                "solution-body",
                f"{_at(unit.where, fn.lineno)}: {fn.name}() has the body of {secrets.bodies[body]}",
            )
        if fn.name in secrets.test_names:
            yield Leak(
                rel,
                "hidden-test",
                f"{_at(unit.where, fn.lineno)}: defines {fn.name}, "
                f"a hidden test ({secrets.test_names[fn.name]})",
            )
    lines = unit.source.splitlines()
    for node in ast.walk(unit.tree):
        modules: list[str] = []
        if isinstance(node, ast.Import):
            modules = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            modules = [node.module]
        for module in modules:
            if module.split(".")[0] in PRIVATE_DIRS:
                at = getattr(node, "lineno", 1)  # an Import or ImportFrom statement has one
                line = lines[at - 1].strip() if at <= len(lines) else ""
                yield Leak(rel, "forbidden-import", f"{_at(unit.where, at)}: {line}")
    if unit.exercise:
        stubs = [
            node
            for node in getattr(unit.tree, "body", [])
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
            and node.name == unit.exercise
        ]
        if not stubs:
            yield Leak(
                rel,
                "unstubbed-exercise",
                f"{unit.where}: the exercise cell of {unit.exercise} defines no {unit.exercise}()",
            )
        for fn in stubs:
            if not _is_stub(fn):
                yield Leak(
                    rel,
                    "unstubbed-exercise",
                    f"{_at(unit.where, fn.lineno)}: {fn.name}() is not a stub "
                    "(its body must be `raise NotImplementedError`)",
                )


def _check_text(rel: Path, where: str, text: str, secrets: Secrets) -> Iterator[Leak]:
    for n, line in enumerate(text.splitlines(), start=1):
        match = _IMPORT_TEXT.search(line)
        if match:
            yield Leak(rel, "forbidden-import", f"{_at(where, n)}: {line.strip()}")
    windows = set(line_windows(significant(text.splitlines())))
    for kind, table in (
        ("solution-fragment", secrets.solution_windows),
        ("hidden-fragment", secrets.hidden_windows),
    ):
        found = sorted({table[w] for w in windows & table.keys()})
        for origin in found:
            count = sum(1 for w in windows if table.get(w) == origin)
            yield Leak(
                rel,
                kind,
                f"{where or 'text'}: {count} run(s) of 3 lines of {origin}",
            )
    if secrets.test_names:
        words = set(re.findall(r"\b[A-Za-z_]\w*\b", text))
        for name in sorted(words & secrets.test_names.keys()):
            yield Leak(
                rel,
                "hidden-test",
                f"{where or 'text'}: mentions {name} ({secrets.test_names[name]})",
            )
    if secrets.strings:
        collapsed = collapse(text)
        for string, origin in secrets.strings.items():
            if string in collapsed:
                shown = string if len(string) <= 60 else string[:57] + "..."
                yield Leak(
                    rel,
                    "hidden-test",
                    f"{where or 'text'}: a string of {origin}: {shown!r}",
                )


def _check_path(rel: Path, path: Path, repo: Path, secrets: Secrets) -> Iterator[Leak]:
    for part in rel.parts[:-1]:
        if part in PRIVATE_DIRS or _PRIVATE_NAME.search(part):
            yield Leak(rel, "private-path", f"inside a folder named {part!r}")
            break
        if part == "__pycache__" or part.endswith(".egg-info"):
            yield Leak(rel, "build-artifact", f"inside {part}/")
            break
    name = rel.name
    if path.is_symlink():
        yield Leak(rel, "build-artifact", f"a symbolic link (to {os.readlink(path)})")
    if path.suffix in {".pyc", ".pyo"}:
        yield Leak(rel, "build-artifact", "compiled bytecode")
    if _PRIVATE_NAME.search(name) or name in PRIVATE_DIRS:
        yield Leak(rel, "private-path", f"named like instructor material ({name!r})")
    elif name in secrets.names and name not in _GENERIC_NAMES:
        twin = repo / rel
        public = rel.parts[0] not in PRIVATE_DIRS and twin.is_file() and not twin.is_symlink()
        if not public:
            yield Leak(rel, "private-path", f"name of {secrets.names[name]}")


def _release_dirs(release_dir: Path) -> Iterator[Path]:
    for dirpath, dirnames, _ in os.walk(release_dir, followlinks=False):
        for name in sorted(dirnames):
            yield Path(dirpath, name)


def find_leaks(release_dir: Path, repo: Path = REPO) -> list[Leak]:
    """Every trace of ``repo``'s ``solutions/`` and ``autograder/`` inside ``release_dir``.

    Parameters
    ----------
    release_dir : Path
        A student release folder (as built by :func:`autograder.release.build_release`).
    repo : Path, optional
        The repository whose instructor folders are the reference; this one by default.

    Returns
    -------
    list of Leak
        Sorted by path, then kind; empty for a clean release.

    Raises
    ------
    FileNotFoundError
        When ``release_dir`` is not a folder.
    """
    release_dir = Path(release_dir)
    repo = Path(repo)
    if not release_dir.is_dir():
        raise FileNotFoundError(f"no release folder at {release_dir}")
    secrets = gather_secrets(repo)
    leaks: set[Leak] = set()
    for folder in _release_dirs(release_dir):
        rel = folder.relative_to(release_dir)
        if folder.name in PRIVATE_DIRS or _PRIVATE_NAME.search(folder.name):
            leaks.add(Leak(rel, "private-path", f"a folder named {folder.name!r}"))
        elif folder.name == "__pycache__" or folder.name.endswith(".egg-info"):
            leaks.add(Leak(rel, "build-artifact", "a build folder"))
    for path in walk_files(release_dir):
        rel = path.relative_to(release_dir)
        leaks.update(_check_path(rel, path, repo, secrets))
        if path.is_symlink() or not path.is_file():
            continue
        data = path.read_bytes()
        digest = hashlib.sha256(data).hexdigest()
        if digest in secrets.hashes:
            leaks.add(Leak(rel, "copied-file", f"same bytes as {secrets.hashes[digest]}"))
        text = read_text(path)
        if text is None:
            continue
        if path.suffix == ".ipynb":
            units, texts, output_leaks = _notebook(rel, text)
            leaks.update(output_leaks)
        elif path.suffix == ".py":
            units, texts = [_Unit("", text, _parse(text))], [("", text)]
        else:
            units, texts = [], [("", text)]
        for unit in units:
            leaks.update(_check_unit(rel, unit, secrets))
        for where, piece in texts:
            leaks.update(_check_text(rel, where, piece, secrets))
    return sorted(leaks)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m autograder.leaks DIR [--repo REPO]``.

    Prints one line per leak and returns 1 when there is any, 0 for a clean release and 2 when
    ``DIR`` is not a folder.
    """
    parser = argparse.ArgumentParser(
        prog="python -m autograder.leaks",
        description="Report anything of solutions/ or autograder/ found in a student release.",
    )
    parser.add_argument("release_dir", type=Path, help="the release folder to inspect")
    parser.add_argument(
        "--repo", type=Path, default=REPO, help="the repository to compare with (default: this one)"
    )
    args = parser.parse_args(argv)
    try:
        leaks = find_leaks(args.release_dir, args.repo)
    except FileNotFoundError as exc:
        print(f"leaks: error: {exc}", file=sys.stderr)
        return 2
    for leak in leaks:
        print(leak)
    if leaks:
        print(f"{len(leaks)} leak(s) in {args.release_dir}", file=sys.stderr)
        return 1
    print(f"no leaks in {args.release_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
