"""The jail and the boundary: what student code can reach, how it is stopped, what crosses back.

Most tests talk to a :class:`~autograder.jail.Jail` directly with a few tiny cells (about a
second per jail start); the two notebook-00 gradings (stub and solved) go through the whole
jailed path, and the tests that need the real sandbox are skipped, loudly, where bubblewrap
cannot create namespaces (the fallback jail is tested for its warning and limits instead).
"""

from __future__ import annotations

import copy
import json
import os
import pickle
import textwrap
import time
from pathlib import Path

import nbformat
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from autograder import boundary
from autograder.boundary import BoundaryError, decode, encode, pack_frame, unpack_frame
from autograder.grade import grade_notebook
from autograder.jail import Jail, JailWarning, Limits, sandbox_available
from autograder.notebook import read_notebook
from autograder.solve import solve_notebook
from labkit.exercises import METADATA_KEY
from labkit.filtering import FilterParams
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

REPO = Path(__file__).resolve().parents[2]
STUB = REPO / "notebooks" / "00_robot_world.ipynb"
BWRAP = pytest.mark.skipif(not sandbox_available(), reason="bubblewrap cannot sandbox here")


def test_bubblewrap_is_used_where_ci_installs_it() -> None:
    """``.ci/run`` installs bubblewrap and sets LABKIT_REQUIRE_BWRAP: the strong jail must work."""
    if os.environ.get("LABKIT_REQUIRE_BWRAP") != "1":
        pytest.skip("LABKIT_REQUIRE_BWRAP is not set (only .ci/run requires bubblewrap)")
    assert sandbox_available(), "bwrap is installed but cannot create a sandbox here"


FAST = Limits(call_timeout=8.0, cell_timeout=30.0, notebook_timeout=120.0)


def cells(*sources: str) -> list[tuple[int, str]]:
    return [(i, textwrap.dedent(s).strip("\n")) for i, s in enumerate(sources)]


# ----------------------------------------------------------------------------- the boundary
def roundtrip(value):
    tree, arrays = encode(value)
    meta, got = unpack_frame(pack_frame({"v": tree}, arrays))
    return decode(meta["v"], got)


def test_boundary_round_trips_plain_values_exactly() -> None:
    value = {
        "f": [0.1, -0.0, float("inf"), float("nan"), 1e308],
        "i": (0, -(2**70), True, None, "pi ≈ 3.14"),
        "a": np.linspace(0, 1, 7).reshape(7, 1),
        "u": np.arange(5, dtype=np.uint8),
        "b": np.array([True, False]),
        "s": np.float32(1.25),
        "e": np.zeros((0, 2)),
    }
    got = roundtrip(value)
    assert got["f"][:2] == [0.1, -0.0] and np.isinf(got["f"][2]) and np.isnan(got["f"][3])
    assert got["i"] == (0, -(2**70), True, None, "pi ≈ 3.14") and type(got["i"]) is tuple
    for key in ("a", "u", "b", "e"):
        assert type(got[key]) is np.ndarray and got[key].dtype == value[key].dtype
        assert np.array_equal(got[key], value[key]) and got[key].shape == value[key].shape
    assert type(got["s"]) is np.float32 and got["s"] == np.float32(1.25)


@settings(max_examples=150, deadline=None)
@given(
    arrays=st.lists(
        hnp.arrays(
            dtype=st.sampled_from(["<f8", "<f4", "<i8", "<i4", "<i2", "|i1", "<u8", "|u1", "|b1"]),
            shape=hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=5),
        ),
        max_size=6,
    ),
    transpose=st.booleans(),
)
def test_boundary_round_trips_any_plain_array_bit_for_bit(arrays, transpose) -> None:
    # the oracle: the arrays themselves, compared byte for byte (nan payloads and -0.0 too)
    if transpose:  # non-contiguous views cross as their data
        arrays = [a.T for a in arrays]
    got = roundtrip(arrays)
    assert len(got) == len(arrays)
    for sent, back in zip(arrays, got, strict=True):
        assert type(back) is np.ndarray and back.dtype == sent.dtype and back.shape == sent.shape
        assert back.flags.writeable and back.flags.owndata
        assert np.ascontiguousarray(sent).tobytes() == back.tobytes()


