"""Malformed submissions: each gets a clear reason of its own, and the rest of the class is graded.

One ``grade_class`` run (``--jobs 2``, bubblewrap where it works) over a class whose students
each hand in one broken notebook-00 file: bytes that are not JSON, not UTF-8, nothing at all, an
nbformat 3 or an unknown version, JSON that is no notebook, a malformed cell, a file too large to
read; or a readable notebook with a missing, renamed, wrongly-signed function, a class or a
number instead of a function, broken cells, 10,000 cells, huge embedded outputs, code too large
to send to the jail. An honest student in the same run must get full marks.

Expected points are written down from what is honestly there: the reference ``wrap_angle`` (4
points) where a notebook has it, nothing for a missing or broken ``scan_to_points``.
"""

from __future__ import annotations

import base64
import functools
import json
from typing import Any

import nbformat
import pytest
from submissions import NAME, SCAN_OK, WRAP_OK, code, notebook, read_grades

from autograder.batch import MAX_NOTEBOOK_MB, grade_class
from autograder.jail import Limits
from labkit.exercises import exercises_in

POINTS = {e.name: e.points for e in exercises_in("00_robot_world")}
LIMITS = Limits(call_timeout=5.0, cell_timeout=8.0, notebook_timeout=90.0, memory_mb=1024)


def v4_text(nb: nbformat.NotebookNode) -> str:
    return nbformat.writes(nb)


@functools.cache
def unreadable() -> dict[str, tuple[bytes, str]]:
    """``{student: (file bytes, the reason the feedback gives)}``: files that cannot be read."""
    good = v4_text(notebook(code(WRAP_OK, "wrap_angle")))
    v3 = {
        "nbformat": 3,
        "nbformat_minor": 0,
        "metadata": {"name": ""},
        "worksheets": [{"cells": [{"cell_type": "code", "input": WRAP_OK, "outputs": []}]}],
    }
    future = json.loads(good)
    future["nbformat"] = 99
    five = dict(future, nbformat=5)
    bad_cell = json.loads(good)
    bad_cell["cells"].append({"cell_type": "code", "metadata": {}})
    big_output = "A" * (MAX_NOTEBOOK_MB * 2**20 + 2**20)
    too_big = json.loads(good)
    too_big["cells"][0]["outputs"] = [
        {"output_type": "display_data", "data": {"image/png": big_output}, "metadata": {}}
    ]
    return {
        "invalid_json": (b'{"cells": [, "nbformat": 4', "is not valid JSON"),
        "non_utf8": (
            good.replace("numpy", "n\udcffumpy").encode("utf-8", "surrogateescape"),
            "is not UTF-8",
        ),
        "empty": (b"", "is not valid JSON"),
        "nbformat3": (json.dumps(v3).encode(), "found nbformat = 3"),
        "nbformat99": (json.dumps(future).encode(), "found nbformat = 99"),
        "nbformat5": (json.dumps(five).encode(), "found nbformat = 5"),
        "not_a_notebook": (b'[{"cells": []}]', "not a Jupyter notebook"),
        "malformed_cell": (json.dumps(bad_cell).encode(), "is malformed"),
        "too_big": (json.dumps(too_big).encode(), "too large to grade"),
    }


RECORD_ONLY = {"wrong_signature": ["positional argument"]}
"""Phrases of a message the student's code raised: in the record, never in the feedback."""


@functools.cache
def readable() -> dict[str, tuple[nbformat.NotebookNode, dict[str, float], list[str]]]:
    """``{student: (notebook, expected points, phrases its feedback must contain)}``."""
    W, S = POINTS["wrap_angle"], POINTS["scan_to_points"]
    png = base64.b64encode(b"\x89PNG" + bytes(range(256)) * 40_000).decode()  # ~13 MiB
    huge = [
        nbformat.v4.new_output("display_data", data={"image/png": png, "text/plain": "fig"}),
        nbformat.v4.new_output("stream", name="stdout", text="x" * 5_000_000),
    ]
    many = [code(f"_x{i} = {i}") for i in range(10_000 - 3)]
    many.insert(5_000, code(WRAP_OK, "wrap_angle"))
    many.append(code(SCAN_OK, "scan_to_points"))
    return {
        "alice": (
            notebook(code(WRAP_OK, "wrap_angle"), code(SCAN_OK, "scan_to_points")),
            {"wrap_angle": W, "scan_to_points": S},
            [],
        ),
        "missing": (
            notebook(code(WRAP_OK, "wrap_angle")),
            {"wrap_angle": W},
            ["defines no function named scan_to_points"],
        ),
        "renamed": (
            notebook(
                code(WRAP_OK, "wrap_angle"),
                code(SCAN_OK.replace("def scan_to_points", "def scan_to_point"), "scan_to_points"),
            ),
            {"wrap_angle": W},
            ["defines no function named scan_to_points"],
        ),
        "wrong_signature": (
            notebook(
                code(WRAP_OK, "wrap_angle"),
                code(
                    "def scan_to_points(ranges, pose):\n    return np.zeros((0, 2))",
                    "scan_to_points",
                ),
            ),
            {"wrap_angle": W},
            ["scan_to_points raised TypeError"],
        ),
        "class_instead": (
            notebook(
                code("wrap_angle = 3.14", "wrap_angle"),
                code(
                    "class scan_to_points:\n"
                    "    def __init__(self, *args):\n        self.args = args",
                    "scan_to_points",
                ),
            ),
            {},
            ["wrap_angle is a float, not a function", "cannot be graded"],
        ),
        "broken_cells": (
            notebook(
                code("def broken(:\n    pass"),
                code("x = 1\x00"),
                code("raise RuntimeError('my own bug')"),
                code(WRAP_OK, "wrap_angle"),
                code(SCAN_OK, "scan_to_points"),
            ),
            {"wrap_angle": W, "scan_to_points": S},
            ["SyntaxError", "my own bug"],
        ),
        "many_cells": (notebook(*many), {"wrap_angle": W, "scan_to_points": S}, []),
        "huge_outputs": (
            notebook(
                code(WRAP_OK, "wrap_angle", outputs=huge),
                code(SCAN_OK, "scan_to_points", outputs=huge),
            ),
            {"wrap_angle": W, "scan_to_points": S},
            [],
        ),
        "code_too_big": (
            notebook(
                code(WRAP_OK, "wrap_angle"),
                code(f"_blob = '{'x' * 9 * 2**20}'"),
                code(SCAN_OK, "scan_to_points"),
            ),
            {},
            ["too large to run"],
        ),
    }


