"""Taking in untrusted submission files: what the grader reads, and how, before any code runs.

Everything a student hands in is hostile until proven otherwise, and this is the code that
touches it first, on the trusted side. Its rules:

- **Only regular files, opened by the grader itself, never through a link.** A file is opened
  with ``O_NOFOLLOW | O_NONBLOCK`` and checked with ``fstat`` on the open descriptor: a
  symbolic link (to another student's notebook, a solved notebook, ``/dev/zero``), a FIFO, a
  socket or a device is refused with a reason, before a single byte is read. Folders are walked
  without following links either, so a student folder that is a link to another one is refused
  too.
- **Sizes are capped before reading**: at most :data:`MAX_NOTEBOOK_MB` MiB per file, checked on
  the descriptor, and the read itself stops one byte past the cap.
- **Parsing is bounded**: at most :data:`MAX_CELLS` cells; JSON nested past the interpreter's
  recursion limit, bad UTF-8, bad JSON or a malformed notebook each end as a
  :class:`~autograder.notebook.NotebookError` with a reason, never as another exception.
- **The trusted side's own work has a time budget** (:func:`time_budget`): reading, parsing,
  validating, neutralising magics and identifying one notebook may take at most
  :data:`TRUSTED_SECONDS`; past it the notebook is refused with a reason.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import math
import os
import signal
import stat
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import nbformat

from autograder.notebook import NotebookError, parse_notebook

__all__ = [
    "MAX_CELLS",
    "MAX_NOTEBOOK_MB",
    "TRUSTED_SECONDS",
    "Found",
    "find_notebooks",
    "load_notebook",
    "read_submission",
    "sha256_of",
    "time_budget",
]

MAX_NOTEBOOK_MB = 50
"""Largest notebook file graded, MiB (a notebook with big outputs; cleared ones are far smaller)."""

MAX_CELLS = 10_000
"""Most cells a graded notebook may have (the kit's own have under 100; reading and checking
10,000 takes about 3 s, 100,000 took 40 s)."""

TRUSTED_SECONDS = 20.0
"""Time budget of the grader's own work on one notebook before it runs: read, parse, validate,
neutralise magics, identify (all linear; a notebook at the caps takes about a second)."""

_OPEN_FLAGS = os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC | os.O_NOCTTY
_CHUNK = 1 << 20


def _kind(mode: int) -> str:
    """What a file of this mode is, in words."""
    for test, name in (
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _refused(name: str, what: str) -> NotebookError:
    return NotebookError(
        f"{name} is {what}, not a notebook file: refused unread (hand in the .ipynb file itself)"
    )


def read_submission(
    path: str | os.PathLike[str], max_mb: float = MAX_NOTEBOOK_MB, *, label: str | None = None
) -> bytes:
    """The bytes of a submitted file, read safely (see the module docs).

    Parameters
    ----------
    path : str or path-like
        The file; its last component must not be a symbolic link.
    max_mb : float
        Size cap, MiB.
    label : str, optional
        What messages call the file; default its name (never the grader's folders).

    Returns
    -------
    bytes
        The whole file.

    Raises
    ------
    NotebookError
        Naming the file (``label``): missing, a link, not a regular file, too large, or
        unreadable.
    """
    path = Path(path)
    name = label or path.name
    cap = int(max_mb * 2**20)
    try:
        fd = os.open(path, _OPEN_FLAGS)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise _refused(name, "a symbolic link") from None
        if exc.errno == errno.ENOENT:
            raise NotebookError(f"{name}: no such file") from None
        if exc.errno in (errno.ENXIO, errno.EOPNOTSUPP, errno.ENODEV):
            raise _refused(name, "a socket or a device") from None
        raise NotebookError(f"{name}: cannot read it ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise _refused(name, _kind(st.st_mode))
        if st.st_size > cap:
            raise _too_large(name, st.st_size, max_mb)
        chunks, size = [], 0
        while size <= cap:
            chunk = os.read(fd, min(_CHUNK, cap + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > cap:  # it grew while we read it
            raise _too_large(name, size, max_mb)
        return b"".join(chunks)
    except OSError as exc:
        raise NotebookError(f"{name}: cannot read it ({exc.strerror or exc})") from None
    finally:
        os.close(fd)


def _too_large(name: str, size: int, max_mb: float) -> NotebookError:
    return NotebookError(
        f"{name} is too large to grade ({size / 2**20:.0f} MiB, at most {max_mb:g} MiB): clear "
        "its outputs (Edit > Clear Outputs of All Cells) and submit it again"
    )


def sha256_of(path: str | os.PathLike[str]) -> str | None:
    """SHA-256 of a submitted file's bytes, read as grading reads them; None if it is refused."""
    try:
        return hashlib.sha256(read_submission(path)).hexdigest()
    except NotebookError:
        return None


def load_notebook(
    path: str | os.PathLike[str],
    *,
    max_mb: float = MAX_NOTEBOOK_MB,
    max_cells: int = MAX_CELLS,
    label: str | None = None,
) -> nbformat.NotebookNode:
    """Read and parse a submitted notebook safely (:func:`read_submission`, then the caps).

    Raises
    ------
    NotebookError
        For every way the file can be wrong, with a reason naming it (``label``, default the
        file's name).
    """
    name = label or Path(path).name
    return parse_notebook(read_submission(path, max_mb, label=name), name, max_cells=max_cells)


@dataclass(frozen=True)
class Found:
    """What a walk of a submission folder found.

    Attributes
    ----------
    notebooks : tuple of Path
        Every entry named ``*.ipynb`` that is not in a hidden or checkpoint folder, links and
        special files included (reading refuses those, with a reason for the feedback).
    others : tuple of str
        The other files' paths relative to the folder (for "no notebook found" messages).
    refused : tuple of str
        Folders not entered because they are links, relative to the folder.
    """

    notebooks: tuple[Path, ...]
    others: tuple[str, ...]
    refused: tuple[str, ...]


_SKIP_DIRS = frozenset({".ipynb_checkpoints", "__pycache__", "__MACOSX"})


def find_notebooks(folder: str | os.PathLike[str]) -> Found:
    """Walk a submission folder without following links (see :class:`Found`)."""
    folder = Path(folder)
    notebooks: list[Path] = []
    others: list[str] = []
    refused: list[str] = []
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        here = Path(dirpath)
        keep = []
        for d in sorted(dirnames):
            if d.startswith(".") or d in _SKIP_DIRS:
                continue
            if (here / d).is_symlink():
                refused.append((here / d).relative_to(folder).as_posix())
                continue
            keep.append(d)
        dirnames[:] = keep
        for f in sorted(filenames):
            if f.startswith("."):
                continue
            path = here / f
            if f.endswith(".ipynb"):
                notebooks.append(path)
            else:
                others.append(path.relative_to(folder).as_posix())
    return Found(tuple(sorted(notebooks)), tuple(sorted(others)), tuple(sorted(refused)))


class BudgetExceeded(NotebookError):
    """The trusted side's work on one notebook went over its time budget."""


@contextlib.contextmanager
def time_budget(seconds: float | None, what: str) -> Iterator[None]:
    """Raise :class:`BudgetExceeded` in the block once it has run for ``seconds``.

    A real-time interval timer (``SIGALRM``), so a Python loop that never ends is interrupted;
    only in the main thread of a process (elsewhere, and with ``seconds=None``, no budget). A
    timer already set by someone else is left alone (no budget then either).
    """
    usable = (
        seconds is not None
        and math.isfinite(seconds)
        and threading.current_thread() is threading.main_thread()
        and hasattr(signal, "setitimer")
        and signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    )
    if not usable:
        yield
        return

    def expired(signum: int, frame: object) -> None:
        raise BudgetExceeded(
            f"{what}: the grader's own preparation of this notebook (reading, checking, "
            f"neutralising magics) took longer than {seconds:g} s; refused"
        )

    assert seconds is not None  # usable says so
    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
