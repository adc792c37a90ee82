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

The same run's reports are checked too (so CI grades the class once): at the default feedback
level no student-facing report (``feedback.md``, ``feedback.html``, ``results.json``, the
summaries they link to) quotes a hidden input or expected value that the instructor's record
shows for a failing test; the class summary has a plot per exercise and the misconceptions
counted (recounted here from the records); and ``summary.html`` and a student's
``feedback.html`` render in headless Chromium, with their links to each other (skipped only
without a browser, unless ``LABKIT_REQUIRE_BROWSER=1``; screenshots in ``/tmp``).
"""

from __future__ import annotations

import html
import json
import os
import re
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from submissions import read_grades

from autograder.batch import grade_class
from autograder.example_class import DEFAULT_OUT, DESIGN, build_class, expected_points
from autograder.grade import hidden_test_file
from autograder.jail import Limits
from autograder.reports import feedback_markdown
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
        f"student_{i:02d}" for i in range(1, 16)
    ]
    notebooks = {u.notebook for s in DESIGN.values() for u in s.uploads}
    assert {"03_motion_models", "04_particle_filter", "05_lidar_localization"} <= notebooks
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
def graded(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[dict, dict[str, dict[str, str]], Path]:
    out = tmp_path_factory.mktemp("grades")
    summary = grade_class(DEFAULT_OUT, out, jobs=2, limits=LIMITS)
    return summary, read_grades(out), out


def test_every_student_graded_as_designed(graded: tuple[dict, dict, Path]) -> None:
    summary, rows, _ = graded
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


def test_the_class_shows_crashes_and_timeouts(graded: tuple[dict, dict, Path]) -> None:
    summary, rows, _ = graded
    assert summary["crashes"] >= 1  # student_07's os._exit
    assert summary["timeouts"] >= 1  # student_08's endless loop
    assert float(rows["student_11"]["total"]) == 0  # the untouched stub


def test_grades_are_those_of_the_snapshot(graded: tuple[dict, dict, Path]) -> None:
    _, rows, _ = graded
    snapshot = json.loads(SNAPSHOT.read_text(encoding="utf-8"))["students"]
    assert points_of(rows) == snapshot, f"the grades changed: see {SNAPSHOT.name}'s docstring"


# ----------------------------------------------------------------------------- the reports
def records(out: Path) -> dict[str, dict[str, Any]]:
    """Every student's instructor record (full messages)."""
    return {
        p.parent.name: json.loads(p.read_text(encoding="utf-8"))
        for p in sorted((out / "students").glob("*/record.json"))
    }


def _significant(number: str) -> int:
    return len(number.lstrip("-").replace(".", "").lstrip("0"))


def hidden_values(record: dict[str, Any]) -> set[str]:
    """What the failing tests' messages quote: the hidden inputs and the expected values.

    Numbers with decimals (3 significant digits or more: ``39.0976``, ``0.149``; a ``0.5`` is
    also a test's points), bracketed lists of numbers (``[274, 284]``) and quoted strings of 3
    characters or more that come from the hidden test's source.
    """
    found: set[str] = set()
    for notebook, nb in record["notebooks"].items():
        source = hidden_test_file(notebook).read_text(encoding="utf-8")
        for t in nb.get("tests", []):
            if t["passed"]:
                continue
            text = f"{t['message']} {t.get('exc_message', '')}"
            found |= {n for n in re.findall(r"-?\d+\.\d+", text) if _significant(n) >= 3}
            found |= {
                re.sub(r"\s+", " ", m)
                for m in re.findall(r"\[\s*-?\d[\d.]*(?:\s*,\s*-?\d[\d.]*)+\s*\]", text)
            }
            for quoted in re.findall(r"('[^']{3,}'|\"[^\"]{3,}\")", text):
                if quoted[1:-1] in source:
                    found.add(quoted)
    return found


def plain(text: str) -> str:
    """A report as its reader sees it: Markdown's backslash escapes and HTML entities undone."""
    return re.sub(r"\s+", " ", html.unescape(re.sub(r"\\(.)", r"\1", text)))


def shows(text: str, value: str) -> bool:
    if re.fullmatch(r"-?\d+\.\d+", value):
        return re.search(rf"(?<![\d.]){re.escape(value)}(?!\d)", text) is not None
    return value in text


def student_facing(out: Path, student: str) -> str:
    """Everything of a student's that a student reads: feedback pages, results.json, summaries."""
    folder = out / "students" / student
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    parts = [(folder / "feedback.md").read_text(), (folder / "feedback.html").read_text()]
    parts += [results["output"], *(t["output"] + " " + t["name"] for t in results["tests"])]
    parts += [(out / "summary.md").read_text(), (out / "summary.html").read_text()]
    return plain("\n".join(parts))


