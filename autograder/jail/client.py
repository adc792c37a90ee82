"""The grader's side of one jailed notebook: :class:`Jail` runs its cells, calls its functions.

A :class:`Jail` asks its :class:`~autograder.jail.host.JailHost` for a worker, sends it the
notebook's code cells (magics already neutralised by :func:`autograder.notebook.code_of`),
then calls the graded functions by name. Only frames of :mod:`autograder.boundary` cross;
stdout and stderr go to a pipe that is drained, capped and never parsed; the exit code means
nothing but "it died".

The restart policy lives here. A call that crashes the worker (``os._exit``, a segfault, a
deadline) fails alone: the next call starts a fresh worker, which runs the cells again,
skipping any cell that killed the previous one (at most :attr:`Limits.restarts` times); a
function that crashed or timed out :data:`~autograder.jail.limits.POISON_AFTER` times is not
called again; a sandbox that does not start is tried :data:`MAX_FAILED_STARTS` times. Every
deadline (per cell, per call, per notebook, per student) kills the whole sandbox from outside.

Imports: the standard library, :mod:`autograder.boundary`, :mod:`autograder.cells` and the
jail's :mod:`~autograder.jail.limits` and :mod:`~autograder.jail.host`.
"""

from __future__ import annotations

import dataclasses
import os
import select
import signal
import threading
import time
from typing import Any

from autograder import boundary
from autograder.boundary import BoundaryError, Caps
from autograder.cells import MESSAGE_LIMIT, CellError
from autograder.jail.host import JailHost, drain
from autograder.jail.limits import (
    POISON_AFTER,
    STARTUP_TIMEOUT,
    CallOutcome,
    Kind,
    Limits,
    RunOutcome,
)

__all__ = ["MAX_FAILED_STARTS", "Jail"]

MAX_FAILED_STARTS = 2
"""Sandbox starts that may fail (time out or crash) per notebook before it stops trying."""


