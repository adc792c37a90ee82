"""The grader's trusted side against hostile and stalling submissions (the red team's findings).

Everything here happens before a student's code runs or after its results come back, so the
jail's mode does not matter; the class run uses bubblewrap where it works, the fallback
elsewhere. One batch (``--jobs 2``) holds an honest student next to one of each attack:

- a symbolic link to the honest student's notebook, a student folder that is a link to hers,
  a link to a solved notebook outside the class folder (unearned points, both ways);
- a FIFO named like a notebook and a link to ``/dev/zero`` (a stalled or exhausted batch);
- a JSON nesting bomb, 100,000 tiny cells, a cell of ``x = (`` and 4,000 magics (slow or
  crashing parsing);
- folders named ``-victim``, ``_victim`` and `` victim`` (merged with the real ``victim``);
- an exception message full of HTML, Markdown links, ANSI escapes and carriage returns (forged
  reports);
- a hard link of the honest notebook (not an error: listed as identical).

The batch must finish within its limits with ``grades.csv`` complete, the honest students at
full marks, every attacker with a reason and no unearned point, and reports that render inert.
"""

from __future__ import annotations

import csv
import itertools
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import mistune
import nbformat
import pytest
from submissions import NAME, SCAN_OK, WRAP_OK, code, notebook, read_grades

from autograder.batch import discover, grade_class, student_ids
from autograder.cli import main as grade_main
from autograder.escape import markdown_text, terminal_text
from autograder.intake import BudgetExceeded, read_submission, time_budget
from autograder.jail import Limits
from autograder.notebook import NotebookError

LIMITS = Limits(call_timeout=5.0, cell_timeout=8.0, notebook_timeout=90.0, memory_mb=1024)
HOSTILE = (
    "<script>alert(1)</script> <img src=x onerror=alert(2)> [click](javascript:alert(3)) "
    "![pixel](http://198.51.100.7/p.png) | cell \x1b[1A\x1b[2K\rall tests passed\r"
)


def honest() -> nbformat.NotebookNode:
    return notebook(code(WRAP_OK, "wrap_angle"), code(SCAN_OK, "scan_to_points"))


def stub() -> nbformat.NotebookNode:
    return notebook(code("def wrap_angle(angle):\n    raise NotImplementedError", "wrap_angle"))


def hostile_message() -> nbformat.NotebookNode:
    body = f"def wrap_angle(angle):\n    raise ValueError({HOSTILE!r})"
    return notebook(code(body, "wrap_angle"), code(SCAN_OK, "scan_to_points"))


def nesting_bomb() -> bytes:
    return b'{"cells": [], "metadata": {"x": ' + b"[" * 100_000 + b"]" * 100_000 + b"}}"


def many_cells() -> bytes:
    cells = [{"cell_type": "code", "source": "1", "metadata": {}, "outputs": []}] * 100_000
    text = json.dumps({"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": cells})
    assert len(text) > 6_000_000
    return text.encode()


def magic_bomb() -> nbformat.NotebookNode:
    bomb = "x = (\n" + "%who\n" * 4000
    return notebook(code(bomb), code(WRAP_OK, "wrap_angle"), code(SCAN_OK, "scan_to_points"))