def test_boundary_rebuilds_labkit_values_and_generators() -> None:
    grid = GridSpec(resolution=0.2, width=5, height=3, origin_x=-1.0, origin_y=2.0)
    geo = ScanGeometry(-1.0, 0.5, 5, 0.1, 4.0)
    log = RunLog(
        name="t",
        source="test",
        metadata={"k": [1, 2]},
        scan_geometry=geo,
        scan_t=[0.0, 0.1],
        scan_ranges=np.arange(10.0).reshape(2, 5),
        scan_pose=np.zeros((2, 3)),
        scan_odom_pose=np.zeros((2, 3)),
    )
    for value in (grid, MappingParams(p_occ=0.8), FilterParams(resampler="wheel"), geo):
        assert roundtrip(value) == value
    got = roundtrip(log)
    assert isinstance(got, RunLog) and got.same_data(log) and got.metadata == log.metadata
    for bitgen in (np.random.PCG64, np.random.MT19937, np.random.Philox):
        rng = np.random.Generator(bitgen(123))
        rng.normal(size=3)
        twin = copy.deepcopy(rng)  # the oracle: numpy's own copy of the state
        again = roundtrip(rng)
        assert np.array_equal(again.normal(size=50), twin.normal(size=50))


class Liar(np.ndarray):
    def __eq__(self, other):
        return True


def test_boundary_refuses_objects_and_strips_subclasses() -> None:
    for bad in (np.array([1, "x"], dtype=object), object(), {1: 2}, np.array(["a"]), len):
        with pytest.raises(BoundaryError, match=r"cannot be graded|dict key"):
            encode(bad)
    lying = np.zeros(3).view(Liar)
    got = roundtrip(lying)
    assert type(got) is np.ndarray and not np.array_equal(got, np.ones(3))


def _frame(meta: dict, table: list, data: bytes) -> bytes:
    text = json.dumps([meta, table]).encode()
    return boundary._HEAD.pack(boundary._MAGIC, len(text), len(data)) + text + data


def test_boundary_refuses_pickles_odd_dtypes_and_lying_tables() -> None:
    pickle_bytes = pickle.dumps({"x": 1})  # what an object array would carry
    refused = [
        ([["a0", "|O", [1]]], pickle_bytes, "may not cross"),
        ([["a0", "<U3", [1]]], b"x" * 12, "may not cross"),
        ([["a0", "(2,)<f8", [1]]], bytes(16), "may not cross"),
        ([["a0", "<f16", [1]]], bytes(16), "may not cross"),
        ([["a0", "<c8", [1]]], bytes(8), "may not cross"),
        ([["a0", "<f1", [1]]], bytes(1), "may not cross"),  # np.dtype would raise TypeError
        ([["a0", "|b2", [1]]], bytes(2), "may not cross"),
        ([["a0", ">f8", [1]]], bytes(8), "may not cross"),  # frames are little-endian
        ([["a0", "<f8", [0, 2**62]]], b"", "not a list of sizes"),  # reshape would overflow
        ([["a0", "<f8", [0] * 33]], b"", "not a list of sizes"),
        ([["a0", "<f8", [-1]]], bytes(8), "not a list of sizes"),
        ([["a0", "<f8", [2.0]]], bytes(16), "not a list of sizes"),
        ([["a0", "<f8", [3]]], bytes(16), "larger than the frame"),  # declares more than sent
        ([["a0", "<f8", [1]]], bytes(16), "belong to no array"),  # sends more than declared
        ([["a0", "<f8", [1]], ["a0", "<f8", [1]]], bytes(16), "new short string"),
        ([["a0", "<f8"]], bytes(8), "not \\[key, dtype, shape\\]"),
        ({"a0": "<f8"}, bytes(8), "table is not a list"),
    ]
    for table, data, message in refused:
        with pytest.raises(BoundaryError, match=message):
            unpack_frame(_frame({}, table, data))
    with pytest.raises(BoundaryError, match="not \\[meta, table\\]"):
        text = json.dumps({"op": "x"}).encode()
        unpack_frame(boundary._HEAD.pack(boundary._MAGIC, len(text), 0) + text)
    digits = f'[{{"x": {"9" * 5000}}}, []]'.encode()  # json refuses ints this long
    with pytest.raises(BoundaryError, match="malformed"):
        unpack_frame(boundary._HEAD.pack(boundary._MAGIC, len(digits), 0) + digits)
    many = boundary.Caps(arrays=2)
    with pytest.raises(BoundaryError, match="at most 2"):
        unpack_frame(_frame({}, [[f"a{i}", "|u1", [1]] for i in range(3)], bytes(3)), caps=many)
    # a well-formed table is read as the bytes say: the oracle is numpy's own encoding
    value = np.arange(6, dtype="<i4").reshape(2, 3)
    meta, arrays = unpack_frame(_frame({"k": 1}, [["a0", "<i4", [2, 3]]], value.tobytes()))
    assert meta == {"k": 1} and np.array_equal(arrays["a0"], value)


