"""The jail: one separate, limited process per submission, which the grader talks to in plain data.

:class:`JailHost` starts one sandbox per submission: ``python -I -S worker.py``
(:mod:`autograder.jail_worker`, copied with :mod:`autograder.boundary` into a read-only ``bin``
folder) in its own process group and session, which imports numpy, matplotlib and labkit once
and then forks a fresh worker for each notebook (and each restart), in milliseconds instead of
a second. :class:`Jail` asks the host for a worker, sends it the notebook's code cells (magics
already neutralised by :func:`autograder.notebook.code_of`), then calls the graded functions by
name. Only frames of :mod:`autograder.boundary` cross; stdout and stderr go to a pipe that is
drained, capped and never parsed; the exit code means nothing but "it died". Sharing the host
changes nothing a notebook can see: the host runs no student code, ends the previous worker
and empties the working folder before each fork, and every worker starts from the host's
pristine imports (``tests/autograder/test_jail_host.py``).

Two modes, chosen by :func:`sandbox_available`:

- **bubblewrap** (``bwrap``, Linux): new user, pid, network, IPC, UTS and cgroup namespaces, all
  capabilities dropped, an empty root with read-only binds of ``/usr``, the Python installation,
  the virtual environment and ``labkit`` (its public data included: ``labkit/data``, as in the
  student release), a size-limited ``tmpfs`` as working folder.
  ``solutions/``, ``autograder/``, the hidden tests, other students' files, the output folder and
  the network do not exist in there. The sandbox dies with the grader (``--die-with-parent``).
- **fallback** (no working ``bwrap``): the same worker, process group, limits and scrubbed
  environment, in a temporary working folder, with :mod:`solutions` and :mod:`autograder` off
  ``sys.path``, and, where the kernel has it, Landlock: files readable only beneath what the
  sandbox would bind, writable only in the working folder; from Landlock ABI 4 no TCP, from
  ABI 6 no signals to other processes (:func:`fallback_protections`). Without Landlock it can
  read and write any file the grader can. Either way it shares the host's disk (only the size
  of each file is limited) and sees its processes in ``/proc``: a :class:`JailWarning` says
  what it cannot stop, once per process. Install bubblewrap (``apt-get install bubblewrap``) to
  grade untrusted work.

In both modes the worker lowers its own rlimits before any student code runs (CPU time, address
space, processes, file size, open files) and, on x86-64 Linux, installs a seccomp filter that
refuses to create processes (threads are fine), so a fork bomb fails at its first fork, to
leave its process group, and to signal, trace or open non-unix sockets to anything but itself
(so that, in the fallback, the grader and the other students' workers are out of reach). The
grader enforces the deadlines from outside: per cell, per call and per notebook, with
``SIGKILL`` to the sandbox's process group (and, under bubblewrap, the whole pid namespace
with it); the next worker then gets a new sandbox. A notebook whose code is too large to send
(``Caps.json_bytes``) fails as a whole at once, with that reason, instead of crashing every
restart.

A call that crashes the worker (``os._exit``, a segfault, a deadline) fails alone: the next call
starts a fresh worker, which runs the cells again, skipping any cell that killed the previous
one (at most :attr:`Limits.restarts` times).

Examples
--------
>>> with Jail([(0, "def double(x):\\n    return 2 * x")]) as jail:  # doctest: +SKIP
...     jail.run().errors, jail.call("double", (21,), {}).result
([], 42)
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import platform
import select
import shutil
import signal
import socket
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from autograder import boundary
from autograder.boundary import BoundaryError, Caps
from autograder.folder_watch import MAX_ENTRIES, FolderWatch

__all__ = [
    "CallOutcome",
    "Jail",
    "JailHost",
    "JailWarning",
    "Limits",
    "NotCallable",
    "RemoteFunction",
    "RunOutcome",
    "fallback_protections",
    "jail_namespace",
    "sandbox_available",
]

REPO = Path(__file__).resolve().parents[1]
_HERE = Path(__file__).resolve().parent
_ENV_KEEP = ("LANG", "LC_ALL", "TZ")
POISON_AFTER = 2
"""Crashes or timeouts after which a function is not called again (its later calls fail)."""
STARTUP_TIMEOUT = 60.0
"""Seconds a sandbox may take to start and import the kit, on top of the first cell's limit."""


