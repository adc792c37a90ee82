"""Grading a class: discovery of submissions, the reports, fairness and resuming.

Three students with minimal notebook-00 submissions (imports plus the two exercise cells): one
correct, one with a wrong wrap_angle and an unreadable extra file, one whose scan_to_points never
returns and whose wrap_angle ends its process. Expected points come from the hidden tests'
declared points (the catalogue), not from running anything.
"""

from __future__ import annotations

import csv
import inspect
import json
import os
import shutil
import stat
import textwrap
from pathlib import Path

import nbformat
import pytest
from submissions import read_grades

import solutions.robot_world as ref
from autograder.batch import discover, grade_class
from autograder.cli import main as grade_main
from autograder.escape import markdown_text
from autograder.jail import Limits
from autograder.reasons import clean_message
from labkit.exercises import METADATA_KEY

LIMITS = Limits(call_timeout=8.0, cell_timeout=30.0, notebook_timeout=120.0)
WRAP = inspect.getsource(ref.wrap_angle)
SCAN = inspect.getsource(ref.scan_to_points)
DEGREES = "def wrap_angle(angle):\n    return (np.asarray(angle) + 180) % 360 - 180\n"
LOOP = (
    "def scan_to_points(ranges, pose, angle_min, angle_increment, range_min, range_max):\n"
    "    while True:\n        pass\n"
)
EXIT = "import os\ndef wrap_angle(angle):\n    os._exit(0)\n"


def notebook(path: Path, wrap: str, scan: str) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("import numpy as np")]
    for source, name in ((wrap, "wrap_angle"), (scan, "scan_to_points")):
        cell = nbformat.v4.new_code_cell(textwrap.dedent(source))
        cell.metadata[METADATA_KEY] = {"exercise": name}
        nb.cells.append(cell)
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)
    return path