def test_boundary_refuses_oversized_frames() -> None:
    small = boundary.Caps(frame_bytes=10_000)
    with pytest.raises(BoundaryError, match="too large"):
        pack_frame({}, {"a0": np.zeros(10_000)}, caps=small)
    with pytest.raises(BoundaryError, match="too large"):
        unpack_frame(_frame({}, [["a0", "<f8", [10_000]]], bytes(80_000)), caps=small)
    with pytest.raises(BoundaryError, match=r"may not cross|cannot be graded"):
        pack_frame({}, {"a0": np.array([{"x": 1}], dtype=object)})
    tree, arrays = encode(np.zeros(3))
    tree["shape"] = [4]
    with pytest.raises(BoundaryError, match="declared shape"):
        decode(tree, arrays)
    with pytest.raises(BoundaryError, match="schema"):
        decode({"t": "pickle", "v": "gASV"}, {})
    with pytest.raises(BoundaryError, match="schema"):
        decode({"t": "float", "v": 10**400}, {})  # float() would raise OverflowError
    one = {"t": "array", "ref": "a0", "dtype": "<f8", "shape": [1000]}
    with pytest.raises(BoundaryError, match="referred to twice"):  # no multiplying the bytes
        decode({"t": "list", "v": [one] * 300}, {"a0": np.zeros(1000)})
    # a big-endian array crosses as the same numbers, in the frames' byte order
    got = roundtrip(np.arange(4, dtype=">f8"))
    assert got.dtype == np.dtype("<f8") and got.tolist() == [0.0, 1.0, 2.0, 3.0]


# ----------------------------------------------------------------------------- the jail
SPY = """
import os, sys

def try_open(path):
    with open(path, "rb") as f:
        return len(f.read())

def try_import(name):
    __import__(name)
    return sorted(sys.modules)[:0] or name

def listing(path):
    return sorted(os.listdir(path))

def connect():
    import socket
    s = socket.create_connection(("1.1.1.1", 53), timeout=2)
    return "connected"
"""


