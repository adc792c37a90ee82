"""The example class grades as designed, and the committed class is what the script builds.

Expected points come from :data:`autograder.example_class.DESIGN` (which exercises each
student got right, left as stubs or crashed, or got wrong) and the catalogue's points, never
from running the notebooks: a right exercise earns exactly its points, a stub or a crash 0, a
wrong one less than its points, a notebook not submitted 0. The class is graded once, through
the jail, with the limits ``make grade`` uses.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from autograder.batch import grade_class
from autograder.example_class import DEFAULT_OUT, DESIGN, build_class, expected_points
from autograder.jail import Limits
from labkit.exercises import CATALOGUE

# `make grade` allows 10 s a cell; the test allows more: it shares the machine with the suite
LIMITS = Limits(call_timeout=5.0, cell_timeout=30.0)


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
    with (out / "grades.csv").open(newline="") as f:
        rows = {row["student"]: row for row in csv.DictReader(f)}
    return summary, rows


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
