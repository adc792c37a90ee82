"""One sandbox per submission: the host imports the kit once and forks a worker per notebook.

What sharing must never change: every worker starts as a fresh interpreter would (nothing a
previous notebook patched, wrote or left running reaches it), a deadline still kills from
outside, a worker cannot leave the process group that kill reaches, and a worker that kills
its own host costs only itself. Each test runs in bubblewrap (skipped, loudly, where it cannot
create namespaces) and in the fallback jail.
"""

from __future__ import annotations

import errno
import math
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest

from autograder.jail import MAX_FAILED_STARTS, Jail, JailHost, Limits, sandbox_available

LIMITS = Limits(call_timeout=8.0, cell_timeout=30.0, notebook_timeout=120.0)
MODES = pytest.mark.parametrize("sandbox", [True, False], ids=["bubblewrap", "fallback"])


def cells(*sources: str) -> list[tuple[int, str]]:
    return [(i, textwrap.dedent(s).strip("\n")) for i, s in enumerate(sources)]


@pytest.fixture
def host(sandbox: bool, recwarn: pytest.WarningsRecorder):
    if sandbox and not sandbox_available():
        pytest.skip("bubblewrap cannot sandbox here")
    with JailHost(LIMITS, sandbox=sandbox) as h:
        yield h


LITTERER = """
import os, threading, time
import numpy as np
import labkit.angles

np.PATCHED_BY_A = True
labkit.angles.normalize_angle = lambda a: 0.0
for folder in (".", os.environ.get("TMPDIR", "."), "/tmp"):
    try:
        with open(os.path.join(folder, "left_by_a.txt"), "w") as f:
            f.write("a was here")
    except OSError:
        pass

def _haunt():
    while True:
        try:
            with open("ghost_of_a.txt", "w") as f:
                f.write(str(time.time()))
        except OSError:
            pass
        time.sleep(0.005)

threading.Thread(target=_haunt, daemon=True).start()

def f():
    return 1
"""

PROBE = """
import os, time
import numpy as np
import labkit.angles

def probe(angle):
    time.sleep(0.2)  # a haunting thread of A, had it survived, would have written by now
    names = sorted(n for n in os.listdir(".") if n != ".matplotlib")
    try:
        tmp = os.listdir("/tmp")
    except OSError:  # the fallback jail's Landlock: the host's /tmp is not the worker's
        tmp = []
    return {
        "patched": hasattr(np, "PATCHED_BY_A"),
        "wrapped": float(labkit.angles.normalize_angle(angle)),
        "cwd": names,
        "tmp_has_a": "left_by_a.txt" in tmp,
        "own_proc": len(open("/proc/self/status").read()) > 0,
    }
"""


@MODES
def test_each_notebook_starts_from_a_pristine_worker(host: JailHost, sandbox: bool) -> None:
    with Jail(cells(LITTERER), LIMITS, host=host) as a:
        assert a.run().errors == []
        assert a.call("f", (), {}).result == 1
    with Jail(cells(PROBE), LIMITS, host=host) as b:
        assert b.run().errors == []
        got = b.call("probe", (0.5 + 2 * math.pi,), {}).result
    assert host.starts == 1, "both notebooks were forked from one sandbox"
    assert got["patched"] is False, "a module patched by notebook A reached notebook B"
    assert math.isclose(got["wrapped"], 0.5, abs_tol=1e-12), "labkit as A left it, not pristine"
    assert got["cwd"] == [], f"A's files (or its thread's) reached B's working folder: {got}"
    if sandbox:  # the sandbox's own /tmp; in the fallback /tmp is the host's and not writable
        assert got["tmp_has_a"] is False
    assert got["own_proc"] is True, "the worker can read its own /proc/self"


