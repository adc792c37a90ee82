"""What grading writes for people: feedback pages, Gradescope's results, the gradebook, the summary.

A student's record (as :mod:`autograder.batch` writes it) is read back as typed outcomes
(:meth:`~autograder.plugin.TestOutcome.from_dict`) and becomes one view
(:func:`feedback_view`), rendered twice from templates (``autograder/templates/reports/
feedback.md`` and ``.html``, :mod:`autograder.templating`), which escape every string for
where it goes (:mod:`autograder.escape`). What a failing test says is the feedback level's
(:mod:`autograder.reasons`): by default the kind of failure and a hint, never a hidden input.
A test whose visibility is ``"hidden"`` is not listed on the student's pages (one line counts
such tests and their points). The gradebook is CSV; the run summary JSON, Markdown in words
and HTML with the class's analytics (:mod:`autograder.analytics`).

Points follow one rule (:mod:`autograder.points`): a bonus exercise's points come on top of
what a notebook is marked out of.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable
from typing import Any
from urllib.parse import quote

from autograder.analytics import class_summary, misconception_lines, plot_of
from autograder.cells import Place
from autograder.escape import plain_text
from autograder.grade import GradingError, hidden_test_file
from autograder.jail.limits import Kind
from autograder.notebook import CellError
from autograder.plugin import TestOutcome
from autograder.points import max_text, maximum, out_of, pts
from autograder.reasons import DEFAULT_LEVEL, check_level, clean_message, student_text
from autograder.templating import render
from labkit.exercises import CATALOGUE, exercises_in

__all__ = [
    "NOTEBOOKS",
    "SUMMARY_FROM_STUDENT",
    "feedback_html",
    "feedback_markdown",
    "feedback_view",
    "grades_csv",
    "gradescope_results",
    "gradescope_test",
    "run_in_words",
    "summary",
    "summary_html",
    "summary_markdown",
    "totals",
]

NOTEBOOKS = tuple(dict.fromkeys(e.notebook for e in CATALOGUE))
"""The kit's notebooks, in teaching order."""

SUMMARY_FROM_STUDENT = "../../summary"
"""The class summary relative to a student's folder (``students/<id>/``), without suffix."""


# ----------------------------------------------------------------------------- reading records
def _tests(record: dict[str, Any]) -> Iterable[tuple[str, TestOutcome]]:
    """``(notebook, outcome)`` of every test of a record, typed."""
    for name, nb in record["notebooks"].items():
        for t in nb.get("tests", []):
            yield name, TestOutcome.from_dict(t)


def graded_notebooks() -> list[str]:
    """The kit's notebooks that have hidden tests."""
    out = []
    for nb in NOTEBOOKS:
        try:
            hidden_test_file(nb)
            out.append(nb)
        except GradingError:
            pass
    return out


def course_maximum() -> tuple[float, float]:
    """``(marked out of, bonus on top)`` over every graded notebook: ``(89, 3)`` for the kit."""
    return maximum(e for nb in graded_notebooks() for e in exercises_in(nb))


def totals(record: dict[str, Any]) -> tuple[float, float]:
    """Points earned (bonus included) and the maximum (bonus excluded) over every graded notebook.

    A notebook not handed in counts 0 of its maximum.
    """
    return sum(t.points for _, t in _tests(record)), course_maximum()[0]


def total_text(record: dict[str, Any]) -> str:
    """``"30 / 89 + 3 bonus"``: a student's total over the course."""
    total, top = totals(record)
    return out_of(total, top, course_maximum()[1])


# ----------------------------------------------------------------------------- feedback
def _hint(t: TestOutcome) -> str:
    """The test's hint, where the student's code gave an answer or raised.

    Not for a stub, a missing function, a timeout or a crash: a hint is about the property.
    """
    return t.hint if not t.passed and t.kind in (Kind.FAILED, Kind.ERROR) else ""


def _test_view(t: TestOutcome, level: str) -> dict[str, Any]:
    return {
        "passed": t.passed,
        "mark": "✔" if t.passed else "✘",
        "title": t.title or t.name,
        "name": t.name,
        "exercise": t.exercise,
        "bonus": t.bonus,
        "points": pts(t.points),
        "max_points": pts(t.max_points),
        "why": student_text(t, level),
        "hint": _hint(t),
        "carried": t.carried_forward if t.passed else "",
    }


def _cell_error_view(data: dict[str, Any]) -> dict[str, Any]:
    e, place = CellError.from_dict(data), Place.from_dict(data.get("place"))
    where = place.describe() if place is not None else f"in cell {e.index}"
    where += f", line {e.line}" if place is None and e.line else ""
    return {"where": where, "exc_type": e.exc_type, "message": clean_message(e.message)}


