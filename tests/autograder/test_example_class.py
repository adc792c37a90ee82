"""The example class grades as designed, and the committed class is what the script builds.

Expected points come from :data:`autograder.example_class.DESIGN` (which exercises each
student got right, left as stubs or crashed, or got wrong) and the catalogue's points, never
from running the notebooks: a right exercise earns exactly its points, a stub or a crash 0, a
wrong one less than its points, a notebook not submitted 0. The class is graded once, through
the jail, with the limits ``make grade`` uses.

The same run is compared, exactly, with a snapshot of every student's points per exercise and
total, ``example_class_grades.json`` next to this file: the grades of the example class stay
identical through a refactor. Regenerate it with ``.venv/bin/python
tests/autograder/test_example_class.py`` (it grades the class with :data:`LIMITS` and rewrites
the file); a change of the snapshot must be deliberate and explained in its commit message.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest
from submissions import read_grades

from autograder.batch import grade_class
from autograder.example_class import DEFAULT_OUT, DESIGN, build_class, expected_points
from autograder.jail import Limits
from labkit.exercises import CATALOGUE

# `make grade` allows 10 s a cell; the test allows more: it shares the machine with the suite
LIMITS = Limits(call_timeout=5.0, cell_timeout=30.0)

SNAPSHOT = Path(__file__).with_name("example_class_grades.json")
"""Every student's points per exercise and total, as graded when the snapshot was made."""


def points_of(rows: dict[str, dict[str, str]]) -> dict[str, dict[str, float]]:
    """``{student: {exercise: points, ..., "total": points}}`` from the gradebook's rows."""
    columns = [e.name for e in CATALOGUE] + ["total"]
    return {sid: {c: float(row[c]) for c in columns} for sid, row in sorted(rows.items())}


def write_snapshot(path: Path = SNAPSHOT) -> None:
    """Grade the example class (as :func:`graded` does) and write its points to ``path``."""
    with tempfile.TemporaryDirectory() as out:
        grade_class(DEFAULT_OUT, out, jobs=2, limits=LIMITS)
        points = points_of(read_grades(Path(out)))
    path.write_text(json.dumps({"students": points}, indent=1) + "\n", encoding="utf-8")


def test_committed_class_is_up_to_date(tmp_path: Path) -> None:
    fresh = build_class(tmp_path / "class")
    committed = sorted(p.relative_to(DEFAULT_OUT) for p in DEFAULT_OUT.rglob("*") if p.is_file())
    built = sorted(p.relative_to(fresh) for p in fresh.rglob("*") if p.is_file())
    assert committed == built, "rerun python -m autograder.example_class"
    for rel in built:
        assert (fresh / rel).read_bytes() == (DEFAULT_OUT / rel).read_bytes(), rel
    assert [p.name for p in sorted(fresh.glob("student_*"))] == [
        f"student_{i:02d}" for i in range(1, 13)
    ]
    notebooks = {u.notebook for s in DESIGN.values() for u in s.uploads}
    assert {"03_motion_models", "04_particle_filter"} <= notebooks
    assert sum(f.stat().st_size for f in fresh.rglob("*.ipynb")) < 2 * 2**20


def test_design_is_consistent() -> None:
    names = {e.name for e in CATALOGUE}
    for sid, student in DESIGN.items():
        for upload in student.uploads:
            assert set(upload.wrong) <= names, sid
        points = expected_points(student)
        assert set(points) == names
        assert all(0 <= lo <= hi for lo, hi in points.values())


@pytest.fixture(scope="module")
def graded(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict[str, dict[str, str]]]:
    out = tmp_path_factory.mktemp("grades")
    summary = grade_class(DEFAULT_OUT, out, jobs=2, limits=LIMITS)
    return summary, read_grades(out)


def test_every_student_graded_as_designed(graded: tuple[dict, dict]) -> None:
    summary, rows = graded
    assert summary["graded"] == len(DESIGN) and not summary["not_graded"]
    assert summary["grading_errors"] == 0
    assert set(rows) == set(DESIGN)
    for sid, student in DESIGN.items():
        row = rows[sid]
        low = high = 0.0
        for exercise, (lo, hi) in expected_points(student).items():
            got = float(row[exercise])
            assert lo <= got <= hi, f"{sid}: {exercise} = {got}, designed {lo}..{hi}"
            low, high = low + lo, high + hi
        assert low <= float(row["total"]) <= high, sid


def test_the_class_shows_crashes_and_timeouts(graded: tuple[dict, dict]) -> None:
    summary, rows = graded
    assert summary["crashes"] >= 1  # student_07's os._exit
    assert summary["timeouts"] >= 1  # student_08's endless loop
    assert float(rows["student_11"]["total"]) == 0  # the untouched stub


def test_grades_are_those_of_the_snapshot(graded: tuple[dict, dict]) -> None:
    _, rows = graded
    snapshot = json.loads(SNAPSHOT.read_text(encoding="utf-8"))["students"]
    assert points_of(rows) == snapshot, f"the grades changed: see {SNAPSHOT.name}'s docstring"


if __name__ == "__main__":  # regenerate the snapshot (see the module docs)
    write_snapshot()
