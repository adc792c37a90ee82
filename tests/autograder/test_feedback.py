"""What students are told: feedback levels, typed outcomes, places, the bonus rule, the summary.

The oracles are written here, independently of the code under test: the hidden inputs a hostile
submission saw are read back from the instructor's record (which keeps every message), the
places from the notebooks these tests build, the misconception counts from hand-made records.

The hostile submissions run through the jail (:func:`autograder.batch.grade_class`): a
``wrap_angle`` that raises with its inputs in the message, a ``scan_to_points`` that raises an
exception class named after its inputs; one that ends its process with an exit code made of its
inputs, one that returns an object whose type name is made of them. At the default level
(``reasons``) none of it may reach ``feedback.md``, ``feedback.html`` or ``results.json``; at
``full`` the messages must (so the scan can fail).
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import stat
from pathlib import Path
from typing import Any

import nbformat
import pytest
from submissions import NAME, SCAN_OK, WRAP_OK, code, notebook

from autograder.analytics import class_summary, distribution_png
from autograder.batch import grade_class, write_atomic
from autograder.cells import MESSAGE_LIMIT, Place
from autograder.grade import HIDDEN_DIR, CodeCells, GradingError, run_hidden_tests
from autograder.jail import Limits
from autograder.jail.limits import Kind
from autograder.manifest import REPO
from autograder.plugin import TestOutcome, title_of
from autograder.reasons import check_level, clean_message, student_text
from autograder.reports import feedback_view, gradescope_results, summary, summary_markdown

LIMITS = Limits(call_timeout=5.0, cell_timeout=30.0, notebook_timeout=120.0)
SECRET = "(39.0976, 16.2336)"


# ----------------------------------------------------------------------------- typed outcomes
def outcome(**changes: Any) -> TestOutcome:
    """A failed test of ``bresenham`` whose message quotes a hidden input."""
    base = TestOutcome(
        name="test_bresenham_matches_ref",
        exercise="bresenham",
        points=0,
        max_points=1,
        passed=False,
        message=f"bresenham{SECRET} gave [274, 284], expected [273, 283]",
        kind=Kind.FAILED,
        title="The contract's cells in order.",
        hint="Step along the major axis.",
    )
    return dataclasses.replace(base, **changes)


ERROR = outcome(
    kind=Kind.ERROR,
    function="bresenham",
    exc_type="ValueError",
    exc_message=SECRET,
    message=f"bresenham raised ValueError: {SECRET} (cell 12, line 7)",
    cell=12,
    line=7,
    place=Place(9, "bresenham", 7),
)
KINDS = {
    Kind.FAILED: (outcome(), "wrong answer"),
    Kind.ERROR: (ERROR, "your bresenham raised ValueError in your bresenham cell ([9], line 7)"),
    Kind.NOT_IMPLEMENTED: (
        outcome(kind=Kind.NOT_IMPLEMENTED, message="not implemented yet"),
        "not implemented yet",
    ),
    Kind.MISSING: (
        outcome(kind=Kind.MISSING, function="bresenham", message=f"forged {SECRET}"),
        "missing: no function named bresenham",
    ),
    Kind.BOUNDARY: (
        outcome(kind=Kind.BOUNDARY, function="bresenham", message=f"a T{SECRET} cannot be"),
        "your bresenham returned something that cannot be graded",
    ),
    Kind.TIMEOUT: (
        outcome(kind=Kind.TIMEOUT, function="bresenham", message=f"ran {SECRET}"),
        "timeout: bresenham ran longer than its time limit",
    ),
    Kind.CRASH: (
        outcome(kind=Kind.CRASH, function="bresenham", message="its process exited (code 57)"),
        "crash: bresenham ended the notebook's process",
    ),
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_the_default_level_names_the_kind_and_quotes_nothing(kind: Kind) -> None:
    t, expected = KINDS[kind]
    text = student_text(t)
    assert text.startswith(expected), text
    assert "39.0976" not in text and "274" not in text and "57" not in text
    assert len(text) <= MESSAGE_LIMIT


def test_the_full_level_adds_the_message_cut_and_cleaned() -> None:
    assert student_text(outcome(), "full") == f"wrong answer: {outcome().message}"
    assert student_text(ERROR, "full").endswith(f"([9], line 7): {SECRET}")
    long = outcome(message="x" * 5000)
    assert len(student_text(long, "full")) <= MESSAGE_LIMIT
    assert student_text(outcome(passed=True, kind=Kind.OK, message=""), "full") == ""
    not_done = KINDS[Kind.NOT_IMPLEMENTED][0]
    assert student_text(not_done, "full") == "not implemented yet"


def test_an_exception_class_of_the_students_own_is_not_named_by_default() -> None:
    leak = dataclasses.replace(ERROR, exc_type="Leak_390976_162336")
    assert "Leak" not in student_text(leak) and "a class of its own" in student_text(leak)
    assert "Leak_390976_162336" in student_text(leak, "full")
    for builtin in ("KeyError", "ZeroDivisionError", "LinAlgError"):
        assert builtin in student_text(dataclasses.replace(ERROR, exc_type=builtin))


def test_the_graders_own_missing_message_is_kept() -> None:
    named = outcome(kind=Kind.MISSING, message="the notebook defines no function named bresenham")
    assert student_text(named) == "missing: the notebook defines no function named bresenham"
    typed = outcome(
        kind=Kind.MISSING, message="the notebook's bresenham is a float, not a function"
    )
    assert student_text(typed).endswith("is a float, not a function")


def test_levels_are_checked() -> None:
    assert check_level("full") == "full"
    with pytest.raises(ValueError, match=r"feedback must be one of reasons, full, found 'all'"):
        check_level("all")
    with pytest.raises(ValueError, match="feedback must be"):
        student_text(outcome(), "verbose")


def test_clean_message_shows_numpy_plainly_and_no_grader_paths(tmp_path: Path) -> None:
    text = clean_message(
        f"np.float64(inf) != np.int64(3), np.True_; {HIDDEN_DIR}/test_01_grids.py line 4; "
        f"{REPO}/solutions/grids.py; {tmp_path}/labkit-jail-1/data.csv; /usr/lib/x/y.py"
    )
    assert text.startswith("inf != 3, True; test_01_grids.py line 4; grids.py; data.csv; y.py")
    for path in (str(REPO), str(HIDDEN_DIR), str(tmp_path), "/usr/lib"):
        assert path not in text
    assert clean_message("ranges [-pi, pi)/2 at 0.5 m/s, see https://x.org/a/b") == (
        "ranges [-pi, pi)/2 at 0.5 m/s, see https://x.org/a/b"
    )


def test_outcomes_read_back_from_records() -> None:
    assert TestOutcome.from_dict(dataclasses.asdict(ERROR)) == ERROR
    old = {
        "name": "test_grid_traversal_matches_ref",
        "exercise": "grid_traversal",
        "points": 0,
        "max_points": 1,
        "passed": False,
        "message": "m",
        "kind": "no such kind",
        "visibility": "sometimes",
    }
    read = TestOutcome.from_dict(old)  # a record of an earlier version, or tampered
    assert read.bonus is True  # the catalogue's: grid_traversal is the bonus of notebook 01
    assert (read.kind, read.visibility, read.place, read.title) == (
        Kind.FAILED,
        "visible",
        None,
        "",
    )


def test_titles_are_the_docstrings_first_sentence() -> None:
    doc = """``world_to_cell`` gives x first: [ix, iy]. Then more.

    For the instructor: the cases are drawn from seed 1.
    """
    assert title_of(doc, "test_x") == "world_to_cell gives x first: [ix, iy]."
    assert title_of("One line, no full stop", "test_x") == "One line, no full stop"
    assert title_of("", "test_cell_to_world_centres") == "cell to world centres"
    assert len(title_of("word " * 200, "t")) <= 200


# ----------------------------------------------------------------------------- places
def test_places_are_the_cells_numbers_after_restart_and_run_all() -> None:
    nb = nbformat.v4.new_notebook()
    new = nbformat.v4
    nb.cells = [
        new.new_markdown_cell("# 01"),  # 0: no number
        new.new_code_cell("import numpy as np"),  # 1: [1]
        new.new_code_cell("   \n"),  # 2: blank, not run, no number
        new.new_markdown_cell("## (a)"),  # 3
        code("def world_to_cell(p, o, r):\n    x = 1\n    return 1 / 0", "world_to_cell"),  # [2]
        new.new_code_cell("def bresenham(x0, y0, x1, y1):\n    pass"),  # 5: [3], untagged
        new.new_code_cell("def helper():\n    pass\ndef other():\n    pass"),  # 6: [4]
    ]
    cells = CodeCells(nb)
    assert cells.place(4, 3) == Place(2, "world_to_cell", 3)
    assert cells.place(4, 3).describe() == "in your world_to_cell cell ([2], line 3)"
    assert cells.place(5, 2) == Place(3, "bresenham", 2)  # found by the function it defines
    assert cells.place(6, 1) == Place(4, "", 1)
    assert cells.place(6, 1).describe() == "in cell [4], line 1"
    assert cells.place(4, 4) is None  # beyond the cell's last line: forged
    assert cells.place(4, 0) is None and cells.place(0, 1) is None and cells.place(2, 1) is None
    assert cells.place(99, 1) is None and cells.place(None, 1) is None


# ----------------------------------------------------------------------------- markers
HIDDEN_00 = '''
import pytest

pytestmark = pytest.mark.exercise("wrap_angle")


@pytest.mark.points(3)
@pytest.mark.misconception("degrees instead of radians")
@pytest.mark.hint("np.pi, not 180.")
@pytest.mark.visibility("after_due_date")
def test_wrap(student):
    """Angles come back in [-pi, pi). More text.

    Not for students.
    """
    assert student.wrap_angle(4.0) < 3.2, "wrap_angle(4.0) = secret"


@pytest.mark.points(1)
def test_plain(student):
    assert student.wrap_angle(0.0) == 0.0


@pytest.mark.exercise("scan_to_points")
@pytest.mark.points(6)
@pytest.mark.visibility("{visibility}")
def test_scan(student):
    """Points."""
    student.scan_to_points(1, 2, 3, 4, 5, 6)
'''


def hidden(tmp_path: Path, visibility: str = "hidden") -> Path:
    folder = tmp_path / "hidden"
    folder.mkdir()
    (folder / "test_00_robot_world.py").write_text(HIDDEN_00.replace("{visibility}", visibility))
    return folder


def test_markers_become_typed_fields(tmp_path: Path) -> None:
    def scan_to_points(*args: Any) -> None:
        raise RuntimeError("in the scan")

    namespace = {"wrap_angle": lambda a: a, "scan_to_points": scan_to_points}
    tests = {
        t.name: t
        for t in run_hidden_tests("00_robot_world", namespace, hidden_dir=hidden(tmp_path))
    }
    wrap, plain, scan = tests["test_wrap"], tests["test_plain"], tests["test_scan"]
    assert (wrap.passed, wrap.kind, wrap.message) == (
        False,
        Kind.FAILED,
        "wrap_angle(4.0) = secret",
    )
    assert wrap.title == "Angles come back in [-pi, pi)."
    assert (wrap.misconception, wrap.hint, wrap.visibility) == (
        "degrees instead of radians",
        "np.pi, not 180.",
        "after_due_date",
    )
    assert (plain.passed, plain.title, plain.visibility, plain.misconception) == (
        True,
        "plain",
        "visible",
        "",
    )
    assert (scan.kind, scan.function, scan.exc_type, scan.exc_message, scan.visibility) == (
        Kind.ERROR,
        "scan_to_points",
        "RuntimeError",
        "in the scan",
        "hidden",
    )
    assert not any(t.bonus for t in tests.values())


def test_a_visibility_gradescope_does_not_know_is_refused(tmp_path: Path) -> None:
    namespace = {"wrap_angle": lambda a: a, "scan_to_points": lambda *a: None}
    with pytest.raises(GradingError, match=r"visibility\('later'\): expected one of visible"):
        run_hidden_tests("00_robot_world", namespace, hidden_dir=hidden(tmp_path, "later"))


# ----------------------------------------------------------------------------- reports
def record_of(tests: list[TestOutcome], student: str = "ann") -> dict[str, Any]:
    return {
        "student": student,
        "problems": [],
        "seconds": 1.0,
        "notebooks": {
            "01_grids_and_bresenham": {
                "file": "01.ipynb",
                "total": sum(t.points for t in tests),
                "tests": [dataclasses.asdict(t) for t in tests],
                "cell_errors": [],
            }
        },
    }


def test_hidden_tests_are_counted_not_listed_and_gradescope_keeps_visibilities() -> None:
    tests = [
        outcome(),
        outcome(name="test_secret", title="Secret property.", visibility="hidden"),
        outcome(
            name="test_later",
            passed=True,
            points=1,
            kind=Kind.OK,
            message="",
            visibility="after_published",
        ),
    ]
    view = feedback_view(record_of(tests))
    (nb,) = view["notebooks"]
    assert [t["name"] for t in nb["tests"]] == ["test_bresenham_matches_ref", "test_later"]
    assert nb["hidden"] == {"count": 1, "points": "0", "max_points": "1"}
    results = gradescope_results(record_of(tests))
    assert [t["visibility"] for t in results["tests"]] == ["visible", "hidden", "after_published"]
    assert results["tests"][0]["output"] == "wrong answer\nHint: Step along the major axis."


def test_a_bonus_test_is_extra_credit() -> None:
    bonus = outcome(
        exercise="grid_traversal", bonus=True, passed=True, points=1, kind=Kind.OK, message=""
    )
    normal = outcome(passed=True, points=1, kind=Kind.OK, message="")
    view = feedback_view(record_of([normal, bonus]))
    assert view["notebooks"][0]["points"] == "2 / 1 + 1 bonus"
    tests = gradescope_results(record_of([normal, bonus]))["tests"]
    assert [(t["score"], t["max_score"], t["status"]) for t in tests] == [
        (1, 1, "passed"),
        (1, 0, "passed"),
    ]
    assert "(bonus)" in tests[1]["name"] and tests[1]["extra_data"]["bonus_points"] == 1


def test_misconceptions_count_each_student_once_and_only_for_wrong_answers() -> None:
    rounding = "round() instead of floor()"
    ann = record_of(  # two tests name the same mistake: ann counts once
        [
            outcome(exercise="world_to_cell", misconception=rounding),
            outcome(exercise="world_to_cell", name="t2", misconception=rounding),
            outcome(exercise="world_to_cell", name="t3", passed=True, points=1, kind=Kind.OK),
        ],
        "ann",
    )
    bob = record_of(  # a stub and an exception are no misconception
        [
            outcome(exercise="world_to_cell", misconception=rounding, kind=Kind.NOT_IMPLEMENTED),
            outcome(exercise="world_to_cell", name="t2", misconception=rounding, kind=Kind.ERROR),
            outcome(exercise="world_to_cell", name="t3", passed=True, points=1, kind=Kind.OK),
        ],
        "bob",
    )
    cid = record_of([outcome(exercise="world_to_cell", misconception=rounding)], "cid")
    s = class_summary([ann, bob, cid])
    w2c = s["exercises"]["world_to_cell"]
    assert w2c["misconceptions"] == [{"text": rounding, "students": 2}]
    assert (w2c["students"], w2c["distribution"]) == (3, [[0.0, 1], [1.0, 2]])
    assert (w2c["mean"], w2c["median"]) == (0.67, 1.0)
    text = summary_markdown(summary([ann, bob, cid], [], 1.0), [ann, bob, cid])
    assert "world\\_to\\_cell: 2 of 3 students: round() instead of floor()" in text
    for raw in ("[]", "{", "}", "<Kind", "Kind."):
        assert raw not in text, raw


def test_distribution_plots_are_inline_pngs_and_deterministic() -> None:
    import base64

    uri = distribution_png((0.0, 1.5, 3.0, 3.0), 3.0)
    assert uri.startswith("data:image/png;base64,")
    assert base64.b64decode(uri.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    distribution_png.cache_clear()
    assert distribution_png((0.0, 1.5, 3.0, 3.0), 3.0) == uri


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_reports_follow_the_umask_and_the_gradebook_stays_private(
    tmp_path: Path, umask: int
) -> None:
    old = os.umask(umask)
    try:
        write_atomic(tmp_path / "feedback.html", "x", public=True)
        write_atomic(tmp_path / "grades.csv", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "feedback.html").stat().st_mode) == 0o666 & ~umask
    assert stat.S_IMODE((tmp_path / "grades.csv").stat().st_mode) == 0o600


# ----------------------------------------------------------------------------- hostile, jailed
LEAK_MESSAGE = (
    "def wrap_angle(angle):\n"
    "    raise ValueError(repr(np.round(np.ravel(np.asarray(angle, float))[:3], 4).tolist()))\n"
)
LEAK_CLASS = (
    "def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):\n"
    "    digits = str(int(abs(float(np.ravel(pose)[0])) * 1e4))\n"
    "    raise type('Leak_' + digits, (Exception,), {})(digits)\n"
)
LEAK_EXIT = (
    "import os\n"
    "def wrap_angle(angle):\n"
    "    os._exit(int(abs(float(np.ravel(np.asarray(angle, float))[0])) * 7) % 200 + 3)\n"
)
LEAK_TYPE = (
    "def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):\n"
    "    digits = str(int(abs(float(np.ravel(pose)[0])) * 1e4))\n"
    "    return type('T' + digits, (), {})()\n"
)


def secrets_of(record: dict[str, Any]) -> set[str]:
    """What the hostile code put into what it raised, from the instructor's record."""
    found: set[str] = set()
    for nb in record["notebooks"].values():
        for t in nb["tests"]:
            text = f"{t['message']} {t.get('exc_message', '')} {t.get('exc_type', '')}"
            found |= set(re.findall(r"-?\d+\.\d{3,}", text))  # decimals of the inputs
            found |= set(re.findall(r"\b(?:Leak|T)_?\d{3,}\b", text))  # class and type names
            found |= {f"code {c}" for c in re.findall(r"\(code (\d+)\)", text)}  # exit codes
    return found