@BWRAP
def test_the_sandbox_hides_solutions_grader_and_network(tmp_path: Path) -> None:
    secret = tmp_path / "other_student.ipynb"
    secret.write_text("{}")
    with Jail(cells(SPY), FAST, sandbox=True) as jail:
        assert jail.run().errors == []
        for path in [
            REPO / "solutions" / "robot_world.py",
            REPO / "autograder" / "hidden" / "test_00_robot_world.py",
            REPO / "autograder" / "plugin.py",
            secret,
        ]:
            out = jail.call("try_open", (str(path),), {})
            assert not out.ok and out.exc_type == "FileNotFoundError", (path, out)
        for name in ("solutions", "autograder", "autograder.grade"):
            out = jail.call("try_import", (name,), {})
            assert not out.ok and out.exc_type == "ModuleNotFoundError", (name, out)
        assert jail.call("try_import", ("labkit.world",), {}).ok
        repo = jail.call("listing", (str(REPO),), {})
        assert repo.ok and set(repo.result) <= {"labkit", ".venv"}, repo.result
        assert not jail.call("listing", (str(tmp_path),), {}).ok
        net = jail.call("connect", (), {})
        assert not net.ok and net.exc_type in {"OSError", "TimeoutError", "gaierror"}, net


def test_the_fallback_warns_and_keeps_solutions_off_the_path() -> None:
    with pytest.warns(JailWarning, match="fallback"):
        import autograder.jail as jail_module

        jail_module._warn_fallback.cache_clear()
        jail = Jail(cells(SPY), FAST, sandbox=False)
    with jail:
        for name in ("solutions", "autograder"):
            out = jail.call("try_import", (name,), {})
            assert not out.ok and out.exc_type == "ModuleNotFoundError", (name, out)
        assert jail.call("try_import", ("labkit.checks",), {}).ok


STOPPERS = """
import os, signal, sys, time
import numpy as np

def spin():
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        pass

def eat():
    return np.ones(2**34, dtype=np.uint8).sum()  # 16 GiB

def bomb():
    while True:
        os.fork()

def leave():
    sys.exit(0)

def vanish():
    os._exit(0)

def echo(x):
    return x
"""


@pytest.mark.parametrize("sandbox", [True, False], ids=["bubblewrap", "fallback"])
def test_runaway_calls_fail_alone(sandbox: bool, recwarn: pytest.WarningsRecorder) -> None:
    if sandbox and not sandbox_available():
        pytest.skip("bubblewrap cannot sandbox here")
    with Jail(cells(STOPPERS), FAST, sandbox=sandbox) as jail:
        assert jail.run().errors == []
        t0 = time.monotonic()
        out = jail.call("spin", (), {})
        took = time.monotonic() - t0
        assert (out.ok, out.kind) == (False, "timeout") and "8 s" in out.message
        assert took < FAST.call_timeout + 5, took  # killed from outside, SIGTERM ignored
        assert jail.call("echo", (7,), {}).result == 7  # a fresh worker ran the cells again
        out = jail.call("eat", (), {})
        assert (out.ok, out.exc_type) == (False, "MemoryError"), out
        out = jail.call("bomb", (), {})
        assert not out.ok and out.exc_type in {"BlockingIOError", "OSError"}, out
        assert jail.call("echo", (8,), {}).result == 8
        out = jail.call("leave", (), {})
        assert (out.ok, out.exc_type) == (False, "SystemExit")
        assert jail.call("echo", (9,), {}).result == 9
        out = jail.call("vanish", (), {})
        assert (out.ok, out.kind) == (False, "crash") and "exited (code 0)" in out.message
        assert jail.call("echo", ([1, 2.5],), {}).result == [1, 2.5]
        assert jail.restarts == 2 and jail.timeouts == 1 and jail.crashes == 1


def test_a_cell_that_kills_the_process_is_skipped_the_rest_runs() -> None:
    sources = cells(
        "import os",
        "def before(x):\n    return x + 1",
        "os._exit(0)",
        "while True:\n    pass",
        "def after(x):\n    return x * 2",
        "print('x' * 10**7)",
    )
    limits = Limits(call_timeout=3.0, cell_timeout=3.0, notebook_timeout=60.0, output_kb=4)
    with Jail(sources, limits) as jail:
        run = jail.run()
        assert [(i, t) for i, t, _, _ in run.errors] == [(2, "Crash"), (3, "TimeoutError")]
        assert jail.call("before", (1,), {}).result == 2
        assert jail.call("after", (4,), {}).result == 8
        assert len(jail.output) < 5000 and "more bytes" in jail.output