class JailWarning(UserWarning):
    """Only the fallback jail is available: student code is limited but not hidden from files."""


@dataclass(frozen=True)
class Limits:
    """Limits of one jailed notebook (times in seconds, sizes in MiB).

    Attributes
    ----------
    call_timeout : float
        Wall time of one call of a graded function.
    cell_timeout : float
        Wall time of one code cell while the notebook runs.
    notebook_timeout : float
        Wall time of one notebook: its cells plus every call, restarts included.
    memory_mb : int
        Address space of the process (``RLIMIT_AS``).
    processes : int
        ``RLIMIT_NPROC`` (enforced for a non-root grader; the seccomp filter refuses new
        processes anyway).
    file_mb : int
        Largest file the process may write (``RLIMIT_FSIZE``).
    open_files : int
        ``RLIMIT_NOFILE``.
    tmp_mb : int
        Size of the working folder: a tmpfs under bubblewrap (as is ``/dev/shm`` there); in the
        fallback a watchdog (:mod:`autograder.folder_watch`) kills the sandbox past it.
    output_kb : int
        stdout + stderr kept, KiB; the rest is drained and dropped.
    message_mb : int
        Largest frame that may cross the boundary.
    restarts : int
        Fresh workers allowed after crashes and timeouts, per notebook. Besides, a function that
        crashed or timed out twice is not called again (:data:`POISON_AFTER`), so that one
        broken function cannot use up the restarts of the others.
    """

    call_timeout: float = 30.0
    cell_timeout: float = 120.0
    notebook_timeout: float = 600.0
    memory_mb: int = 3072
    processes: int = 64
    file_mb: int = 64
    open_files: int = 256
    tmp_mb: int = 256
    output_kb: int = 64
    message_mb: int = 256
    restarts: int = 20

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ValueError(f"Limits.{f.name} must be a number > 0, found {value!r}")


@dataclass(frozen=True)
class RunOutcome:
    """What running the cells left: cell errors ``(index, exc_type, message, line)`` and names.

    ``names`` maps each public top-level name to ``(type name, callable)``.
    """

    errors: list[tuple[int, str, str, int | None]]
    names: dict[str, tuple[str, bool]]
    seconds: float


@dataclass(frozen=True)
class CallOutcome:
    """One call: its result and argument copies, or why it failed.

    Attributes
    ----------
    ok : bool
        The function returned and its result crossed the boundary.
    result, args, kwargs
        The decoded result, and (when asked) the arguments as the function left them.
    exc_type, message, where : str
        When not ok: the exception's class name (``"TimeoutError"``, ``"Crash"`` for the jail),
        a short message, and ``"cell 5, line 3"`` when known.
    kind : str
        ``""`` when ok; ``"error"`` (the function raised), ``"not_implemented"``, ``"missing"``,
        ``"boundary"`` (a result that may not cross), ``"timeout"``, ``"crash"``.
    """

    ok: bool
    result: Any = None
    args: tuple[Any, ...] = ()
    kwargs: dict[str, Any] = field(default_factory=dict)
    exc_type: str = ""
    message: str = ""
    where: str = ""
    kind: str = ""


