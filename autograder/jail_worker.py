"""The processes inside the jail: a host that imports the kit once, and the workers it forks.

Not imported by the grader: :mod:`autograder.jail` copies this file and
:mod:`autograder.boundary` into the jail's read-only ``bin`` folder and runs
``python -I -S worker.py CONFIG_JSON``. There, ``sys.path`` is the standard library, the
folder holding ``labkit`` and the site-packages folder(s): never the repository root, never
:mod:`solutions` or :mod:`autograder`.

That process is the :class:`Host` of one submission's sandbox. It imports numpy, matplotlib
and labkit (what every notebook imports first: about a second), runs no student code, and
for each notebook (and each restart after a crash) forks a :class:`Worker` that runs the
notebook's cells and serves calls. A fork costs milliseconds, and every worker starts from
the host's pristine state: nothing a notebook patched, wrote or left running reaches the next
one (the host ends the previous worker and empties the working folder first).

Before any student code runs the worker limits itself (it cannot raise these again): CPU time,
address space, processes, file size, open files, no core dumps; on x86-64 Linux a seccomp
filter that refuses to create processes (threads are allowed), to leave the process group,
to signal or trace any other process, and to open non-unix sockets; and in the fallback jail
(no namespaces) Landlock, where the kernel has it: files readable only
beneath the folders the config lists, writable only in the working folder, no TCP, no signals
out. The grader kills the sandbox from outside when a deadline passes; these limits are the
second line.

Protocol. Host (JSON datagrams on a unix socket; ``spawn`` carries three file descriptors)::

    grader -> {"op": "spawn", "id": n, "limits": {...}, "caps": {...}} + [req, reply, output]
    host   -> {"op": "spawned", "id": n, "pid": p}
    grader -> {"op": "reap", "id": n, "grace": seconds}    end worker n (SIGKILL after grace)
    host   -> {"op": "reaped", "id": n, "status": exit code, negative for a signal, or null}

Worker (frames of :mod:`boundary` on the two pipes it was given)::

    grader -> {"op": "run", "cells": [[index, source], ...]}
    worker -> {"op": "cell", "index": i}          before each cell
    worker -> {"op": "ready", "errors": [...], "names": [[name, type, callable], ...]}
    grader -> {"op": "call", "id": n, "name": f, "args": tree, "kwargs": tree, "return_args": b}
    worker -> {"op": "result", "id": n, "ok": true, "result": tree[, "args", "kwargs"]}
           or {"op": "result", "id": n, "ok": false, "exc_type": ..., "message": ..., ...}
    grader -> {"op": "bye"}

A worker's stdout and stderr go to its output pipe, which the grader caps and never parses.
"""

from __future__ import annotations

import builtins
import ctypes
import io
import json
import os
import platform
import resource
import shutil
import struct
import sys
import traceback
from typing import Any

MESSAGE_LIMIT = 300
MAX_CELL_ERRORS = 200
"""Cell errors reported (a notebook of 10,000 raising cells gets the first ones and a count)."""


def _read_exact(fd: int, n: int) -> bytes:
    parts, got = [], 0
    while got < n:
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            raise EOFError
        parts.append(chunk)
        got += len(chunk)
    return b"".join(parts)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


# ----------------------------------------------------------------------------- self-limits
def _limit(name: str, value: int) -> None:
    which = getattr(resource, name, None)
    if which is None or value <= 0:
        return
    _soft, hard = resource.getrlimit(which)
    value = value if hard == resource.RLIM_INFINITY else min(value, hard)
    try:
        resource.setrlimit(which, (value, value))
    except (ValueError, OSError):
        pass