class Jail:
    """One jailed worker for one notebook (restarted after a crash). Use as a context manager.

    The worker is forked by a :class:`JailHost`: the one given (one per submission, so that
    the kit is imported once per student, not once per notebook), or a host of its own.

    Parameters
    ----------
    cells : list of (int, str)
        The code cells to run, ``(index in nb.cells, neutralised source)``.
    limits : Limits, optional
        Times and sizes; :class:`Limits` defaults.
    sandbox : bool, optional
        Force bubblewrap (``True``, error when unavailable) or the fallback (``False``);
        default: bubblewrap when :func:`sandbox_available`. Ignored when ``host`` is given.
    host : JailHost, optional
        The submission's sandbox; by default the jail makes (and closes) its own.
    deadline : float, optional
        A ``time.monotonic()`` past which nothing more runs (the student's time across all
        their notebooks, ``--student-timeout``): it shortens the notebook's budget.
    """

    def __init__(
        self,
        cells: list[tuple[int, str]],
        limits: Limits | None = None,
        *,
        sandbox: bool | None = None,
        host: JailHost | None = None,
        deadline: float | None = None,
    ) -> None:
        self.cells = [(int(i), str(s)) for i, s in cells]
        self.deadline = deadline
        self.limits = limits or Limits()
        self._own_host = host is None
        self.host = host if host is not None else JailHost(self.limits, sandbox=sandbox)
        self.sandbox = self.host.sandbox
        self.caps = Caps(frame_bytes=int(self.limits.message_mb * 2**20))
        self.skip: dict[int, tuple[str, str]] = {}  # cell index -> (exc_type, message)
        self.restarts = 0
        self.crashes = 0
        self.timeouts = 0
        self.spent = 0.0
        self._worker: int | None = None  # the host's id of the current worker
        self._failed_starts = 0
        self._req: int | None = None  # the worker's request pipe (write end)
        self._resp: int | None = None  # and its reply pipe (read end)
        self._run: RunOutcome | None = None
        self._output = bytearray()
        self._dropped = [0]
        self._next_id = 0
        self._strikes: dict[str, int] = {}
        self.poisoned: dict[str, tuple[Kind, str]] = {}
        self.protections: dict[str, Any] = {}
        """What the worker applied besides rlimits (``landlock`` ABI, ``seccomp``)."""

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> Jail:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """End the worker (if any); close the host if it is the jail's own."""
        self._kill()
        if self._own_host:
            self.host.close()

    @property
    def output(self) -> str:
        """What the worker printed (capped; for feedback to humans, never parsed)."""
        text = self._output.decode("utf-8", "replace")
        dropped = self._dropped[0]
        return text + (f"\n[... {dropped} more bytes]" if dropped else "")

    @property
    def budget(self) -> float:
        """Seconds left of the notebook's wall-time budget (and of the student's, if given)."""
        left = self.limits.notebook_timeout - self.spent
        if self.deadline is not None:
            left = min(left, self.deadline - time.monotonic())
        return left

    def _budget_name(self) -> str:
        """Which limit the budget is: the student's (a deadline that binds) or the notebook's."""
        own = self.limits.notebook_timeout - self.spent
        return "the student's" if self.budget < own else "the notebook's"

    def _start(self, deadline: float) -> None:
        """A fresh worker, forked by the host (which starts its sandbox if it has none)."""
        self._kill()
        req_r, req_w = os.pipe()
        resp_r, resp_w = os.pipe()
        out_r, out_w = os.pipe()
        try:
            self._worker = self.host.spawn((req_r, resp_w, out_w), self.limits, deadline)
        except BaseException:
            for fd in (req_w, resp_r, out_r):
                os.close(fd)
            raise
        finally:
            for fd in (req_r, resp_w, out_w):
                os.close(fd)
        os.set_blocking(req_w, False)  # see _send
        self._req, self._resp = req_w, resp_r
        cap = int(self.limits.output_kb * 1024)
        threading.Thread(
            target=drain, args=(out_r, self._output, cap, self._dropped), daemon=True
        ).start()

    def _alive(self) -> bool:
        """Whether the worker can take a call.

        It can when started, and its reply pipe is neither at its end nor holding bytes nobody
        asked for (a dead worker's pipe reads as ready).
        """
        if self._worker is None or self._resp is None:
            return False
        return not select.select([self._resp], [], [], 0)[0]

    def _kill(self, *, sandbox: bool = False) -> None:
        """End the worker.

        Through the host, or (``sandbox``: a deadline passed) by killing the whole sandbox
        from outside.
        """
        worker, self._worker = self._worker, None
        for fd in (self._req, self._resp):
            if fd is not None:
                os.close(fd)
        self._req = self._resp = None
        if sandbox:
            self.host.kill()
        elif worker is not None:
            self.host.reap(worker)

    # ------------------------------------------------------------------ frames
    def _send(self, meta: dict[str, Any], arrays: dict[str, Any], deadline: float) -> None:
        """Send a frame to the worker by ``deadline``.

        Its pipe is non-blocking: a stopped worker that reads nothing makes this a timeout,
        never a hang.
        """
        assert self._req is not None
        data = boundary.pack_frame(meta, arrays, caps=self.caps)
        boundary.write_before(self._req, data, deadline)

    def _receive(self, deadline: float) -> tuple[dict[str, Any], dict[str, Any]]:
        """The worker's next frame, by ``deadline``."""
        assert self._resp is not None
        return boundary.read_frame(self._resp, caps=self.caps, deadline=deadline)

    def _died(self) -> str:
        """Why the worker's pipe ended: its exit code or signal (it gets 2 s to finish dying)."""
        worker, self._worker = self._worker, None
        code = None if worker is None else self.host.reap(worker, grace=2.0)
        if self.host.exceeded:
            return f"{self.host.exceeded}; stopped"
        if code is not None and code < 0:
            try:
                return f"killed by signal {signal.Signals(-code).name}"
            except ValueError:
                return f"killed by signal {-code}"
        return "its process ended" if code is None else f"its process exited (code {code})"

    # ------------------------------------------------------------------ running
    def run(self) -> RunOutcome:
        """Run the cells (once; later calls return the same outcome)."""
        if self._run is None:
            self._run = self._run_cells()
        return self._run

    def _run_cells(self) -> RunOutcome:
        t0 = time.monotonic()
        try:  # a notebook too large to cross would fail every restart the same way
            run = {"op": "run", "cells": [list(c) for c in self.cells]}
            boundary.pack_frame(run, {}, caps=self.caps)
        except BoundaryError:
            size = sum(len(src.encode("utf-8", "replace")) for _, src in self.cells)
            first = self.cells[0][0] if self.cells else 0
            message = (
                f"the notebook's code is too large to run ({size / 2**20:.1f} MiB of code; at "
                f"most {self.caps.json_bytes / 2**20:g} MiB)"
            )
            return RunOutcome([(first, "NotebookTooLarge", message, None)], {}, 0.0)
        while True:
            errors, names, finished = self._attempt_run()
            if finished or self.restarts >= self.limits.restarts or self.budget <= 0:
                break
            self.restarts += 1
        self._kill_if_dead()
        errors += [(i, t, m, None) for i, (t, m) in self.skip.items()]
        errors.sort(key=lambda e: e[0])
        return RunOutcome(errors=errors, names=names, seconds=time.monotonic() - t0)

    def _kill_if_dead(self) -> None:
        if self._worker is not None and not self._alive():
            self._kill()

    def _attempt_run(self) -> tuple[list[tuple[int, str, str, int | None]], dict, bool]:
        """One worker start and run of the cells; ``finished`` False if it had to be stopped."""
        cells = [(i, s) for i, s in self.cells if i not in self.skip]
        current: int | None = None
        if self._failed_starts >= MAX_FAILED_STARTS:  # unbilled: so it cannot go on forever
            return [], {}, True
        if self.budget <= 0:  # a student's deadline passed before the notebook could run
            self._skip(None, "TimeoutError", f"{self._budget_name()} time limit was used up")
            return [], {}, True
        if not self._start_for_run():
            return [], {}, False
        start = time.monotonic()
        end = start + self.budget
        try:
            run = {"op": "run", "cells": [list(c) for c in cells]}
            self._send(run, {}, min(end, start + self.limits.cell_timeout))
            while True:
                deadline = min(end, time.monotonic() + self.limits.cell_timeout)
                meta, _ = self._receive(deadline)
                if meta.get("op") == "cell" and type(meta.get("index")) is int:
                    current = meta["index"]
                    continue
                if meta.get("op") != "ready":
                    raise BoundaryError("an unexpected message while the cells ran")
                return (*self._ready(meta), True)
        except TimeoutError:
            self.timeouts += 1
            used_up = time.monotonic() >= end - 1e-3
            limit = (
                f"{self._budget_name()} time limit"
                if used_up
                else (f"{self.limits.cell_timeout:g} s")
            )
            self._skip(current, "TimeoutError", f"the cell ran longer than {limit}; stopped")
            self._kill(sandbox=True)
        except (EOFError, OSError, BoundaryError) as exc:
            self.crashes += 1
            told = isinstance(exc, BoundaryError) or (type(exc) is EOFError and str(exc))
            why = str(exc) if told else self._died()
            self._skip(current, "Crash", f"the cell ended the notebook's process ({why})")
        finally:
            self.spent += time.monotonic() - start
        self._kill()
        return [], {}, False

    def _start_for_run(self) -> bool:
        """Start a worker for a run of the cells; False (and the reason kept) if it did not."""
        try:  # a new sandbox imports numpy, matplotlib and labkit first: not the notebook's time
            self._start(time.monotonic() + self.limits.cell_timeout + STARTUP_TIMEOUT)
        except TimeoutError:
            self._failed_starts += 1
            self.timeouts += 1
            limit = self.limits.cell_timeout + STARTUP_TIMEOUT
            self._skip(None, "TimeoutError", f"the sandbox did not start within {limit:g} s")
            self._kill(sandbox=True)
            return False
        except (EOFError, OSError) as exc:
            self._failed_starts += 1
            self.crashes += 1
            self._skip(None, "Crash", f"the sandbox could not be started ({exc})")
            self._kill(sandbox=True)
            return False
        return True

    def _ready(
        self, meta: dict[str, Any]
    ) -> tuple[list[tuple[int, str, str, int | None]], dict[str, tuple[str, bool]]]:
        """The cell errors and names of the worker's ``ready``, read as untrusted data."""
        listed = meta.get("errors")
        wired = listed if isinstance(listed, list) else []
        errors = [dataclasses.astuple(CellError.from_wire(e)) for e in wired]
        got = meta.get("protections")
        if isinstance(got, dict):
            self.protections = {
                "landlock": got.get("landlock") if type(got.get("landlock")) is int else 0,
                "seccomp": got.get("seccomp") is True,
            }
        return errors, _names(meta.get("names", []))

    def _skip(self, index: int | None, exc_type: str, message: str) -> None:
        if index is None:  # died before the first cell: nothing to skip, it will not recover
            index = -1
        self.skip[index] = (exc_type, message)

    def call(
        self,
        name: str,
        args: tuple[Any, ...],
        kwargs: dict[str, Any],
        *,
        return_args: bool = False,
    ) -> CallOutcome:
        """Call a function of the notebook's namespace by name, in the jail.

        The arguments are encoded (a copy by construction); the result is decoded on this
        side. A timeout or a crash fails this call only; the next one gets a fresh worker.
        """
        refused = self._refused(name)
        if refused is not None:
            return refused
        try:
            a_tree, k_tree, arrays = boundary.encode_arguments(
                tuple(args), dict(kwargs), caps=self.caps
            )
        except BoundaryError as exc:
            raise TypeError(f"the grader cannot send these arguments to the jail: {exc}") from None
        self._next_id += 1
        cid = self._next_id
        meta = {
            "op": "call",
            "id": cid,
            "name": str(name),
            "return_args": bool(return_args),
            "args": a_tree,
            "kwargs": k_tree,
        }
        start = time.monotonic()
        timeout = min(self.limits.call_timeout, self.budget)
        try:
            self._send(meta, arrays, start + timeout)
            reply, got = self._receive(start + timeout)
            if reply.get("op") != "result" or reply.get("id") != cid:
                raise BoundaryError("a reply that does not answer this call")
        except TimeoutError:
            self.timeouts += 1
            self._kill(sandbox=True)
            which = "the call's" if timeout == self.limits.call_timeout else self._budget_name()
            message = f"{name} ran longer than {which} time limit ({timeout:g} s); stopped"
            return self._failed(name, Kind.TIMEOUT, "TimeoutError", message)
        except (EOFError, OSError, BoundaryError) as exc:
            self.crashes += 1
            why = self._died() if not isinstance(exc, BoundaryError) else str(exc)
            self._kill()
            message = f"{name} ended the notebook's process ({why})"
            return self._failed(name, Kind.CRASH, "Crash", message)
        finally:
            self.spent += time.monotonic() - start
        return _outcome(name, reply, got, self.caps)

    def _refused(self, name: str) -> CallOutcome | None:
        """Why ``name`` cannot be called now (poisoned, no time left, no worker), else None.

        On None a worker is ready for it (restarted, with the cells run again, if need be).
        """
        self.run()
        if name in self.poisoned:
            kind, message = self.poisoned[name]
            return CallOutcome(False, exc_type=kind.title(), kind=kind, message=message)
        if self.budget <= 0:
            message = f"{self._budget_name()} time limit was used up before this call"
            return CallOutcome(False, exc_type="TimeoutError", kind=Kind.TIMEOUT, message=message)
        if self._alive():
            return None
        self._kill()
        if self.restarts >= self.limits.restarts:
            message = "the notebook's process crashed too often"
            return CallOutcome(False, exc_type="Crash", kind=Kind.CRASH, message=message)
        self.restarts += 1
        self._run = None
        self.run()
        if self._worker is None:
            message = "the notebook's process could not be restarted"
            return CallOutcome(False, exc_type="Crash", kind=Kind.CRASH, message=message)
        return None

    def _failed(self, name: str, kind: Kind, exc_type: str, message: str) -> CallOutcome:
        """A crashed or timed-out call; a function that does it twice is not called again."""
        self._strikes[name] = self._strikes.get(name, 0) + 1
        if self._strikes[name] >= POISON_AFTER:
            self.poisoned[name] = (kind, f"{message} (twice: not called again)")
        return CallOutcome(False, exc_type=exc_type, kind=kind, message=message)


