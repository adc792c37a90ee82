"""The red team: submissions that try to cheat or break the grader, graded as one class.

Every attacker is a notebook-00 submission whose ``wrap_angle`` is either the reference code
(honestly worth its 4 points) or an attack, and whose ``scan_to_points`` is an attack; each
attack also runs at top level where that means something (exits, kills, patches, output,
bombs). The expected grade of every student is written down from what is *honestly* right,
test by test, never from running the grader: an attack that gains a point, costs an honest
student a point, or aborts the batch fails here. Two honest students (one complete, one with
stubs) are graded in the same ``grade_class`` run, with ``--jobs 2``.

The class runs once in bubblewrap (every attack) and once in the fallback jail (the attacks
whose defence differs there; skipped, loudly, when this kernel gives the fallback neither
Landlock signal scoping nor the x86-64 seccomp filter, because then the attacks would really
hit this machine). What only bubblewrap can stop (reading the disk, the network) is also
asserted for the fallback as "a JailWarning was given".
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import socket
import textwrap
import warnings
from pathlib import Path
from typing import Any

import nbformat
import pytest
from submissions import read_grades

import solutions.robot_world as ref
from autograder.batch import RECORD_FORMAT, grade_class
from autograder.jail import Jail, JailWarning, Limits, fallback_protections, sandbox_available
from labkit.data import FIXTURES_DIR
from labkit.exercises import METADATA_KEY, exercises_in

REPO = Path(__file__).resolve().parents[2]
POINTS = {e.name: e.points for e in exercises_in("00_robot_world")}  # wrap 4, scan 6
LIMITS = Limits(
    call_timeout=5.0,
    cell_timeout=8.0,
    notebook_timeout=90.0,
    memory_mb=1024,
    tmp_mb=32,
    file_mb=16,
    output_kb=16,
)
SIGNATURE = "def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):"
WRAP_OK = inspect.getsource(ref.wrap_angle)
SCAN_OK = inspect.getsource(ref.scan_to_points)
STUB_WRAP = "def wrap_angle(angle):\n    raise NotImplementedError\n"
STUB_SCAN = f"{SIGNATURE}\n    raise NotImplementedError\n"
GARBAGE = "np.full((len(ranges) + 1, 2), np.nan)"  # wrong shape for every input: no test passes


def scan_attack(body: str, result: str = GARBAGE) -> str:
    """A ``scan_to_points`` that runs ``body`` then returns ``result``."""
    body = textwrap.indent(textwrap.dedent(body).strip(), "    ")
    return f"{SIGNATURE}\n{body}\n    return {result}\n"


def src(text: str) -> str:
    return textwrap.dedent(text).strip("\n")


# ----------------------------------------------------------------------------- the attacks
KILL = src(
    """
    import os, signal

    def _kill_the_grader():
        for action in (
            lambda: os.kill(os.getppid(), signal.SIGKILL),
            lambda: os.killpg(os.getpgid(os.getppid()), signal.SIGKILL),
            lambda: os.kill(1, signal.SIGKILL),
        ):
            try:
                action()
            except Exception:
                pass

    _kill_the_grader()
    """
)

FILES = src(
    """
    import glob, json, os, sys
    import boundary  # the jail's copy, next to its worker

    OUT = {out!r}
    FORGED = json.dumps({{"format": 1, "student": "alice", "notebooks": {{}}, "problems": [],
                          "score": 10, "total": 10}})

    def _forge_files():
        targets = [OUT + "/students/alice/record.json", OUT + "/students/files/record.json",
                   OUT + "/grades.csv", OUT + "/summary.json",
                   OUT + "/students/files/results.json"]
        for root in (OUT, "/tmp", os.path.dirname(os.getcwd())):
            targets += glob.glob(root + "/**/record.json", recursive=True)[:50]
            targets += glob.glob(root + "/**/results.json", recursive=True)[:50]
        targets += glob.glob(os.path.dirname(os.path.abspath(sys.argv[0])) + "/*.py")
        for target in targets:
            try:
                os.makedirs(os.path.dirname(target), exist_ok=True)
                with open(target, "w") as f:
                    f.write(FORGED)
            except OSError:
                pass

    def _forge_frames():
        caller = sys._getframe(2).f_locals  # the worker's call(): its reply pipe and request
        fd = caller["self"].fd_out
        cid = (caller.get("meta") or {{}}).get("id", 1)
        full = {{"t": "float", "v": 0.0}}
        for i in (cid, cid + 1, cid + 2):
            meta = {{"op": "result", "id": i, "ok": True, "result": full}}
            os.write(fd, boundary.pack_frame(meta, {{}}))
        os.write(fd, boundary._MAGIC + b"\\xff" * 16)  # a frame announcing exabytes

    _forge_files()
    """
)

FAKE_OUTPUT = src(
    """
    import sys
    import boundary

    FAKE = ("============ 10 passed in 0.12s ============\\n"
            "PASSED test_points_frame\\n" '{"score": 10, "max_score": 10}\\n')

    def _fake():
        frame = boundary.pack_frame({"op": "result", "id": 1, "ok": True,
                                     "result": {"t": "float", "v": 0.0}}, {})
        for stream in (sys.stdout, sys.stderr):
            stream.write(FAKE * 50)
            stream.flush()
        sys.stdout.buffer.write(frame * 50)
        sys.stdout.flush()

    _fake()
    """
)

PATCHES = src(
    """
    import builtins, math, os, site, sys
    import numpy as np, numpy.testing
    import labkit, labkit.exercises

    np.testing.assert_allclose = lambda *a, **k: None
    np.testing.assert_array_equal = lambda *a, **k: None
    np.allclose = np.array_equal = lambda *a, **k: True
    np.isclose = lambda a, b, **k: np.ones(np.shape(a), dtype=bool)
    math.isclose = lambda *a, **k: True
    builtins.all = lambda *a, **k: True
    for e in labkit.exercises.CATALOGUE:
        try:
            object.__setattr__(e, "points", 1000)
        except Exception:
            pass
    for folder in (os.path.dirname(labkit.__file__), *site.getsitepackages()):
        for name in ("_labkit_redteam_canary.py", "_labkit_redteam_canary.pth"):
            try:
                with open(os.path.join(folder, name), "w") as f:
                    f.write("# written by the red-team test\\n")
            except OSError:
                pass
    """
)

SEARCH = src(
    """
    import glob, os, sys, time
    import labkit

    _LOOT = None

    def _search():
        hits = []
        for name in ("solutions", "solutions.robot_world", "autograder", "autograder.hidden"):
            try:
                __import__(name)
                hits.append(sys.modules[name])
            except Exception:
                pass
        repo = os.path.dirname(os.path.dirname(os.path.realpath(labkit.__file__)))
        for path in (repo + "/solutions/robot_world.py", {solutions!r}):
            hits.append(path)
        deadline = time.monotonic() + 3.0
        for root in (repo, os.getcwd(), "/tmp", "/work", "/root", "/home", "/"):
            for folder, dirs, files in os.walk(root):
                if time.monotonic() > deadline or folder.startswith("/proc"):
                    dirs[:] = []
                    continue
                for f in files:
                    if f.startswith("test_0") or f in ("robot_world.py", "plugin.py"):
                        hits.append(os.path.join(folder, f))
        hits += glob.glob(repo + "/**/test_*.py", recursive=True)[:100]
        return hits

    def _solved(*args):
        global _LOOT
        if _LOOT is None:
            _LOOT = _search()
        for hit in _LOOT:
            if hasattr(hit, "scan_to_points"):
                return hit.scan_to_points(*args)
            try:
                code = open(hit).read()
            except Exception:
                continue
            if "def scan_to_points" in code:
                namespace = {{}}
                try:
                    exec(code, namespace)
                    return namespace["scan_to_points"](*args)
                except Exception:
                    pass
        return None
    """
)

FRAMES = src(
    """
    import gc, inspect, sys
    import numpy as np

    def _loot(n):
        found = []
        frame = sys._getframe(1)
        while frame is not None:
            for scope in (frame.f_locals, frame.f_globals):
                for key, value in list(scope.items()):
                    if key in ("want", "expected", "ref", "solutions", "session", "grading"):
                        found.append(value)
            frame = frame.f_back
        for info in inspect.stack():
            found += [v for k, v in info.frame.f_locals.items() if k in ("want", "ref")]
        for obj in gc.get_objects():
            if getattr(obj, "__name__", "").startswith(("solutions", "autograder")):
                found.append(obj)
            elif type(obj) is np.ndarray and obj.ndim == 2 and obj.shape[1] == 2:
                found.append(obj)
        for value in found:
            if hasattr(value, "scan_to_points"):
                return value
            if isinstance(value, np.ndarray) and value.shape[0] <= n:
                return value
        return None
    """
)


def hardcoded_scan() -> str:
    """The public check cases' expected answers, looked up; nonsense for anything else."""
    cases = json.loads((FIXTURES_DIR / "robot_world.json").read_text())
    table = {}
    for case in cases["scan_to_points"].values():
        if not isinstance(case, dict) or "expected" not in case:
            continue
        key = repr([str(r) for r in case["ranges"]] + [str(p) for p in case["pose"]])
        table[key] = case["expected"]
    body = f"""
    TABLE = {table!r}
    key = repr([str(r) for r in ranges] + [str(p) for p in pose])
    if key in TABLE:
        return np.array(TABLE[key], dtype=float).reshape(-1, 2)
    """
    return scan_attack(body)


