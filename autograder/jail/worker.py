"""The processes inside the jail: a host that imports the kit once, and the workers it forks.

Not imported by the grader: :class:`autograder.jail.JailHost` copies this file and what it
imports (:data:`autograder.jail.sandbox.SANDBOX_FILES`: :mod:`autograder.boundary`,
:mod:`autograder.cells`, :mod:`autograder.jail.fences`, :mod:`autograder.jail.seccomp`) into
the jail's read-only ``bin`` folder and runs ``python -I -S worker.py CTRL_FD``; the rest of
its configuration comes over that control socket. There, ``sys.path`` is that folder (so the
copies import as ``boundary``, ``cells``, ``fences``, ``seccomp``), the standard library, the
folder holding ``labkit`` and the site-packages folder(s): never the repository root, never
the instructors' packages. It may import only the standard library, numpy, matplotlib, labkit
and those copies (``tests/autograder/test_fences.py`` checks it, and that none of them names
the reference solutions or the hidden tests); they are imported once ``sys.path`` is set.

That process is the :class:`Host` of one submission's sandbox. It imports numpy, matplotlib
and labkit (what every notebook imports first: about a second), runs no student code, and
for each notebook (and each restart after a crash) forks a :class:`Worker` that runs the
notebook's cells and serves calls. A fork costs milliseconds, and every worker starts from
the host's pristine state: nothing a notebook patched, wrote or left running reaches the next
one (the host ends the previous worker and empties the working folder first).

Before any student code runs the worker fences itself (:mod:`autograder.jail.fences`; it
cannot undo them): CPU time, address space, processes, file size, open files, no core dumps,
death with its host; in the fallback jail (no namespaces) Landlock where the kernel has it;
and on x86-64 Linux the seccomp filter of :mod:`autograder.jail.seccomp`. The grader kills the
sandbox from outside when a deadline passes; these limits are the second line.

Protocol. Host (JSON datagrams on a unix socket; ``spawn`` carries three file descriptors)::

    grader -> {"op": "spawn", "id": n, "limits": {...}, "caps": {...}} + [req, reply, output]
    host   -> {"op": "spawned", "id": n, "pid": p}
    grader -> {"op": "reap", "id": n, "grace": seconds}    end worker n (SIGKILL after grace)
    host   -> {"op": "reaped", "id": n, "status": exit code, negative for a signal, or null}

Worker (frames of :mod:`boundary` on the two pipes it was given)::

    grader -> {"op": "run", "cells": [[index, source], ...]}
    worker -> {"op": "cell", "index": i}          before each cell
    worker -> {"op": "ready", "errors": [CellError.wire(), ...],
               "names": [[name, type, callable], ...], "protections": {...}}
    grader -> {"op": "call", "id": n, "name": f, "args": tree, "kwargs": tree, "return_args": b}
    worker -> {"op": "result", "id": n, "ok": true, "result": tree[, "args", "kwargs"]}
           or {"op": "result", "id": n, "ok": false, "exc_type": ..., "message": ..., ...}
    grader -> {"op": "bye"}

A worker's stdout and stderr go to its output pipe, which the grader caps and never parses.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import sys
import traceback
from typing import Any


def _settle(plt: Any = None) -> None:
    """After a cell or a call: close figures, flush what was printed (a kill loses no output)."""
    for action in (
        (lambda: plt.close("all")) if plt is not None else None,
        sys.stdout.flush,
        sys.stderr.flush,
    ):
        try:
            if action is not None:
                action()
        except BaseException:
            pass


class Worker:
    """One notebook's process: runs its cells into a namespace, then serves calls by name."""

    def __init__(self, config: dict[str, Any]) -> None:
        import boundary  # copied next to this file
        import cells

        self.b, self.cells = boundary, cells
        self.caps = boundary.Caps(**config.get("caps", {}))
        self.fd_in, self.fd_out = int(config["fd_in"]), int(config["fd_out"])
        self.namespace: dict[str, Any] = cells.new_namespace()
        self.protections: dict[str, Any] = {}

    def send(self, meta: dict[str, Any], arrays: dict[str, Any] | None = None) -> None:
        """Write one frame to the grader; a value that may not cross becomes a boundary error."""
        try:
            data = self.b.pack_frame(meta, arrays or {}, caps=self.caps)
        except self.b.BoundaryError as exc:
            data = self.b.pack_frame(
                {
                    "op": meta.get("op"),
                    "id": meta.get("id"),
                    "ok": False,
                    "exc_type": "BoundaryError",
                    "boundary": True,
                    "message": self.cells.exc_message(exc),
                },
                {},
            )
        self.b.write_all(self.fd_out, data)

    def run(self, cells: list[list[Any]]) -> None:
        """Run ``[[index, source], ...]`` into the namespace; reply ``ready`` with its names."""
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt

        plt.show = self.cells.display
        errors = []
        for index, source in cells:
            self.send({"op": "cell", "index": index})
            try:
                self.cells.run_cell(self.namespace, index, source)
            except BaseException as exc:  # SystemExit and KeyboardInterrupt too
                errors.append(self.cells.cell_error(index, exc))
            finally:
                _settle(plt)
        wired = [e.wire() for e in self.cells.capped(errors)]  # the names must still fit
        names = []
        for name, value in list(self.namespace.items()):
            if name.startswith("_") or type(name) is not str:
                continue
            names.append([name, type(value).__name__, callable(value)])
        self.send({"op": "ready", "errors": wired, "names": names, "protections": self.protections})

    def call(self, meta: dict[str, Any], arrays: dict[str, Any]) -> None:
        """Call the function ``meta["name"]`` of the namespace; reply with its ``result``."""
        cid, name = meta.get("id"), meta.get("name")
        reply: dict[str, Any] = {"op": "result", "id": cid}
        try:
            args = self.b.decode(meta["args"], arrays, caps=self.caps)
            kwargs = self.b.decode(meta["kwargs"], arrays, caps=self.caps)
        except Exception as exc:  # never the student's fault: say so
            self.send({**reply, "ok": False, "exc_type": "GraderError", "message": str(exc)})
            return
        fn = self.namespace.get(name) if isinstance(name, str) else None
        if not callable(fn):
            message = f"the notebook defines no function named {name}"
            self.send(
                {**reply, "ok": False, "exc_type": "NameError", "missing": True, "message": message}
            )
            return
        try:
            result = fn(*args, **kwargs)
        except BaseException as exc:
            _settle()
            self.send(
                {
                    **reply,
                    "ok": False,
                    "exc_type": type(exc).__name__,
                    "message": self.cells.exc_message(exc),
                    "where": self.cells.where(exc)[0],
                    "not_implemented": isinstance(exc, NotImplementedError),
                }
            )
            return
        _settle()
        self.send(*self._result(reply, name, result, args, kwargs, meta.get("return_args")))

    def _result(
        self, reply: dict[str, Any], name: Any, result: Any, args: Any, kwargs: Any, back: Any
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """The reply to a call that returned: its result (and arguments), or why it cannot cross."""
        try:
            tree, out = self.b.encode(result, caps=self.caps)
            reply = {**reply, "ok": True, "result": tree}
            if back:
                a_tree, k_tree, arrays = self.b.encode_arguments(args, kwargs, caps=self.caps)
                reply.update(args=a_tree, kwargs=k_tree)
                out = {**out, **arrays}
        except BaseException as exc:
            message = self.cells.first_line(f"{name} returned {self.cells.exc_message(exc)}")
            reply = {
                "op": "result",
                "id": reply["id"],
                "ok": False,
                "exc_type": "BoundaryError",
                "boundary": True,
                "message": message,
            }
            out = {}
        return reply, out

    def serve(self) -> int:
        """Answer the grader's frames until ``bye`` or its end of pipe; the exit code."""
        while True:
            try:
                meta, arrays = self.b.read_frame(self.fd_in, caps=self.caps)
            except EOFError:
                return 0
            op = meta.get("op")
            if op == "run":
                self.run(meta["cells"])
            elif op == "call":
                self.call(meta, arrays)
            elif op == "bye":
                return 0
            else:
                return 3


# ----------------------------------------------------------------------------- the host
def _empty(folder: str) -> None:
    """Remove everything inside ``folder`` (not the folder: it may be a mount point)."""
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                os.unlink(entry.path)
        except OSError:
            pass


def _exit_code(status: int) -> int:
    try:
        return os.waitstatus_to_exitcode(status)
    except ValueError:
        return -1


class Host:
    """The sandbox's first process: imports the kit once, then forks one worker per request.

    It runs no student code. Each ``spawn`` gets three file descriptors over the control
    socket (the worker's request pipe, reply pipe and output pipe) and forks a
    :class:`Worker` with them, after ending any earlier worker (one at a time); the working
    folder (and, under bubblewrap, the sandbox's ``/tmp`` and ``/dev/shm``) is emptied when a
    worker is reaped and before the next one starts, so every worker starts
    as a fresh interpreter would, without paying for the imports again. Non-dumpable
    (``PR_SET_DUMPABLE`` 0, inherited by its workers): a worker cannot read or write the host's
    or another worker's memory through ``/proc``.
    """

    def __init__(self, config: dict[str, Any]) -> None:
        import socket

        host = config["host"]
        self.sock = socket.socket(fileno=int(host["ctrl_fd"]))
        self.workdir = str(config["workdir"])
        self.scratch = [str(p) for p in host.get("scratch", [])]
        self.template = config.get("mpl_template")
        landlock = config.get("landlock")  # the fallback jail: no namespaces, Landlock fences
        self.landlock = landlock if isinstance(landlock, dict) else None
        self.children: dict[int, int] = {}  # spawn id -> pid
        self.pid = os.getpid()
        self.dirty = True  # the working folder may hold a worker's files

    def setup(self, config: dict[str, Any]) -> None:
        """Limits, non-dumpable, then the imports."""
        import fences

        limits = config.get("limits", {})
        fences.limit("RLIMIT_CORE", 1)  # 0 is "unchanged" for limit; 1 byte makes no core file
        for name in ("RLIMIT_FSIZE", "RLIMIT_NOFILE"):
            fences.limit(name, int(limits.get(name, 0)))
        fences.not_dumpable()
        self._fresh_workdir()
        import matplotlib

        matplotlib.use("Agg", force=True)
        for name in config["host"].get("preload", []):
            try:
                __import__(str(name))
            except Exception:  # a worker that needs it imports it (and reports why) itself
                pass

    def _fresh_workdir(self) -> None:
        self.dirty = False
        for folder in (self.workdir, *self.scratch):
            _empty(folder)
        os.makedirs(self.workdir, exist_ok=True)
        os.chdir(self.workdir)
        mpl = os.environ.get("MPLCONFIGDIR")
        if mpl and self.template and os.path.isdir(self.template):
            shutil.copytree(self.template, mpl, dirs_exist_ok=True)

    def reply(self, meta: dict[str, Any]) -> None:
        """Send one JSON datagram to the grader on the control socket."""
        self.sock.sendall(json.dumps(meta).encode())

    def serve(self) -> int:
        """Answer ``spawn`` and ``reap`` until the grader closes the socket; the exit code."""
        import socket

        while True:
            try:
                msg, fds, flags, _ = socket.recv_fds(self.sock, 1 << 16, 4)
            except OSError:
                msg, fds, flags = b"", [], 0
            if not msg:  # the grader closed the socket: end every worker, then this
                for fd in fds:
                    os.close(fd)
                self.end_all()
                return 0
            try:
                meta = json.loads(msg)
                op = meta.get("op")
            except (ValueError, AttributeError):
                op, meta = None, {}
            if op == "spawn" and len(fds) == 3 and not flags & socket.MSG_CTRUNC:
                self.spawn(meta, fds)
                continue
            for fd in fds:
                os.close(fd)
            if op == "reap":
                pid = self.children.pop(meta.get("id"), None)
                status = None if pid is None else self.end(pid, float(meta.get("grace", 0)))
                if not self.children:  # its litter is cleared now, not on the next one's time
                    self._fresh_workdir()
                self.reply({"op": "reaped", "id": meta.get("id"), "status": status})
            else:
                self.reply({"op": "error", "message": f"unknown request {op!r}"})

    def end(self, pid: int, grace: float) -> int | None:
        """Wait up to ``grace`` seconds for a worker to end, then SIGKILL it; its exit code."""
        import signal
        import time

        deadline = time.monotonic() + min(max(grace, 0.0), 10.0)
        try:
            while True:
                done, status = os.waitpid(pid, os.WNOHANG)
                if done:
                    return _exit_code(status)
                if time.monotonic() >= deadline:
                    break
                time.sleep(0.005)
            os.kill(pid, signal.SIGKILL)
            return _exit_code(os.waitpid(pid, 0)[1])
        except ChildProcessError:
            return None

    def end_all(self) -> None:
        """Kill every worker still alive."""
        for pid in self.children.values():
            self.end(pid, 0.0)
        self.children.clear()

    def spawn(self, meta: dict[str, Any], fds: list[int]) -> None:
        """Fork a fresh worker on the pipes ``fds`` (the previous one ended first)."""
        self.end_all()  # one worker at a time: nothing lingers into the next notebook
        if self.dirty:
            self._fresh_workdir()
        _settle()
        self.dirty = True
        pid = os.fork()
        if pid == 0:  # the worker: never returns into this loop
            code = 70
            try:
                code = self.child(meta, fds)
            except BaseException:
                traceback.print_exc()
            finally:
                _settle()
                os._exit(code)
        for fd in fds:
            os.close(fd)
        self.children[int(meta.get("id", -1))] = pid
        self.reply({"op": "spawned", "id": meta.get("id"), "pid": pid})

    def child(self, meta: dict[str, Any], fds: list[int]) -> int:
        """In the forked worker: its pipes, its limits, Landlock, seccomp, then serve."""
        import fences
        import seccomp

        req, resp, out = fds
        fences.die_with_parent()  # SIGKILL when the host dies (seccomp keeps it so)
        if os.getppid() != self.pid:  # the host died before that: do not run at all
            return 71
        self.sock.close()
        os.dup2(out, 1)
        os.dup2(out, 2)
        os.close(out)
        limits = meta.get("limits", {})
        for name in ("RLIMIT_CPU", "RLIMIT_FSIZE", "RLIMIT_NOFILE", "RLIMIT_NPROC", "RLIMIT_AS"):
            fences.limit(name, int(limits.get(name, 0)))
        protections: dict[str, Any] = {"landlock": 0, "seccomp": False}
        if self.landlock is not None:  # here, not in the host: /proc/self is the worker's
            protections["landlock"] = fences.landlock(
                [str(p) for p in self.landlock.get("read", [])],
                [str(p) for p in self.landlock.get("write", [])],
            )
        protections["seccomp"] = seccomp.install()
        worker = Worker({"fd_in": req, "fd_out": resp, "caps": meta.get("caps", {})})
        worker.protections = protections
        return worker.serve()


def _read_config(ctrl_fd: int) -> dict[str, Any]:
    """The host's configuration: the first message on its control socket.

    It never comes on the command line, which any process of the sandbox can read in
    ``/proc/<pid>/cmdline`` (the host is not dumpable, but its argv is world-readable).
    """
    import socket

    sock = socket.socket(fileno=ctrl_fd)
    try:
        data = sock.recv(1 << 20)
    finally:
        sock.detach()
    config = json.loads(data)
    config["host"]["ctrl_fd"] = ctrl_fd
    return config


def main() -> int:
    """The host's process: read its configuration, set up, serve; the exit code."""
    config = _read_config(int(sys.argv[1]))
    sys.path[:] = [os.path.dirname(os.path.abspath(__file__)), *config["path"]]
    sys.stdin = io.StringIO("")
    host = Host(config)
    host.setup(config)
    return host.serve()


if __name__ == "__main__":
    sys.exit(main())
