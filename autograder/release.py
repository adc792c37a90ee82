"""Build the student release: what students get, and nothing of the instructors' folders.

``python -m autograder.release --out dist/student`` (``make release``) writes a folder that a
student can unpack and start with ``make lab``:

``notebooks/*.ipynb``
    The lessons with their exercise stubs, as committed, outputs stripped once more.
``labkit/``
    The package, every file but caches and bytecode, its package data included
    (``labkit/data/``: worlds, recorded runs, fixtures and the Intel log, :mod:`labkit.data`).
    Nothing of the repository's top-level ``data/`` (the example class of submissions for the
    instructor demo) is ever copied.
``README.md``, ``pyproject.toml``, ``requirements.txt``, ``Makefile``, ``.gitignore``
    Written for students: set-up, the notebooks, how self-checks and stub cells work; a
    ``pyproject.toml`` that packages ``labkit`` only (same name, version and dependencies as
    the repository's, one extra ``lab``), so ``pip install .`` works in the folder; a
    ``requirements.txt`` for a course JupyterHub or Binder (the dependencies and the folder
    itself, ``.``); ``make lab``.
``.labkit-release``
    The marker (JSON: format, version and a manifest of every file with its SHA-256) that tells
    a folder built here from any other folder.

Safety rules:

- The release is built in a temporary sibling folder, checked with
  :func:`autograder.leaks.find_leaks` (a leaking release is never written), then swapped in:
  atomically with ``renameat2(RENAME_EXCHANGE)`` where Linux offers it, else by two renames
  that roll back on failure.
- It refuses to write into the repository itself, a folder containing it or one of its source
  folders, and into any existing path that is not a previous release. A previous release is
  replaced only when its files are still those its manifest lists, unless ``force=True``: what a
  user had is never lost.
"""

from __future__ import annotations

import argparse
import ctypes
import errno
import hashlib
import json
import os
import re
import shutil
import sys
import tempfile
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import nbformat
import tomli_w

from autograder.leaks import find_leaks
from autograder.manifest import PUBLIC_SOURCES, REPO, REQUIRED_DATA
from autograder.points import exercise_points, maximum, total_phrase
from autograder.templating import render
from labkit.exercises import Exercise, get_exercise

__all__ = [
    "MARKER",
    "PUBLIC_SOURCES",
    "REPO",
    "ReleaseError",
    "build_release",
    "is_release",
    "main",
]

MARKER = ".labkit-release"
"""Name of the marker file at the top of every release folder."""

MARKER_FORMAT = "labkit-release/1"

_PROTECTED = ("labkit", "notebooks", "data", "solutions", "autograder", "tests", "benchmarks")
_SKIPPED_NAMES = frozenset({"__pycache__", ".ipynb_checkpoints", ".pytest_cache", ".DS_Store"})
_SKIPPED_SUFFIXES = frozenset({".pyc", ".pyo"})
_NOISY_CELL_METADATA = ("execution", "ExecuteTime")
_NOISY_NOTEBOOK_METADATA = ("widgets",)


class ReleaseError(RuntimeError):
    """The release cannot be built or written where asked; nothing was changed."""


