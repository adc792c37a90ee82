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

    grades.csv                       private: one row per student, each exercise's points, total
    summary.json, .md, .html         the run in words and the class's analytics (plots in .html)
    students/<id>/record.json        private: everything graded, full messages (the resume record)
    students/<id>/feedback.md|.html  per test: what it checks, points, the feedback level's reason
    students/<id>/results.json       Gradescope's format (tests with score, max_score, ...)

The private files (the gradebook: ``grades.csv`` and each ``record.json``, which keeps every
failure message in full, hidden inputs included) are readable by their owner only (0600). The
reports (feedback pages, ``results.json``, the summaries) get the permissions of any file the
instructor creates, ``0666`` less the umask (0644 with the usual 022), so that a course folder
can serve them; a private umask (077) keeps them private too. What students are told follows
the feedback level (``feedback``, :mod:`autograder.reasons`); the level only changes reports,
never grades, so a rerun with another level rewrites every student's reports from their record
without grading anyone again.

A rerun resumes: a student whose ``record.json`` matches their current files (a SHA-256 of
names and contents) and the grader's settings is not graded again, unless ``regrade``. A crash,
a timeout or a missing function fails only the tests it touches; an unreadable notebook fails
that notebook only, with the reason in the feedback; a file larger than
:data:`MAX_NOTEBOOK_MB`, a symbolic link (to another student's notebook, say), a FIFO or a
device is refused unread (:mod:`autograder.intake`). Two submission folders never become one
student (:func:`student_ids`), files handed in identically by several students are listed in
the summary, and ``grades.csv`` and the summary are rewritten as each student finishes. A
grading process that dies (in the fallback jail a
student cannot kill it, but memory can run out) never aborts the batch: the students in flight
with it are graded again, each alone in a fresh process, and only the one whose process dies
again is listed as not graded.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import multiprocessing
import os
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from autograder.discovery import Submission, discover, student_ids
from autograder.grade import GradingError, grade_jailed, hidden_test_file, prepare_notebook
from autograder.intake import MAX_NOTEBOOK_MB, TRUSTED_SECONDS, sha256_of
from autograder.jail import JailHost, Limits
from autograder.notebook import NotebookError
from autograder.reasons import DEFAULT_LEVEL, check_level
from autograder.reports import (
    NOTEBOOKS,
    feedback_html,
    feedback_markdown,
    grades_csv,
    gradescope_results,
    summary,
    summary_html,
    summary_markdown,
    total_text,
)

__all__ = [
    "MAX_NOTEBOOK_MB",
    "RECORD_FORMAT",
    "Submission",
    "discover",
    "grade_class",
    "student_ids",
    "write_atomic",
    "write_student_reports",
]

RECORD_FORMAT = 2
"""Version of ``record.json``; a record of another format is regraded (2: typed test fields,
the cells' places and the bonus rule)."""


# ----------------------------------------------------------------------------- atomic files
def _umask() -> int:
    """The process's umask, read without changing it where Linux tells it (thread-safe)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o077)  # elsewhere: set and restore (a single-threaded moment)
    os.umask(mask)
    return mask


def write_atomic(path: Path, text: str, *, public: bool = False) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and os.replace.

    The file is readable by its owner only (0600), unless ``public``: then it gets what any
    file the user creates gets, ``0666`` less the umask (0644 with a umask of 022).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        if public:
            os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# ----------------------------------------------------------------------------- one student
def _settings_key(
    limits: Limits, hidden_dir: Path | None, student_timeout: float | None = None
) -> str:
    """What else decides a grade: the limits and the hidden tests' contents."""
    h = hashlib.sha256(json.dumps(dataclasses.asdict(limits), sort_keys=True).encode())
    if student_timeout is not None:
        h.update(f"student_timeout={student_timeout!r}".encode())
    for nb in NOTEBOOKS:
        try:
            h.update(hidden_test_file(nb, hidden_dir).read_bytes())
        except GradingError:
            pass
    return h.hexdigest()


def write_student_reports(folder: Path, record: dict[str, Any], feedback: str) -> None:
    """Write a student's feedback pages and results.json (at level ``feedback``) from a record."""
    write_atomic(folder / "feedback.md", feedback_markdown(record, feedback), public=True)
    write_atomic(folder / "feedback.html", feedback_html(record, feedback), public=True)
    results = json.dumps(gradescope_results(record, feedback), indent=1) + "\n"
    write_atomic(folder / "results.json", results, public=True)


def grade_student(
    sub: Submission,
    out: Path,
    limits: Limits,
    hidden_dir: Path | None,
    sandbox: bool | None,
    settings: str,
    student_timeout: float | None = None,
    feedback: str = DEFAULT_LEVEL,
) -> dict[str, Any]:
    """Grade one student's notebooks, write their record and feedback; the record.

    All of the student's notebooks run in one sandbox (:class:`~autograder.jail.JailHost`),
    each in a fresh worker forked from it, so the kit is imported once per student.
    ``student_timeout``: seconds of wall time for all of the student's notebooks; what is not
    done by then fails as a timeout, and the notebooks not started are listed as not graded.
    ``feedback``: the level of the student's reports (:mod:`autograder.reasons`); the record
    keeps everything.
    """
    t0 = time.monotonic()
    deadline = None if student_timeout is None else t0 + student_timeout
    hashes = [sha256_of(f) for f in sub.files]
    with JailHost(limits, sandbox=sandbox) as host:
        notebooks, problems = _grade_files(sub, limits, hidden_dir, host, deadline)
    record = {
        "format": RECORD_FORMAT,
        "student": sub.student,
        "name": sub.name or sub.student,
        "digest": sub.digest(hashes),
        "settings": settings,
        "notebooks": notebooks,
        "problems": [*sub.problems, *problems],
        "file_hashes": [[f.name, h] for f, h in zip(sub.files, hashes, strict=True) if h],
        "seconds": round(time.monotonic() - t0, 3),
    }
    folder = out / "students" / sub.student
    write_student_reports(folder, record, feedback)
    write_atomic(folder / "record.json", json.dumps(record, indent=1) + "\n")  # last: "finished"
    return record


def _grade_files(
    sub: Submission,
    limits: Limits,
    hidden_dir: Path | None,
    host: JailHost,
    deadline: float | None = None,
) -> tuple[dict[str, Any], list[str]]:
    """Each of a submission's files graded (in ``host``), and the problems of those that are not."""
    notebooks: dict[str, Any] = {}
    problems: list[str] = []
    for path in sub.files:
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and left <= 0:
            problems.append(f"{path.name}: not graded, the student's time limit ran out first")
            continue
        try:
            prepared = prepare_notebook(path, budget=min(TRUSTED_SECONDS, left or TRUSTED_SECONDS))
        except NotebookError as exc:
            problems.append(f"{path.name}: {_strip_paths(str(exc), path)}")
            continue
        name = prepared.notebook
        if name in notebooks:
            problems.append(f"{path.name}: a second copy of notebook {name}; graded the first")
            continue
        try:
            hidden_test_file(name, hidden_dir)
        except GradingError:
            problems.append(f"{path.name}: notebook {name} is not graded")
            continue
        try:
            result = grade_jailed(
                prepared, hidden_dir=hidden_dir, limits=limits, host=host, deadline=deadline
            )
        except Exception as exc:  # the grader's failure (GradingError or a bug): this notebook
            why = str(exc) if isinstance(exc, GradingError) else f"{type(exc).__name__}: {exc}"
            notebooks[name] = {"file": path.name, "grading_error": why[:2000]}
            continue
        notebooks[name] = {"file": path.name, **result.to_dict()}
    return notebooks, problems


def _strip_paths(text: str, path: Path) -> str:
    """A notebook error without the grader's folders in it."""
    return text.replace(str(path), path.name).replace(str(path.parent), ".")


# ----------------------------------------------------------------------------- the class
def _load_record(path: Path) -> dict[str, Any] | None:
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("format") == RECORD_FORMAT else None


def _up_to_date(record: dict[str, Any], sub: Submission, settings: str) -> bool:
    """Whether ``record`` graded ``sub``'s current files with the current settings."""
    return bool(record["digest"] == sub.digest() and record["settings"] == settings)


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
            pending: dict[Future[dict[str, Any]], Submission] = {}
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
                    if not _collect(fut, sub, finished, failed, suspects if retry else None):
                        broken = True
            if broken:  # the others in flight died with it: suspects too
                for fut, sub in pending.items():
                    _collect(fut, sub, finished, failed, suspects if retry else None)
    return suspects


def _collect(
    fut: Future[dict[str, Any]],
    sub: Submission,
    finished: Callable[[dict[str, Any]], None],
    failed: Callable[[Submission, BaseException], None],
    suspects: list[Submission] | None,
) -> bool:
    """Hand a done future's record to ``finished``; False when its process died (broke the pool).

    A student whose process died joins ``suspects`` (to be graded again alone) or, with no
    list, fails; the grader's own failure for the student fails them.
    """
    try:
        finished(fut.result())
    except BrokenProcessPool as exc:
        if suspects is not None:
            suspects.append(sub)
        else:
            failed(sub, exc)
        return False
    except Exception as exc:  # the grader's own failure for this student
        failed(sub, exc)
    return True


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
    student_timeout: float | None = None,
    feedback: str = DEFAULT_LEVEL,
) -> dict[str, Any]:
    """Grade every student of a class folder and write the reports; the run summary.

    ``grades.csv`` and the summary are rewritten (atomically) each time a student finishes, so
    the gradebook is always complete for everyone graded so far, whatever happens next.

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
    student_timeout : float, optional
        Wall-time seconds for all of one student's notebooks (see :func:`grade_student`).
    feedback : {"reasons", "full"}
        What the students' reports say about a failed test (:mod:`autograder.reasons`):
        ``"reasons"`` (the default) never quotes a hidden input or a message.

    Raises
    ------
    ValueError
        ``jobs`` below 1, or an unknown ``feedback`` level.
    NotebookError
        ``out`` lies inside ``submissions`` (or holds it).
    """
    t0 = time.monotonic()
    check_level(feedback)
    submissions, out = Path(submissions), Path(out)
    _check_out(out, submissions)
    subs = discover(submissions)
    limits = limits or Limits()
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, found {jobs}")
    hidden = Path(hidden_dir) if hidden_dir is not None else None
    settings = _settings_key(limits, hidden, student_timeout)
    run = _ClassRun(out, subs, t0, total_timeout, progress or (lambda line: None))
    todo = run.resume(settings, regrade, feedback)
    run.write_reports(pending=len(todo))  # the resumed students' grades, before anyone runs
    args = (out, limits, hidden, sandbox, settings, student_timeout, feedback)
    if jobs == 1:
        _grade_in_turn(todo, args, run)
    else:
        suspects = _grade_in_pool(
            todo, jobs, args, run.time_left, run.finished, run.failed, run.not_graded
        )
        for sub in suspects:  # alone, each in a fresh process: the culprit fails, not the rest
            run.say(f"{sub.student}: its grading process died; grading it again on its own")
            _grade_in_pool(
                [sub], 1, args, run.time_left, run.finished, run.failed, run.not_graded, retry=False
            )
    return run.write_reports(pending=0)