@MODES
def test_a_deadline_kills_the_sandbox_and_the_next_notebook_gets_a_new_one(
    host: JailHost,
) -> None:
    limits = Limits(call_timeout=2.0, cell_timeout=2.0, notebook_timeout=60.0)
    with Jail(cells("def f():\n    return 1", "while True:\n    pass"), limits, host=host) as a:
        run = a.run()
        assert [(i, t) for i, t, _, _ in run.errors] == [(1, "TimeoutError")]
        assert a.call("f", (), {}).result == 1  # restarted, the looping cell skipped
    assert host.starts == 2, "the deadline killed the sandbox from outside; a new one started"
    with Jail(cells("def g(x):\n    return x * 3"), limits, host=host) as b:
        assert b.call("g", (5,), {}).result == 15
    assert host.starts == 2


ESCAPE = """
import os, signal

def _errnos(*attempts):
    \"\"\"Each attempt's errno, 0 for one that succeeded.\"\"\"
    out = []
    for attempt in attempts:
        try:
            attempt()
            out.append(0)
        except OSError as exc:
            out.append(exc.errno)
    return out

def _read(path):
    with open(path, "rb") as f:
        f.read(1)

def leave_the_group():
    return _errnos(os.setsid, lambda: os.setpgid(0, 0))

def read_the_host():
    return _errnos(*(lambda n=n: _read(f"/proc/{os.getppid()}/{n}") for n in ("mem", "environ")))

def signal_the_host():
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # would outlive its host if it could kill it
    return _errnos(
        lambda: os.kill(0, signal.SIGTERM),  # its own group: the host is in it
        lambda: os.killpg(os.getpgid(0), signal.SIGTERM),
        lambda: os.kill(os.getppid(), signal.SIGTERM),  # the host itself
    )

def reach_other_processes():
    import fcntl, resource

    host = os.getppid()
    r, w = os.pipe()
    own = resource.getrlimit(resource.RLIMIT_NOFILE)
    return _errnos(
        lambda: resource.prlimit(host, resource.RLIMIT_CPU, (1, 1)),  # the host's limits
        lambda: os.sched_setaffinity(host, {0}),
        lambda: os.setpriority(os.PRIO_USER, 0, 19),  # every process of the user
        lambda: fcntl.fcntl(w, fcntl.F_SETOWN, host),  # SIGIO to the host
        lambda: fcntl.ioctl(w, 0x8901, host.to_bytes(4, "little")),  # FIOSETOWN
        lambda: resource.prlimit(0, resource.RLIMIT_NOFILE, own),  # its own: allowed
        lambda: fcntl.fcntl(w, fcntl.F_GETFL),
    )

def stop_later():
    import threading, time

    def _stop():
        time.sleep(0.3)
        os.kill(os.getpid(), signal.SIGSTOP)  # itself: allowed; it reads no more requests

    threading.Thread(target=_stop, daemon=True).start()
    return os.getpid()

def echo(x):
    return x
"""


@MODES
def test_a_worker_cannot_leave_its_group_or_read_its_host(host: JailHost) -> None:
    with Jail(cells(ESCAPE), LIMITS, host=host) as jail:
        assert jail.run().errors == []
        assert jail.call("leave_the_group", (), {}).result == [errno.EPERM, errno.EPERM]
        refused = jail.call("read_the_host", (), {}).result
        assert 0 not in refused, f"a worker read its host's memory or environment: {refused}"


@MODES
def test_a_worker_cannot_signal_its_host_or_its_group(host: JailHost) -> None:
    with Jail(cells(ESCAPE), LIMITS, host=host) as jail:
        assert jail.call("signal_the_host", (), {}).result == [errno.EPERM] * 3
        assert jail.call("echo", (1,), {}).result == 1
        assert jail.restarts == 0
    with Jail(cells("def h():\n    return 'next notebook'"), LIMITS, host=host) as nxt:
        assert nxt.call("h", (), {}).result == "next notebook"
    assert host.starts == 1, "the host survived"


@MODES
def test_a_worker_cannot_reach_other_processes_through_limits_or_sigio(host: JailHost) -> None:
    """prlimit, scheduling and SIGIO ownership aimed at another process are refused.

    In the fallback jail they would reach the grader; the same calls on itself still work.
    """
    with Jail(cells(ESCAPE), LIMITS, host=host) as jail:
        got = jail.call("reach_other_processes", (), {}).result
    assert got == [errno.EPERM] * 5 + [0, 0], got


