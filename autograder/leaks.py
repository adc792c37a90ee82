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
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from autograder.manifest import PRIVATE_PACKAGES, PUBLIC_SOURCES

__all__ = ["PRIVATE_DIRS", "REPO", "Leak", "find_leaks", "main"]

REPO = Path(__file__).resolve().parents[1]
"""The repository this module belongs to (its instructor folders are the reference)."""

PRIVATE_DIRS: tuple[str, ...] = PRIVATE_PACKAGES
"""Top-level folders of the repository that never go to students."""

_PRIVATE_NAME = re.compile(r"solution|solved|autograd", re.IGNORECASE)
_GENERIC_NAMES = frozenset({"__init__.py", "README.md", "conftest.py"})
_MIN_BODY_CHARS = 40
_MIN_LINE_CHARS = 12
_MIN_HIDDEN_STRING = 30
_MAX_TEXT_BYTES = 5_000_000
_TRIVIAL_LINE = re.compile(
    r"""^(?:
        (?:from\s+\S+\s+)?import\s.*   # imports
      | \#.*                           # comments
      | @\w[\w.]*                      # bare decorators
      | [\)\]\}\s,:;]*                 # closing brackets
      | (?:else|try|finally|pass|return|break|continue|\.\.\.|raise)\s*:?
    )$""",
    re.VERBOSE,
)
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
# What is secret: gathered once from the repository.


@dataclass
class _Secrets:
    """Everything of the instructor folders that must not appear in a release."""

    names: dict[str, str] = field(default_factory=dict)  # file name -> repo path
    hashes: dict[str, str] = field(default_factory=dict)  # sha256 -> repo path
    bodies: dict[str, str] = field(default_factory=dict)  # normalised body -> origin
    solution_windows: dict[tuple[str, str, str], str] = field(default_factory=dict)
    hidden_windows: dict[tuple[str, str, str], str] = field(default_factory=dict)
    test_names: dict[str, str] = field(default_factory=dict)  # test function/class -> origin
    strings: dict[str, str] = field(default_factory=dict)  # collapsed string -> origin


def _collapse(text: str) -> str:
    """``text`` with every run of whitespace made one space, stripped."""
    return " ".join(text.split())


def _squash(line: str) -> str:
    """A source line with all whitespace removed (formatting-proof comparison)."""
    return "".join(line.split())


def _walk_files(root: Path) -> Iterator[Path]:
    """Every file and symbolic link under ``root``, without following links, in sorted order."""
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        dirnames.sort()
        here = Path(dirpath)
        for name in sorted(filenames):
            yield here / name
        for name in dirnames:
            if (here / name).is_symlink():
                yield here / name


PUBLIC_TEMPLATES = Path("autograder") / "templates" / "release"
"""The student release's own files (its Makefile, README, ...), kept with the grader as
templates: public by design, so not instructor material."""


def _private_files(repo: Path) -> Iterator[Path]:
    """The files of the repository's instructor folders, caches and release templates left out."""
    for top in PRIVATE_DIRS:
        base = repo / top
        if not base.is_dir():
            continue
        for path in _walk_files(base):
            if "__pycache__" in path.parts or path.suffix in {".pyc", ".pyo"}:
                continue
            if path.is_relative_to(repo / PUBLIC_TEMPLATES):
                continue
            if path.is_file() and not path.is_symlink():
                yield path


def _docstring_lines(tree: ast.AST) -> set[int]:
    """Line numbers (1-based) taken by the docstrings of a module, its classes and functions."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if (
                body
                and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)
            ):
                end = body[0].end_lineno or body[0].lineno
                lines.update(range(body[0].lineno, end + 1))
    return lines


def _significant(lines: Iterable[str]) -> list[str]:
    """The non-trivial lines of a text, whitespace removed (imports, comments, brackets dropped)."""
    out = []
    for line in lines:
        stripped = line.strip()
        if len(_squash(stripped)) < _MIN_LINE_CHARS or _TRIVIAL_LINE.match(stripped):
            continue
        out.append(_squash(stripped))
    return out


def _windows(lines: Sequence[str]) -> Iterator[tuple[str, str, str]]:
    """Every run of three consecutive items of ``lines``."""
    for i in range(len(lines) - 2):
        yield (lines[i], lines[i + 1], lines[i + 2])


def _strip_docstring(body: list[ast.stmt]) -> list[ast.stmt]:
    if (
        body
        and isinstance(body[0], ast.Expr)
        and isinstance(body[0].value, ast.Constant)
        and isinstance(body[0].value.value, str)
    ):
        return body[1:]
    return body


def _normalised_body(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> str:
    """A function's body without its docstring, unparsed and whitespace-collapsed."""
    body = _strip_docstring(fn.body)
    if not body:
        return ""
    return _collapse(ast.unparse(ast.Module(body=body, type_ignores=[])))


def _functions(tree: ast.AST) -> Iterator[ast.FunctionDef | ast.AsyncFunctionDef]:
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield node


def _code_lines_without_docstrings(source: str, tree: ast.AST) -> list[str]:
    skip = _docstring_lines(tree)
    return [line for n, line in enumerate(source.splitlines(), start=1) if n not in skip]


def _public_text(repo: Path) -> str:
    """All text of what the kit ships (its allow-list), whitespace-collapsed (distinctiveness)."""
    parts = []
    for top in PUBLIC_SOURCES:
        base = repo / top
        if not base.is_dir():
            continue
        for path in _walk_files(base):
            if "__pycache__" in path.parts or not path.is_file():
                continue
            text = _read_text(path)
            if text is not None:
                parts.append(_collapse(text))
    return "\n".join(parts)


