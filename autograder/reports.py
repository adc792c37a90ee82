"""What grading writes for people: feedback pages, the gradebook, the class summary.

Every string that comes from a submission (test messages quoting a student's values, exception
messages, file names) is hostile text. It reaches three kinds of reader, each with its own
escaping, always applied here and nowhere else:

- **Markdown** (``feedback.md``, ``summary.md``, rendered by Jupyter, GitLab, an LMS):
  :func:`markdown_text` drops control characters and writes every ASCII punctuation character
  as a backslash escape or an HTML entity, so no student text can open a tag (``<script>``,
  ``<img onerror>``), a link (``[x](javascript:...)``), an image, a table cell or a heading;
- **HTML** (``feedback.html``, ``summary.html``): :func:`html_text`, ``html.escape`` after
  dropping control characters; the pages also carry a Content-Security-Policy that allows no
  script and no remote content at all;
- **a terminal** (the single-file command line): :func:`terminal_text` shows control
  characters as visible escapes, so ``\\x1b[1A\\x1b[2K\\r`` cannot overwrite a line.
"""

from __future__ import annotations

import csv
import html
import io
import re
import unicodedata
from collections.abc import Iterable
from typing import Any

from autograder.grade import GradingError, hidden_test_file
from labkit.exercises import CATALOGUE, exercises_in

__all__ = [
    "NOTEBOOKS",
    "feedback_html",
    "feedback_markdown",
    "grades_csv",
    "gradescope_results",
    "html_text",
    "markdown_text",
    "summary",
    "summary_markdown",
    "terminal_text",
    "totals",
]

NOTEBOOKS = tuple(dict.fromkeys(e.notebook for e in CATALOGUE))
"""The kit's notebooks, in teaching order."""

# C0 and C1 controls, DEL, and the Unicode format characters that reorder or hide text (bidi
# embeddings, overrides and isolates; zero-width joiners are harmless and kept).
_CONTROLS = re.compile(
    "[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069\ufeff]"
)
_ENTITIES = {"&": "&amp;", "<": "&lt;", ">": "&gt;"}
# What Markdown (CommonMark, GFM, Jupyter's MathJax) could read as syntax in a line of text:
# links and images ([ ] !), code and emphasis (` * _ ~), table cells (|), headings (#), math
# ($) and our own escapes (\). Quotes, parentheses and the rest are inert once these are.
_PUNCTUATION = frozenset("\\`*_[]|!~#$")


def _without_controls(text: str, newlines: bool) -> str:
    text = str(text).replace("\r\n", "\n").replace("\r", "\n").replace("\t", " ")
    text = _CONTROLS.sub("", text)
    return text if newlines else text.replace("\n", " ")


def markdown_text(text: object) -> str:
    """``text`` as inert Markdown on one line: shown as written, interpreted as nothing.

    Examples
    --------
    >>> print(markdown_text("<script>x</script> | ![a](javascript:b)\\r*"))
    &lt;script&gt;x&lt;/script&gt; \\| \\!\\[a\\](javascript:b) \\*
    """
    out = []
    for c in _without_controls(str(text), newlines=False):
        if c in _ENTITIES:
            out.append(_ENTITIES[c])
        elif c in _PUNCTUATION:
            out.append("\\" + c)
        else:
            out.append(c)
    return "".join(out)


def html_text(text: object) -> str:
    """``text`` escaped for HTML, control characters dropped, newlines kept."""
    return html.escape(_without_controls(str(text), newlines=True), quote=True)


def terminal_text(text: object) -> str:
    """``text`` safe to print on a terminal: control characters shown as escapes.

    Examples
    --------
    >>> terminal_text("ok\\x1b[1A\\x1b[2K\\rall tests passed")
    'ok\\\\x1b[1A\\\\x1b[2K\\\\rall tests passed'
    """
    out = []
    for c in str(text):
        if c in "\n\t" or not (
            _CONTROLS.match(c) or unicodedata.category(c) in {"Cc", "Cf", "Zl", "Zp"}
        ):
            out.append(c)
        else:
            out.append(c.encode("unicode_escape").decode("ascii"))
    return "".join(out)


def _tests(record: dict[str, Any]) -> Iterable[tuple[str, dict[str, Any]]]:
    for name, nb in record["notebooks"].items():
        for t in nb.get("tests", []):
            yield name, t


def _pts(x: float) -> str:
    return f"{x:g}"