# --------------------------------------------------------------------------------------------
# The target folder.


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _manifest(root: Path) -> dict[str, str]:
    """``{relative posix path: sha256}`` of every file under ``root`` but the marker."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        dirnames.sort()
        for name in sorted(filenames):
            path = Path(dirpath, name)
            rel = path.relative_to(root).as_posix()
            if rel != MARKER:
                out[rel] = _sha256(path) if not path.is_symlink() else "symlink"
    return out


def _read_marker(folder: Path) -> dict[str, Any] | None:
    marker = folder / MARKER
    if not marker.is_file() or marker.is_symlink():
        return None
    try:
        data = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("format") != MARKER_FORMAT:
        return None
    return data


def is_release(folder: Path) -> bool:
    """Whether ``folder`` is a release written by :func:`build_release` (it has the marker)."""
    folder = Path(folder)
    return folder.is_dir() and not folder.is_symlink() and _read_marker(folder) is not None


def _changed_files(folder: Path) -> list[str]:
    """Files of a previous release added, changed or removed since it was built."""
    marker = _read_marker(folder) or {}
    recorded = marker.get("files")
    if not isinstance(recorded, dict):
        return ["(the marker has no manifest)"]
    now = _manifest(folder)
    changed = [f"{p} (added)" for p in sorted(now.keys() - recorded.keys())]
    changed += [f"{p} (removed)" for p in sorted(recorded.keys() - now.keys())]
    changed += [
        f"{p} (changed)" for p in sorted(now.keys() & recorded.keys()) if now[p] != recorded[p]
    ]
    return changed


def _check_target(out: Path, repo: Path, force: bool) -> Path:
    """The absolute target folder, after refusing every unsafe one (see the module docstring)."""
    absolute = Path(os.path.abspath(out))
    if absolute.is_symlink():
        raise ReleaseError(f"{out} is a symbolic link; give the real folder instead")
    target = absolute.resolve()
    repo = repo.resolve()
    if target == repo or repo.is_relative_to(target):
        raise ReleaseError(
            f"refusing to write the release into {target}: it is the repository or contains it "
            "(use a folder of its own, e.g. --out dist/student)"
        )
    for name in _PROTECTED:
        if target.is_relative_to(repo / name):
            raise ReleaseError(
                f"refusing to write the release into {target}: it is inside the repository's "
                f"{name}/ folder (use a folder of its own, e.g. --out dist/student)"
            )
    if target.exists() or target.is_symlink():
        if not target.is_dir():
            raise ReleaseError(f"{target} exists and is not a folder; nothing was changed")
        if not is_release(target):
            raise ReleaseError(
                f"{target} exists and is not a labkit release (it has no {MARKER} marker): "
                "refusing to replace it, nothing was changed. Choose another --out, or move "
                "that folder away first."
            )
        changed = _changed_files(target)
        if changed and not force:
            shown = ", ".join(changed[:8]) + (", ..." if len(changed) > 8 else "")
            raise ReleaseError(
                f"{target} is a previous release, but {len(changed)} file(s) changed since it "
                f"was built: {shown}. Refusing to replace it, nothing was changed. Move what "
                "you want to keep, or pass --force to replace it anyway."
            )
    return target


# --------------------------------------------------------------------------------------------
# The contents.


def _ignore(directory: str, names: list[str]) -> set[str]:
    """``shutil.copytree`` filter: caches, bytecode, hidden files and build metadata stay."""
    return {
        n
        for n in names
        if n in _SKIPPED_NAMES
        or n.startswith(".")
        or Path(n).suffix in _SKIPPED_SUFFIXES
        or n.endswith(".egg-info")
    }


def _strip_notebook(src: Path, dst: Path) -> dict[str, Any]:
    """Copy a notebook without outputs, execution counts or saved widget state."""
    nb = nbformat.read(src, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        for key in _NOISY_CELL_METADATA:
            cell.metadata.pop(key, None)
    for key in _NOISY_NOTEBOOK_METADATA:
        nb.metadata.pop(key, None)
    nbformat.validate(nb)
    nbformat.write(nb, dst)
    return nb


def _notebook_summary(name: str, nb: Any) -> tuple[str, list[str]]:
    """The title (first markdown heading) and the exercise names of a notebook."""
    title = name
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            match = re.search(r"^#\s+(.+)$", cell.source, re.MULTILINE)
            if match:
                title = match.group(1).strip()
                break
    exercises = []
    for cell in nb.cells:
        meta = cell.metadata.get("labkit")
        if cell.cell_type == "code" and isinstance(meta, dict) and meta.get("exercise"):
            exercises.append(str(meta["exercise"]))
    return title, exercises


def _exercise(name: str) -> Exercise | None:
    try:
        return get_exercise(name)
    except KeyError:
        return None


def _readme(project: dict[str, Any], notebooks: list[tuple[str, str, list[str]]]) -> str:
    """The student README: set-up, the notebooks (exercises with their points), self-checks.

    Points follow the one rule of :mod:`autograder.points`: ``grid_traversal (bonus, 3
    points)``, and per notebook ``11 points + 3 bonus``.
    """
    rows = []
    for file, title, names in notebooks:
        exercises = [(name, _exercise(name)) for name in names]
        listed = [
            f"`{name}`" + (f" ({exercise_points(e)})" if e is not None else "")
            for name, e in exercises
        ]
        known = [e for _, e in exercises if e is not None]
        cell = ", ".join(listed) or "none"
        if known:
            cell += f"; {total_phrase(*maximum(known))}"
        rows.append(f"| `{file}` | {title} | {cell} |")
    return render(
        "release/README.md",
        description=project.get("description", ""),
        python=project.get("requires-python", ">=3.11").lstrip(">="),
        table="\n".join(rows),
        example=next((name for _, _, names in notebooks for name in names), "wrap_angle"),
    )


def _is_private_requirement(requirement: str) -> bool:
    return bool(re.match(r"\s*(solutions|autograder)\b", requirement))


def _pyproject(repo_pyproject: dict[str, Any], package_data: list[str]) -> str:
    """The student ``pyproject.toml``: labkit only, same version and dependencies, extra lab."""
    project = repo_pyproject.get("project", {})
    build = repo_pyproject.get("build-system") or {
        "requires": ["setuptools>=77"],
        "build-backend": "setuptools.build_meta",
    }
    extras = project.get("optional-dependencies", {})
    meta: dict[str, Any] = {"name": "labkit", "version": project["version"]}
    for key in ("description", "requires-python", "license", "authors", "keywords"):
        if key in project:
            meta[key] = project[key]
    meta["readme"] = "README.md"
    meta["dependencies"] = [
        d for d in project.get("dependencies", []) if not _is_private_requirement(d)
    ]
    scripts = {
        name: target
        for name, target in project.get("scripts", {}).items()
        if re.match(r"labkit(\.|:)", target)
    }
    document: dict[str, Any] = {
        "build-system": build,
        "project": {
            **meta,
            "optional-dependencies": {"lab": extras.get("lab", ["jupyterlab>=4.0"])},
        },
        "tool": {"setuptools": {"packages": {"find": {"include": ["labkit*"]}}}},
    }
    if scripts:
        document["project"]["scripts"] = scripts
    if package_data:
        document["tool"]["setuptools"]["package-data"] = {"labkit": package_data}
    text = "# The student edition of labkit, written by the kit's release builder.\n\n"
    text += tomli_w.dumps(document)
    tomllib.loads(text)  # what we wrote must read back
    return text


def _write_contents(dest: Path, repo: Path) -> int:
    """Fill the (empty) folder ``dest`` with the release; the number of notebooks copied."""
    pyproject_path = repo / "pyproject.toml"
    if not pyproject_path.is_file():
        raise ReleaseError(f"no pyproject.toml in {repo}")
    repo_pyproject = tomllib.loads(pyproject_path.read_text(encoding="utf-8"))

    if not (repo / "labkit" / "__init__.py").is_file():
        raise ReleaseError(f"no labkit package in {repo}")
    for folder in REQUIRED_DATA:
        if not (repo / "labkit" / "data" / folder).is_dir():
            raise ReleaseError(
                f"{repo / 'labkit' / 'data' / folder} is missing: the notebooks need it "
                "(`make logs` regenerates labkit/data/logs)"
            )
    shutil.copytree(repo / "labkit", dest / "labkit", ignore=_ignore, symlinks=False)

    (dest / "notebooks").mkdir()
    summaries = []
    for src in sorted((repo / "notebooks").glob("*.ipynb")):
        nb = _strip_notebook(src, dest / "notebooks" / src.name)
        summaries.append((src.name, *_notebook_summary(src.stem, nb)))
    if not summaries:
        raise ReleaseError(f"no notebooks in {repo / 'notebooks'}")

    for extra in sorted(repo.glob("LICEN[CS]E*")):
        if extra.is_file():
            shutil.copy2(extra, dest / extra.name)

    non_py = sorted(
        {
            f"**/*{p.suffix}"
            for p in (dest / "labkit").rglob("*")
            if p.is_file() and p.suffix != ".py"
        }
    )
    project = repo_pyproject.get("project", {})
    python = project.get("requires-python", ">=3.11").lstrip(">=")
    (dest / "README.md").write_text(_readme(project, summaries), encoding="utf-8")
    (dest / "pyproject.toml").write_text(_pyproject(repo_pyproject, non_py), encoding="utf-8")
    (dest / "requirements.txt").write_text(render("release/requirements.txt"), encoding="utf-8")
    (dest / "Makefile").write_text(render("release/Makefile", python=python), encoding="utf-8")
    (dest / ".gitignore").write_text(render("release/gitignore"), encoding="utf-8")
    return len(summaries)


# --------------------------------------------------------------------------------------------
# The swap.

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically with Linux's ``renameat2``; False where it is not available."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    renameat2.restype = ctypes.c_int
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EPERM):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _swap_in(new: Path, target: Path) -> None:
    """Put the folder ``new`` at ``target``, replacing a previous release there."""
    if not target.exists():
        os.rename(new, target)
        return
    if _exchange(new, target):
        shutil.rmtree(new)  # now the previous release
        return
    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.previous-", dir=target.parent))
    old.rmdir()
    os.rename(target, old)
    try:
        os.rename(new, target)
    except OSError:
        os.rename(old, target)
        raise
    shutil.rmtree(old)


def build_release(out: Path, repo: Path = REPO, *, force: bool = False) -> Path:
    """Build the student release of ``repo`` into the folder ``out``.

    Parameters
    ----------
    out : Path
        The release folder to write. It must not exist yet, or be a previous release (it has the
        :data:`MARKER` file); its parents are created.
    repo : Path, optional
        The repository to release; this one by default.
    force : bool, optional
        Replace a previous release even if files in it changed since it was built.

    Returns
    -------
    Path
        The release folder, absolute.

    Raises
    ------
    ReleaseError
        When ``out`` is unsafe (the repository, a folder inside its sources, an existing folder
        that is not a release, a changed previous release), when the repository lacks a part of
        the release, or when :func:`~autograder.leaks.find_leaks` finds a leak in the build. In
        every case nothing at ``out`` was changed.
    """
    repo = Path(repo).resolve()
    target = _check_target(Path(out), repo, force)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.building-", dir=target.parent))
    try:
        _write_contents(staging, repo)
        leaks = find_leaks(staging, repo)
        if leaks:
            listed = "\n  ".join(str(leak) for leak in leaks[:20])
            more = f"\n  ... and {len(leaks) - 20} more" if len(leaks) > 20 else ""
            raise ReleaseError(
                f"the release would leak instructor material ({len(leaks)} finding(s)); "
                f"nothing was written:\n  {listed}{more}"
            )
        project = tomllib.loads((staging / "pyproject.toml").read_text(encoding="utf-8"))
        marker = {
            "format": MARKER_FORMAT,
            "name": "labkit",
            "version": project["project"]["version"],
            "note": "Written by the labkit release builder; a rebuild replaces this folder.",
            "files": _manifest(staging),
        }
        (staging / MARKER).write_text(json.dumps(marker, indent=1) + "\n", encoding="utf-8")
        umask = os.umask(0)
        os.umask(umask)
        staging.chmod(0o777 & ~umask)
        _check_target(target, repo, force)  # nothing appeared there meanwhile
        _swap_in(staging, target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return target


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m autograder.release [--out DIR] [--force]``.

    Returns 0 after writing the release, 2 (with the reason on stderr) when it refused.
    """
    parser = argparse.ArgumentParser(
        prog="python -m autograder.release",
        description="Build the student release: notebooks, labkit, data, README, pyproject.",
    )
    parser.add_argument(
        "--out", type=Path, default=REPO / "dist" / "student", help="release folder to write"
    )
    parser.add_argument("--repo", type=Path, default=REPO, help="repository to release")
    parser.add_argument(
        "--force", action="store_true", help="replace a previous release even if files changed"
    )
    args = parser.parse_args(argv)
    try:
        out = build_release(args.out, args.repo, force=args.force)
    except ReleaseError as exc:
        print(f"release: error: {exc}", file=sys.stderr)
        return 2
    files = sum(1 for p in out.rglob("*") if p.is_file())
    print(f"student release written to {out} ({files} files); no leaks found")
    return 0


if __name__ == "__main__":
    sys.exit(main())