@pytest.fixture(scope="module")
def klass(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("class") / "submissions"
    notebook(root / "alice" / "00_robot_world.ipynb", WRAP, SCAN)
    notebook(root / "bob" / "homework.ipynb", DEGREES, SCAN)
    (root / "bob" / "notes.ipynb").write_text("this is not json")
    notebook(root / "carol" / "00_robot_world.ipynb", EXIT, LOOP)
    return root


@pytest.fixture(scope="module")
def graded(klass: Path) -> tuple[Path, dict, list[str]]:
    out = klass.parent / "reports"
    lines: list[str] = []
    summary = grade_class(klass, out, jobs=2, limits=LIMITS, progress=lines.append)
    return out, summary, lines


def test_discover_folders_and_flat_exports(tmp_path: Path) -> None:
    flat = tmp_path / "export"
    notebook(flat / "alice_00_robot_world.ipynb", WRAP, SCAN)
    notebook(flat / "bob-01_grids_and_bresenham.ipynb", WRAP, SCAN)
    notebook(flat / "carol_4711_00_robot_world.ipynb", WRAP, SCAN)
    notebook(flat / "dave_final.ipynb", WRAP, SCAN)
    notebook(flat / "alice" / "02_occupancy_mapping.ipynb", WRAP, SCAN)  # a folder too
    found = {s.student: [f.name for f in s.files] for s in discover(flat)}
    assert found == {
        "alice": ["02_occupancy_mapping.ipynb", "alice_00_robot_world.ipynb"],
        "bob": ["bob-01_grids_and_bresenham.ipynb"],
        "carol_4711": ["carol_4711_00_robot_world.ipynb"],
        "dave": ["dave_final.ipynb"],
    }


def test_grades_per_student_and_exercise(graded) -> None:
    out, summary, _ = graded
    grades = read_grades(out)
    assert set(grades) == {"alice", "bob", "carol"}
    assert (grades["alice"]["wrap_angle"], grades["alice"]["scan_to_points"]) == ("4", "6")
    assert (grades["bob"]["wrap_angle"], grades["bob"]["scan_to_points"]) == ("0", "6")
    assert (grades["carol"]["wrap_angle"], grades["carol"]["scan_to_points"]) == ("0", "0")
    assert summary["graded"] == 3 and summary["not_graded"] == []
    assert summary["timeouts"] >= 1 and summary["crashes"] >= 1
    kinds = summary["failures_by_kind"]
    assert kinds.get("timeout", 0) >= 1 and kinds.get("crash", 0) >= 1
    assert summary["tests_passed"] == 8 + 4 and summary["unreadable_or_unknown_files"] == 1
    assert json.loads((out / "summary.json").read_text()) == summary


def test_feedback_and_gradescope_results(graded, klass: Path) -> None:
    out, _, _ = graded
    for student in ("alice", "bob", "carol"):
        folder = out / "students" / student
        md = (folder / "feedback.md").read_text()
        page = (folder / "feedback.html").read_text()
        results = json.loads((folder / "results.json").read_text())
        assert md.startswith(f"# Feedback for {student}") and "<html>" in page
        assert len(results["tests"]) == 8
        for t in results["tests"]:
            assert set(t) >= {"name", "score", "max_score", "output", "visibility"}
            assert 0 <= t["score"] <= t["max_score"]
            lines = t["output"].splitlines()  # the reason, a hint, a carried-forward note
            assert len(lines) <= 3 and all(len(line) <= 300 for line in lines), lines
            assert "def " not in t["output"]
        assert results["score"] == sum(t["score"] for t in results["tests"])
        assert str(klass) not in md + page + json.dumps(results)
    carol = (out / "students" / "carol" / "feedback.md").read_text()
    assert "time limit" in carol and "ended the notebook's process" in carol
    bob = (out / "students" / "bob" / "feedback.md").read_text()
    assert "notes.ipynb" in bob and "not valid JSON" in bob


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_reports_are_ordinary_files_and_the_gradebook_private(graded) -> None:
    out, _, _ = graded
    public = 0o666 & ~_umask()  # what any file the instructor creates gets
    for name in ("summary.md", "summary.html", "summary.json"):
        assert stat.S_IMODE((out / name).stat().st_mode) == public, name
    assert stat.S_IMODE((out / "grades.csv").stat().st_mode) == 0o600
    for student in ("alice", "bob", "carol"):
        folder = out / "students" / student
        for name in ("feedback.md", "feedback.html", "results.json"):
            assert stat.S_IMODE((folder / name).stat().st_mode) == public, (student, name)
        assert stat.S_IMODE((folder / "record.json").stat().st_mode) == 0o600, student


def test_another_feedback_level_rewrites_the_reports_without_grading(
    graded, klass: Path, tmp_path: Path
) -> None:
    out, _, _ = graded
    copy = tmp_path / "reports"
    shutil.copytree(out, copy)
    message = next(
        t["message"]
        for t in json.loads((copy / "students" / "bob" / "record.json").read_text())["notebooks"][
            "00_robot_world"
        ]["tests"]
        if t["kind"] == "failed"
    )
    before = (copy / "students" / "bob" / "feedback.md").read_text()
    assert "wrong answer" in before and markdown_text(message) not in before
    lines: list[str] = []
    grade_class(klass, copy, limits=LIMITS, progress=lines.append, feedback="full")
    assert sorted(line.split(":")[0] for line in lines) == ["alice", "bob", "carol"]
    assert all("up to date, not regraded" in line for line in lines), lines
    after = (copy / "students" / "bob" / "feedback.md").read_text()
    assert markdown_text(clean_message(message)) in after
    assert (copy / "grades.csv").read_text() == (out / "grades.csv").read_text()
    with pytest.raises(ValueError, match="feedback must be one of reasons, full"):
        grade_class(klass, copy, limits=LIMITS, feedback="everything")


def test_rerun_resumes_and_regrades_only_what_changed(graded, klass: Path) -> None:
    out, _, _ = graded
    before = (out / "grades.csv").read_text()
    (out / "students" / "carol" / "record.json").unlink()  # carol was interrupted
    notebook(klass / "alice" / "00_robot_world.ipynb", DEGREES, SCAN)  # alice resubmits
    lines: list[str] = []
    summary = grade_class(klass, out, limits=LIMITS, progress=lines.append)
    assert any(line.startswith("bob: up to date") for line in lines), lines
    assert not any(line.startswith(("alice: up", "carol: up")) for line in lines), lines
    grades = read_grades(out)
    assert grades["alice"]["wrap_angle"] == "0" and grades["carol"]["total"] == "0"
    assert grades["bob"] == {k: v for k, v in list(csv.DictReader(before.splitlines()))[1].items()}
    assert summary["graded"] == 3
    assert not list(out.rglob("*.tmp")), "no temporary files are left behind"


def test_cli_batch_usage_errors(klass: Path, tmp_path: Path) -> None:
    assert grade_main([str(klass)]) == 2  # a folder needs --out
    assert grade_main([str(klass), "--out", str(klass / "reports")]) == 2  # inside it
    assert grade_main([str(klass), "--out", str(tmp_path), "--jobs", "0"]) == 2