# ----------------------------------------------------------------------------- the sandbox tool
@functools.cache
def sandbox_available() -> bool:
    """Whether ``bwrap`` exists and can create the namespaces the jail needs, here and now."""
    exe = shutil.which("bwrap")
    if exe is None or not sys.platform.startswith("linux"):
        return False
    try:
        probe = subprocess.run(
            [
                exe,
                "--ro-bind",
                "/",
                "/",
                "--unshare-all",
                "--die-with-parent",
                "--cap-drop",
                "ALL",
                "--",
                "/bin/true",
            ],
            capture_output=True,
            timeout=20,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return probe.returncode == 0


@functools.cache
def _warn_fallback() -> None:
    fences = fallback_protections()
    abi = fences["landlock"]
    if abi >= 6:
        also = (
            f"Landlock (ABI {abi}) keeps it to its folder and the kit's files, without TCP or "
            "signals to other processes; a watchdog kills it when its folder holds more than "
            "tmp_mb (checked 5 times a second, so a burst between two looks is not bounded), "
            "but it can see other processes in /proc."
        )
    elif abi >= 1:
        also = (
            f"Landlock (ABI {abi}) keeps its files to its folder and the kit's, but this kernel's "
            "Landlock cannot fence the network or signals"
            + (" (the seccomp filter does)." if fences["seccomp"] else ".")
        )
    else:
        also = "Without Landlock it can read and write every file the grader can" + (
            " (the seccomp filter still stops new processes, signals and the network)."
            if fences["seccomp"]
            else " and use the network."
        )
    warnings.warn(
        "bubblewrap (bwrap) is not available or cannot create namespaces here: student code runs "
        "in the fallback jail (separate process group, resource limits, scrubbed environment, "
        f"temporary folder, solutions off sys.path). {also} Install bubblewrap to grade "
        "untrusted submissions.",
        JailWarning,
        stacklevel=3,
    )


def _system_dirs() -> list[str]:
    """``/usr`` and the top-level library and binary folders that exist (not symlinks)."""
    out = ["/usr"]
    for top in ("/bin", "/lib", "/lib64", "/lib32", "/sbin"):
        if os.path.isdir(top) and not os.path.islink(top):
            out.append(top)
    return out


def fallback_protections() -> dict[str, Any]:
    """What the fallback jail adds to limits here: ``{"landlock": ABI or 0, "seccomp": bool}``.

    Landlock (Linux >= 5.13) fences files (read only what the sandbox would bind, write only the
    working folder), and from ABI 4 TCP, from ABI 6 signals to other processes; the seccomp
    filter (x86-64 Linux) refuses new processes, signals and ptrace aimed at other processes,
    and non-unix sockets. The worker reports what it actually applied
    (:attr:`Jail.protections`).
    """
    import importlib.util

    spec = importlib.util.spec_from_file_location("_labkit_jail_worker", _HERE / "jail_worker.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    seccomp = sys.platform.startswith("linux") and platform.machine() == "x86_64"
    return {"landlock": int(module.landlock_abi()), "seccomp": bool(seccomp)}


def _python_paths() -> list[str]:
    """The interpreter's standard library and site-packages folders, without the repository."""
    paths = [p for p in sys.path if p and os.path.isdir(p)]
    names = {"stdlib", "platstdlib", "purelib", "platlib"}
    keep = [sysconfig.get_paths()[n] for n in sorted(names)]
    dynload = [p for p in paths if p.endswith("lib-dynload")]
    zipped = [p for p in sys.path if p.endswith(".zip")]
    out: list[str] = []
    for p in [*zipped, *keep, *dynload]:
        if p not in out and Path(p).resolve() != REPO:
            out.append(p)
    return out


def _package_dir(name: str) -> Path | None:
    import importlib.util

    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations))).resolve()


@functools.cache
def _mpl_template() -> str | None:
    """A folder with matplotlib's font cache, copied into each jail (saves seconds per start)."""
    try:
        import matplotlib

        cache = Path(matplotlib.get_cachedir())
        found = sorted(cache.glob("fontlist-*.json"))
    except Exception:
        return None
    if not found:
        return None
    folder = Path(tempfile.mkdtemp(prefix="labkit-mpl-"))
    for f in found:
        shutil.copy2(f, folder / f.name)
    folder.chmod(0o755)
    return str(folder)


# ----------------------------------------------------------------------------- the host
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
MAX_FAILED_STARTS = 2
"""Sandbox starts that may fail (time out or crash) per notebook before it stops trying."""
HOST_REPLY_TIMEOUT = 10.0
"""Seconds the host may take to answer a request (it only forks and reaps); then it is killed."""