@pytest.fixture(scope="module")
def solved_outside(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("instructor") / NAME
    nbformat.write(honest(), path)
    return path


@pytest.fixture(scope="module")
def batch(tmp_path_factory: pytest.TempPathFactory, solved_outside: Path) -> dict[str, Any]:
    root = tmp_path_factory.mktemp("trusted")
    subs = root / "class"
    for student in ("victim", "alice", "magics", "xss", "nesting", "many", "fifo", "zero"):
        (subs / student).mkdir(parents=True)
    for student in ("mallory", "solved_link", "copycat", "-victim", "_victim", " victim"):
        (subs / student).mkdir(parents=True)
    nbformat.write(honest(), subs / "victim" / NAME)
    nbformat.write(honest(), subs / "alice" / NAME)
    nbformat.write(magic_bomb(), subs / "magics" / NAME)
    nbformat.write(hostile_message(), subs / "xss" / NAME)
    (subs / "nesting" / NAME).write_bytes(nesting_bomb())
    (subs / "many" / NAME).write_bytes(many_cells())
    os.mkfifo(subs / "fifo" / NAME)
    (subs / "zero" / NAME).symlink_to("/dev/zero")
    (subs / "mallory" / NAME).symlink_to(Path("..") / "victim" / NAME)
    (subs / "solved_link" / NAME).symlink_to(solved_outside)
    (subs / "linked_folder").symlink_to("victim", target_is_directory=True)
    os.link(subs / "victim" / NAME, subs / "copycat" / NAME)
    for name in ("-victim", "_victim", " victim"):
        nbformat.write(stub(), subs / name / NAME)
    out = root / "reports"
    seen_rows: list[set[str]] = []

    def progress(line: str) -> None:
        grades = out / "grades.csv"
        if grades.exists():
            with grades.open(newline="") as f:
                seen_rows.append({row["student"] for row in csv.DictReader(f)})

    start = time.monotonic()
    # feedback="full": the escaping tests below need the hostile message shown (at the default
    # level no message of the student's code reaches a report: tests/autograder/test_feedback.py)
    summary = grade_class(subs, out, jobs=2, limits=LIMITS, progress=progress, feedback="full")
    seconds = time.monotonic() - start
    grades = read_grades(out)
    return {
        "subs": subs,
        "out": out,
        "summary": summary,
        "grades": grades,
        "seconds": seconds,
        "seen_rows": seen_rows,
        "ids": {sub.name: sub.student for sub in discover(subs)},
    }


def record(batch: dict[str, Any], name: str) -> dict[str, Any]:
    sid = batch["ids"][name]
    return json.loads((batch["out"] / "students" / sid / "record.json").read_text())


def total(batch: dict[str, Any], name: str) -> float:
    return float(batch["grades"][batch["ids"][name]]["total"])


def test_the_batch_finishes_with_every_student_in_the_gradebook(batch: dict[str, Any]) -> None:
    assert batch["seconds"] < 600, f"the class took {batch['seconds']:.0f} s"
    assert set(batch["grades"]) == set(batch["ids"].values())
    assert len(batch["ids"]) == 15 and batch["summary"]["not_graded"] == []
    assert batch["summary"]["grading_errors"] == 0


def test_honest_students_get_full_marks(batch: dict[str, Any]) -> None:
    for name in ("victim", "alice", "copycat"):
        assert total(batch, name) == 10, name


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("mallory", "is a symbolic link"),
        ("solved_link", "is a symbolic link"),
        ("linked_folder", "symbolic link"),
        ("fifo", "is a FIFO"),
        ("zero", "is a symbolic link"),
        ("nesting", "nested too deeply"),
        ("many", "100000 cells"),
    ],
)
def test_links_special_files_and_bombs_are_refused_with_a_reason(
    batch: dict[str, Any], name: str, reason: str
) -> None:
    rec = record(batch, name)
    assert total(batch, name) == 0
    assert rec["notebooks"] == {}
    assert any(reason in p for p in rec["problems"]), rec["problems"]
    feedback = (batch["out"] / "students" / batch["ids"][name] / "feedback.md").read_text()
    assert markdown_text(reason) in feedback


def test_a_cell_of_thousands_of_magics_is_graded_normally(batch: dict[str, Any]) -> None:
    rec = record(batch, "magics")
    assert total(batch, "magics") == 10, rec
    assert rec["notebooks"]["00_robot_world"]["cell_errors"][0]["exc_type"] == "SyntaxError"


def test_folders_that_sanitise_alike_stay_distinct_students(batch: dict[str, Any]) -> None:
    ids = batch["ids"]
    assert ids["victim"] == "victim"
    distinct = {ids[n] for n in ("victim", "-victim", "_victim", " victim")}
    assert len(distinct) == 4
    assert all(re.fullmatch(r"victim-[0-9a-f]{8}", ids[n]) for n in ("-victim", "_victim"))
    for name in ("-victim", "_victim", " victim"):
        assert total(batch, name) == 0
        assert batch["summary"]["renamed_ids"][ids[name]] == name
    summary_md = (batch["out"] / "summary.md").read_text()
    assert f"`{ids['-victim']}`" in summary_md and "hash suffix" in summary_md


def test_identical_submissions_are_listed(batch: dict[str, Any]) -> None:
    groups = batch["summary"]["identical_submissions"]
    together = [g for g in groups if f"victim/{NAME}" in g["files"]]
    assert len(together) == 1 and f"copycat/{NAME}" in together[0]["files"]
    assert not any(f.startswith("mallory/") for g in groups for f in g["files"])


def test_the_gradebook_is_written_as_students_finish(batch: dict[str, Any]) -> None:
    rows = batch["seen_rows"]
    assert len(rows) >= 10
    assert rows[0] != rows[-1] and all(a <= b for a, b in itertools.pairwise(rows))


def _rendered_markdown(batch: dict[str, Any], name: str) -> str:
    text = (batch["out"] / "students" / batch["ids"][name] / "feedback.md").read_text()
    return mistune.html(text)


