"""Grade a class: every student's notebooks through the jail, then the gradebook and the feedback.

``labkit-grade SUBMISSIONS --out DIR [--jobs N]`` (:mod:`autograder.cli`) calls
:func:`grade_class`. ``SUBMISSIONS`` is either

- **one folder per student** (``SUBMISSIONS/alice/01_grids_and_bresenham.ipynb``): the folder's
  name is the student, every ``.ipynb`` in it (and below) is one of their notebooks, whatever
  its name (identified by its exercise cells, :func:`~autograder.grade.identify_notebook`);
- or a **flat export** (Gradescope, Moodle, Canvas...) of files named by student: the part of the
  file name before the kit's notebook name is the student, e.g.
  ``alice_01_grids_and_bresenham.ipynb``, ``bob-00_robot_world.ipynb``,
  ``carol_4711_00_robot_world.ipynb`` (student ``carol_4711``). A file naming no notebook of the
  kit is the student up to its first ``_`` and is identified by its cells.

Written under ``DIR`` (every file atomically: a temporary file, then :func:`os.replace`)::

    grades.csv                       one row per student: each exercise's points and the total
    summary.json, summary.md         counts of tests passed and failed, crashes, timeouts, ...
    students/<id>/record.json        everything graded for the student (the resume record)
    students/<id>/feedback.md|.html  per test: name, points, a one-line reason
    students/<id>/results.json       Gradescope's format (tests with score, max_score, ...)

A rerun resumes: a student whose ``record.json`` matches their current files (a SHA-256 of
names and contents) and the grader's settings is not graded again, unless ``regrade``. A crash,
a timeout or a missing function fails only the tests it touches; an unreadable notebook fails
that notebook only, with the reason in the feedback; a file larger than
:data:`MAX_NOTEBOOK_MB` is refused unread. A grading process that dies (in the fallback jail a
student cannot kill it, but memory can run out) never aborts the batch: the students in flight
with it are graded again, each alone in a fresh process, and only the one whose process dies
again is listed as not graded.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import html
import io
import json
import multiprocessing
import os
import re
import tempfile
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from autograder.grade import (
    MAX_NOTEBOOK_MB,
    GradingError,
    check_size,
    grade_jailed,
    hidden_test_file,
    identify_notebook,
)
from autograder.jail import JailHost, Limits
from autograder.notebook import NotebookError, read_notebook
from labkit.exercises import CATALOGUE, exercises_in

__all__ = [
    "MAX_NOTEBOOK_MB",
    "RECORD_FORMAT",
    "Submission",
    "discover",
    "grade_class",
    "write_atomic",
]

RECORD_FORMAT = 1
"""Version of ``record.json``; a record of another format is regraded."""

NOTEBOOKS = tuple(dict.fromkeys(e.notebook for e in CATALOGUE))
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class Submission:
    """One student's files: ``student`` (a safe id) and their notebook ``files``."""

    student: str
    files: tuple[Path, ...]

    def digest(self) -> str:
        """SHA-256 over the files' names and contents (read in chunks: files may be huge)."""
        h = hashlib.sha256()
        for f in self.files:
            h.update(f.name.encode() + b"\0")
            one = hashlib.sha256()
            try:
                with f.open("rb") as stream:
                    for chunk in iter(lambda: stream.read(1 << 20), b""):
                        one.update(chunk)
            except OSError as exc:  # unreadable: graded as such, and regraded next time
                one.update(f"unreadable: {exc}".encode())
            h.update(one.digest())
        return h.hexdigest()


def _safe_id(name: str) -> str:
    return _SAFE.sub("_", name).strip("._-") or "student"


def _split_name(stem: str) -> tuple[str, str | None]:
    """``(student, notebook)`` from a flat export's file stem."""
    for nb in sorted(NOTEBOOKS, key=len, reverse=True):
        at = stem.find(nb)
        if at > 0:
            return stem[:at].rstrip("_- ."), nb
    head = stem.split("_", 1)[0]
    return head, None