class JailHost:
    """The sandbox of one submission: one process that imports the kit once and forks workers.

    Starting a sandbox costs a new interpreter and its imports (numpy, matplotlib, labkit:
    about a second on the course machine); a notebook graded in its own sandbox pays that
    every time, and again at every restart after a crash. A host runs
    :class:`autograder.jail_worker.Host` in one sandbox (bubblewrap or the fallback, as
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
            _warn_fallback()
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
            self._root = Path(tempfile.mkdtemp(prefix="labkit-jail-"))
            bindir = self._root / "bin"
            bindir.mkdir()
            shutil.copy2(_HERE / "jail_worker.py", bindir / "worker.py")
            shutil.copy2(_HERE / "boundary.py", bindir / "boundary.py")
            for p in (self._root, bindir, *bindir.iterdir()):
                p.chmod(0o755 if p.is_dir() else 0o644)
        (self._root / "work").mkdir(exist_ok=True)  # the host empties it before each worker
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        out_r, out_w = os.pipe()
        argv, env, config, args_fd = self._command(theirs.fileno())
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
        threading.Thread(target=_drain, args=(out_r, self._log, 16 * 1024), daemon=True).start()

    def _command(
        self, ctrl_fd: int
    ) -> tuple[list[str], dict[str, str], dict[str, Any], int | None]:
        """argv, environment and configuration of the sandbox's host, and bwrap's args fd.

        Nothing of the grader's paths is on a command line inside the sandbox (every process
        there can read ``/proc/<pid>/cmdline``): the host's configuration goes over its control
        socket, and bubblewrap reads its options from a pipe (``--args FD``), so the sandbox's
        pid 1 and its host both show only ``[bwrap --args N] python -I -S worker.py N`` (the
        interpreter's path, which the sandbox sees anyway).
        """
        assert self._root is not None
        lim = self.limits
        labkit_dir = _package_dir("labkit")
        if labkit_dir is None:
            raise RuntimeError("labkit is not importable: the jail needs it")
        python = os.path.abspath(sys.executable)
        paths = _python_paths()
        if self.sandbox:
            bindir, workdir, home = "/jail/bin", "/jail/work", "/jail/work"
        else:
            bindir, workdir = str(self._root / "bin"), str(self._root / "work")
            home = workdir
            # labkit's parent may hold solutions and autograder: give labkit its own folder.
            lib = self._root / "lib"
            lib.mkdir(exist_ok=True)
            if not (lib / "labkit").exists():
                (lib / "labkit").symlink_to(labkit_dir, target_is_directory=True)
        labkit_parent = str(labkit_dir.parent) if self.sandbox else str(self._root / "lib")
        config = {
            "host": {
                "ctrl_fd": ctrl_fd,
                "preload": list(PRELOAD),
                "scratch": ["/tmp", "/dev/shm"] if self.sandbox else [],
            },
            "workdir": workdir,
            "path": [labkit_parent, *(p for p in paths if Path(p).resolve() != labkit_dir.parent)],
            "mpl_template": "/jail/mpl" if self.sandbox else _mpl_template(),
            "limits": {
                "RLIMIT_FSIZE": int(lim.file_mb * 2**20),
                "RLIMIT_NOFILE": int(lim.open_files),
            },
        }
        env = {k: os.environ[k] for k in _ENV_KEEP if k in os.environ}
        env.update(
            PATH="/usr/bin:/bin",
            HOME=home,
            TMPDIR=workdir,
            MPLBACKEND="Agg",
            MPLCONFIGDIR=f"{workdir}/.matplotlib",
            PYTHONHASHSEED="0",
            PYTHONDONTWRITEBYTECODE="1",
            OPENBLAS_NUM_THREADS="1",
            OMP_NUM_THREADS="1",
            MKL_NUM_THREADS="1",
            NUMEXPR_NUM_THREADS="1",
            JUPYTER_PLATFORM_DIRS="1",
        )
        if not self.sandbox:
            config["landlock"] = self._landlock_paths(labkit_dir, paths)
        worker = [python, "-I", "-S", f"{bindir}/worker.py", str(ctrl_fd)]
        if not self.sandbox:
            return worker, env, config, None
        bwrap, *options = self._bwrap(labkit_dir, paths, env)
        args_fd = _args_pipe(options)  # bwrap takes only options from it: the command follows
        return [bwrap, "--args", str(args_fd), *worker], env, config, args_fd

    def _landlock_paths(self, labkit_dir: Path, paths: list[str]) -> dict[str, list[str]]:
        """What the fallback worker may read (the sandbox's binds) and write (its folder)."""
        assert self._root is not None
        read = [str(p) for p in _system_dirs()]
        read += [str(Path(sys.base_prefix).resolve()), str(Path(sys.prefix).resolve()), *paths]
        read += [str(labkit_dir), str(Path(sys.executable).parent)]
        read += [str(self._root / "bin"), str(self._root / "lib")]
        template = _mpl_template()
        if template:
            read.append(template)
        read += ["/proc/self", "/dev/urandom", "/dev/random", "/etc/ld.so.cache", "/etc/localtime"]
        write = [str(self._root / "work"), "/dev/null", "/dev/zero"]
        return {"read": list(dict.fromkeys(read)), "write": write}

    def _bwrap(self, labkit_dir: Path, paths: list[str], env: dict[str, str]) -> list[str]:
        """The bubblewrap command line; ``env`` is set inside (``--clearenv`` first)."""
        assert self._root is not None
        args = ["bwrap", "--unshare-all", "--die-with-parent", "--new-session"]
        args += ["--cap-drop", "ALL", "--hostname", "jail", "--clearenv"]
        # /tmp first: the binds below may live under /tmp (a clone in /tmp, a temporary venv),
        # and a later tmpfs on /tmp would hide them.
        args += ["--size", str(16 * 2**20), "--tmpfs", "/tmp"]
        binds: list[str] = ["/usr"]
        for top in ("/bin", "/lib", "/lib64", "/lib32", "/sbin"):
            if os.path.islink(top):
                args += ["--symlink", os.readlink(top), top]
            elif os.path.isdir(top):
                binds.append(top)
        prefix = Path(sys.base_prefix).resolve()
        venv = Path(sys.prefix).resolve()
        binds += [str(prefix), str(venv), *paths, str(labkit_dir)]
        exe = Path(sys.executable)
        binds.append(str(exe.parent))
        seen: set[str] = set()
        for b in binds:
            if b in seen or not os.path.exists(b):
                continue
            seen.add(b)
            args += ["--ro-bind", b, b]
        # Hide the instructors' packages wherever they are installed (a site-packages copy).
        for name in ("solutions", "autograder"):
            where = _package_dir(name)
            if where is not None and any(
                where == Path(b).resolve() or Path(b).resolve() in where.parents for b in seen
            ):
                args += ["--tmpfs", str(where)]
        args += ["--proc", "/proc", "--dev", "/dev"]
        # /dev/shm of the same size as the working folder (not half the RAM, as the /dev tmpfs
        # would give it), emptied with it between workers; /dev itself read-only
        args += ["--size", str(int(self.limits.tmp_mb * 2**20)), "--tmpfs", "/dev/shm"]
        args += ["--remount-ro", "/dev"]
        args += ["--size", str(int(self.limits.tmp_mb * 2**20)), "--tmpfs", "/jail/work"]
        args += ["--ro-bind", str(self._root / "bin"), "/jail/bin"]
        template = _mpl_template()
        if template:
            args += ["--ro-bind", template, "/jail/mpl"]
        args += ["--chdir", "/jail/work"]
        for k, v in env.items():
            args += ["--setenv", k, v]
        return [*args, "--"]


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


def _drain(fd: int, kept: bytearray, cap: int, dropped: list[int] | None = None) -> None:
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


def _args_pipe(args: list[str]) -> int:
    """A pipe's read end holding ``args`` NUL-separated, for ``bwrap --args FD``."""
    data = b"".join(os.fsencode(a) + b"\0" for a in args)
    r, w = os.pipe()
    try:
        if len(data) > 60_000:  # a pipe holds 64 KiB: never block the grader on it
            raise RuntimeError(f"bubblewrap's arguments are too long ({len(data)} bytes)")
        os.write(w, data)
    except BaseException:
        os.close(r)
        raise
    finally:
        os.close(w)
    return r


# ----------------------------------------------------------------------------- the jail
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
        self.poisoned: dict[str, tuple[str, str]] = {}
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
            target=_drain, args=(out_r, self._output, cap, self._dropped), daemon=True
        ).start()

    def _alive(self) -> bool:
        """Whether the worker can take a call: started, and its reply pipe neither at its end
        nor holding bytes nobody asked for (a dead worker's pipe reads as ready)."""
        if self._worker is None or self._resp is None:
            return False
        return not select.select([self._resp], [], [], 0)[0]

    def _kill(self, *, sandbox: bool = False) -> None:
        """End the worker: through the host, or (``sandbox``: a deadline passed) by killing
        the whole sandbox from outside."""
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
        """Write a frame to the request pipe (non-blocking: a stopped worker that reads
        nothing makes this a timeout, never a hang)."""
        data = boundary.pack_frame(meta, arrays, caps=self.caps)
        view = memoryview(data)
        while view:
            try:
                n = os.write(self._req, view)
            except BlockingIOError:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([], [self._req], [], left)[1]:
                    raise TimeoutError from None
                continue
            view = view[n:]

    def _read_into(self, view: memoryview, deadline: float) -> None:
        """Fill ``view`` from the reply pipe (no copies: a frame may be 256 MiB)."""
        got, n = 0, len(view)
        while got < n:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            ready, _, _ = select.select([self._resp], [], [], left)
            if not ready:
                raise TimeoutError
            k = os.readv(self._resp, [view[got : got + min(n - got, 1 << 20)]])
            if not k:
                raise EOFError
            got += k

    def _receive(self, deadline: float) -> tuple[dict[str, Any], dict[str, Any]]:
        head = bytearray(boundary.HEADER_BYTES)
        self._read_into(memoryview(head), deadline)
        n_json, n_data = boundary.frame_lengths(bytes(head), caps=self.caps)
        frame = bytearray(boundary.HEADER_BYTES + n_json + n_data)
        frame[: boundary.HEADER_BYTES] = head
        self._read_into(memoryview(frame)[boundary.HEADER_BYTES :], deadline)
        return boundary.unpack_frame(frame, caps=self.caps)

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
        try:  # a new sandbox imports numpy, matplotlib and labkit first: not the notebook's time
            self._start(time.monotonic() + self.limits.cell_timeout + STARTUP_TIMEOUT)
        except TimeoutError:
            self._failed_starts += 1
            self.timeouts += 1
            limit = self.limits.cell_timeout + STARTUP_TIMEOUT
            self._skip(None, "TimeoutError", f"the sandbox did not start within {limit:g} s")
            self._kill(sandbox=True)
            return [], {}, False
        except (EOFError, OSError) as exc:
            self._failed_starts += 1
            self.crashes += 1
            self._skip(None, "Crash", f"the sandbox could not be started ({exc})")
            self._kill(sandbox=True)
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
                listed = meta.get("errors")
                errors = [_cell_error(e) for e in listed] if isinstance(listed, list) else []
                names = _names(meta.get("names", []))
                got = meta.get("protections")
                if isinstance(got, dict):
                    self.protections = {
                        "landlock": got.get("landlock") if type(got.get("landlock")) is int else 0,
                        "seccomp": got.get("seccomp") is True,
                    }
                return errors, names, True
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
        run = self.run()
        if name in self.poisoned:
            kind, message = self.poisoned[name]
            return CallOutcome(False, exc_type=kind.title(), kind=kind, message=message)
        if self.budget <= 0:
            return CallOutcome(
                False,
                exc_type="TimeoutError",
                kind="timeout",
                message=f"{self._budget_name()} time limit was used up before this call",
            )
        if not self._alive():
            self._kill()
            if self.restarts >= self.limits.restarts:
                return CallOutcome(
                    False,
                    exc_type="Crash",
                    kind="crash",
                    message="the notebook's process crashed too often",
                )
            self.restarts += 1
            self._run = None
            self.run()
            if self._worker is None:
                return CallOutcome(
                    False,
                    exc_type="Crash",
                    kind="crash",
                    message="the notebook's process could not be restarted",
                )
        del run
        try:
            a_tree, a_arrays = boundary.encode(tuple(args), caps=self.caps)
            k_tree, k_arrays = boundary.encode(dict(kwargs), caps=self.caps)
        except BoundaryError as exc:
            raise TypeError(f"the grader cannot send these arguments to the jail: {exc}") from None
        arrays = {
            **{f"x{k}": v for k, v in a_arrays.items()},
            **{f"k{k}": v for k, v in k_arrays.items()},
        }
        self._next_id += 1
        cid = self._next_id
        meta = {
            "op": "call",
            "id": cid,
            "name": str(name),
            "return_args": bool(return_args),
            "args": _rekey(a_tree, "x"),
            "kwargs": _rekey(k_tree, "k"),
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
            return self._failed(name, "timeout", "TimeoutError", message)
        except (EOFError, OSError, BoundaryError) as exc:
            self.crashes += 1
            why = self._died() if not isinstance(exc, BoundaryError) else str(exc)
            self._kill()
            message = f"{name} ended the notebook's process ({why})"
            return self._failed(name, "crash", "Crash", message)
        finally:
            self.spent += time.monotonic() - start
        return _outcome(name, reply, got, self.caps)

    def _failed(self, name: str, kind: str, exc_type: str, message: str) -> CallOutcome:
        """A crashed or timed-out call; a function that does it twice is not called again."""
        self._strikes[name] = self._strikes.get(name, 0) + 1
        if self._strikes[name] >= POISON_AFTER:
            self.poisoned[name] = (kind, f"{message} (twice: not called again)")
        return CallOutcome(False, exc_type=exc_type, kind=kind, message=message)


def _outcome(name: str, reply: dict[str, Any], arrays: dict[str, Any], caps: Caps) -> CallOutcome:
    def text(key: str) -> str:
        value = reply.get(key, "")
        return value[:300] if isinstance(value, str) else ""

    if reply.get("ok") is not True:
        kind = "error"
        if reply.get("not_implemented") is True:
            kind = "not_implemented"
        elif reply.get("missing") is True:
            kind = "missing"
        elif reply.get("boundary") is True:
            kind = "boundary"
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
            kind="boundary",
            message=f"{name} returned something that cannot be graded: {exc}",
        )
    return CallOutcome(True, result=result, args=args, kwargs=kwargs)


def _rekey(tree: Any, prefix: str) -> Any:
    if isinstance(tree, dict):
        out = {k: _rekey(v, prefix) for k, v in tree.items()}
        if out.get("t") in ("array", "scalar") and isinstance(out.get("ref"), str):
            out["ref"] = prefix + out["ref"]
        return out
    if isinstance(tree, list):
        return [_rekey(v, prefix) for v in tree]
    return tree


def _cell_error(e: Any) -> tuple[int, str, str, int | None]:
    if not (isinstance(e, list) and len(e) == 4):
        return (-1, "Error", "a malformed cell error", None)
    index, exc_type, message, line = e
    return (
        int(index) if type(index) is int else -1,
        str(exc_type)[:100],
        str(message)[:500],
        line if type(line) is int else None,
    )


def _names(items: Any) -> dict[str, tuple[str, bool]]:
    out: dict[str, tuple[str, bool]] = {}
    for item in items if isinstance(items, list) else []:
        if isinstance(item, list) and len(item) == 3 and isinstance(item[0], str):
            out[item[0][:200]] = (str(item[1])[:100], item[2] is True)
    return out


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


# ----------------------------------------------------------------------------- the namespace
class RemoteFunction:
    """A function of the jailed namespace, as the trusted side sees it: calls cross the boundary.

    :class:`autograder.plugin.StudentFunction` recognises it by :meth:`remote_call`.
    """

    def __init__(self, jail: Jail, name: str) -> None:
        self._jail, self.__name__ = jail, name

    def remote_call(
        self, args: tuple[Any, ...], kwargs: dict[str, Any], *, return_args: bool = False
    ) -> CallOutcome:
        """Call it in the jail; the :class:`CallOutcome`."""
        return self._jail.call(self.__name__, args, kwargs, return_args=return_args)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        out = self.remote_call(args, kwargs)
        if not out.ok:
            raise RuntimeError(f"{self.__name__} failed in the jail: {out.exc_type}: {out.message}")
        return out.result

    def __repr__(self) -> str:
        return f"<jailed function {self.__name__}>"


class NotCallable:
    """A non-callable name of the jailed namespace (only its type name crosses)."""

    def __init__(self, type_name: str) -> None:
        self.labkit_type_name = type_name


def jail_namespace(jail: Jail) -> dict[str, Any]:
    """The namespace the hidden tests see: :class:`RemoteFunction` per callable name."""
    return {
        name: RemoteFunction(jail, name) if is_callable else NotCallable(type_name)
        for name, (type_name, is_callable) in jail.run().names.items()
    }