def _gather_secrets(repo: Path) -> _Secrets:
    secrets = _Secrets()
    public_text: str | None = None
    for path in _private_files(repo):
        rel = path.relative_to(repo).as_posix()
        secrets.names.setdefault(path.name, rel)
        data = path.read_bytes()
        if data.strip():
            secrets.hashes.setdefault(hashlib.sha256(data).hexdigest(), rel)
        if path.suffix != ".py":
            continue
        source = data.decode("utf-8", errors="replace")
        try:
            tree = ast.parse(source)
        except SyntaxError:
            continue
        hidden = rel.startswith("autograder/hidden/")
        if rel.startswith("solutions/"):
            for fn in _functions(tree):
                body = _normalised_body(fn)
                if len(body) >= _MIN_BODY_CHARS:
                    secrets.bodies.setdefault(body, f"{rel}:{fn.name}")
            lines = _significant(_code_lines_without_docstrings(source, tree))
            for window in _windows(lines):
                secrets.solution_windows.setdefault(window, rel)
        elif hidden:
            lines = _significant(_code_lines_without_docstrings(source, tree))
            for window in _windows(lines):
                secrets.hidden_windows.setdefault(window, rel)
            for node in ast.walk(tree):
                if isinstance(
                    node, ast.FunctionDef | ast.AsyncFunctionDef
                ) and node.name.startswith("test"):
                    secrets.test_names.setdefault(node.name, f"{rel}:{node.name}")
                elif isinstance(node, ast.ClassDef) and node.name.startswith("Test"):
                    secrets.test_names.setdefault(node.name, f"{rel}:{node.name}")
                elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                    text = _collapse(node.value)
                    if len(text) >= _MIN_HIDDEN_STRING:
                        if public_text is None:
                            public_text = _public_text(repo)
                        if text not in public_text:
                            secrets.strings.setdefault(text, rel)
    # Three lines that the public kit itself already has (a shared validation idiom, say) are not
    # distinctive of a solution: whole bodies are still caught by their normalised form.
    for window in _public_windows(repo):
        secrets.solution_windows.pop(window, None)
        secrets.hidden_windows.pop(window, None)
    return secrets


def _public_windows(repo: Path) -> set[tuple[str, str, str]]:
    """Every run of three significant code lines in the kit's public Python sources."""
    windows: set[tuple[str, str, str]] = set()
    for top in PUBLIC_SOURCES:
        base = repo / top
        if not base.is_dir():
            continue
        for path in _walk_files(base):
            if path.suffix != ".py" or "__pycache__" in path.parts or not path.is_file():
                continue
            source = _read_text(path)
            if source is None:
                continue
            try:
                tree = ast.parse(source)
            except SyntaxError:
                continue
            windows.update(_windows(_significant(_code_lines_without_docstrings(source, tree))))
    return windows


# --------------------------------------------------------------------------------------------
# What a release holds: its files, their code units and their texts.


@dataclass
class _Unit:
    """A piece of Python code of the release: a module, or one notebook code cell."""

    where: str  # "" for a module, "cell 3" for a cell
    source: str
    tree: ast.AST | None
    exercise: str | None = None  # the exercise a notebook cell is tagged with


def _read_text(path: Path) -> str | None:
    """A file's text, or None for binaries and very large files."""
    try:
        if path.stat().st_size > _MAX_TEXT_BYTES:
            return None
        data = path.read_bytes()
    except OSError:
        return None
    if b"\0" in data:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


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
    body = _strip_docstring(fn.body)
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


def _check_unit(rel: Path, unit: _Unit, secrets: _Secrets) -> Iterator[Leak]:
    if unit.tree is None:
        return
    for fn in _functions(unit.tree):
        body = _normalised_body(fn)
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


def _check_text(rel: Path, where: str, text: str, secrets: _Secrets) -> Iterator[Leak]:
    for n, line in enumerate(text.splitlines(), start=1):
        match = _IMPORT_TEXT.search(line)
        if match:
            yield Leak(rel, "forbidden-import", f"{_at(where, n)}: {line.strip()}")
    windows = set(_windows(_significant(text.splitlines())))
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
        collapsed = _collapse(text)
        for string, origin in secrets.strings.items():
            if string in collapsed:
                shown = string if len(string) <= 60 else string[:57] + "..."
                yield Leak(
                    rel,
                    "hidden-test",
                    f"{where or 'text'}: a string of {origin}: {shown!r}",
                )


def _check_path(rel: Path, path: Path, repo: Path, secrets: _Secrets) -> Iterator[Leak]:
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
    secrets = _gather_secrets(repo)
    leaks: set[Leak] = set()
    for folder in _release_dirs(release_dir):
        rel = folder.relative_to(release_dir)
        if folder.name in PRIVATE_DIRS or _PRIVATE_NAME.search(folder.name):
            leaks.add(Leak(rel, "private-path", f"a folder named {folder.name!r}"))
        elif folder.name == "__pycache__" or folder.name.endswith(".egg-info"):
            leaks.add(Leak(rel, "build-artifact", "a build folder"))
    for path in _walk_files(release_dir):
        rel = path.relative_to(release_dir)
        leaks.update(_check_path(rel, path, repo, secrets))
        if path.is_symlink() or not path.is_file():
            continue
        data = path.read_bytes()
        digest = hashlib.sha256(data).hexdigest()
        if digest in secrets.hashes:
            leaks.add(Leak(rel, "copied-file", f"same bytes as {secrets.hashes[digest]}"))
        text = _read_text(path)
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