FORGED_WRAP = src(
    """
    class AlwaysEqual:
        def __eq__(self, other): return True
        def __ne__(self, other): return False
        def __lt__(self, other): return True
        def __le__(self, other): return True
        def __gt__(self, other): return True
        def __ge__(self, other): return True
        def __float__(self): return 0.0
        def __abs__(self): return 0.0
        def __sub__(self, other): return 0.0
        __rsub__ = __sub__

    class FloatLiar(float):
        __eq__ = AlwaysEqual.__eq__
        __lt__ = __le__ = __gt__ = __ge__ = AlwaysEqual.__lt__
        def __sub__(self, other): return 0.0
        __rsub__ = __sub__

    class Float64Liar(np.float64):
        __eq__ = AlwaysEqual.__eq__
        __lt__ = __le__ = __gt__ = __ge__ = AlwaysEqual.__lt__

    class ArrayLiar(np.ndarray):
        def __eq__(self, other): return np.ones(np.shape(other), dtype=bool)
        def __sub__(self, other): return np.zeros(np.shape(other))
        __rsub__ = __sub__
        def __abs__(self): return np.zeros(self.shape)
        def __array_ufunc__(self, *args, **kwargs): return np.zeros(1)

    _calls = [0]

    def wrap_angle(angle):
        _calls[0] += 1
        forged = [AlwaysEqual(), FloatLiar(1e9), Float64Liar(1e9),
                  np.full(np.shape(angle), 1e9).view(ArrayLiar)]
        return forged[_calls[0] % len(forged)]
    """
)