def discover(folder: str | os.PathLike[str]) -> list[Submission]:
    """The submissions of a class folder (see the module docs), sorted by student.

    Raises
    ------
    NotebookError
        The folder does not exist or holds no notebook at all.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise NotebookError(f"{folder}: not a folder of submissions")
    by_student: dict[str, list[Path]] = {}
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith("."):
            continue
        if entry.is_dir():
            files = sorted(p for p in entry.rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts)
            by_student.setdefault(_safe_id(entry.name), []).extend(files)
        elif entry.suffix == ".ipynb":
            student, _ = _split_name(entry.stem)
            by_student.setdefault(_safe_id(student), []).append(entry)
    if not by_student:
        raise NotebookError(f"{folder}: no notebooks (.ipynb) and no student folders in it")
    return [Submission(s, tuple(f)) for s, f in sorted(by_student.items())]


# ----------------------------------------------------------------------------- atomic files
def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and os.replace."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# ----------------------------------------------------------------------------- one student
def _settings_key(limits: Limits, hidden_dir: Path | None) -> str:
    """What else decides a grade: the limits and the hidden tests' contents."""
    h = hashlib.sha256(json.dumps(dataclasses.asdict(limits), sort_keys=True).encode())
    for nb in NOTEBOOKS:
        try:
            h.update(hidden_test_file(nb, hidden_dir).read_bytes())
        except GradingError:
            pass
    return h.hexdigest()


def grade_student(
    sub: Submission,
    out: Path,
    limits: Limits,
    hidden_dir: Path | None,
    sandbox: bool | None,
    settings: str,
) -> dict[str, Any]:
    """Grade one student's notebooks, write their record and feedback; the record.

    All of the student's notebooks run in one sandbox (:class:`~autograder.jail.JailHost`),
    each in a fresh worker forked from it, so the kit is imported once per student.
    """
    t0 = time.monotonic()
    with JailHost(limits, sandbox=sandbox) as host:
        notebooks, problems = _grade_files(sub, limits, hidden_dir, host)
    record = {
        "format": RECORD_FORMAT,
        "student": sub.student,
        "digest": sub.digest(),
        "settings": settings,
        "notebooks": notebooks,
        "problems": problems,
        "seconds": round(time.monotonic() - t0, 3),
    }
    folder = out / "students" / sub.student
    write_atomic(folder / "feedback.md", feedback_markdown(record))
    write_atomic(folder / "feedback.html", feedback_html(record))
    write_atomic(folder / "results.json", json.dumps(gradescope_results(record), indent=1) + "\n")
    write_atomic(folder / "record.json", json.dumps(record, indent=1) + "\n")  # last: "finished"
    return record


def _grade_files(
    sub: Submission, limits: Limits, hidden_dir: Path | None, host: JailHost
) -> tuple[dict[str, Any], list[str]]:
    """Each of a submission's files graded (in ``host``), and the problems of those that are not."""
    notebooks: dict[str, Any] = {}
    problems: list[str] = []
    for path in sub.files:
        try:
            check_size(path)
            nb = read_notebook(path)
            name = identify_notebook(nb, filename=path.name)
        except NotebookError as exc:
            problems.append(f"{path.name}: {_strip_paths(str(exc), path)}")
            continue
        if name in notebooks:
            problems.append(f"{path.name}: a second copy of notebook {name}; graded the first")
            continue
        try:
            hidden_test_file(name, hidden_dir)
        except GradingError:
            problems.append(f"{path.name}: notebook {name} is not graded")
            continue
        try:
            result = grade_jailed(nb, name, hidden_dir=hidden_dir, limits=limits, host=host)
        except Exception as exc:  # the grader's failure (GradingError or a bug): this notebook
            why = str(exc) if isinstance(exc, GradingError) else f"{type(exc).__name__}: {exc}"
            notebooks[name] = {"file": path.name, "grading_error": why[:2000]}
            continue
        notebooks[name] = {"file": path.name, **result.to_dict()}
    return notebooks, problems


def _strip_paths(text: str, path: Path) -> str:
    """A notebook error without the grader's folders in it."""
    return text.replace(str(path), path.name).replace(str(path.parent), ".")


def _tests(record: dict[str, Any]) -> Iterable[tuple[str, dict[str, Any]]]:
    for name, nb in record["notebooks"].items():
        for t in nb.get("tests", []):
            yield name, t


# ----------------------------------------------------------------------------- reports
def _pts(x: float) -> str:
    return f"{x:g}"