def _notebook_view(name: str, nb: dict[str, Any], level: str) -> dict[str, Any]:
    item: dict[str, Any] = {"name": name, "file": nb["file"], "error": "grading_error" in nb}
    if item["error"]:
        return item
    tests = [TestOutcome.from_dict(t) for t in nb.get("tests", [])]
    shown = [t for t in tests if t.visibility != "hidden"]
    hidden = [t for t in tests if t.visibility == "hidden"]
    top = sum(t.max_points for t in tests if not t.bonus)
    bonus = sum(t.max_points for t in tests if t.bonus)
    item["points"] = out_of(sum(t.points for t in tests), top, bonus)
    item["tests"] = [_test_view(t, level) for t in shown]
    item["hidden"] = {
        "count": len(hidden),
        "points": pts(sum(t.points for t in hidden)),
        "max_points": pts(sum(t.max_points for t in hidden)),
    }
    item["cell_errors"] = [_cell_error_view(e) for e in nb["cell_errors"]]
    return item


def feedback_view(record: dict[str, Any], level: str = DEFAULT_LEVEL) -> dict[str, Any]:
    """What a student's feedback shows, from their record: the one model both renderings use.

    Numbers come formatted; every string is raw (the templates escape it). ``level``: the
    feedback level (:data:`autograder.reasons.LEVELS`).
    """
    check_level(level)
    return {
        "student": record["student"],
        "total": total_text(record),
        "level": level,
        "problems": list(record["problems"]),
        "notebooks": [_notebook_view(n, nb, level) for n, nb in record["notebooks"].items()],
        "missing": [nb for nb in graded_notebooks() if nb not in record["notebooks"]],
        "summary": SUMMARY_FROM_STUDENT,
    }


def feedback_markdown(record: dict[str, Any], level: str = DEFAULT_LEVEL) -> str:
    """The student's feedback in Markdown: per notebook, each test's points and reason."""
    return render("reports/feedback.md", "markdown", **feedback_view(record, level))


def feedback_html(record: dict[str, Any], level: str = DEFAULT_LEVEL) -> str:
    """The same feedback as a standalone HTML page (every text escaped, no script allowed)."""
    return render("reports/feedback.html", "html", **feedback_view(record, level))


# ----------------------------------------------------------------------------- Gradescope
def gradescope_test(
    name: str,
    score: float,
    top: float,
    output: str,
    tags: list[str],
    *,
    passed: bool,
    bonus: bool = False,
    visibility: str = "visible",
) -> dict[str, Any]:
    """One test of Gradescope's ``results.json``.

    A bonus test is extra credit: ``max_score`` 0 (Gradescope's maximum is the sum of the
    tests' ``max_score``, the assignment's points without the bonus) and its points in
    ``score``; ``status`` says passed or failed (the specification lets it override the
    comparison of score and max_score); its points on offer are in ``extra_data``.
    """
    test: dict[str, Any] = {
        "name": name,
        "score": score,
        "max_score": 0 if bonus else top,
        "status": "passed" if passed else "failed",
        "output": output,
        "visibility": visibility,
        "tags": tags,
    }
    if bonus:
        test["extra_data"] = {"bonus": True, "bonus_points": top}
    return test


def _gradescope_output(t: TestOutcome, level: str) -> str:
    lines = [student_text(t, level)]
    if _hint(t):
        lines.append(f"Hint: {_hint(t)}")
    if t.passed and t.carried_forward:
        lines.append(t.carried_forward)
    return plain_text("\n".join(line for line in lines if line))


def gradescope_results(record: dict[str, Any], level: str = DEFAULT_LEVEL) -> dict[str, Any]:
    """Gradescope's ``results.json``: one test per hidden test, the score and the level's text.

    Gradescope shows ``output`` as plain text (``output_format`` left at its default, "text"),
    so the strings are only stripped of control characters. Each test keeps its visibility
    (``@pytest.mark.visibility``): a ``"hidden"`` test is never shown to students, and a
    student who has hidden tests does not see their total score (Gradescope's rule).
    """
    check_level(level)
    tests = []
    for name, t in _tests(record):
        title = plain_text(t.title or t.name, newlines=False)
        bonus = " (bonus)" if t.bonus else ""
        tests.append(
            gradescope_test(
                f"{name} / {t.exercise}{bonus}: {title}",
                t.points,
                t.max_points,
                _gradescope_output(t, level),
                [t.exercise],
                passed=t.passed,
                bonus=t.bonus,
                visibility=t.visibility,
            )
        )
    total, _ = totals(record)
    notes = [plain_text(p, newlines=False) for p in record["problems"]]
    notes += [
        f"{n}: grading failed on the grader's side"
        for n, nb in record["notebooks"].items()
        if "grading_error" in nb
    ]
    return {
        "score": total,
        "execution_time": record["seconds"],
        "output": "\n".join(notes),
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
    }


