"""``labkit-grade``: grade one notebook, or a whole class, through the jail.

Three modes::

    labkit-grade NOTEBOOK.ipynb [--json OUT]          one submission: print the table
    labkit-grade SUBMISSIONS --out DIR [--jobs N]     a class folder: write the reports
    labkit-grade gradescope-bundle [--out FILE.zip]   the autograder zip for Gradescope

The first word ``gradescope-bundle`` selects the subcommand (:mod:`autograder.gradescope`:
``--notebook NAME`` (repeatable) restricts the assignment to some notebooks, the limits below
are stored in the bundle); a notebook or folder of that very name is graded as
``./gradescope-bundle``.

One notebook: prints the points per exercise and per test (✔ or ✘, what the test checks and,
for each failure, the feedback level's reason and the test's hint), the cells that raised while
the notebook ran (as ``[n]``, the number JupyterLab shows after Restart Kernel and Run All
Cells), and the total (a bonus exercise's points come on top: ``14 / 11 + 3 bonus``). ``--json``
writes everything, full messages included, whatever the level. Exit codes: 0 when grading
succeeded, whatever the score; 2 for bad usage or a file that is not a readable notebook of the
kit; 1 when the grading itself failed (hidden tests missing or malformed).

``--feedback reasons|full`` (one notebook, a class, the Gradescope bundle): what a failed test
says (:mod:`autograder.reasons`). ``reasons``, the default, names the kind of failure and never
quotes a hidden input, an expected value or the message of an exception the student's code
raised; ``full`` adds the message, cut, escaped and without the grader's paths.

A class (:mod:`autograder.batch`: one folder per student, or a flat LMS/Gradescope export of
files named ``<student>_<notebook>.ipynb``): writes ``grades.csv``, per-student feedback
(Markdown, HTML), Gradescope ``results.json`` and a run summary under ``--out``; a rerun resumes
(``--regrade`` to grade everyone again). Exit code 0 when every student was graded, 1 when some
were not (total time limit, or a grading failure), 2 for bad usage.

Limits (per notebook unless said): ``--call-timeout``, ``--cell-timeout``,
``--notebook-timeout``, ``--student-timeout`` (all of one student's notebooks),
``--total-timeout`` (the whole class run), ``--memory-mb``;
``--sandbox {auto,bwrap,fallback}``. ``--in-process`` grades one trusted notebook without the
jail (debugging hidden tests only).

Also available as ``python -m autograder``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from autograder.escape import terminal_text
from autograder.grade import GradeResult, GradingError, grade_notebook
from autograder.jail import Limits
from autograder.notebook import NotebookError
from autograder.points import out_of, pts
from autograder.reasons import DEFAULT_LEVEL, LEVELS, check_level, clean_message, student_text

__all__ = ["format_result", "main"]

WIDTH = 60
"""Column of the points in the table."""


def _row(indent: int, label: str, score: str) -> str:
    return f"{' ' * indent}{label}".ljust(WIDTH) + f"{score:>9}"


def format_result(
    result: GradeResult, source: str | None = None, feedback: str = DEFAULT_LEVEL
) -> str:
    """The readable table that :func:`main` prints, failures explained at level ``feedback``.

    It is printed through :func:`~autograder.escape.terminal_text`: student text may hold
    escape codes.
    """
    check_level(feedback)
    title = f"{result.notebook}" + (f"  ({source})" if source else "")
    lines = [title, "=" * len(title)]
    for exercise, (points, top) in result.by_exercise().items():
        tests = [t for t in result.tests if t.exercise == exercise]
        bonus = any(t.bonus for t in tests)
        lines.append(_row(0, exercise + (" (bonus)" if bonus else ""), out_of(points, top)))
        for t in tests:
            score = f"{pts(t.points)} / {pts(t.max_points)}"
            lines.append(_row(2, f"{'✔' if t.passed else '✘'} {t.name}", score))
            if t.title:
                lines.append(f"      {t.title}")
            if not t.passed:
                lines.append(f"      -> {student_text(t, feedback)}")
                lines += [f"      hint: {t.hint}"] if t.hint else []
            elif t.carried_forward:
                lines.append(f"      {t.carried_forward}")
    if result.cell_errors:
        lines += ["", "cells that raised while the notebook ran:"]
        for e in result.cell_errors:
            place = result.places.get(e.index)
            where = place.describe() if place else f"cell {e.index}"
            lines.append(f"  {where}: {e.exc_type}: {clean_message(e.message)}")
    total = out_of(result.total, result.max_total, result.max_bonus)
    lines += ["-" * (WIDTH + 9), f"{'total'.ljust(WIDTH)}{total:>9}"]
    return "\n".join(lines)


def _positive(kind: type) -> Any:
    def parse(text: str) -> Any:
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"expected a number > 0, found {text}")
        return value

    return parse


_LIMIT_OPTIONS: tuple[tuple[str, type, str], ...] = (
    ("call_timeout", float, "seconds per call of a graded function ({:g})"),
    ("cell_timeout", float, "seconds per notebook cell ({:g})"),
    ("notebook_timeout", float, "seconds per notebook, cells and calls ({:g})"),
    ("memory_mb", int, "address space per jail, MiB ({})"),
)
"""The per-notebook limits on the command line: :class:`Limits` field, type, help."""


def _add_limits(parser: argparse.ArgumentParser) -> None:
    """The per-notebook limits, shared by grading and the Gradescope bundle."""
    defaults = Limits()
    for field, kind, text in _LIMIT_OPTIONS:
        default = getattr(defaults, field)
        parser.add_argument(
            "--" + field.replace("_", "-"),
            type=_positive(kind),
            default=default,
            help=text.format(default),
        )


def _add_feedback(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--feedback",
        choices=LEVELS,
        default=DEFAULT_LEVEL,
        help="what students are told about a failed test: 'reasons' (the default: the kind "
        "of failure and a hint, never a hidden input or a message) or 'full' (the message too, "
        "cut and without the grader's paths); the instructor's record keeps everything",
    )


def _limits(args: argparse.Namespace) -> Limits:
    return Limits(**{field: getattr(args, field) for field, _, _ in _LIMIT_OPTIONS})


def _bundle_main(argv: Sequence[str]) -> int:
    """``labkit-grade gradescope-bundle [--out FILE.zip] [--notebook NAME ...] [limits]``."""
    from autograder.gradescope import DEFAULT_OUT, build_bundle

    parser = argparse.ArgumentParser(
        prog="labkit-grade gradescope-bundle",
        description="Build the autograder zip that Gradescope runs on every submission "
        "(setup.sh, run_autograder, the hidden tests, solutions and labkit inside).",
    )
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"the zip to write ({DEFAULT_OUT})"
    )
    parser.add_argument(
        "--notebook",
        action="append",
        default=[],
        metavar="NAME",
        help="a notebook the assignment grades, e.g. 01_grids_and_bresenham (repeatable; "
        "default: every notebook submitted)",
    )
    _add_feedback(parser)
    _add_limits(parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        path = build_bundle(
            args.out, notebooks=args.notebook, limits=_limits(args), feedback=args.feedback
        )
    except (ValueError, FileNotFoundError) as exc:
        print(f"labkit-grade gradescope-bundle: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(
            f"labkit-grade gradescope-bundle: error: cannot write {args.out}: {exc}",
            file=sys.stderr,
        )
        return 2
    size = path.stat().st_size / 2**20
    print(f"wrote {path} ({size:.1f} MiB): upload it as the assignment's Gradescope autograder")
    return 0


def _parser() -> argparse.ArgumentParser:
    """The command line of ``labkit-grade`` (one notebook or a class)."""
    parser = argparse.ArgumentParser(
        prog="labkit-grade",
        description="Grade a submitted labkit notebook, or a class folder, with the hidden "
        "tests. 'labkit-grade gradescope-bundle --help': the Gradescope autograder zip.",
    )
    parser.add_argument("path", type=Path, help="a submitted .ipynb, or a folder of submissions")
    parser.add_argument("--json", type=Path, metavar="OUT", help="one notebook: also write JSON")
    parser.add_argument("--out", type=Path, metavar="DIR", help="a class: the reports folder")
    parser.add_argument("--jobs", type=_positive(int), default=1, help="students at once (1)")
    parser.add_argument("--regrade", action="store_true", help="grade finished students again")
    _add_feedback(parser)
    _add_limits(parser)
    parser.add_argument(
        "--total-timeout",
        type=_positive(float),
        default=None,
        help="seconds for the whole class run (default: no limit); students not "
        "started in time are left for a rerun",
    )
    parser.add_argument(
        "--student-timeout",
        type=_positive(float),
        default=None,
        help="a class: seconds of wall time for all of one student's notebooks (default: no "
        "limit beyond the per-notebook ones); what is not done by then fails as a timeout",
    )
    parser.add_argument(
        "--sandbox",
        choices=["auto", "bwrap", "fallback"],
        default="auto",
        help="bubblewrap when available (auto), required (bwrap), or not used",
    )
    parser.add_argument(
        "--in-process",
        action="store_true",
        help="one trusted notebook without the jail (debugging only)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``labkit-grade``; the exit code (0 graded, 1 grading failed, 2 bad usage)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["gradescope-bundle"]:
        return _bundle_main(argv[1:])
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2)
        return int(exc.code or 0)
    limits = _limits(args)
    sandbox = {"auto": None, "bwrap": True, "fallback": False}[args.sandbox]
    if args.sandbox == "bwrap":
        from autograder.jail import sandbox_available

        if not sandbox_available():
            print(
                "labkit-grade: error: --sandbox bwrap, but bubblewrap is not usable here",
                file=sys.stderr,
            )
            return 2
    if args.path.is_dir():
        return _grade_class(args, limits, sandbox)
    return _grade_one(args, limits, sandbox)


def _grade_one(args: argparse.Namespace, limits: Limits, sandbox: bool | None) -> int:
    """Grade the notebook ``args.path``, print its table (and write ``--json``); the exit code."""
    if args.out is not None:
        print("labkit-grade: error: --out is for a folder of submissions", file=sys.stderr)
        return 2
    try:
        result = grade_notebook(
            args.path,
            isolation="inprocess" if args.in_process else "jail",
            limits=limits,
            sandbox=sandbox,
        )
    except NotebookError as exc:
        print(terminal_text(f"labkit-grade: error: {exc}"), file=sys.stderr)
        return 2
    except GradingError as exc:
        print(terminal_text(f"labkit-grade: grading failed: {exc}"), file=sys.stderr)
        return 1
    print(terminal_text(format_result(result, str(args.path), args.feedback)))
    if args.json is not None:
        try:
            args.json.write_text(json.dumps(result.to_dict(), indent=2) + "\n", encoding="utf-8")
        except OSError as exc:
            print(f"labkit-grade: error: cannot write {args.json}: {exc.strerror}", file=sys.stderr)
            return 2
    return 0


def _grade_class(args: argparse.Namespace, limits: Limits, sandbox: bool | None) -> int:
    from autograder.batch import grade_class
    from autograder.reports import run_in_words

    if args.out is None:
        print("labkit-grade: error: grading a folder needs --out DIR", file=sys.stderr)
        return 2
    try:
        result = grade_class(
            args.path,
            args.out,
            jobs=args.jobs,
            limits=limits,
            total_timeout=args.total_timeout,
            regrade=args.regrade,
            sandbox=sandbox,
            progress=lambda line: print(terminal_text(line), flush=True),
            student_timeout=args.student_timeout,
            feedback=args.feedback,
        )
    except NotebookError as exc:
        print(terminal_text(f"labkit-grade: error: {exc}"), file=sys.stderr)
        return 2
    print("\n".join(run_in_words(result)))
    print(terminal_text(f"Reports in {args.out} (class summary: summary.html, summary.md)."))
    return 0 if not result["not_graded"] and not result["grading_errors"] else 1