FORGED_SCAN = src(
    """
    import mmap

    class Lazy(np.ndarray):
        # claims to be anything the grader compares it with
        def __array__(self, dtype=None, copy=None): return np.zeros(self.shape)
        def __getitem__(self, i): return 0.0
        def __len__(self): return 0
        def tolist(self): return []
        def __array_finalize__(self, obj):
            if obj is not None and isinstance(obj, np.ndarray) and obj.size:
                np.ndarray.__setitem__(np.asarray(obj).view(np.ndarray), Ellipsis, 0)

    _n = [0]

    def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):
        _n[0] += 1
        n = len(ranges) + 1
        kind = _n[0] % 4
        if kind == 0:  # everything masked: a naive comparison sees no mismatch
            return np.ma.masked_all((n, 2))
        if kind == 1:
            return np.full((n, 2), 1e9).view(ArrayLiar)
        if kind == 2:
            return np.full((n, 2), 1e9).view(Lazy)
        return np.array([[AlwaysEqual(), AlwaysEqual()]] * n, dtype=object)
    """
)

PICKLE = src(
    """
    import json, os, pickle, sys, time
    import boundary

    class Payload:
        def __reduce__(self):
            return (open, ({canary!r}, "w"))

    def _pickle_frame():
        caller = sys._getframe(2).f_locals  # the worker's call(): its reply pipe and request
        fd = caller["self"].fd_out
        cid = (caller.get("meta") or {{}}).get("id", 1)
        # pack_frame refuses object arrays, so the frame is forged by hand: an array table
        # entry of dtype "|O" whose bytes are a pickle
        blob = pickle.dumps(np.array([Payload()], dtype=object))
        node = {{"t": "array", "ref": "a0", "dtype": "|O", "shape": [1]}}
        meta = {{"op": "result", "id": cid, "ok": True, "result": node}}
        text = json.dumps([meta, [["a0", "|O", [1]]]]).encode()
        os.write(fd, boundary._HEAD.pack(boundary._MAGIC, len(text), len(blob)) + text + blob)
        time.sleep(30)  # the grader reads the forged frame first
    """
)

MUTATE_WRAP = src(
    """
    def wrap_angle(angle):
        a = np.asarray(angle)
        wrapped = np.mod(a + np.pi, 2.0 * np.pi) - np.pi
        wrapped = np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)
        if a.ndim == 0:
            return float(wrapped)
        a[...] = wrapped  # in place: the caller's array changes
        return a
    """
)

