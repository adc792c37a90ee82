"""What grading writes for people: feedback pages, the gradebook, the class summary.

A student's record becomes one view (:func:`feedback_view`), rendered twice from templates
(``autograder/templates/reports/feedback.md`` and ``.html``, :mod:`autograder.templating`),
which escape every string for where it goes (:mod:`autograder.escape`); the gradebook is CSV;
the summary JSON and Markdown.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable
from typing import Any

from autograder.escape import markdown_text, plain_text
from autograder.grade import GradingError, hidden_test_file
from autograder.templating import render
from labkit.exercises import CATALOGUE, exercises_in

__all__ = [
    "NOTEBOOKS",
    "feedback_html",
    "feedback_markdown",
    "feedback_view",
    "grades_csv",
    "gradescope_results",
    "summary",
    "summary_markdown",
    "totals",
]

NOTEBOOKS = tuple(dict.fromkeys(e.notebook for e in CATALOGUE))
"""The kit's notebooks, in teaching order."""


def _tests(record: dict[str, Any]) -> Iterable[tuple[str, dict[str, Any]]]:
    for name, nb in record["notebooks"].items():
        for t in nb.get("tests", []):
            yield name, t


def _pts(x: float) -> str:
    return f"{x:g}"


def feedback_view(record: dict[str, Any]) -> dict[str, Any]:
    """What a student's feedback shows, from their record: the one model both renderings use.

    Numbers come formatted; every string is as recorded (the templates escape it).
    """
    total, top = totals(record)
    notebooks = []
    for name, nb in record["notebooks"].items():
        item: dict[str, Any] = {"name": name, "file": nb["file"], "error": "grading_error" in nb}
        if not item["error"]:
            item["points"], item["max_points"] = _pts(nb["total"]), _pts(nb["max_total"])
            item["tests"] = [
                {
                    "passed": t["passed"],
                    "mark": "✔" if t["passed"] else "✘",
                    "name": t["name"],
                    "exercise": t["exercise"],
                    "points": _pts(t["points"]),
                    "max_points": _pts(t["max_points"]),
                    "why": "" if t["passed"] else t["message"],
                }
                for t in nb["tests"]
            ]
            item["cell_errors"] = [
                {
                    "where": f"cell {int(e['index'])}"
                    + (f", line {int(e['line'])}" if e.get("line") else ""),
                    "exc_type": e["exc_type"],
                    "message": e["message"],
                }
                for e in nb["cell_errors"]
            ]
        notebooks.append(item)
    return {
        "student": record["student"],
        "total": _pts(total),
        "top": _pts(top),
        "problems": list(record["problems"]),
        "notebooks": notebooks,
        "missing": [nb for nb in graded_notebooks() if nb not in record["notebooks"]],
    }


def feedback_markdown(record: dict[str, Any]) -> str:
    """The student's feedback in Markdown: per notebook, each test's points and reason."""
    return render("reports/feedback.md", "markdown", **feedback_view(record))


def feedback_html(record: dict[str, Any]) -> str:
    """The same feedback as a standalone HTML page (every text escaped, no script allowed)."""
    return render("reports/feedback.html", "html", **feedback_view(record))


def gradescope_results(record: dict[str, Any]) -> dict[str, Any]:
    """Gradescope's ``results.json``: one test per hidden test, the score and a short output.

    Gradescope shows ``output`` as plain text (``output_format`` left at its default, "text"),
    so the strings are only stripped of control characters.
    """
    tests = []
    for name, t in _tests(record):
        tests.append(
            {
                "name": f"{name} / {plain_text(t['name'], newlines=False)}",
                "score": t["points"],
                "max_score": t["max_points"],
                "output": "" if t["passed"] else plain_text(t["message"]),
                "visibility": "visible",
                "tags": [t["exercise"]],
            }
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


def totals(record: dict[str, Any]) -> tuple[float, float]:
    """Points earned and available over every graded notebook (missing ones count 0 / max)."""
    total = sum(t["points"] for _, t in _tests(record))
    top = sum(e.points for nb in graded_notebooks() for e in exercises_in(nb) if not e.bonus)
    return total, top


def _columns() -> list[str]:
    return [e.name for nb in graded_notebooks() for e in exercises_in(nb)]


def grades_csv(records: list[dict[str, Any]]) -> str:
    """One row per student: points per exercise (bonus ones included) and the total."""
    columns = _columns()
    buffer = io.StringIO()
    w = csv.writer(buffer, lineterminator="\n")
    w.writerow(["student", *columns, "total", "max_total"])
    for r in records:
        per = dict.fromkeys(columns, 0.0)
        for _, t in _tests(r):
            per[t["exercise"]] = per.get(t["exercise"], 0.0) + t["points"]
        total, top = totals(r)
        w.writerow([r["student"], *(_pts(per[c]) for c in columns), _pts(total), _pts(top)])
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


def summary(
    records: list[dict[str, Any]],
    not_graded: list[str],
    seconds: float,
    *,
    renamed: dict[str, str] | None = None,
    pending: int = 0,
) -> dict[str, Any]:
    """Counts over the batch: students, tests passed and failed by kind, crashes, timeouts.

    ``renamed``: student id -> the submission folder or name it stands for, where the two
    differ (:func:`autograder.batch.discover`). ``pending``: students still being graded.
    """
    kinds: dict[str, int] = {}
    passed = failed = 0
    for r in records:
        for _, t in _tests(r):
            if t["passed"]:
                passed += 1
            else:
                failed += 1
                kind = str(t.get("kind") or "failed")  # a jail Kind is a str: its value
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
        "timeouts": sum(j.get("timeouts", 0) for j in jails),
        "unreadable_or_unknown_files": sum(len(r["problems"]) for r in records),
        "grading_errors": sum(
            1 for r in records for nb in r["notebooks"].values() if "grading_error" in nb
        ),
        "jail_modes": sorted({j["mode"] for j in jails if "mode" in j}),
        "renamed_ids": dict(sorted((renamed or {}).items())),
        "identical_submissions": identical_submissions(records),
        "seconds": round(seconds, 1),
    }


def _plain(value: object) -> str:
    """A summary value as words: lists joined (``none`` when empty), dicts as ``key n``.

    Examples
    --------
    >>> _plain([]), _plain(["a", "b"]), _plain({"crash": 3, "timeout": 1}), _plain(2.5)
    ('none', 'a, b', 'crash 3, timeout 1', '2.5')
    """
    if isinstance(value, list | tuple):
        return ", ".join(map(str, value)) or "none"
    if isinstance(value, dict):
        return ", ".join(f"{k} {v}" for k, v in value.items()) or "none"
    return str(value)


def summary_markdown(s: dict[str, Any]) -> str:
    """The run summary as Markdown (every value escaped)."""
    lines = ["# Grading run", ""]
    for k, v in s.items():
        if k in ("renamed_ids", "identical_submissions"):
            continue
        lines.append(f"- {k.replace('_', ' ')}: {markdown_text(_plain(v))}")
    if s.get("renamed_ids"):
        lines += [
            "",
            "## Student ids that differ from their submission's name",
            "",
            "Two submissions never share an id: a name that had to be made safe for a file "
            "name, or that collided with another once made safe, got a short hash suffix.",
            "",
        ]
        for sid, original in s["renamed_ids"].items():
            lines.append(f"- `{sid}`: {markdown_text(repr(original))}")
    if s.get("identical_submissions"):
        lines += ["", "## Identical files handed in by different students", ""]
        for group in s["identical_submissions"]:
            lines.append("- " + ", ".join(markdown_text(f) for f in group["files"]))
    return "\n".join(lines) + "\n"