class _ClassRun:
    """The state of one :func:`grade_class` run: the records so far and the reports they make.

    ``grades.csv`` and the summary are rewritten each time a student finishes or fails.
    """

    def __init__(
        self,
        out: Path,
        subs: list[Submission],
        t0: float,
        total_timeout: float | None,
        say: Callable[[str], None],
    ) -> None:
        self.out, self.subs, self.t0 = out, subs, t0
        self.total_timeout, self.say = total_timeout, say
        self.records: dict[str, dict[str, Any]] = {}
        self.not_graded: list[str] = []
        self.renamed = {s.student: s.name for s in subs if s.name and s.name != s.student}

    def resume(self, settings: str, regrade: bool, feedback: str) -> list[Submission]:
        """Keep the up-to-date records of earlier runs (unless ``regrade``); the rest to grade.

        A kept student's reports are written again from their record, at level ``feedback``
        (which may differ from the earlier run's), with today's templates.
        """
        todo: list[Submission] = []
        for sub in self.subs:
            folder = self.out / "students" / sub.student
            old = _load_record(folder / "record.json")
            if not regrade and old and _up_to_date(old, sub, settings):
                self.records[sub.student] = old
                write_student_reports(folder, old, feedback)
                self.say(f"{sub.student}: up to date, not regraded")
            else:
                todo.append(sub)
        return todo

    def _left(self) -> int:
        return len(self.subs) - len(self.records) - len(self.not_graded)

    def write_reports(self, pending: int) -> dict[str, Any]:
        """Write ``grades.csv`` and the summary of everyone graded so far; the summary."""
        ordered = [self.records[s.student] for s in self.subs if s.student in self.records]
        write_atomic(self.out / "grades.csv", grades_csv(ordered))
        result = summary(
            ordered,
            sorted(self.not_graded),
            time.monotonic() - self.t0,
            renamed=self.renamed,
            pending=pending,
        )
        write_atomic(self.out / "summary.json", json.dumps(result, indent=1) + "\n", public=True)
        write_atomic(self.out / "summary.md", summary_markdown(result, ordered), public=True)
        write_atomic(self.out / "summary.html", summary_html(result, ordered), public=True)
        return result

    def finished(self, record: dict[str, Any]) -> None:
        """A student's record is in: say their total and rewrite the reports."""
        self.records[record["student"]] = record
        self.say(f"{record['student']}: {total_text(record)} ({record['seconds']:.1f} s)")
        self.write_reports(pending=self._left())

    def failed(self, sub: Submission, exc: BaseException) -> None:
        """Grading ``sub`` failed (the grader's failure): list them as not graded."""
        self.not_graded.append(sub.student)
        self.say(f"{sub.student}: not graded ({type(exc).__name__}: {exc})")
        self.write_reports(pending=self._left())

    def time_left(self) -> bool:
        """Whether the run's total time limit still allows starting a student."""
        return self.total_timeout is None or time.monotonic() - self.t0 < self.total_timeout


def _grade_in_turn(todo: list[Submission], args: tuple[Any, ...], run: _ClassRun) -> None:
    """Grade ``todo`` one after the other in this process (``jobs=1``)."""
    for sub in todo:
        if not run.time_left():
            run.not_graded.append(sub.student)
            continue
        try:
            run.finished(grade_student(sub, *args))
        except Exception as exc:  # the grader's own failure for this student
            run.failed(sub, exc)