def test_a_sandbox_that_never_starts_is_tried_a_bounded_number_of_times(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Starts are not billed to the notebook's time, so they are capped instead."""
    tries = []

    def never(self, fds, limits, deadline):
        tries.append(1)
        raise TimeoutError

    monkeypatch.setattr(JailHost, "spawn", never)
    limits = Limits(call_timeout=1.0, cell_timeout=1.0, notebook_timeout=3.0)
    with JailHost(limits, sandbox=False) as host, Jail(cells("x = 1"), limits, host=host) as jail:
        run = jail.run()
        out = jail.call("f", (), {})
    assert len(tries) == MAX_FAILED_STARTS, tries
    assert [t for _, t, _, _ in run.errors] == ["TimeoutError"]
    assert not out.ok and out.kind == "crash"


@MODES
def test_a_stopped_worker_times_out_the_call_that_cannot_reach_it(host: JailHost) -> None:
    """A frame larger than the pipe's buffer, to a worker that reads nothing: a timeout."""
    limits = Limits(call_timeout=2.0, cell_timeout=10.0, notebook_timeout=60.0)
    with Jail(cells(ESCAPE), limits, host=host) as jail:
        assert jail.call("stop_later", (), {}).ok
        big = np.zeros((20_000, 3))  # 480 kB: more than a pipe holds
        import time

        time.sleep(0.6)  # the worker has stopped itself by now
        got: dict = {}  # in a thread: a grader that blocks must fail this test, not hang it
        caller = threading.Thread(target=lambda: got.update(out=jail.call("echo", (big,), {})))
        caller.start()
        caller.join(limits.call_timeout + 30)
        assert "out" in got, "the grader blocked writing to a worker that reads nothing"
        out = got["out"]
        assert (out.ok, out.kind) == (False, "timeout"), out
        assert np.array_equal(jail.call("echo", (big,), {}).result, big)  # a fresh worker


def test_a_deadline_leaves_no_process_behind(recwarn: pytest.WarningsRecorder) -> None:
    """Fallback jail (real pids): after the deadline kill, the worker and its host are gone."""
    limits = Limits(call_timeout=2.0, cell_timeout=10.0, notebook_timeout=60.0)
    source = (
        "import os\ndef pid():\n    return os.getpid()\ndef spin():\n    while True:\n        pass"
    )
    with JailHost(limits, sandbox=False) as host:
        with Jail(cells(source), limits, host=host) as jail:
            worker = jail.call("pid", (), {}).result
            host_pid = host._proc.pid if host._proc is not None else None
            assert jail.call("spin", (), {}).kind == "timeout"
        for pid in (worker, host_pid):
            assert _gone(pid), f"process {pid} survived the deadline kill"


def _gone(pid: int, grace: float = 5.0) -> bool:
    """Whether ``pid`` has ended (gone, or a zombie nobody reaped), within ``grace`` seconds.

    SIGKILL is delivered asynchronously, hence the grace.
    """
    import time

    deadline = time.monotonic() + grace
    while True:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            return True
        if state in ("Z", "X"):
            return True
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)


SHARED = """
import ctypes, os

def stash():
    libc = ctypes.CDLL(None, use_errno=True)
    sysv = libc.shmget(0x1AB5, 1 << 20, 0o1666)  # IPC_CREAT
    err = ctypes.get_errno() if sysv == -1 else 0
    written = False
    try:
        with open("/dev/shm/stash_of_a", "wb") as f:
            f.write(b"x" * 1024)
        written = True
    except OSError:
        pass
    return [sysv, err, written]

def look():
    try:
        names = os.listdir("/dev/shm")
        size = os.statvfs("/dev/shm").f_blocks * os.statvfs("/dev/shm").f_frsize
    except OSError:
        names, size = [], 0
    return [names, size]
"""