def feedback_markdown(record: dict[str, Any]) -> str:
    """The student's feedback: per notebook, each test's name, points and a one-line reason."""
    total, top = _totals(record)
    lines = [f"# Feedback for {record['student']}", "", f"**Total: {_pts(total)} / {_pts(top)}**"]
    for problem in record["problems"]:
        lines += ["", f"- {problem}"]
    for name, nb in record["notebooks"].items():
        lines += ["", f"## {name} ({nb['file']})", ""]
        if "grading_error" in nb:
            lines += [
                "Grading this notebook failed on the grader's side; your instructor will "
                "look into it (this is not your fault)."
            ]
            continue
        lines += [f"Points: {_pts(nb['total'])} / {_pts(nb['max_total'])}", ""]
        lines += ["| test | exercise | points | why not full marks |", "|---|---|---|---|"]
        for t in nb["tests"]:
            why = _cell(t["message"]) if not t["passed"] else ""
            lines.append(
                f"| {'✔' if t['passed'] else '✘'} {t['name']} | {t['exercise']} | "
                f"{_pts(t['points'])} / {_pts(t['max_points'])} | {why} |"
            )
        if nb["cell_errors"]:
            lines += ["", "Cells that raised while your notebook ran:", ""]
            for e in nb["cell_errors"]:
                where = f"cell {e['index']}" + (f", line {e['line']}" if e.get("line") else "")
                lines.append(f"- {where}: {e['exc_type']}: {_cell(e['message'])}")
    missing = [nb for nb in _graded_notebooks() if nb not in record["notebooks"]]
    if missing:
        lines += ["", "Not submitted (0 points): " + ", ".join(missing)]
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def feedback_html(record: dict[str, Any]) -> str:
    """The same feedback as a standalone HTML page (every text escaped)."""
    e = html.escape
    total, top = _totals(record)
    parts = [
        "<!doctype html>",
        '<html><head><meta charset="utf-8">',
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
                f"<li>cell {c['index']}: {e(c['exc_type'])}: {e(c['message'])}</li>"
                for c in nb["cell_errors"]
            )
            parts.append(f"<p>Cells that raised while your notebook ran:</p><ul>{items}</ul>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def gradescope_results(record: dict[str, Any]) -> dict[str, Any]:
    """Gradescope's ``results.json``: one test per hidden test, the score and a short output."""
    tests = []
    for name, t in _tests(record):
        tests.append(
            {
                "name": f"{name} / {t['name']}",
                "score": t["points"],
                "max_score": t["max_points"],
                "output": "" if t["passed"] else t["message"],
                "visibility": "visible",
                "tags": [t["exercise"]],
            }
        )
    total, _ = _totals(record)
    notes = list(record["problems"])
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


def _graded_notebooks() -> list[str]:
    out = []
    for nb in NOTEBOOKS:
        try:
            hidden_test_file(nb)
            out.append(nb)
        except GradingError:
            pass
    return out


def _totals(record: dict[str, Any]) -> tuple[float, float]:
    """Points earned and available over every graded notebook (missing ones count 0 / max)."""
    total = sum(t["points"] for _, t in _tests(record))
    top = sum(e.points for nb in _graded_notebooks() for e in exercises_in(nb) if not e.bonus)
    return total, top


def _columns() -> list[str]:
    return [e.name for nb in _graded_notebooks() for e in exercises_in(nb)]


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
        total, top = _totals(r)
        w.writerow([r["student"], *(_pts(per[c]) for c in columns), _pts(total), _pts(top)])
    return buffer.getvalue()


def summary(records: list[dict[str, Any]], not_graded: list[str], seconds: float) -> dict:
    """Counts over the batch: students, tests passed and failed by kind, crashes, timeouts."""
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
        "students": len(records) + len(not_graded),
        "graded": len(records),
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
        "seconds": round(seconds, 1),
    }


def summary_markdown(s: dict[str, Any]) -> str:
    lines = ["# Grading run", ""]
    for k, v in s.items():
        lines.append(f"- {k.replace('_', ' ')}: {v}")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- the class
def _load_record(path: Path) -> dict[str, Any] | None:
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("format") == RECORD_FORMAT else None


def _check_out(out: Path, submissions: Path) -> None:
    out_r, sub_r = out.resolve(), submissions.resolve()
    if out_r == sub_r or sub_r in out_r.parents or out_r in sub_r.parents:
        raise NotebookError(
            f"--out {out} must lie outside the submissions folder {submissions} (and not hold it)"
        )