# ----------------------------------------------------------------------------- gradebook
def _columns() -> list[str]:
    return [e.name for nb in graded_notebooks() for e in exercises_in(nb)]


def grades_csv(records: list[dict[str, Any]]) -> str:
    """One row per student: points per exercise (bonus ones included), total, maximum, bonus."""
    columns = _columns()
    top, bonus = course_maximum()
    buffer = io.StringIO()
    w = csv.writer(buffer, lineterminator="\n")
    w.writerow(["student", *columns, "total", "max_total", "max_bonus"])
    for r in records:
        per = dict.fromkeys(columns, 0.0)
        for _, t in _tests(r):
            per[t.exercise] = per.get(t.exercise, 0.0) + t.points
        total, _ = totals(r)
        w.writerow(
            [r["student"], *(pts(per[c]) for c in columns), pts(total), pts(top), pts(bonus)]
        )
    return buffer.getvalue()


def identical_submissions(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Files with the same bytes handed in by more than one student (copies, hard links).

    Not an error for the grader (each copy is graded on its own): a list for the instructor.
    """
    by_hash: dict[str, list[str]] = {}
    for r in records:
        pairs = r.get("file_hashes") or []
        for pair in pairs if isinstance(pairs, list) else []:
            if isinstance(pair, list) and len(pair) == 2:
                by_hash.setdefault(str(pair[1]), []).append(f"{r['student']}/{pair[0]}")
    groups = []
    for digest, where in sorted(by_hash.items(), key=lambda kv: kv[1]):
        students = {w.split("/", 1)[0] for w in where}
        if len(students) > 1:
            groups.append({"sha256": digest[:16], "files": where})
    return groups


# ----------------------------------------------------------------------------- the run summary
def summary(
    records: list[dict[str, Any]],
    not_graded: list[str],
    seconds: float,
    *,
    renamed: dict[str, str] | None = None,
    pending: int = 0,
) -> dict[str, Any]:
    """Counts over the batch, and the class analytics (:func:`autograder.analytics.class_summary`).

    ``tests_failed`` counts failed hidden tests and ``failures_by_kind`` splits them by why
    (a :class:`~autograder.jail.Kind` value: ``"failed"`` is a wrong answer, ``"crash"`` a test
    whose call ended the student's process, ...). ``crashes`` and ``timeouts`` count something
    else: how often the jail saw a student's process die or stopped it at a time limit (while
    the cells ran or during a call, restarts included), in ``notebooks_with_crash`` and
    ``notebooks_with_timeout`` notebooks. ``renamed``: student id -> the submission folder or
    name it stands for, where the two differ (:func:`autograder.batch.discover`).
    ``pending``: students still being graded.
    """
    kinds: dict[str, int] = {}
    passed = failed = 0
    for r in records:
        for _, t in _tests(r):
            if t.passed:
                passed += 1
            else:
                failed += 1
                kind = str(t.kind or Kind.FAILED)
                kinds[kind] = kinds.get(kind, 0) + 1
    jails = [nb.get("jail") or {} for r in records for nb in r["notebooks"].values()]
    return {
        "students": len(records) + len(not_graded) + pending,
        "graded": len(records),
        "pending": pending,
        "not_graded": not_graded,
        "notebooks": sum(len(r["notebooks"]) for r in records),
        "tests_passed": passed,
        "tests_failed": failed,
        "failures_by_kind": dict(sorted(kinds.items())),
        "crashes": sum(j.get("crashes", 0) for j in jails),
        "notebooks_with_crash": sum(1 for j in jails if j.get("crashes", 0)),
        "timeouts": sum(j.get("timeouts", 0) for j in jails),
        "notebooks_with_timeout": sum(1 for j in jails if j.get("timeouts", 0)),
        "unreadable_or_unknown_files": sum(len(r["problems"]) for r in records),
        "grading_errors": sum(
            1 for r in records for nb in r["notebooks"].values() if "grading_error" in nb
        ),
        "jail_modes": sorted({j["mode"] for j in jails if "mode" in j}),
        "renamed_ids": dict(sorted((renamed or {}).items())),
        "identical_submissions": identical_submissions(records),
        "seconds": round(seconds, 1),
        "class": class_summary(records),
    }


_KIND_WORDS = {
    Kind.FAILED: ("wrong answer", "wrong answers"),
    Kind.NOT_IMPLEMENTED: ("not implemented", "not implemented"),
    Kind.ERROR: ("raised an exception", "raised an exception"),
    Kind.MISSING: ("function missing", "functions missing"),
    Kind.BOUNDARY: ("result that cannot be graded", "results that cannot be graded"),
    Kind.TIMEOUT: ("timed out", "timed out"),
    Kind.CRASH: ("crashed", "crashed"),
}
"""How the summaries name each kind of failed test (one, many), in this order."""


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def _kinds_in_words(kinds: dict[str, int]) -> str:
    known = [(k.value, words) for k, words in _KIND_WORDS.items()]
    known += [(k, (k, k)) for k in kinds if k not in {v for v, _ in known}]
    return ", ".join(_count(kinds[k], *words) for k, words in known if kinds.get(k)) or "none"


def _process_events(n: int, notebooks: int, what: str, never: str) -> str:
    """``died 7 times in 1 notebook``, or ``never`` when ``n`` is 0."""
    if not n:
        return never
    return f"{what} {_count(n, 'time', 'times')} in {_count(notebooks, 'notebook', 'notebooks')}"


def run_in_words(s: dict[str, Any]) -> list[str]:
    """The run summary as sentences (no raw Python): the terminal's and summary.md's words.

    Two counts that differ on purpose are named apart: failed tests by kind (a test "crashed"
    when its call ended the student's process) and how often the students' processes died or
    were stopped at a time limit (while cells ran too, each restart counted).
    """
    not_graded = ", ".join(s["not_graded"]) or "none"
    crashes = _process_events(s["crashes"], s.get("notebooks_with_crash", 0), "died", "never died")
    timeouts = _process_events(
        s["timeouts"],
        s.get("notebooks_with_timeout", 0),
        "were stopped at a time limit",
        "were never stopped at a time limit",
    )
    return [
        f"Students: {s['students']}; graded {s['graded']}, still being graded {s['pending']}, "
        f"not graded: {not_graded}. Notebooks graded: {s['notebooks']}.",
        f"Hidden tests: {s['tests_passed']} passed, {s['tests_failed']} failed. Failed tests "
        f"by kind: {_kinds_in_words(s['failures_by_kind'])}.",
        f"The students' processes (in the jail, cells and calls): {crashes}; {timeouts}.",
        f"Files that could not be read or identified: {s['unreadable_or_unknown_files']}; "
        f"grading errors (the grader's own failures): {s['grading_errors']}; jail: "
        f"{', '.join(s['jail_modes']) or 'none used'}; {s['seconds']} s.",
    ]


def _stat(value: float | None) -> str:
    return "-" if value is None else pts(value)


def _students_view(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [
        {
            "id": r["student"],
            "total": total_text(r),
            "href": f"students/{quote(r['student'], safe='')}/feedback",
        }
        for r in records
    ]


def _class_view(s: dict[str, Any], records: list[dict[str, Any]], plots: bool) -> dict[str, Any]:
    """The model of summary.md and summary.html: numbers formatted, strings raw."""
    analysis = s["class"]
    notebooks = [
        {
            "name": name,
            "students": nb["students"],
            "mean": _stat(nb["mean"]),
            "median": _stat(nb["median"]),
            "out_of": max_text(nb["max"], nb["bonus"]),
        }
        for name, nb in analysis["notebooks"].items()
    ]
    exercises = [
        {
            "name": name,
            "notebook": e["notebook"],
            "students": e["students"],
            "mean": _stat(e["mean"]),
            "median": _stat(e["median"]),
            "out_of": pts(e["max"]) + (" (bonus)" if e["bonus"] else ""),
            "misconceptions": [
                f"{m['students']} of {e['students']} students: {m['text']}"
                for m in e["misconceptions"]
            ],
            "plot": plot_of(name, e) if plots else "",
        }
        for name, e in analysis["exercises"].items()
    ]
    top, bonus = course_maximum()
    course = analysis["course"]
    return {
        "run": run_in_words(s),
        "course": {
            "students": course["students"],
            "mean": _stat(course["mean"]),
            "median": _stat(course["median"]),
            "out_of": max_text(top, bonus),
        },
        "notebooks": notebooks,
        "exercises": exercises,
        "misconceptions": misconception_lines(analysis),
        "students": _students_view(records),
        "renamed": [[sid, repr(original)] for sid, original in s["renamed_ids"].items()],
        "identical": [group["files"] for group in s["identical_submissions"]],
    }


def summary_markdown(s: dict[str, Any], records: list[dict[str, Any]] | None = None) -> str:
    """The run summary and the class's analytics as Markdown, in words (every value escaped)."""
    return render("reports/summary.md", "markdown", **_class_view(s, records or [], False))


def summary_html(s: dict[str, Any], records: list[dict[str, Any]]) -> str:
    """The class summary page: the same as :func:`summary_markdown`, with a plot per exercise."""
    return render("reports/summary.html", "html", **_class_view(s, records, True))