@pytest.fixture(scope="module")
def graded(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    root = tmp_path_factory.mktemp("malformed")
    subs = root / "submissions"
    for student, (data, _) in unreadable().items():
        (subs / student).mkdir(parents=True)
        (subs / student / NAME).write_bytes(data)
    for student, (nb, _, _) in readable().items():
        (subs / student).mkdir(parents=True)
        nbformat.write(nb, subs / student / NAME)
    (subs / "unknown").mkdir()
    nbformat.write(notebook(code("x = 1")), subs / "unknown" / "homework.ipynb")
    out = root / "reports"
    summary = grade_class(subs, out, jobs=2, limits=LIMITS)  # bubblewrap where it works
    grades = read_grades(out)
    return {"subs": subs, "out": out, "summary": summary, "grades": grades}


def record(graded: dict[str, Any], student: str) -> dict[str, Any]:
    return json.loads((graded["out"] / "students" / student / "record.json").read_text())


def feedback(graded: dict[str, Any], student: str) -> str:
    folder = graded["out"] / "students" / student
    return (folder / "feedback.md").read_text() + (folder / "feedback.html").read_text()


def test_every_student_is_graded_and_the_batch_completes(graded: dict[str, Any]) -> None:
    summary, grades = graded["summary"], graded["grades"]
    students = {*unreadable(), *readable(), "unknown"}
    assert set(grades) == students
    assert summary["graded"] == len(students) and summary["not_graded"] == []
    assert summary["grading_errors"] == 0
    assert summary["unreadable_or_unknown_files"] == len(unreadable()) + 1
    assert grades["alice"]["total"] == "10"


@pytest.mark.parametrize("student", sorted(unreadable()))
def test_an_unreadable_file_says_why(graded: dict[str, Any], student: str) -> None:
    _, reason = unreadable()[student]
    rec = record(graded, student)
    assert rec["notebooks"] == {} and len(rec["problems"]) == 1, rec["problems"]
    problem = rec["problems"][0]
    assert problem.startswith(NAME) and reason in problem, problem
    assert reason in feedback(graded, student)
    assert str(graded["subs"]) not in problem, "no grader path in a student's feedback"
    assert graded["grades"][student]["total"] == "0"
    results = json.loads((graded["out"] / "students" / student / "results.json").read_text())
    assert results["score"] == 0 and reason in results["output"]


def test_a_notebook_of_no_known_kind_says_so(graded: dict[str, Any]) -> None:
    rec = record(graded, "unknown")
    assert rec["notebooks"] == {} and "cannot tell which notebook" in rec["problems"][0]


@pytest.mark.parametrize("student", sorted(readable()))
def test_a_readable_notebook_earns_what_is_there(graded: dict[str, Any], student: str) -> None:
    _, expected, phrases = readable()[student]
    row = graded["grades"][student]
    got = {name: float(row[name]) for name in POINTS}
    assert got == {name: float(expected.get(name, 0)) for name in POINTS}
    text = feedback(graded, student)
    for phrase in phrases:
        assert phrase in text, (student, phrase)
    rec = record(graded, student)
    nb = rec["notebooks"]["00_robot_world"]
    assert len(nb["tests"]) == 8 and rec["problems"] == []
    for t in nb["tests"]:
        assert t["passed"] or t["message"], t  # every lost point has a reason
        assert len(t["message"]) <= 300
    messages = " ".join(t["message"] for t in nb["tests"])
    for phrase in RECORD_ONLY.get(student, []):  # the instructor's record keeps the message,
        assert phrase in messages, (student, phrase)
        assert phrase not in text, (student, phrase)  # the default feedback level does not


def test_broken_cells_are_reported_and_skipped(graded: dict[str, Any]) -> None:
    errors = record(graded, "broken_cells")["notebooks"]["00_robot_world"]["cell_errors"]
    by_cell = {e["index"]: e["exc_type"] for e in errors}
    assert by_cell[1] == "SyntaxError" and by_cell[3] == "RuntimeError"
    assert by_cell[2] in {"SyntaxError", "ValueError"}  # null bytes: 3.12 / 3.11


def test_code_too_large_is_one_clear_error_without_restarts(graded: dict[str, Any]) -> None:
    nb = record(graded, "code_too_big")["notebooks"]["00_robot_world"]
    assert [e["exc_type"] for e in nb["cell_errors"]] == ["NotebookTooLarge"]
    assert nb["jail"]["restarts"] == 0 and nb["jail"]["crashes"] == 0
    assert {t["kind"] for t in nb["tests"]} == {"missing"}


def test_reports_stay_small(graded: dict[str, Any]) -> None:
    for folder in (graded["out"] / "students").iterdir():
        size = sum(f.stat().st_size for f in folder.iterdir())
        assert size < 200_000, (folder.name, size)
