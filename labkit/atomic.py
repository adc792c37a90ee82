"""Replacing a file atomically: write beside it, flush to disk, then rename over it.

Every file the kit writes for later use (run logs, ``map_server`` maps) goes through
:func:`write_atomic`, so a crash, a full disk or an exception half-way leaves the old file intact
and never a half-written one under the final name.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

__all__ = ["write_atomic"]


def write_atomic(path: str | os.PathLike[str], write: Callable[[BinaryIO], object]) -> Path:
    """Create or replace ``path`` with what ``write`` writes, all or nothing.

    ``write`` is called with a binary file opened on a new temporary file in the same folder
    (``.<name>.<pid>.<random>.tmp``, created exclusively, mode ``0o666`` before the umask).
    The data is then flushed and ``fsync``-ed and the temporary file is moved over ``path``
    with :func:`os.replace`. If anything fails, including ``write`` itself, the temporary file
    is removed, ``path`` is left as it was, and the exception propagates.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its folder must exist.
    write : callable
        ``write(f)`` writes the whole content to the binary file ``f``; its return value is
        ignored.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = write_atomic(Path(d) / "hello.txt", lambda f: f.write(b"hi"))
    ...     p.read_bytes(), sorted(q.name for q in Path(d).iterdir())
    (b'hi', ['hello.txt'])
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