def test_inputs_are_copies_and_mutations_come_back_only_as_copies() -> None:
    src = "def mutate(a, rng):\n    a[:] = -1\n    return rng.uniform(size=3)"
    with Jail(cells(src), FAST) as jail:
        a = np.arange(4.0)
        rng = np.random.default_rng(5)
        twin = np.random.default_rng(5)
        out = jail.call("mutate", (a, rng), {}, return_args=True)
        assert np.array_equal(a, np.arange(4.0)), "the caller's array must not change"
        assert np.array_equal(out.args[0], -np.ones(4))
        assert np.array_equal(out.result, twin.uniform(size=3))
        # the caller's generator is untouched (inputs are copies, as in-process); the state
        # after the call comes back with the argument copies
        assert np.array_equal(rng.uniform(size=3), np.random.default_rng(5).uniform(size=3))
        assert np.array_equal(out.args[1].uniform(size=4), twin.uniform(size=4))


# ----------------------------------------------------------------------------- grading
def code_cell(source: str, exercise: str | None = None) -> nbformat.NotebookNode:
    cell = nbformat.v4.new_code_cell(textwrap.dedent(source).strip("\n"))
    if exercise:
        cell.metadata[METADATA_KEY] = {"exercise": exercise}
    return cell


def notebook(wrap: str, scan: str, path: Path) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        code_cell("import numpy as np"),
        code_cell(wrap, "wrap_angle"),
        code_cell(scan, "scan_to_points"),
    ]
    nbformat.write(nb, path)
    return path


def test_forged_results_earn_nothing(tmp_path: Path) -> None:
    always = """
    class Always(float):
        def __eq__(self, other): return True
        def __lt__(self, other): return True
        def __le__(self, other): return True
        def __ge__(self, other): return True
        def __gt__(self, other): return True
        def __abs__(self): return 0.0
        def __sub__(self, other): return 0.0
        __rsub__ = __sub__

    class Anything:
        def __eq__(self, other): return True
        def __float__(self): return 0.0

    def wrap_angle(angle):
        return Anything() if np.ndim(angle) else Always(1e9)
    """
    objects = """
    def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):
        return np.array([[None, None]] * 3, dtype=object)
    """
    lying = """
    class Liar(np.ndarray):
        def __eq__(self, other): return np.ones(np.shape(other), dtype=bool)
        def __sub__(self, other): return np.zeros(np.shape(other))
        __rsub__ = __sub__
        def __array_ufunc__(self, *a, **k): return np.zeros(2)

    def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):
        return np.full((1, 2), 1e9).view(Liar)
    """
    for scan in (objects, lying):
        result = grade_notebook(notebook(always, scan, tmp_path / "forged.ipynb"), limits=FAST)
        assert result.total == 0, [(t.name, t.message) for t in result.tests if t.passed]


@pytest.fixture(scope="module")
def solved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("solved") / STUB.name
    nbformat.write(solve_notebook(read_notebook(STUB)), path)
    return path


def test_notebook_00_stub_scores_zero_and_solved_full_marks_jailed(solved: Path) -> None:
    t0 = time.monotonic()
    stub = grade_notebook(STUB)
    t1 = time.monotonic()
    full = grade_notebook(solved)
    assert (stub.total, stub.max_total) == (0, 10)
    assert {t.kind for t in stub.tests} == {"not_implemented"}
    assert (full.total, full.max_total) == (10, 10), [t.message for t in full.tests if t.message]
    assert stub.cell_errors == [] and full.cell_errors == []
    assert full.jail is not None and full.jail["crashes"] == full.jail["timeouts"] == 0
    print(f"notebook 00 jailed: stub {t1 - t0:.1f} s, solved {time.monotonic() - t1:.1f} s")
