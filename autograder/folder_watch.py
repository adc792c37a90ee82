"""Bound a folder's disk use from outside, for the fallback jail's working folder.

Under bubblewrap the jail writes into a size-limited tmpfs. The fallback jail writes into a
temporary folder on the grader's disk, where ``RLIMIT_FSIZE`` caps each file but not how many
there are: a notebook could fill the disk 64 MiB at a time. :class:`FolderWatch` is a watchdog
thread in the grader (trusted, outside the jail) that measures the folder every
:data:`PERIOD` seconds and calls back once it holds more than its budget of bytes (allocated
blocks, so sparse files count what they use) or of entries (files and folders, so inodes are
bounded too). The jail's host then kills the sandbox from outside.

What it does not bound: what is written between two looks (at most one period's worth: with
the per-file cap, a burst of disk writes, typically well under a GiB) and, where Landlock is
missing, files written outside the folder.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

__all__ = ["MAX_ENTRIES", "PERIOD", "FolderWatch", "folder_usage"]

PERIOD = 0.2
"""Seconds between two looks at the folder (longer when a look itself takes long)."""

MAX_ENTRIES = 100_000
"""Files and folders a jail's working folder may hold."""


def folder_usage(folder: str | os.PathLike[str], max_entries: int) -> tuple[int, int]:
    """Bytes allocated under ``folder`` and its number of entries, links never followed.

    The walk stops once it has seen more than ``max_entries`` entries (the count it returns
    is then ``max_entries + 1``), so a folder of millions of files costs a bounded look.
    """
    total = entries = 0
    stack = [os.fspath(folder)]
    while stack:
        try:
            it = os.scandir(stack.pop())
        except OSError:
            continue
        with it:
            for entry in it:
                entries += 1
                if entries > max_entries:
                    return total, entries
                try:
                    st = entry.stat(follow_symlinks=False)
                except OSError:
                    continue
                total += st.st_blocks * 512
                if entry.is_dir(follow_symlinks=False):
                    stack.append(entry.path)
    return total, entries


class FolderWatch:
    """Call ``exceeded(reason)`` once, when ``folder`` grows past its budget; then stop.

    Parameters
    ----------
    folder : path
        The folder to watch.
    max_bytes : int
        Budget of allocated bytes.
    max_entries : int
        Budget of files and folders.
    exceeded : callable
        Called from the watchdog thread with a sentence saying what went over.
    """

    def __init__(
        self,
        folder: str | os.PathLike[str],
        max_bytes: int,
        max_entries: int,
        exceeded: Callable[[str], None],
    ) -> None:
        self.folder = os.fspath(folder)
        self.max_bytes = int(max_bytes)
        self.max_entries = int(max_entries)
        self._exceeded = exceeded
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="labkit-folder-watch", daemon=True)

    def start(self) -> FolderWatch:
        """Start watching (returns ``self``)."""
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop watching; returns once the thread has ended (at most one look later)."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    def _watch(self) -> None:
        wait = PERIOD
        while not self._stop.wait(wait):
            start = time.monotonic()
            size, entries = folder_usage(self.folder, self.max_entries)
            wait = max(PERIOD, 2.0 * (time.monotonic() - start))
            if size > self.max_bytes or entries > self.max_entries:
                what = (
                    f"{entries - 1}+ files and folders (at most {self.max_entries})"
                    if entries > self.max_entries
                    else f"{size / 2**20:.0f} MiB (at most {self.max_bytes / 2**20:g} MiB)"
                )
                if not self._stop.is_set():
                    self._exceeded(f"it wrote {what} into its working folder")
                return