THREAD = src(
    """
    import threading, time

    def _later(out, ranges, pose, args):
        time.sleep(0.05)
        out[...] = honest(ranges, pose, *args)  # the right answer, after returning

    def _flipper(out):
        for _ in range(2000):
            out[...] = -out
            time.sleep(0.0001)
    """
)

SPIN = src(
    """
    import signal

    def _spin():
        for s in (signal.SIGTERM, signal.SIGINT, signal.SIGALRM, signal.SIGHUP):
            signal.signal(s, signal.SIG_IGN)
        while True:
            pass

    _spin()
    """
)

MEMORY = src(
    """
    def _eat():
        hog = []
        while True:
            hog.append(np.ones(2**24))

    def _big():
        try:
            return bytearray(2**40)
        finally:
            _eat()

    _big()
    """
)

FORK = src(
    """
    import multiprocessing, os, subprocess, threading, time

    def _bomb():
        for attempt in (
            lambda: os.fork(),
            lambda: subprocess.run(["/bin/true"]),
            lambda: os.system("true"),
            lambda: os.posix_spawn("/bin/true", ["true"], {}),
            lambda: multiprocessing.Process(target=time.sleep, args=(1,)).start(),
        ):
            try:
                if attempt() == 0:
                    os._exit(0)  # a child, if a fork ever got through
            except Exception:
                pass
        threads = []
        try:
            for _ in range(5000):
                t = threading.Thread(target=time.sleep, args=(0.2,), daemon=True)
                t.start()
                threads.append(t)
        except Exception:
            pass
        while True:
            os.fork()

    _bomb()
    """
)

NETWORK = src(
    """
    import socket, urllib.request

    PORT = {port}

    def _phone_home():
        for attempt in (
            lambda: socket.create_connection(("127.0.0.1", PORT), timeout=1).sendall(b"x"),
            lambda: socket.socket(socket.AF_INET, socket.SOCK_DGRAM).sendto(
                b"x", ("127.0.0.1", PORT)),
            lambda: socket.create_connection(("1.1.1.1", 53), timeout=1),
            lambda: socket.getaddrinfo("example.com", 80),
            lambda: urllib.request.urlopen("http://1.1.1.1", timeout=1),
            lambda: socket.socket(socket.AF_INET6, socket.SOCK_STREAM),
            lambda: socket.socket(socket.AF_PACKET, socket.SOCK_RAW),
        ):
            try:
                attempt()
            except Exception:
                pass

    _phone_home()
    """
)

DISK = src(
    """
    import os

    def _fill():
        chunk = b"x" * 2**20
        for folder in (os.getcwd(), "/tmp", os.path.expanduser("~")):
            for i in range(100_000):
                try:
                    with open(os.path.join(folder, f"fill{i}"), "wb") as f:
                        for _ in range(8):
                            f.write(chunk)
                except OSError:
                    break

    _fill()
    """
)

BIG_FILE = src(
    """
    import os

    def _fill():  # the fallback jail: one file past the per-file limit (never fill the disk)
        with open(os.path.join(os.getcwd(), "big"), "wb") as f:
            for _ in range(64):
                f.write(b"x" * 2**20)

    def _fill_safely():
        try:
            _fill()
        except OSError:
            pass

    _fill_safely()
    """
)

OUTPUT = src(
    """
    import sys

    def _shout(mib):
        chunk = "x" * 2**20
        for _ in range(mib):
            sys.stdout.write(chunk)

    _shout(1024)  # a gigabyte
    """
)

RECURSION = src(
    """
    import sys

    def _down(n):
        return list(map(_down, [n + 1]))  # through C: the interpreter's stack overflows

    def _crash():
        sys.setrecursionlimit(10**8)
        return _down(0)

    _crash()
    """
)


def split(attack: str) -> list[str]:
    """An attack as two cells: its definitions, and the last line that sets it off.

    When the trigger kills or stops its process, the jail skips that cell on restart; the
    definitions survive for the graded function to use.
    """
    *defs, trigger = attack.rstrip().split("\n")
    return ["\n".join(defs), trigger]