def test_default_feedback_quotes_no_hidden_input(graded: tuple[dict, dict, Path]) -> None:
    _, _, out = graded
    everything: set[str] = set()
    for student, record in records(out).items():
        values = hidden_values(record)
        everything |= values
        shown = student_facing(out, student)
        leaked = sorted(v for v in values if shows(shown, v))
        assert not leaked, f"{student}'s reports quote hidden values: {leaked}"
        if values:  # the same scan finds them once the level shows the messages
            full = plain(feedback_markdown(record, "full"))
            assert any(shows(full, v) for v in values), (student, sorted(values)[:5])
    assert len(everything) >= 5, f"the class's messages quote few hidden values: {everything}"


def recount(out: Path) -> dict[str, Counter[str]]:
    """``{exercise: {misconception: students}}`` from the records, counted here."""
    counted: dict[str, Counter[str]] = {}
    for record in records(out).values():
        made = {
            (t["exercise"], t["misconception"])
            for nb in record["notebooks"].values()
            for t in nb.get("tests", [])
            if not t["passed"] and t["kind"] == "failed" and t.get("misconception")
        }
        for exercise, text in made:
            counted.setdefault(exercise, Counter())[text] += 1
    return counted


def test_the_class_summary_has_plots_and_misconceptions(graded: tuple[dict, dict, Path]) -> None:
    summary, _, out = graded
    analysis = json.loads((out / "summary.json").read_text())["class"]
    assert analysis == summary["class"]
    expected = recount(out)
    assert expected, "the example class makes no typical mistake a hidden test names"
    got = {
        name: Counter({m["text"]: m["students"] for m in e["misconceptions"]})
        for name, e in analysis["exercises"].items()
        if e["misconceptions"]
    }
    assert got == expected
    page = plain((out / "summary.html").read_text())
    markdown = plain((out / "summary.md").read_text())
    for exercise, counts in expected.items():
        handed_in = analysis["exercises"][exercise]["students"]
        for text, n in counts.items():
            line = f"{exercise}: {n} of {handed_in} students: {text}"
            assert line in page and line in markdown, line
    raw = (out / "summary.html").read_text()
    assert raw.count('src="data:image/png;base64,') == len(analysis["exercises"])
    assert "<script" not in raw and "http://" not in raw and "https://" not in raw
    for student in records(out):
        assert f'href="students/{student}/feedback.html"' in raw
        assert (
            'href="../../summary.html"'
            in (out / "students" / student / "feedback.html").read_text()
        )
    for raw_python in ("[]", "{", "<Kind", "'crash'"):
        assert raw_python not in (out / "summary.md").read_text(), raw_python


REQUIRE_BROWSER = os.environ.get("LABKIT_REQUIRE_BROWSER") == "1"


def test_summary_and_feedback_render_in_chromium(graded: tuple[dict, dict, Path]) -> None:
    from benchmarks._jupyterlab import chromium_path, launch_chromium

    executable = chromium_path()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        executable = None
    if executable is None:
        if REQUIRE_BROWSER:
            pytest.fail("LABKIT_REQUIRE_BROWSER=1 but no Chromium (or no Playwright) is installed")
        pytest.skip("no Chromium (apt-get install chromium) or no Playwright")
    _, _, out = graded
    student = "student_05"  # a typical mistake: rounds instead of flooring
    problems: list[str] = []
    with sync_playwright() as pw:
        browser = launch_chromium(pw, executable)
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: problems.append(str(e)))
            page.goto((out / "summary.html").as_uri())
            assert page.title() == "How the class did"
            images = page.locator("img")
            assert images.count() == len(
                json.loads((out / "summary.json").read_text())["class"]["exercises"]
            )
            sizes = page.eval_on_selector_all(
                "img", "els => els.map(e => [e.complete, e.naturalWidth, e.naturalHeight])"
            )
            assert all(done and w > 100 and h > 50 for done, w, h in sizes), sizes
            page.screenshot(path="/tmp/labkit_summary.png", full_page=True)
            page.click(f"text={student}")
            page.wait_for_load_state()
            assert page.title() == f"Feedback for {student}"
            assert page.locator("td.ko").count() >= 1  # the failed tests, marked
            page.screenshot(path="/tmp/labkit_feedback.png", full_page=True)
            page.click("text=How the class did")
            page.wait_for_load_state()
            assert page.title() == "How the class did"
        finally:
            browser.close()
    assert not problems, problems  # no script error, nothing the page's CSP refused


if __name__ == "__main__":  # regenerate the snapshot (see the module docs)
    write_snapshot()
