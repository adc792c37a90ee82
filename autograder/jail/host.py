"""The host side of a sandbox: :class:`JailHost` starts it, forks workers in it, kills it.

One :class:`JailHost` per submission: it starts the sandbox's host process (the command of
:mod:`autograder.jail.sandbox`, running :mod:`autograder.jail.worker` inside), talks to it in
JSON datagrams over a unix socket (``spawn`` and ``reap``, see the worker's protocol), drains
what it prints, and kills the sandbox's whole process group from outside when asked (a
deadline) or when its folder outgrows its budget (the fallback's watchdog,
:mod:`autograder.folder_watch`). It never reads a worker's frames: :class:`autograder.jail.Jail`
does, on the pipes it hands over.

Imports: the standard library, :mod:`autograder.boundary` (:class:`~autograder.boundary.Caps`),
:mod:`autograder.folder_watch` and the jail's :mod:`~autograder.jail.limits` and
:mod:`~autograder.jail.sandbox`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import select
import shutil
import signal
import socket
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

from autograder.boundary import Caps
from autograder.folder_watch import MAX_ENTRIES, FolderWatch
from autograder.jail.limits import Limits
from autograder.jail.sandbox import host_command, make_root, sandbox_available, warn_fallback

__all__ = ["HOST_REPLY_TIMEOUT", "PRELOAD", "JailHost", "drain"]

PRELOAD = (
    "numpy",
    "matplotlib.pyplot",
    "labkit",
    "labkit.angles",
    "labkit.checks",
    "labkit.demos",
    "labkit.exercises",
    "labkit.filtering",
    "labkit.grid",
    "labkit.mapio",
    "labkit.mapping",
    "labkit.plotting",
    "labkit.scan",
    "labkit.world",
)
"""Modules the host imports once per sandbox, before it forks the first worker."""
HOST_REPLY_TIMEOUT = 10.0
"""Seconds the host may take to answer a request (it only forks and reaps); then it is killed."""


class JailHost:
    """The sandbox of one submission: one process that imports the kit once and forks workers.

    Starting a sandbox costs a new interpreter and its imports (numpy, matplotlib, labkit:
    about a second on the course machine); a notebook graded in its own sandbox pays that
    every time, and again at every restart after a crash. A host runs
    :class:`autograder.jail.worker.Host` in one sandbox (bubblewrap or the fallback, as
    :class:`Jail` describes), imports :data:`PRELOAD` there, and forks a fresh worker for
    each :class:`Jail` that uses it, in milliseconds. The host runs no student code; it ends
    the previous worker and empties the working folder before each fork, so a notebook starts
    as it would in a new sandbox. A deadline that passes kills the whole sandbox from outside
    (:meth:`kill`: SIGKILL to its process group, and with bubblewrap its pid namespace); the
    next worker then gets a new one.

    One host serves one submission (all of one student's notebooks): their workers share its
    working folder's tmpfs and its processes, never another student's. Use as a context
    manager, or let each :class:`Jail` make its own.

    Parameters
    ----------
    limits : Limits, optional
        The sandbox's sizes (``tmp_mb``, ``file_mb``, ``open_files``) come from here; each
        worker gets its own :class:`Limits` from its :class:`Jail`.
    sandbox : bool, optional
        Force bubblewrap (``True``, error when unavailable) or the fallback (``False``);
        default: bubblewrap when :func:`sandbox_available`.
    """

    def __init__(self, limits: Limits | None = None, *, sandbox: bool | None = None) -> None:
        self.limits = limits or Limits()
        if sandbox is None:
            sandbox = sandbox_available()
        elif sandbox and not sandbox_available():
            raise RuntimeError("bubblewrap was asked for but is not available here")
        if not sandbox:
            warn_fallback()
        self.sandbox = sandbox
        self.starts = 0
        """Sandboxes started so far (1 + the kills after deadlines, when all went well)."""
        self._proc: subprocess.Popen[bytes] | None = None
        self._sock: socket.socket | None = None
        self._root: Path | None = None
        self._next_id = 0
        self._log = bytearray()
        self._watch: FolderWatch | None = None
        self.exceeded: str | None = None
        """Why the watchdog killed the sandbox (fallback: its folder went over budget), if so."""

    def __enter__(self) -> JailHost:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Kill the sandbox (if any) and remove its folders."""
        self.kill()
        if self._root is not None:
            shutil.rmtree(self._root, ignore_errors=True)
            self._root = None

    @property
    def log(self) -> str:
        """What the host itself printed (capped; an import that failed, for humans)."""
        return self._log.decode("utf-8", "replace")

    def kill(self) -> None:
        """SIGKILL the sandbox: the host and any worker, from outside. The next spawn restarts."""
        if self._watch is not None:
            self._watch.stop()
            self._watch = None
        proc, self._proc = self._proc, None
        sock, self._sock = self._sock, None
        if sock is not None:
            sock.close()
        if proc is None:
            return
        try:  # first, even if the host is dead: its group lives on while a worker does
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        if proc.poll() is None:
            try:
                proc.kill()
            except ProcessLookupError:
                pass
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass

    def _over_budget(self, pid: int, reason: str) -> None:
        """The watchdog's call (its own thread): kill the sandbox's group, say why."""
        self.exceeded = reason
        try:
            os.killpg(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass

    def spawn(self, fds: tuple[int, int, int], limits: Limits, deadline: float) -> int:
        """Fork a worker on the pipe ends ``fds`` (request read, reply write, output write).

        Starts the sandbox first when there is none (or it died). Returns the worker's id for
        :meth:`reap`. Raises ``EOFError`` when the host cannot be started or reached, and
        ``TimeoutError`` when it did not answer by ``deadline`` (``time.monotonic()``); the
        sandbox is killed in both cases.
        """
        for attempt in (0, 1):  # a host that died between notebooks: start a new one, once
            if self._proc is None or self._proc.poll() is not None:
                self._start()
            self._next_id += 1
            cid = self._next_id
            meta = {
                "op": "spawn",
                "id": cid,
                "caps": dataclasses.asdict(Caps(frame_bytes=int(limits.message_mb * 2**20))),
                "limits": _worker_rlimits(limits),
            }
            assert self._sock is not None
            try:
                socket.send_fds(self._sock, [json.dumps(meta).encode()], list(fds))
                self._answer("spawned", cid, deadline)
                return cid
            except TimeoutError:  # _answer killed it
                raise
            except (OSError, EOFError):
                self.kill()
                if attempt:
                    raise EOFError("the sandbox's host could not be reached") from None
        raise AssertionError("unreachable")

    def reap(self, cid: int, grace: float = 0.0) -> int | None:
        """End worker ``cid``: wait up to ``grace`` s, then SIGKILL; its exit code (or None).

        A negative code is the signal that ended it. None when the host does not know it
        (already reaped, or the host died with it). A host that does not answer is killed.
        """
        if self._sock is None or self._proc is None or self._proc.poll() is not None:
            self.kill()
            return None
        try:
            self._sock.sendall(json.dumps({"op": "reap", "id": cid, "grace": grace}).encode())
            meta = self._answer("reaped", cid, time.monotonic() + grace + HOST_REPLY_TIMEOUT)
        except (OSError, EOFError, TimeoutError):
            self.kill()
            return None
        status = meta.get("status")
        return status if type(status) is int else None

    def _answer(self, op: str, cid: int, deadline: float) -> dict[str, Any]:
        """The host's reply to request ``cid``; kills the host on a timeout."""
        assert self._sock is not None
        while True:
            left = deadline - time.monotonic()
            ready = select.select([self._sock], [], [], max(left, 0.0))[0] if left > 0 else []
            if not ready:
                self.kill()
                raise TimeoutError
            data = self._sock.recv(65536)
            if not data:
                raise EOFError
            try:
                meta = json.loads(data)
            except ValueError:
                continue
            if isinstance(meta, dict) and meta.get("op") == "error":
                raise EOFError(f"the sandbox's host refused a request: {meta.get('message')}")
            if isinstance(meta, dict) and meta.get("op") == op and meta.get("id") == cid:
                return meta

    # ------------------------------------------------------------------ the sandbox
    def _start(self) -> None:
        self.kill()
        if self._root is None:
            self._root = make_root()
        (self._root / "work").mkdir(exist_ok=True)  # the host empties it before each worker
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        out_r, out_w = os.pipe()
        argv, env, config, args_fd = host_command(
            self._root, self.limits, sandbox=self.sandbox, ctrl_fd=theirs.fileno(), preload=PRELOAD
        )
        passed = (theirs.fileno(),) if args_fd is None else (theirs.fileno(), args_fd)
        try:
            ours.sendall(json.dumps(config).encode())  # read first by the host: not its argv
            self._proc = subprocess.Popen(
                argv,
                stdin=subprocess.DEVNULL,
                stdout=out_w,
                stderr=out_w,
                pass_fds=passed,
                env=env,
                cwd=str(self._root / "work"),
                start_new_session=True,
            )
        except OSError:
            ours.close()
            os.close(out_r)
            raise EOFError("the sandbox could not be started") from None
        finally:
            theirs.close()
            os.close(out_w)
            if args_fd is not None:
                os.close(args_fd)
        self._sock = ours
        self.starts += 1
        self.exceeded = None
        if not self.sandbox:  # no tmpfs around the working folder: watch it from here
            self._watch = FolderWatch(
                self._root / "work",
                int(self.limits.tmp_mb * 2**20),
                MAX_ENTRIES,
                functools.partial(self._over_budget, self._proc.pid),
            ).start()
        threading.Thread(target=drain, args=(out_r, self._log, 16 * 1024), daemon=True).start()


def _worker_rlimits(lim: Limits) -> dict[str, int]:
    """The rlimits a worker sets itself before any student code runs."""
    soft_nproc = lim.processes
    if os.geteuid() != 0:  # NPROC counts every process of the user
        soft_nproc += _count_processes(os.geteuid())
    return {
        "RLIMIT_CPU": int(lim.notebook_timeout) + 5,
        "RLIMIT_AS": int(lim.memory_mb * 2**20),
        "RLIMIT_NPROC": int(soft_nproc),
        "RLIMIT_FSIZE": int(lim.file_mb * 2**20),
        "RLIMIT_NOFILE": int(lim.open_files),
    }


def drain(fd: int, kept: bytearray, cap: int, dropped: list[int] | None = None) -> None:
    """Read ``fd`` to its end: the first ``cap`` bytes into ``kept``, the rest counted."""
    try:
        while True:
            chunk = os.read(fd, 65536)
            if not chunk:
                break
            room = cap - len(kept)
            if room > 0:
                kept += chunk[:room]
            if dropped is not None:
                dropped[0] += max(0, len(chunk) - max(room, 0))
    except OSError:
        pass
    finally:
        os.close(fd)


def _count_processes(uid: int) -> int:
    n = 0
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            try:
                if entry.stat().st_uid == uid:
                    n += 1
            except OSError:
                pass
    return n