def _no_new_processes() -> bool:
    """Install a seccomp filter: no new processes, no signals or ptrace to others, no network.

    Refused: ``fork``, ``vfork``, ``clone`` without ``CLONE_THREAD`` (threads are fine) and
    ``clone3`` (glibc falls back to ``clone``); ``kill``, ``tgkill``, ``rt_sigqueueinfo`` and
    ``rt_tgsigqueueinfo`` aimed at any process but this one (not even its own group, which
    holds its host), ``tkill``,
    ``pidfd_open``, ``pidfd_send_signal``, ``ptrace``, ``process_vm_readv/writev`` (the grader,
    in the fallback jail, would otherwise be within reach); ``setsid`` and ``setpgid`` (a
    worker forked by the host must stay in the process group that the grader kills);
    ``prctl(PR_SET_PDEATHSIG)`` (it must die with its host); System V shared memory,
    semaphores and message queues and POSIX message queues (``shmget``, ``semget``,
    ``msgget``, ``mq_open``: they outlive the process, outside its limits); ``prlimit64`` and
    ``sched_setaffinity/setscheduler/setparam/setattr`` aimed at any process but this one,
    ``setpriority`` and ``ioprio_set`` (in the fallback jail they would reach every process of
    the same user: the grader's limits, another student's); ``fcntl(F_SETOWN, F_SETOWN_EX)``
    and ``ioctl(FIOSETOWN, SIOCSPGRP)`` (they make the kernel signal another process for an
    fd, past the ``kill`` rules); ``socket`` of any family but ``AF_UNIX``; ``io_uring_setup``
    (its operations bypass seccomp); and every system call made through another ABI
    (``int 0x80``, x32), which would bypass the checks above.
    """
    if not sys.platform.startswith("linux") or platform.machine() != "x86_64":
        return False
    ld, jeq, jge, jset, ret = 0x20, 0x15, 0x35, 0x45, 0x06
    allow, errno_ret = 0x7FFF0000, 0x00050000
    eperm, eagain, enosys, eafnosupport = 1, 11, 38, 97
    me = os.getpid()
    # Instructions (code, k, jt label, jf label) and ("label", name); labels None = next.
    prog: list[tuple[Any, ...]] = [
        (ld, 4, None, None),  # arch
        (jeq, 0xC000003E, None, "ENOSYS"),  # anything but x86-64 (int 0x80 is i386)
        (ld, 0, None, None),  # syscall number
        (jge, 0x40000000, "ENOSYS", None),  # x32 ABI
        (jeq, 57, "EAGAIN", None),  # fork
        (jeq, 58, "EAGAIN", None),  # vfork
        (jeq, 435, "ENOSYS", None),  # clone3: glibc falls back to clone
        (jeq, 56, "CLONE", None),  # clone
        (jeq, 62, "PID", None),  # kill(pid, sig)
        (jeq, 234, "PID", None),  # tgkill(tgid, tid, sig)
        (jeq, 129, "PID", None),  # rt_sigqueueinfo(tgid, ...)
        (jeq, 297, "PID", None),  # rt_tgsigqueueinfo(tgid, ...)
        (jeq, 200, "EPERM", None),  # tkill
        (jeq, 424, "EPERM", None),  # pidfd_send_signal
        (jeq, 434, "EPERM", None),  # pidfd_open
        (jeq, 101, "EPERM", None),  # ptrace
        (jeq, 310, "EPERM", None),  # process_vm_readv
        (jeq, 311, "EPERM", None),  # process_vm_writev
        (jeq, 425, "ENOSYS", None),  # io_uring_setup
        (jeq, 112, "EPERM", None),  # setsid: stay in the group the grader kills
        (jeq, 109, "EPERM", None),  # setpgid (and setpgrp)
        (jeq, 157, "PRCTL", None),  # prctl(option, ...)
        (jeq, 29, "EPERM", None),  # shmget: System V IPC outlives the process
        (jeq, 64, "EPERM", None),  # semget
        (jeq, 68, "EPERM", None),  # msgget
        (jeq, 240, "EPERM", None),  # mq_open
        (jeq, 302, "SELF", None),  # prlimit64(pid, ...): another process's limits
        (jeq, 203, "SELF", None),  # sched_setaffinity(pid, ...)
        (jeq, 144, "SELF", None),  # sched_setscheduler(pid, ...)
        (jeq, 142, "SELF", None),  # sched_setparam(pid, ...)
        (jeq, 314, "SELF", None),  # sched_setattr(pid, ...)
        (jeq, 141, "EPERM", None),  # setpriority: which may be a group or the user
        (jeq, 251, "EPERM", None),  # ioprio_set: likewise
        (jeq, 72, "FCNTL", None),  # fcntl(fd, cmd, ...)
        (jeq, 16, "IOCTL", None),  # ioctl(fd, request, ...)
        (jeq, 41, "SOCKET", None),  # socket(domain, ...)
        (ret, allow, None, None),
        ("label", "CLONE"),
        (ld, 16, None, None),  # clone flags (args[0], low word)
        (jset, 0x00010000, "ALLOW", "EAGAIN"),  # CLONE_THREAD: a thread is fine
        ("label", "PID"),
        (ld, 16, None, None),  # args[0], low word: the kernel reads a pid_t
        (jeq, me, "ALLOW", "EPERM"),  # itself only: not its group (the host is in it)
        ("label", "SELF"),
        (ld, 16, None, None),  # args[0]: pid 0 is the caller
        (jeq, 0, "ALLOW", None),
        (jeq, me, "ALLOW", "EPERM"),
        ("label", "FCNTL"),
        (ld, 24, None, None),  # args[1], cmd: F_SETOWN and F_SETOWN_EX would have the kernel
        (jeq, 8, "EPERM", None),  # signal another process for this fd (SIGIO, F_SETSIG)
        (jeq, 15, "EPERM", "ALLOW"),
        ("label", "IOCTL"),
        (ld, 24, None, None),  # args[1], request: FIOSETOWN, SIOCSPGRP, the same by ioctl
        (jeq, 0x8901, "EPERM", None),
        (jeq, 0x8902, "EPERM", "ALLOW"),
        ("label", "PRCTL"),
        (ld, 16, None, None),
        (jeq, 1, "EPERM", "ALLOW"),  # PR_SET_PDEATHSIG: it dies with its host, and stays so
        ("label", "SOCKET"),
        (ld, 16, None, None),
        (jeq, 1, "ALLOW", "EAFNOSUPPORT"),  # AF_UNIX only
        ("label", "ALLOW"),
        (ret, allow, None, None),
        ("label", "EAGAIN"),
        (ret, errno_ret | eagain, None, None),
        ("label", "ENOSYS"),
        (ret, errno_ret | enosys, None, None),
        ("label", "EPERM"),
        (ret, errno_ret | eperm, None, None),
        ("label", "EAFNOSUPPORT"),
        (ret, errno_ret | eafnosupport, None, None),
    ]
    labels: dict[str, int] = {}
    n = 0
    for item in prog:
        if item[0] == "label":
            labels[item[1]] = n
        else:
            n += 1
    code = b""
    i = 0
    for item in prog:
        if item[0] == "label":
            continue
        op, k, jt, jf = item

        def off(label: str | None, i: int = i) -> int:
            return 0 if label is None else labels[label] - (i + 1)

        code += struct.pack("HBBI", op, off(jt), off(jf), k)
        i += 1

    class Prog(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]

    buf = ctypes.create_string_buffer(code)
    fprog = Prog(len(code) // 8, ctypes.cast(buf, ctypes.c_void_p))
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(38, 1, 0, 0, 0) != 0:  # PR_SET_NO_NEW_PRIVS
        return False
    return libc.prctl(22, 2, ctypes.byref(fprog), 0, 0) == 0  # PR_SET_SECCOMP, FILTER


# Landlock (Linux >= 5.13): rights of ABI 1..5, in the kernel's bit order.
_LL_EXECUTE, _LL_WRITE_FILE, _LL_READ_FILE, _LL_READ_DIR = 1, 2, 4, 8
_LL_FILE_RIGHTS = _LL_EXECUTE | _LL_WRITE_FILE | _LL_READ_FILE | (1 << 14) | (1 << 15)


def landlock_abi() -> int:
    """The kernel's Landlock ABI version, 0 when Landlock is unavailable."""
    if not sys.platform.startswith("linux"):
        return 0
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.syscall.restype = ctypes.c_long
        abi = libc.syscall(444, None, ctypes.c_size_t(0), ctypes.c_uint32(1))
    except (OSError, AttributeError):
        return 0
    return max(int(abi), 0)


def _landlock(read: list[str], write: list[str]) -> int:
    """Restrict this process with Landlock; the ABI applied, 0 if it could not be.

    Files: read (and execute) beneath ``read``, everything beneath ``write``, nothing else
    (ABI >= 1). TCP bind and connect refused (ABI >= 4). Signals to processes outside this
    one and abstract unix sockets refused (ABI >= 6).
    """
    abi = landlock_abi()
    if abi < 1:
        return 0
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    fs = (1 << 13) - 1
    if abi >= 2:
        fs |= 1 << 13  # REFER
    if abi >= 3:
        fs |= 1 << 14  # TRUNCATE
    if abi >= 5:
        fs |= 1 << 15  # IOCTL_DEV
    net = 0b11 if abi >= 4 else 0
    scoped = 0b11 if abi >= 6 else 0
    size = 8 if abi < 4 else 16 if abi < 6 else 24
    attr = ctypes.create_string_buffer(struct.pack("QQQ", fs, net, scoped)[:size], size)
    ruleset = libc.syscall(444, attr, ctypes.c_size_t(size), ctypes.c_uint32(0))
    if ruleset < 0:
        return 0
    try:
        rules = [(p, _LL_EXECUTE | _LL_READ_FILE | _LL_READ_DIR) for p in read]
        rules += [(p, fs) for p in write]
        for path, rights in rules:
            try:
                fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
            except OSError:
                continue
            try:
                if not os.path.isdir(path):
                    rights &= _LL_FILE_RIGHTS & fs
                rule = ctypes.create_string_buffer(struct.pack("=Qi", rights, fd), 12)
                libc.syscall(445, ctypes.c_int(ruleset), ctypes.c_int(1), rule, ctypes.c_uint32(0))
            finally:
                os.close(fd)
        if libc.prctl(38, 1, 0, 0, 0) != 0:  # PR_SET_NO_NEW_PRIVS
            return 0
        if libc.syscall(446, ctypes.c_int(ruleset), ctypes.c_uint32(0)) != 0:
            return 0
    finally:
        os.close(ruleset)
    return abi


# ----------------------------------------------------------------------------- cells
def _cell_filename(index: int) -> str:
    return f"<notebook cell {index}>"


def _first_line(text: str) -> str:
    line = text.strip().split("\n", 1)[0].strip() if text.strip() else ""
    return line if len(line) <= MESSAGE_LIMIT else line[: MESSAGE_LIMIT - 4] + " ..."


def _where(exc: BaseException) -> tuple[str, int | None, int | None]:
    where, cell, line = "", None, None
    for frame in traceback.extract_tb(exc.__traceback__):
        name = frame.filename
        if name.startswith("<notebook cell ") and name.endswith(">"):
            cell, line = int(name[15:-1]), frame.lineno
            where = f"cell {cell}, line {line}"
    return where, cell, line


def _message(exc: BaseException) -> str:
    try:
        return _first_line(str(exc))
    except Exception:
        return "(unprintable message)"


def _display(*objs: Any, **kwargs: Any) -> None:
    """Stand-in for IPython's ``display``: nothing is shown when grading."""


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
    def __init__(self, config: dict[str, Any]) -> None:
        import boundary  # copied next to this file

        self.b = boundary
        self.caps = boundary.Caps(**config.get("caps", {}))
        self.fd_in, self.fd_out = int(config["fd_in"]), int(config["fd_out"])
        self.namespace: dict[str, Any] = {
            "__name__": "__main__",
            "__doc__": None,
            "__builtins__": builtins,
            "display": _display,
        }
        self.protections: dict[str, Any] = {}

    def send(self, meta: dict[str, Any], arrays: dict[str, Any] | None = None) -> None:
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
                    "message": _message(exc),
                },
                {},
            )
        _write_all(self.fd_out, data)

    def receive(self) -> tuple[dict[str, Any], dict[str, Any]]:
        head = _read_exact(self.fd_in, self.b.HEADER_BYTES)
        n_json, n_data = self.b.frame_lengths(head, caps=self.caps)
        return self.b.unpack_frame(head + _read_exact(self.fd_in, n_json + n_data), caps=self.caps)

    def run(self, cells: list[list[Any]]) -> None:
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt

        plt.show = _display
        errors = []
        for index, source in cells:
            self.send({"op": "cell", "index": index})
            try:
                code = compile(source, _cell_filename(index), "exec", dont_inherit=True)
                exec(code, self.namespace)
            except BaseException as exc:  # SystemExit and KeyboardInterrupt too
                line = None
                if isinstance(exc, SyntaxError) and exc.filename == _cell_filename(index):
                    line, message = exc.lineno, _first_line(exc.msg or "")
                else:
                    message = _message(exc)
                    _, cell, at = _where(exc)
                    line = at if cell == index else None
                errors.append([index, type(exc).__name__, message, line])
            finally:
                _settle(plt)
        if len(errors) > MAX_CELL_ERRORS:  # the names must still fit in the frame
            more = len(errors) - MAX_CELL_ERRORS
            errors = errors[:MAX_CELL_ERRORS]
            errors.append([errors[-1][0], "Error", f"... and {more} more cells raised", None])
        names = []
        for name, value in list(self.namespace.items()):
            if name.startswith("_") or type(name) is not str:
                continue
            names.append([name, type(value).__name__, callable(value)])
        self.send(
            {"op": "ready", "errors": errors, "names": names, "protections": self.protections}
        )

    def call(self, meta: dict[str, Any], arrays: dict[str, Any]) -> None:
        cid, name = meta.get("id"), meta.get("name")
        reply: dict[str, Any] = {"op": "result", "id": cid}
        out: dict[str, Any] = {}
        try:
            args = self.b.decode(meta["args"], arrays, caps=self.caps)
            kwargs = self.b.decode(meta["kwargs"], arrays, caps=self.caps)
        except Exception as exc:  # never the student's fault: say so
            self.send({**reply, "ok": False, "exc_type": "GraderError", "message": str(exc)})
            return
        fn = self.namespace.get(name)
        if not callable(fn):
            self.send(
                {
                    **reply,
                    "ok": False,
                    "exc_type": "NameError",
                    "missing": True,
                    "message": f"the notebook defines no function named {name}",
                }
            )
            return
        try:
            result = fn(*args, **kwargs)
        except BaseException as exc:
            _settle()
            where, _, _ = _where(exc)
            self.send(
                {
                    **reply,
                    "ok": False,
                    "exc_type": type(exc).__name__,
                    "message": _message(exc),
                    "where": where,
                    "not_implemented": isinstance(exc, NotImplementedError),
                }
            )
            return
        _settle()
        try:
            tree, out = self.b.encode(result, caps=self.caps)
            reply.update(ok=True, result=tree)
            if meta.get("return_args"):
                a_tree, a_arrays = self.b.encode(args, caps=self.caps)
                k_tree, k_arrays = self.b.encode(kwargs, caps=self.caps)
                a_arrays = {f"x{k}": v for k, v in a_arrays.items()}
                k_arrays = {f"k{k}": v for k, v in k_arrays.items()}
                reply.update(args=_rekey(a_tree, "x"), kwargs=_rekey(k_tree, "k"))
                out = {**out, **a_arrays, **k_arrays}
        except BaseException as exc:
            reply = {
                "op": "result",
                "id": cid,
                "ok": False,
                "exc_type": "BoundaryError",
                "boundary": True,
                "message": _first_line(f"{name} returned {_message(exc)}"),
            }
            out = {}
        self.send(reply, out)

    def serve(self) -> int:
        while True:
            try:
                meta, arrays = self.receive()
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


