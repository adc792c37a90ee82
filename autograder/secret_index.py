"""What is secret: the instructor material a release must not hold, gathered once from the repo.

:func:`gather_secrets` reads the repository's instructor folders (:data:`PRIVATE_DIRS`:
``solutions/`` and ``autograder/``, the release's own templates left out) into a
:class:`Secrets` index: file names, file hashes, normalised function bodies of ``solutions/``,
runs of three significant lines of the solutions and of the hidden tests, the hidden tests'
names and distinctive strings. What the public kit already has is taken out, so that a shared
idiom is not a leak. :mod:`autograder.leaks` scans a release against it; the text helpers that
make the comparison formatting-proof (:func:`collapse`, :func:`significant`, :func:`line_windows`,
:func:`normalised_body`) serve both sides.
"""

from __future__ import annotations

import ast
import hashlib
import os
import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from autograder.manifest import PRIVATE_PACKAGES, PUBLIC_SOURCES

__all__ = [
    "PRIVATE_DIRS",
    "PUBLIC_TEMPLATES",
    "Secrets",
    "collapse",
    "functions",
    "gather_secrets",
    "line_windows",
    "normalised_body",
    "read_text",
    "significant",
    "strip_docstring",
    "walk_files",
]

PRIVATE_DIRS: tuple[str, ...] = PRIVATE_PACKAGES
"""Top-level folders of the repository that never go to students."""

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


@dataclass
class Secrets:
    """Everything of the instructor folders that must not appear in a release."""

    names: dict[str, str] = field(default_factory=dict)  # file name -> repo path
    hashes: dict[str, str] = field(default_factory=dict)  # sha256 -> repo path
    bodies: dict[str, str] = field(default_factory=dict)  # normalised body -> origin
    solution_windows: dict[tuple[str, str, str], str] = field(default_factory=dict)
    hidden_windows: dict[tuple[str, str, str], str] = field(default_factory=dict)
    test_names: dict[str, str] = field(default_factory=dict)  # test function/class -> origin
    strings: dict[str, str] = field(default_factory=dict)  # collapsed string -> origin


def collapse(text: str) -> str:
    """``text`` with every run of whitespace made one space, stripped."""
    return " ".join(text.split())


def _squash(line: str) -> str:
    """A source line with all whitespace removed (formatting-proof comparison)."""
    return "".join(line.split())


def walk_files(root: Path) -> Iterator[Path]:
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
        for path in walk_files(base):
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


def significant(lines: Iterable[str]) -> list[str]:
    """The non-trivial lines of a text, whitespace removed (imports, comments, brackets dropped)."""
    out = []
    for line in lines:
        stripped = line.strip()
        if len(_squash(stripped)) < _MIN_LINE_CHARS or _TRIVIAL_LINE.match(stripped):
            continue
        out.append(_squash(stripped))
    return out


def line_windows(lines: Sequence[str]) -> Iterator[tuple[str, str, str]]:
    """Every run of three consecutive items of ``lines``."""
    for i in range(len(lines) - 2):
        yield (lines[i], lines[i + 1], lines[i + 2])


def strip_docstring(body: list[ast.stmt]) -> list[ast.stmt]:
    """A function's or module's statements without the leading docstring."""
    if (
        body
        and isinstance(body[0], ast.Expr)
        and isinstance(body[0].value, ast.Constant)
        and isinstance(body[0].value.value, str)
    ):
        return body[1:]
    return body


def normalised_body(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> str:
    """A function's body without its docstring, unparsed and whitespace-collapsed."""
    body = strip_docstring(fn.body)
    if not body:
        return ""
    return collapse(ast.unparse(ast.Module(body=body, type_ignores=[])))


def functions(tree: ast.AST) -> Iterator[ast.FunctionDef | ast.AsyncFunctionDef]:
    """Every function (sync or async, nested included) of ``tree``."""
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
        for path in walk_files(base):
            if "__pycache__" in path.parts or not path.is_file():
                continue
            text = read_text(path)
            if text is not None:
                parts.append(collapse(text))
    return "\n".join(parts)


def gather_secrets(repo: Path) -> Secrets:
    """The index of ``repo``'s instructor material, less what its public kit already holds."""
    secrets = Secrets()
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
            for fn in functions(tree):
                body = normalised_body(fn)
                if len(body) >= _MIN_BODY_CHARS:
                    secrets.bodies.setdefault(body, f"{rel}:{fn.name}")
            lines = significant(_code_lines_without_docstrings(source, tree))
            for window in line_windows(lines):
                secrets.solution_windows.setdefault(window, rel)
        elif hidden:
            lines = significant(_code_lines_without_docstrings(source, tree))
            for window in line_windows(lines):
                secrets.hidden_windows.setdefault(window, rel)
            for node in ast.walk(tree):
                if isinstance(
                    node, ast.FunctionDef | ast.AsyncFunctionDef
                ) and node.name.startswith("test"):
                    secrets.test_names.setdefault(node.name, f"{rel}:{node.name}")
                elif isinstance(node, ast.ClassDef) and node.name.startswith("Test"):
                    secrets.test_names.setdefault(node.name, f"{rel}:{node.name}")
                elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                    text = collapse(node.value)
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
        for path in walk_files(base):
            if path.suffix != ".py" or "__pycache__" in path.parts or not path.is_file():
                continue
            source = read_text(path)
            if source is None:
                continue
            try:
                tree = ast.parse(source)
            except SyntaxError:
                continue
            windows.update(line_windows(significant(_code_lines_without_docstrings(source, tree))))
    return windows


def read_text(path: Path) -> str | None:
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