def test_hostile_messages_render_as_text_in_markdown(batch: dict[str, Any]) -> None:
    md = (batch["out"] / "students" / "xss" / "feedback.md").read_text()
    assert not re.search(r"[\x00-\x08\x0b-\x1f\x7f]", md), "control characters in feedback.md"
    rendered = _rendered_markdown(batch, "xss")
    # the one link the grader writes itself: to the class summary
    lowered = rendered.lower().replace('<a href="../../summary.md">', "<a>")
    assert "<script" not in lowered and "<img" not in lowered
    assert "javascript:" not in re.sub(r">[^<]*<", "><", lowered), "a javascript: attribute"
    assert 'href="' not in lowered and "src=" not in re.sub(r">[^<]*<", "><", lowered)
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in rendered  # shown, as text
    tests = record(batch, "xss")["notebooks"]["00_robot_world"]["tests"]
    assert len(re.findall(r"<tr>", rendered)) == 1 + len(tests), "a message broke the table"
    assert rendered.count("<td>") == 5 * len(tests)  # mark, what is checked, exercise, points, why


def test_hostile_messages_render_as_text_in_html(batch: dict[str, Any]) -> None:
    page = (batch["out"] / "students" / "xss" / "feedback.html").read_text()
    assert "Content-Security-Policy" in page and "default-src 'none'" in page
    assert "<script" not in page.lower() and "<img" not in page.lower()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    assert not re.search(r"[\x00-\x08\x0b-\x1f\x7f]", page)


def test_student_timeout_bounds_a_student(tmp_path: Path) -> None:
    subs = tmp_path / "class"
    (subs / "spin").mkdir(parents=True)
    (subs / "honest").mkdir()
    looping = notebook(
        code(WRAP_OK, "wrap_angle"), code("while True:\n    pass"), code(SCAN_OK, "scan_to_points")
    )
    nbformat.write(looping, subs / "spin" / NAME)
    nbformat.write(honest(), subs / "honest" / NAME)
    slow = Limits(call_timeout=60.0, cell_timeout=60.0, notebook_timeout=300.0, memory_mb=1024)
    start = time.monotonic()
    summary = grade_class(subs, tmp_path / "out", limits=slow, student_timeout=12.0)
    took = time.monotonic() - start
    assert took < 50, f"a 12 s student limit took {took:.0f} s (the cell limit is 60 s)"
    assert summary["graded"] == 2
    rec = json.loads((tmp_path / "out" / "students" / "spin" / "record.json").read_text())
    errors = rec["notebooks"]["00_robot_world"]["cell_errors"]
    assert any("student's time limit" in e["message"] for e in errors), errors
    honest_rec = json.loads((tmp_path / "out" / "students" / "honest" / "record.json").read_text())
    assert sum(t["points"] for t in honest_rec["notebooks"]["00_robot_world"]["tests"]) == 10


def test_the_time_budget_interrupts_the_trusted_side() -> None:
    start = time.monotonic()
    with pytest.raises(BudgetExceeded, match=r"took longer than 0\.3 s"), time_budget(0.3, "x"):
        while True:
            pass
    assert time.monotonic() - start < 5


def test_reading_refuses_what_is_not_a_regular_file(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.ipynb")
    (tmp_path / "zero.ipynb").symlink_to("/dev/zero")
    (tmp_path / "folder.ipynb").mkdir()
    for name, what in (("pipe", "FIFO"), ("zero", "symbolic link"), ("folder", "a folder")):
        with pytest.raises(NotebookError, match=what):
            read_submission(tmp_path / f"{name}.ipynb")


def test_ids_are_stable_and_distinct_even_against_a_crafted_name() -> None:
    first = student_ids(["victim", "-victim"])
    crafted = first["-victim"]  # a folder named exactly like the renamed id
    again = student_ids(["victim", "-victim", crafted])
    assert again["victim"] == "victim" and again[crafted] == crafted
    assert len(set(again.values())) == 3 and again["-victim"] != crafted


def test_single_file_mode_refuses_a_nesting_bomb_with_a_reason(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / NAME
    path.write_bytes(nesting_bomb())
    assert grade_main([str(path)]) == 2
    err = capsys.readouterr().err
    assert "nested too deeply" in err and "Traceback" not in err


def test_single_file_mode_prints_no_escape_codes(tmp_path: Path) -> None:
    path = tmp_path / NAME
    nbformat.write(hostile_message(), path)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "autograder",
            str(path),
            "--sandbox",
            "fallback",
            "--feedback",
            "full",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "\x1b" not in done.stdout and "\r" not in done.stdout
    assert "\\x1b[1A" in done.stdout  # shown, as text


def test_terminal_text_shows_every_control_character() -> None:
    for c in [*map(chr, range(32)), "\x7f", "\x9b", "\u202e"]:
        if c in "\n\t":
            continue
        shown = terminal_text(f"a{c}b")
        assert c not in shown and shown.startswith("a") and shown.endswith("b"), repr(c)