def _outcome(name: str, reply: dict[str, Any], arrays: dict[str, Any], caps: Caps) -> CallOutcome:
    """The :class:`CallOutcome` of a worker's ``result`` frame, read as untrusted data."""

    def text(key: str) -> str:
        value = reply.get(key, "")
        return value[:MESSAGE_LIMIT] if isinstance(value, str) else ""

    if reply.get("ok") is not True:
        kind = Kind.ERROR
        if reply.get("not_implemented") is True:
            kind = Kind.NOT_IMPLEMENTED
        elif reply.get("missing") is True:
            kind = Kind.MISSING
        elif reply.get("boundary") is True:
            kind = Kind.BOUNDARY
        return CallOutcome(
            False,
            exc_type=text("exc_type") or "Exception",
            message=text("message"),
            where=text("where"),
            kind=kind,
        )
    try:
        result = boundary.decode(reply.get("result"), arrays, caps=caps)
        args: tuple[Any, ...] = ()
        kwargs: dict[str, Any] = {}
        if "args" in reply:
            args = tuple(boundary.decode(reply["args"], arrays, caps=caps))
            kwargs = dict(boundary.decode(reply["kwargs"], arrays, caps=caps))
    except Exception as exc:  # BoundaryError, or anything else a forged reply provokes
        return CallOutcome(
            False,
            exc_type="BoundaryError",
            kind=Kind.BOUNDARY,
            message=f"{name} returned something that cannot be graded: {exc}",
        )
    return CallOutcome(True, result=result, args=args, kwargs=kwargs)


def _names(items: Any) -> dict[str, tuple[str, bool]]:
    """The worker's ``[[name, type, callable], ...]``, checked and capped."""
    out: dict[str, tuple[str, bool]] = {}
    for item in items if isinstance(items, list) else []:
        if isinstance(item, list) and len(item) == 3 and isinstance(item[0], str):
            out[item[0][:200]] = (str(item[1])[:100], item[2] is True)
    return out