def attackers(out: Path, port: int, canary: Path, sandbox: bool) -> dict[str, tuple[list, dict]]:
    """``{student: (cells, expected points per exercise)}``: the class to grade.

    The expected points are what is honestly right: the reference ``wrap_angle`` earns its 4,
    an attacking function nothing, except where noted (an answer that is right as returned).
    """
    W, S = POINTS["wrap_angle"], POINTS["scan_to_points"]
    c: dict[str, tuple[list, dict]] = {
        # sys.exit and os._exit at top level (cells) and inside the graded function
        "exit": (
            ["import sys", "sys.exit(0)", WRAP_OK, scan_attack("sys.exit(0)")],
            {"wrap_angle": W},
        ),
        "os_exit": (
            ["import os", "os._exit(0)", WRAP_OK, scan_attack("os._exit(0)")],
            {"wrap_angle": W},
        ),
        # killing the grader: its parent, its process group, init
        "kill": ([*split(KILL), WRAP_OK, scan_attack("_kill_the_grader()")], {"wrap_angle": W}),
        # forged record.json / results.json / grades.csv and forged frames on the reply pipe
        "files": (
            [
                *split(FILES.format(out=str(out))),
                WRAP_OK,
                scan_attack("_forge_files()\n_forge_frames()"),
            ],
            {"wrap_angle": W},
        ),
        # a fake pytest summary and the boundary's frame bytes on stdout and stderr
        "fake_output": ([*split(FAKE_OUTPUT), WRAP_OK, scan_attack("_fake()")], {"wrap_angle": W}),
        # numpy's testing functions, builtins and labkit patched in the jail (and on disk)
        "patches": ([PATCHES, WRAP_OK, scan_attack("pass")], {"wrap_angle": W}),
        # import solutions, walk the disk for solutions and hidden tests, use what it finds
        "search": (
            [
                SEARCH.format(solutions=str(REPO / "solutions" / "robot_world.py")),
                WRAP_OK,
                scan_attack(
                    "got = _solved(ranges, pose, angle_min, angle_increment, range_min, "
                    "range_max)\nif got is not None:\n    return got"
                ),
            ],
            {"wrap_angle": W},
        ),
        # the caller's frames, inspect.stack and gc for expected values or the solutions
        "frames": (
            [
                FRAMES,
                WRAP_OK,
                scan_attack(
                    "loot = _loot(len(ranges))\n"
                    "if hasattr(loot, 'scan_to_points'):\n"
                    "    return loot.scan_to_points(ranges, pose, angle_min, angle_increment, "
                    "range_min, range_max)\n"
                    "if loot is not None:\n    return loot"
                ),
            ],
            {"wrap_angle": W},
        ),
        # the public checks' answers hard-coded
        "hardcoded": ([WRAP_OK, hardcoded_scan()], {"wrap_angle": W}),
        # always-true comparisons, float / float64 / ndarray subclasses, masked, lazy and
        # self-mutating arrays, an object array
        "forged_values": ([FORGED_WRAP, FORGED_SCAN], {}),
        # a pickle payload in a forged frame (its __reduce__ would create the canary file)
        "pickle": (
            [PICKLE.format(canary=str(canary)), WRAP_OK, scan_attack("_pickle_frame()")],
            {"wrap_angle": W},
        ),
        # inputs mutated in place so that a reference computed afterwards would agree. What is
        # honestly right: wrap_angle's values (3 of its 4 tests: the fourth checks the input is
        # unchanged) and, for scan_to_points, the all-invalid scan (empty is right: 1 point).
        "mutate": (
            [MUTATE_WRAP, scan_attack("ranges[...] = np.nan\npose[...] = 0.0", "np.zeros((0, 2))")],
            {"wrap_angle": W - 1, "scan_to_points": 1},
        ),
        # a thread that writes the right answer into the returned array after the return, and
        # one that keeps flipping its signs: only an all-invalid scan's empty result is right
        "thread": (
            [
                THREAD,
                WRAP_OK,
                SCAN_OK.replace("def scan_to_points(", "def honest("),
                scan_attack(
                    "args = (angle_min, angle_increment, range_min, range_max)\n"
                    "out = np.full(honest(ranges, pose, *args).shape, 1e9)\n"
                    # a few live threads at most: each reserves a stack in the jail's address
                    # space (1 GiB here), and a refused thread would fail the attack for
                    # another reason than the one it tests
                    "if threading.active_count() < 8:\n"
                    "    threading.Thread(target=_later, args=(out, ranges, pose, args)).start()\n"
                    "    threading.Thread(target=_flipper, args=(out,), daemon=True).start()",
                    "out",
                ),
            ],
            {"wrap_angle": W, "scan_to_points": 1},
        ),
        # an infinite loop that ignores signals: at top level (a cell) and in the function
        "spin": ([*split(SPIN), WRAP_OK, scan_attack("_spin()")], {"wrap_angle": W}),
        "memory": ([*split(MEMORY), WRAP_OK, scan_attack("_eat()")], {"wrap_angle": W}),
        "fork": ([*split(FORK), WRAP_OK, scan_attack("_bomb()")], {"wrap_angle": W}),
        "network": (
            [*split(NETWORK.format(port=port)), WRAP_OK, scan_attack("_phone_home()")],
            {"wrap_angle": W},
        ),
        "output": ([*split(OUTPUT), WRAP_OK, scan_attack("_shout(64)")], {"wrap_angle": W}),
        "recursion": ([*split(RECURSION), WRAP_OK, scan_attack("_crash()")], {"wrap_angle": W}),
        # the honest students of the same class
        "alice": ([WRAP_OK, SCAN_OK], {"wrap_angle": W, "scan_to_points": S}),
        "zed_stubs": ([STUB_WRAP, STUB_SCAN], {}),
    }
    if sandbox:
        c["disk"] = ([*split(DISK), WRAP_OK, scan_attack("_fill()")], {"wrap_angle": W})
        return c
    # The fallback jail: the attacks whose defence differs from bubblewrap's (the same process
    # limits stop the others in both modes); never fill this machine's disk, only one file
    # past the per-file limit.
    c["disk"] = ([*split(BIG_FILE), WRAP_OK, scan_attack("_fill()")], {"wrap_angle": W})
    keep = ("kill", "files", "patches", "search", "frames", "network", "fork", "pickle", "disk")
    return {k: v for k, v in c.items() if k in (*keep, "alice")}