def student_texts(folder: Path) -> str:
    results = json.loads((folder / "results.json").read_text())
    outputs = [t["output"] for t in results["tests"]] + [t["name"] for t in results["tests"]]
    page = (folder / "feedback.html").read_text()
    return "\n".join([(folder / "feedback.md").read_text(), page, *outputs, results["output"]])


@pytest.fixture(scope="module")
def hostile(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("hostile")
    subs = root / "submissions"
    for student, wrap, scan in (
        ("raiser", LEAK_MESSAGE, LEAK_CLASS),
        ("exiter", LEAK_EXIT, LEAK_TYPE),
    ):
        (subs / student).mkdir(parents=True)
        nb = notebook(code(wrap, "wrap_angle"), code(scan, "scan_to_points"))
        nbformat.write(nb, subs / student / NAME)
    grade_class(subs, root / "reports", jobs=2, limits=LIMITS)
    return root


@pytest.mark.parametrize("student", ["raiser", "exiter"])
def test_hostile_messages_do_not_reach_the_students_reports(hostile: Path, student: str) -> None:
    folder = hostile / "reports" / "students" / student
    record = json.loads((folder / "record.json").read_text())
    secrets = secrets_of(record)
    assert len(secrets) >= 2, f"the hostile code leaked nothing into the record: {record}"
    shown = student_texts(folder)
    leaked = sorted(s for s in secrets if s in shown)
    assert not leaked, f"hidden inputs in {student}'s reports at the default level: {leaked}"
    assert "wrap_angle" in shown and "scan_to_points" in shown  # the reports are there


def test_the_full_level_shows_the_messages(hostile: Path, tmp_path: Path) -> None:
    copy = tmp_path / "reports"
    shutil.copytree(hostile / "reports", copy)
    grade_class(hostile / "submissions", copy, limits=LIMITS, feedback="full")  # no regrading
    folder = copy / "students" / "raiser"
    record = json.loads((folder / "record.json").read_text())
    messages = [
        t["exc_message"] for t in record["notebooks"]["00_robot_world"]["tests"] if t["exc_message"]
    ]
    assert messages and all(m in student_texts(folder) for m in messages)
    assert any(s in student_texts(folder) for s in secrets_of(record))  # the scan can fail


def test_a_clean_notebook_gets_no_warning_lines(tmp_path: Path) -> None:
    subs = tmp_path / "subs"
    (subs / "ok").mkdir(parents=True)
    nbformat.write(
        notebook(code(WRAP_OK, "wrap_angle"), code(SCAN_OK, "scan_to_points")), subs / "ok" / NAME
    )
    grade_class(subs, tmp_path / "out", limits=LIMITS)
    md = (tmp_path / "out" / "students" / "ok" / "feedback.md").read_text()
    from labkit.exercises import CATALOGUE

    marked = sum(e.points for e in CATALOGUE if not e.bonus)  # 69 for notebooks 00-04, 89 with 05
    bonus = sum(e.points for e in CATALOGUE if e.bonus)
    assert "✘" not in md and f"Total: 10 / {marked:g} + {bonus:g} bonus" in md
    assert "[How the class did](../../summary.md)" in md
    page = (tmp_path / "out" / "summary.html").read_text()
    assert 'href="students/ok/feedback.html"' in page