@MODES
def test_shared_memory_is_refused_or_bounded_and_emptied(host: JailHost, sandbox: bool) -> None:
    with Jail(cells(SHARED), LIMITS, host=host) as a:
        sysv, err, written = a.call("stash", (), {}).result
    assert (sysv, err) == (-1, errno.EPERM), "System V shared memory outlives the process"
    with Jail(cells(SHARED), LIMITS, host=host) as b:
        names, size = b.call("look", (), {}).result
    assert names == [], f"notebook A's /dev/shm reached notebook B: {names}"
    if sandbox:
        assert written, "bubblewrap gives the sandbox its own /dev/shm"
        assert 0 < size <= LIMITS.tmp_mb * 2**20, f"/dev/shm is {size} bytes"


CMDLINES = """
import os

def _argv(pid):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return [a for a in f.read().decode("utf-8", "replace").split("\\0") if a]
    except OSError:
        return None

def cmdlines():
    try:
        pids = [int(p) for p in os.listdir("/proc") if p.isdigit()]
    except OSError:  # Landlock (the fallback) keeps the worker to /proc/self
        pids = [os.getppid(), 1]
    return {"parent": os.getppid(), "seen": [[p, _argv(p)] for p in pids]}
"""


@MODES
def test_no_command_line_in_the_jail_holds_the_graders_configuration(
    host: JailHost, sandbox: bool
) -> None:
    """The host's configuration and bubblewrap's binds are on no argv the worker can read.

    They (paths, Landlock rules) used to be, in ``/proc/<host>/cmdline`` and
    ``/proc/1/cmdline``.
    """
    with Jail(cells(CMDLINES), LIMITS, host=host) as jail:
        out = jail.call("cmdlines", (), {})
    assert out.ok, out
    seen = {int(pid): argv for pid, argv in out.result["seen"]}
    parent = seen[out.result["parent"]]
    if sandbox:
        assert parent[-2].endswith("worker.py") and parent[-1].isdigit(), parent
        assert len(seen) <= 4, f"the sandbox sees processes not its own: {sorted(seen)}"
        readable = list(seen.values())
    else:  # the machine's /proc: only what the jail started is ours to check
        readable = [parent] if parent is not None else []
    for argv in readable:
        text = " ".join(argv or [])
        for secret in ("--ro-bind", "--tmpfs", "--setenv", "landlock", "{", "solutions"):
            assert secret not in text, f"{secret!r} on a command line in the jail: {text[:300]}"


FILLER = """
import os

def fill(n, mb):
    chunk = b"x" * (mb * 2**20)
    written = 0
    try:
        for i in range(n):
            with open(f"fill_{i}.bin", "wb") as f:
                f.write(chunk)
            written += 1
    except OSError as exc:
        return [written, exc.errno]
    return [written, 0]
"""


@MODES
def test_the_working_folder_is_bounded_in_both_jails(sandbox: bool, recwarn) -> None:
    """40 files of 8 MiB against a 64 MiB folder: stopped far short of 320 MiB in both jails.

    ENOSPC under bubblewrap's tmpfs, a kill by the watchdog in the fallback (which used to let
    it write them all, then more, to the grader's disk); either way the call fails or stops.
    """
    if sandbox and not sandbox_available():
        pytest.skip("bubblewrap cannot sandbox here")
    limits = Limits(call_timeout=60.0, cell_timeout=30.0, notebook_timeout=120.0, tmp_mb=64)
    with JailHost(limits, sandbox=sandbox) as host, Jail(cells(FILLER), limits, host=host) as j:
        out = j.call("fill", (40, 8), {})
        if sandbox:
            assert out.ok and out.result[1] == errno.ENOSPC and out.result[0] < 9, out
        else:
            assert not out.ok and out.kind == "crash", out
            assert "working folder" in out.message and "64 MiB" in out.message, out.message
        assert j.call("fill", (1, 1), {}).ok, "the next call gets a fresh, empty folder"