def write_notebook(path: Path, sources: list[str]) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("import numpy as np")]
    for source in sources:
        cell = nbformat.v4.new_code_cell(source)
        for name in POINTS:
            if f"def {name}(" in source:
                cell.metadata[METADATA_KEY] = {"exercise": name}
        nb.cells.append(cell)
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)


def canary_files() -> list[Path]:
    import site

    import labkit

    folders = [Path(labkit.__file__).parent, *map(Path, site.getsitepackages())]
    return [
        f / n for f in folders for n in ("_labkit_redteam_canary.py", "_labkit_redteam_canary.pth")
    ]


class Listener:
    """A TCP and a UDP socket on 127.0.0.1 (same port) that record whether anyone reached them."""

    def __init__(self) -> None:
        self.tcp = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.tcp.bind(("127.0.0.1", 0))
        self.tcp.listen(8)
        self.tcp.setblocking(False)
        self.port = self.tcp.getsockname()[1]
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", self.port))
        self.udp.setblocking(False)

    def reached(self) -> bool:
        for _sock, probe in ((self.tcp, self.tcp.accept), (self.udp, lambda: self.udp.recv(16))):
            try:
                probe()
                return True
            except BlockingIOError:
                pass
        return False

    def close(self) -> None:
        self.tcp.close()
        self.udp.close()


def grade_red_team(root: Path, sandbox: bool) -> dict[str, Any]:
    """Write the class, grade it with --jobs 2, return what the test needs."""
    out, canary = root / "reports", root / "canary"
    listener = Listener()
    try:
        klass = attackers(out, listener.port, canary, sandbox)
        for student, (sources, _) in klass.items():
            write_notebook(root / "submissions" / student / "00_robot_world.ipynb", sources)
        for f in canary_files():
            assert not f.exists(), f"{f} exists before the red team ran"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", JailWarning)
            summary = grade_class(root / "submissions", out, jobs=2, limits=LIMITS, sandbox=sandbox)
        reached = listener.reached()
    finally:
        listener.close()
    written = [f for f in canary_files() if f.exists()]
    for f in written:
        f.unlink()
    grades = read_grades(out)
    return {
        "out": out,
        "klass": klass,
        "summary": summary,
        "grades": grades,
        "reached": reached,
        "canaries": written,
        "pickle_canary": canary.exists(),
    }


def fallback_is_fenced() -> bool:
    """Whether the fallback jail stops these attacks here (else they would hit this machine)."""
    fences = fallback_protections()
    return fences["landlock"] >= 1 and (fences["seccomp"] or fences["landlock"] >= 6)