def feedback_markdown(record: dict[str, Any]) -> str:
    """The student's feedback: per notebook, each test's name, points and a one-line reason."""
    m = markdown_text
    total, top = totals(record)
    lines = [
        f"# Feedback for {m(record['student'])}",
        "",
        f"**Total: {_pts(total)} / {_pts(top)}**",
    ]
    for problem in record["problems"]:
        lines += ["", f"- {m(problem)}"]
    for name, nb in record["notebooks"].items():
        lines += ["", f"## {m(name)} ({m(nb['file'])})", ""]
        if "grading_error" in nb:
            lines += [
                "Grading this notebook failed on the grader's side; your instructor will "
                "look into it (this is not your fault)."
            ]
            continue
        lines += [f"Points: {_pts(nb['total'])} / {_pts(nb['max_total'])}", ""]
        lines += ["| test | exercise | points | why not full marks |", "|---|---|---|---|"]
        for t in nb["tests"]:
            why = m(t["message"]) if not t["passed"] else ""
            lines.append(
                f"| {'✔' if t['passed'] else '✘'} {m(t['name'])} | {m(t['exercise'])} | "
                f"{_pts(t['points'])} / {_pts(t['max_points'])} | {why} |"
            )
        if nb["cell_errors"]:
            lines += ["", "Cells that raised while your notebook ran:", ""]
            for e in nb["cell_errors"]:
                where = f"cell {e['index']}" + (f", line {e['line']}" if e.get("line") else "")
                lines.append(f"- {where}: {m(e['exc_type'])}: {m(e['message'])}")
    missing = [nb for nb in graded_notebooks() if nb not in record["notebooks"]]
    if missing:
        lines += ["", "Not submitted (0 points): " + ", ".join(m(n) for n in missing)]
    return "\n".join(lines) + "\n"


_CSP = (
    '<meta http-equiv="Content-Security-Policy" '
    "content=\"default-src 'none'; style-src 'unsafe-inline'; img-src data:\">"
)


def feedback_html(record: dict[str, Any]) -> str:
    """The same feedback as a standalone HTML page (every text escaped, no script allowed)."""
    e = html_text
    total, top = totals(record)
    parts = [
        "<!doctype html>",
        f'<html><head><meta charset="utf-8">{_CSP}',
        f"<title>Feedback for {e(record['student'])}</title>",
        "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto}"
        "td,th{border:1px solid #ccc;padding:.3em .6em}table{border-collapse:collapse}"
        ".ok{color:#176f2c}.ko{color:#a01515}</style></head><body>",
        f"<h1>Feedback for {e(record['student'])}</h1>",
        f"<p><strong>Total: {_pts(total)} / {_pts(top)}</strong></p>",
    ]
    if record["problems"]:
        parts.append("<ul>" + "".join(f"<li>{e(p)}</li>" for p in record["problems"]) + "</ul>")
    for name, nb in record["notebooks"].items():
        parts.append(f"<h2>{e(name)} ({e(nb['file'])})</h2>")
        if "grading_error" in nb:
            parts.append("<p>Grading this notebook failed on the grader's side.</p>")
            continue
        parts.append(f"<p>Points: {_pts(nb['total'])} / {_pts(nb['max_total'])}</p>")
        parts.append("<table><tr><th>test</th><th>exercise</th><th>points</th><th>why</th></tr>")
        for t in nb["tests"]:
            cls, mark = ("ok", "✔") if t["passed"] else ("ko", "✘")
            parts.append(
                f'<tr><td class="{cls}">{mark} {e(t["name"])}</td><td>{e(t["exercise"])}</td>'
                f"<td>{_pts(t['points'])} / {_pts(t['max_points'])}</td>"
                f"<td>{e(t['message']) if not t['passed'] else ''}</td></tr>"
            )
        parts.append("</table>")
        if nb["cell_errors"]:
            items = "".join(
                f"<li>cell {int(c['index'])}: {e(c['exc_type'])}: {e(c['message'])}</li>"
                for c in nb["cell_errors"]
            )
            parts.append(f"<p>Cells that raised while your notebook ran:</p><ul>{items}</ul>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def gradescope_results(record: dict[str, Any]) -> dict[str, Any]:
    """Gradescope's ``results.json``: one test per hidden test, the score and a short output.

    Gradescope shows ``output`` as plain text (``output_format`` left at its default, "text"),
    so the strings are only stripped of control characters.
    """
    tests = []
    for name, t in _tests(record):
        tests.append(
            {
                "name": f"{name} / {_without_controls(t['name'], newlines=False)}",
                "score": t["points"],
                "max_score": t["max_points"],
                "output": "" if t["passed"] else _without_controls(t["message"], newlines=True),
                "visibility": "visible",
                "tags": [t["exercise"]],
            }
        )
    total, _ = totals(record)
    notes = [_without_controls(p, newlines=False) for p in record["problems"]]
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
                kinds[t.get("kind") or "failed"] = kinds.get(t.get("kind") or "failed", 0) + 1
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


def summary_markdown(s: dict[str, Any]) -> str:
    """The run summary as Markdown (every value escaped)."""
    lines = ["# Grading run", ""]
    for k, v in s.items():
        if k in ("renamed_ids", "identical_submissions"):
            continue
        lines.append(f"- {k.replace('_', ' ')}: {markdown_text(v)}")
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