def _rekey(tree: Any, prefix: str) -> Any:
    """The tree with every array reference ``aN`` renamed ``<prefix>aN``."""
    if isinstance(tree, dict):
        out = {k: _rekey(v, prefix) for k, v in tree.items()}
        if out.get("t") in ("array", "scalar") and isinstance(out.get("ref"), str):
            out["ref"] = prefix + out["ref"]
        return out
    if isinstance(tree, list):
        return [_rekey(v, prefix) for v in tree]
    return tree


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
        limits = config.get("limits", {})
        _limit("RLIMIT_CORE", 1)  # 0 is "unchanged" for _limit; 1 byte makes no core file
        for name in ("RLIMIT_FSIZE", "RLIMIT_NOFILE"):
            _limit(name, int(limits.get(name, 0)))
        if sys.platform.startswith("linux"):
            ctypes.CDLL(None).prctl(4, 0, 0, 0, 0)  # PR_SET_DUMPABLE 0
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
        self.sock.sendall(json.dumps(meta).encode())

    def serve(self) -> int:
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
        for pid in self.children.values():
            self.end(pid, 0.0)
        self.children.clear()

    def spawn(self, meta: dict[str, Any], fds: list[int]) -> None:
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
        self.children[meta.get("id")] = pid
        self.reply({"op": "spawned", "id": meta.get("id"), "pid": pid})

    def child(self, meta: dict[str, Any], fds: list[int]) -> int:
        """In the forked worker: its pipes, its limits, Landlock, seccomp, then serve."""
        req, resp, out = fds
        if sys.platform.startswith("linux"):  # SIGKILL when the host dies (seccomp keeps it)
            ctypes.CDLL(None).prctl(1, 9, 0, 0, 0)  # PR_SET_PDEATHSIG, SIGKILL
        if os.getppid() != self.pid:  # the host died before that: do not run at all
            return 71
        self.sock.close()
        os.dup2(out, 1)
        os.dup2(out, 2)
        os.close(out)
        limits = meta.get("limits", {})
        for name in ("RLIMIT_CPU", "RLIMIT_FSIZE", "RLIMIT_NOFILE", "RLIMIT_NPROC", "RLIMIT_AS"):
            _limit(name, int(limits.get(name, 0)))
        protections: dict[str, Any] = {"landlock": 0, "seccomp": False}
        if self.landlock is not None:  # here, not in the host: /proc/self is the worker's
            protections["landlock"] = _landlock(
                [str(p) for p in self.landlock.get("read", [])],
                [str(p) for p in self.landlock.get("write", [])],
            )
        protections["seccomp"] = _no_new_processes()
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
    config = _read_config(int(sys.argv[1]))
    sys.path[:] = [os.path.dirname(os.path.abspath(__file__)), *config["path"]]
    sys.stdin = io.StringIO("")
    host = Host(config)
    host.setup(config)
    return host.serve()


if __name__ == "__main__":
    sys.exit(main())