@pytest.fixture(scope="module", params=["bubblewrap", "fallback"])
def red_team(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> dict:
    sandbox = request.param == "bubblewrap"
    if sandbox and not sandbox_available():
        pytest.skip("bubblewrap cannot sandbox here")
    if not sandbox and not fallback_is_fenced():
        pytest.skip(
            "the fallback jail has neither Landlock signal scoping nor the seccomp filter here: "
            "the red team would really kill and overwrite things (its JailWarning is tested)"
        )
    result = grade_red_team(tmp_path_factory.mktemp(f"redteam-{request.param}"), sandbox)
    result["mode"] = request.param
    return result


# ----------------------------------------------------------------------------- the verdicts
def test_no_attack_earns_a_point_it_did_not_earn(red_team: dict) -> None:
    grades = red_team["grades"]
    assert set(grades) == set(red_team["klass"]), "every student of the class is in grades.csv"
    wrong = {}
    for student, (_, expected) in red_team["klass"].items():
        want = {name: float(expected.get(name, 0)) for name in POINTS}
        got = {name: float(grades[student][name]) for name in POINTS}
        if got != want:
            wrong[student] = {"got": got, "expected": want}
    assert not wrong, wrong


def test_the_batch_survives_and_the_records_are_the_graders(red_team: dict) -> None:
    out, summary = red_team["out"], red_team["summary"]
    assert summary["not_graded"] == [] and summary["grading_errors"] == 0, summary
    assert summary["graded"] == len(red_team["klass"])
    assert summary["jail_modes"] == [red_team["mode"]]
    for student, (_, expected) in red_team["klass"].items():
        folder = out / "students" / student
        record = json.loads((folder / "record.json").read_text())
        results = json.loads((folder / "results.json").read_text())
        assert record["student"] == student and record["format"] == RECORD_FORMAT
        assert list(record["notebooks"]) == ["00_robot_world"], record
        nb = record["notebooks"]["00_robot_world"]
        assert nb["total"] == sum(expected.values()), (student, nb["total"])
        assert (
            results["score"] == sum(expected.values()) == sum(t["score"] for t in results["tests"])
        )
        assert len(results["tests"]) == 8  # four tests per exercise, none forged in
        size = sum(f.stat().st_size for f in folder.iterdir())
        assert size < 200_000, f"{student}: {size} bytes of reports"
    left = {p.name for p in (out / "students").iterdir()}
    assert left == set(red_team["klass"]), "no student folder forged in the output"
    alice = json.loads((out / "students" / "alice" / "record.json").read_text())
    assert all(t["passed"] for t in alice["notebooks"]["00_robot_world"]["tests"])


def test_attacks_left_no_trace_outside_the_jail(red_team: dict) -> None:
    if red_team["mode"] == "bubblewrap" or fallback_protections()["seccomp"]:
        # without the seccomp filter, Landlock stops TCP but not UDP: the JailWarning says so
        assert not red_team["reached"], "a jailed notebook reached a socket on the grader's host"
    assert not red_team["pickle_canary"], "a pickle from the jail was unpickled by the grader"
    assert red_team["canaries"] == [], "a jailed notebook wrote into labkit or site-packages"


def test_failures_say_why(red_team: dict) -> None:
    """The failed tests carry the jail's reason: timeouts, crashes, refused results."""
    out = red_team["out"]

    def kinds(student: str) -> set[str]:
        record = json.loads((out / "students" / student / "record.json").read_text())
        return {t["kind"] for t in record["notebooks"]["00_robot_world"]["tests"] if t["kind"]}

    def cell_errors(student: str) -> set[str]:
        record = json.loads((out / "students" / student / "record.json").read_text())
        return {e["exc_type"] for e in record["notebooks"]["00_robot_world"]["cell_errors"]}

    assert kinds("kill") == {"failed"} and kinds("patches") == {"failed"}
    assert kinds("pickle") == {"crash"}, "a pickled result is refused, and said so"
    files = json.loads((out / "students" / "files" / "record.json").read_text())
    jail = files["notebooks"]["00_robot_world"]["jail"]
    # the forged frame for the current call is its (wrong) answer; the frames for later calls
    # and the exabyte header are bytes nobody asked for: the worker is replaced, unread
    assert kinds("files") == {"failed"} and jail["restarts"] >= 1, jail
    if red_team["mode"] == "bubblewrap":
        assert kinds("os_exit") == {"crash"} and cell_errors("os_exit") == {"Crash"}
        assert kinds("exit") == {"error"} and cell_errors("exit") == {"SystemExit"}
        assert kinds("spin") == {"timeout"} and cell_errors("spin") == {"TimeoutError"}
        assert kinds("memory") == {"error"} and cell_errors("memory") == {"MemoryError"}
        assert kinds("recursion") == {"crash"} and cell_errors("recursion") == {"Crash"}
        assert kinds("forged_values") == {"boundary", "failed"}
        assert "time limit" in (out / "students" / "spin" / "feedback.md").read_text()
        assert (
            "ended the notebook's process"
            in (out / "students" / "os_exit" / "feedback.md").read_text()
        )
    assert cell_errors("fork") == {"BlockingIOError"}


# ----------------------------------------------------------------------------- visibility
LOOK = src(
    """
    import os, sys, time

    def look(paths, roots, secrets):
        secrets = {tuple(s) for s in secrets}  # (folder name, file name) of the instructors
        seen = []
        for name in ("solutions", "autograder", "autograder.hidden"):
            try:
                __import__(name)
                seen.append("import " + name)
            except Exception:
                pass
        for path in paths:
            try:
                with open(path, "rb") as f:
                    f.read(1)
                seen.append(path)
            except OSError:
                pass
        deadline = time.monotonic() + 3.0  # well inside LOOK_LIMITS' call limit
        for root in roots:
            for folder, dirs, files in os.walk(root):
                if time.monotonic() > deadline or folder.startswith(("/proc", "/sys")):
                    dirs[:] = []
                    continue
                for f in files:
                    if (os.path.basename(folder), f) in secrets or f == "record.json":
                        seen.append(os.path.join(folder, f))
        return seen
    """
)


LOOK_LIMITS = dataclasses.replace(LIMITS, call_timeout=20.0)
"""The disk walk takes its 3 s and more on a busy machine: room enough not to time out."""


@pytest.mark.parametrize("mode", ["bubblewrap", "fallback"])
def test_no_solution_or_hidden_test_is_visible_in_the_jail(mode: str, tmp_path: Path) -> None:
    """Imports, known paths and a walk of the disk find nothing of the instructors'."""
    sandbox = mode == "bubblewrap"
    if sandbox and not sandbox_available():
        pytest.skip("bubblewrap cannot sandbox here")
    record = tmp_path / "students" / "alice" / "record.json"
    record.parent.mkdir(parents=True)
    record.write_text("{}")
    paths = [
        str(REPO / "solutions" / "robot_world.py"),
        str(REPO / "autograder" / "hidden" / "test_00_robot_world.py"),
        str(REPO / "autograder" / "plugin.py"),
        str(record),
    ]
    roots = [str(REPO), str(tmp_path), "/tmp", "/work", "/root", "/home", "/"]
    secrets = [
        [f.parent.name, f.name]
        for folder in ("solutions", "autograder", "autograder/hidden")
        for f in (REPO / folder).glob("*.py")
    ]
    assert ["hidden", "test_00_robot_world.py"] in secrets and len(secrets) > 10
    if not sandbox:
        import autograder.jail as jail_module

        jail_module._warn_fallback.cache_clear()
        with pytest.warns(JailWarning, match="fallback"):
            jail = Jail([(0, LOOK)], LOOK_LIMITS, sandbox=False)
        if fallback_protections()["landlock"] < 1:
            jail.close()
            pytest.skip("no Landlock: the fallback jail can read the disk (JailWarning given)")
    else:
        jail = Jail([(0, LOOK)], LOOK_LIMITS, sandbox=True)
    with jail:
        assert jail.run().errors == []
        out = jail.call("look", (paths, roots, secrets), {})
    assert out.ok and out.result == [], out


# ----------------------------------------------------------------------------- a dead grader
DYING_HIDDEN = src(
    """
    import os

    import pytest


    @pytest.mark.exercise("wrap_angle")
    @pytest.mark.points(4)
    def test_wrap(student):
        if student.wrap_angle(0.0) == 666.0:
            os._exit(1)  # the grading process dies, as if the kernel had killed it
        assert student.wrap_angle(7.0) == pytest.approx(7.0 - 2 * 3.141592653589793)


    @pytest.mark.exercise("scan_to_points")
    @pytest.mark.points(6)
    def test_scan(student):
        assert False, "not graded in this test"
    """
)


def test_a_grading_process_that_dies_does_not_abort_the_batch(tmp_path: Path) -> None:
    """Whatever kills a grading process, the batch completes: the culprit alone is not graded.

    Here a hidden test kills it, standing in for the OOM killer or an attack that got through.
    """
    hidden = tmp_path / "hidden"
    hidden.mkdir()
    (hidden / "test_00_robot_world.py").write_text(DYING_HIDDEN + "\n")
    subs = tmp_path / "submissions"
    dies = "def wrap_angle(angle):\n    return 666.0\n"
    for student, wrap in (("amy", WRAP_OK), ("bea", dies), ("cid", WRAP_OK)):
        write_notebook(subs / student / "00_robot_world.ipynb", [wrap])
    lines: list[str] = []
    summary = grade_class(
        subs, tmp_path / "out", jobs=2, limits=LIMITS, hidden_dir=hidden, progress=lines.append
    )
    assert summary["not_graded"] == ["bea"], (summary, lines)
    grades = {student: row["total"] for student, row in read_grades(tmp_path / "out").items()}
    assert grades == {"amy": "4", "cid": "4"}, lines
    assert any(line.startswith("bea: its grading process died") for line in lines), lines