def _grade_in_pool(
    todo: list[Submission],
    jobs: int,
    args: tuple[Any, ...],
    time_left: Callable[[], bool],
    finished: Callable[[dict[str, Any]], None],
    failed: Callable[[Submission, BaseException], None],
    not_graded: list[str],
    *,
    retry: bool = True,
) -> list[Submission]:
    """Grade ``todo`` in a pool of ``jobs`` processes; the students whose process died.

    A grading process that dies (killed, out of memory) breaks the whole pool: every student
    in flight with it is returned as a suspect (with ``retry``) and the rest go on in a fresh
    pool, so one student can never abort the batch. Without ``retry`` a death fails the student.
    """
    ctx = multiprocessing.get_context("spawn")
    queue = list(todo)
    suspects: list[Submission] = []
    while queue:
        broken = False
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            pending: dict[Any, Submission] = {}
            while (queue or pending) and not broken:
                while queue and len(pending) < jobs:
                    sub = queue.pop(0)
                    if not time_left():
                        not_graded.append(sub.student)
                        continue
                    try:
                        pending[pool.submit(grade_student, sub, *args)] = sub
                    except BrokenProcessPool:
                        queue.insert(0, sub)
                        broken = True
                        break
                if not pending:
                    break
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    sub = pending.pop(fut)
                    try:
                        finished(fut.result())
                    except BrokenProcessPool as exc:
                        broken = True
                        if retry:
                            suspects.append(sub)
                        else:
                            failed(sub, exc)
                    except Exception as exc:  # the grader's own failure for this student
                        failed(sub, exc)
            if broken:  # the others in flight died with it: suspects too
                for fut, sub in pending.items():
                    try:
                        finished(fut.result())
                    except BrokenProcessPool as exc:
                        if retry:
                            suspects.append(sub)
                        else:
                            failed(sub, exc)
                    except Exception as exc:
                        failed(sub, exc)
    return suspects


def grade_class(
    submissions: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    jobs: int = 1,
    limits: Limits | None = None,
    total_timeout: float | None = None,
    regrade: bool = False,
    hidden_dir: str | os.PathLike[str] | None = None,
    sandbox: bool | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Grade every student of a class folder and write the reports; the run summary.

    Parameters
    ----------
    submissions, out : path
        The class folder (see the module docs) and the report folder (outside it).
    jobs : int
        Students graded at once (separate processes).
    limits : Limits, optional
        The jail's limits per notebook.
    total_timeout : float, optional
        Seconds for the whole run: students not started by then are left for a rerun and listed
        as ``not_graded``.
    regrade : bool
        Grade again students whose record is up to date.
    hidden_dir : path, optional
        The hidden tests' folder.
    sandbox : bool, optional
        Force (True) or refuse (False) bubblewrap; default: use it when available.
    progress : callable, optional
        Called with one line per student.
    """
    t0 = time.monotonic()
    submissions, out = Path(submissions), Path(out)
    _check_out(out, submissions)
    subs = discover(submissions)
    limits = limits or Limits()
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, found {jobs}")
    hidden = Path(hidden_dir) if hidden_dir is not None else None
    settings = _settings_key(limits, hidden)
    say = progress or (lambda line: None)
    records: dict[str, dict[str, Any]] = {}
    todo: list[Submission] = []
    for sub in subs:
        old = _load_record(out / "students" / sub.student / "record.json")
        if not regrade and old and old["digest"] == sub.digest() and old["settings"] == settings:
            records[sub.student] = old
            say(f"{sub.student}: up to date, not regraded")
        else:
            todo.append(sub)
    not_graded: list[str] = []

    def finished(record: dict[str, Any]) -> None:
        records[record["student"]] = record
        total, top = _totals(record)
        say(f"{record['student']}: {_pts(total)} / {_pts(top)} ({record['seconds']:.1f} s)")

    def time_left() -> bool:
        return total_timeout is None or time.monotonic() - t0 < total_timeout

    args = (out, limits, hidden, sandbox, settings)

    def failed(sub: Submission, exc: BaseException) -> None:
        not_graded.append(sub.student)
        say(f"{sub.student}: not graded ({type(exc).__name__}: {exc})")

    if jobs == 1:
        for sub in todo:
            if not time_left():
                not_graded.append(sub.student)
                continue
            try:
                finished(grade_student(sub, *args))
            except Exception as exc:  # the grader's own failure for this student
                failed(sub, exc)
    else:
        suspects = _grade_in_pool(todo, jobs, args, time_left, finished, failed, not_graded)
        for sub in suspects:  # alone, each in a fresh process: the culprit fails, not the rest
            say(f"{sub.student}: its grading process died; grading it again on its own")
            _grade_in_pool([sub], 1, args, time_left, finished, failed, not_graded, retry=False)
    ordered = [records[s.student] for s in subs if s.student in records]
    write_atomic(out / "grades.csv", grades_csv(ordered))
    result = summary(ordered, sorted(not_graded), time.monotonic() - t0)
    write_atomic(out / "summary.json", json.dumps(result, indent=1) + "\n")
    write_atomic(out / "summary.md", summary_markdown(result))
    return result
