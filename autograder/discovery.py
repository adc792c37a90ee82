"""Find a class's submissions: which files are whose, each student with a safe, distinct id.

A class folder (:func:`discover`) is either one folder per student (the folder's name is the
student; every ``.ipynb`` in it and below is one of their notebooks) or a flat export of files
named by student (``alice_01_grids_and_bresenham.ipynb``: the part before the kit's notebook
name is the student; a file naming no notebook of the kit is the student up to its first
``_``). Nothing is followed through a link. :func:`student_ids` makes the ids safe without ever
merging two submissions; :class:`Submission` carries one student's files and their digest, by
which :mod:`autograder.batch` resumes.
"""

from __future__ import annotations

import hashlib
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from autograder.intake import find_notebooks, sha256_of
from autograder.notebook import NotebookError
from autograder.reports import NOTEBOOKS

__all__ = ["Submission", "discover", "student_ids"]

_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class Submission:
    """One student's files.

    Attributes
    ----------
    student : str
        A safe, distinct id (letters, digits, ``._-``; see :func:`student_ids`).
    files : tuple of Path
        Their notebook files (links and special files included: grading refuses them).
    name : str
        The folder name or file-name prefix the submission came by (``student`` if the same).
    problems : tuple of str
        What was refused before grading (a student folder that is a link, say).
    """

    student: str
    files: tuple[Path, ...]
    name: str = ""
    problems: tuple[str, ...] = ()

    def digest(self, hashes: Sequence[str | None] | None = None) -> str:
        """SHA-256 over the files' names and contents, read as grading reads them.

        ``hashes``: each file's :func:`~autograder.intake.sha256_of`, if already known.
        """
        if hashes is None:
            hashes = [sha256_of(f) for f in self.files]
        h = hashlib.sha256()
        for f, one in zip(self.files, hashes, strict=True):
            h.update(f.name.encode() + b"\0" + (one or "refused").encode())
        for problem in self.problems:
            h.update(problem.encode() + b"\0")
        return h.hexdigest()


def _safe_id(name: str) -> str:
    return _SAFE.sub("_", name).strip("._-") or "student"


def student_ids(names: Iterable[str]) -> dict[str, str]:
    """A distinct safe id for each submission name: ``{name: id}``.

    A name that is already safe is its own id. Any other gets the safe form plus a short hash
    of the name (``-victim`` -> ``victim-1b2c3d4e``), so that names which become the same once
    made safe (``-victim``, ``_victim``, `` victim``) never merge with each other or with the
    real ``victim``; the hash grows in the (crafted) case of a clash with a safe name.

    Examples
    --------
    >>> ids = student_ids(["victim", "-victim", "_victim"])
    >>> ids["victim"], len(set(ids.values()))
    ('victim', 3)
    """
    names = sorted(set(names))
    ids = {n: n for n in names if _safe_id(n) == n}
    taken = set(ids.values())
    for n in names:
        if n in ids:
            continue
        digest = hashlib.sha256(n.encode("utf-8", "surrogateescape")).hexdigest()
        for length in (8, 16, 64):
            candidate = f"{_safe_id(n)}-{digest[:length]}"
            if candidate not in taken:
                break
        ids[n] = candidate
        taken.add(candidate)
    return ids


def _split_name(stem: str) -> tuple[str, str | None]:
    """``(student, notebook)`` from a flat export's file stem."""
    for nb in sorted(NOTEBOOKS, key=len, reverse=True):
        at = stem.find(nb)
        if at > 0:
            return stem[:at].rstrip("_- ."), nb
    head = stem.split("_", 1)[0]
    return head, None


def discover(folder: str | os.PathLike[str]) -> list[Submission]:
    """The submissions of a class folder (see the module docs), sorted by student.

    Nothing is followed through a link: a student folder that is a symbolic link is refused
    (its submission lists why), and every ``*.ipynb`` entry is kept for grading to refuse or
    read (:mod:`autograder.intake`).

    Raises
    ------
    NotebookError
        The folder does not exist or holds no notebook at all.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise NotebookError(f"{folder}: not a folder of submissions")
    files: dict[str, list[Path]] = {}
    problems: dict[str, list[str]] = {}
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith("."):
            continue
        if entry.is_symlink() and entry.suffix != ".ipynb":
            problems.setdefault(entry.name, []).append(
                f"{entry.name}/: the submission folder is a symbolic link; refused unread"
            )
            files.setdefault(entry.name, [])
        elif entry.is_dir() and not entry.is_symlink():
            found = find_notebooks(entry)
            files.setdefault(entry.name, []).extend(found.notebooks)
            for rel in found.refused:
                problems.setdefault(entry.name, []).append(
                    f"{rel}/: a symbolic link to a folder; refused unread"
                )
        elif entry.suffix == ".ipynb":
            student, _ = _split_name(entry.stem)
            files.setdefault(student, []).append(entry)
    if not files:
        raise NotebookError(f"{folder}: no notebooks (.ipynb) and no student folders in it")
    ids = student_ids(files)
    return sorted(
        (
            Submission(ids[name], tuple(paths), name, tuple(problems.get(name, ())))
            for name, paths in files.items()
        ),
        key=lambda sub: sub.student,
    )
