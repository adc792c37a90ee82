"""The Gradescope autograder: a zip that Gradescope runs once per submission, with the jail.

``labkit-grade gradescope-bundle [--out FILE.zip]`` (:func:`build_bundle`) writes the zip that
an instructor uploads as a Gradescope "autograder". Gradescope unpacks it into
``/autograder/source``, runs ``setup.sh`` once when it builds its Docker image (as root, with
network), copies ``run_autograder`` to ``/autograder/run_autograder`` and, for every
submission, puts the student's files in ``/autograder/submission`` and runs it; whatever
``run_autograder`` leaves in ``/autograder/results/results.json`` is the grade
(https://gradescope-autograders.readthedocs.io/en/latest/specs/).

The zip holds::

    setup.sh            apt: bubblewrap (and Python 3.11+ if the image lacks it); a venv at
                        /autograder/venv with requirements.txt installed from PyPI
    run_autograder      bash: runs ``python -m autograder.gradescope run``; if even that fails,
                        writes a results.json with the reason itself
    requirements.txt    the grader's dependencies (labkit's, the [grade] extra, pytest)
    gradescope.json     the bundle's settings: which notebooks it grades, the jail's limits,
                        the feedback level
    labkit/ solutions/ autograder/ (hidden tests included; labkit's package data, labkit/data,
                        with it)
    pyproject.toml README.md

Nothing else of the repository goes in (no tests, benchmarks, example class, caches).
``run_autograder`` puts ``/autograder/source`` first on ``PYTHONPATH``: the grader runs the
bundle's own code, never an installed copy. Every notebook in the submission (any name, any
sub-folder) is identified by its cells and graded in the jail (:mod:`autograder.jail`), as
:func:`autograder.batch.grade_student` does for one student of a class; the results.json has
one test per hidden test (name, score, max_score, status, output, visibility), the total score,
and a message per problem (an unreadable file, no notebook at all, a notebook not submitted).
Each test's ``output`` is what the feedback level gives (``--feedback reasons|full`` when the
bundle is built, :mod:`autograder.reasons`; by default the kind of failure and a hint, never a
hidden input), and its ``visibility`` is the hidden test's (``@pytest.mark.visibility``). A
bonus exercise's tests are extra credit: ``max_score`` 0, their points in ``score``, the
status set explicitly (:func:`autograder.reports.gradescope_test`), so Gradescope's maximum is
the assignment's points without the bonus.
Gradescope's containers usually cannot create the namespaces bubblewrap needs: then the jail
falls back (its warning goes to the instructor-only stdout).

``GRADESCOPE_ROOT`` (default ``/autograder``) moves the whole layout, so the kit's tests run the
real scripts in a temporary folder; ``LABKIT_PYTHON`` names the interpreter ``run_autograder``
uses (default ``$GRADESCOPE_ROOT/venv/bin/python``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import stat
import sys
import tempfile
import time
import tomllib
import traceback
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from autograder.escape import terminal_text
from autograder.intake import find_notebooks
from autograder.jail import Limits
from autograder.manifest import GRADER_PACKAGES, REPO
from autograder.plugin import VISIBILITIES
from autograder.points import out_of
from autograder.reasons import DEFAULT_LEVEL, LEVELS, check_level
from autograder.templating import render

__all__ = [
    "BUNDLE_FORMAT",
    "CONFIG_NAME",
    "DEFAULT_OUT",
    "RUN_AUTOGRADER",
    "SETUP_SH",
    "VISIBILITIES",
    "build_bundle",
    "bundle_files",
    "main",
    "results_for",
    "run",
    "run_autograder_script",
]

BUNDLE_FORMAT = "labkit-gradescope/1"
CONFIG_NAME = "gradescope.json"
DEFAULT_OUT = Path("build") / "gradescope" / "labkit-autograder.zip"
"""Where ``labkit-grade gradescope-bundle`` writes the zip by default (relative to the cwd)."""
_PACKAGES = GRADER_PACKAGES  # autograder.manifest: the kit, its solutions, the grader
_TOP_FILES = ("pyproject.toml", "README.md")
_SKIP_DIRS = frozenset({"__pycache__", ".ipynb_checkpoints", ".pytest_cache", ".ruff_cache"})
_SKIP_SUFFIXES = frozenset({".pyc", ".pyo"})
_ZIP_DATE = (2020, 1, 1, 0, 0, 0)  # fixed: the same sources give the same zip, byte for byte

SETUP_SH = render("gradescope/setup.sh")
"""``setup.sh``: apt bubblewrap (and Python 3.11+), a venv with requirements.txt (a template,
``autograder/templates/gradescope/setup.sh``)."""


def run_autograder_script(feedback: str = DEFAULT_LEVEL) -> str:
    """``run_autograder`` for a bundle whose students get feedback at level ``feedback``."""
    return render("gradescope/run_autograder", feedback=check_level(feedback))


RUN_AUTOGRADER = run_autograder_script()
"""``run_autograder``: grade the submission; always leave a results.json (a template)."""


# ----------------------------------------------------------------------------- building
def _requirements(pyproject: dict[str, Any]) -> list[str]:
    """The grader's requirements: labkit's dependencies, the ``grade`` extra and pytest."""
    project = pyproject.get("project", {})
    extras = project.get("optional-dependencies", {})
    reqs = list(project.get("dependencies", [])) + list(extras.get("grade", []))
    if not any(_req_name(r) == "pytest" for r in reqs):  # grading runs the hidden tests
        reqs += [r for r in extras.get("dev", []) if _req_name(r) == "pytest"] or ["pytest>=8"]
    out: dict[str, str] = {}
    for r in reqs:
        out.setdefault(_req_name(r), r.split("#")[0].strip())
    return list(out.values())


def _req_name(requirement: str) -> str:
    return re.split(r"[\s<>=!~;\[(]", requirement.strip(), maxsplit=1)[0].lower()


def _walk(root: Path, rel: str) -> list[str]:
    """Files under ``root / rel`` (posix, relative to ``root``), without caches and bytecode."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root / rel):
        dirnames[:] = sorted(d for d in dirnames if d not in _SKIP_DIRS and not d.startswith("."))
        for name in sorted(filenames):
            if Path(name).suffix in _SKIP_SUFFIXES or name.startswith("."):
                continue
            out.append(Path(dirpath, name).relative_to(root).as_posix())
    return out


def bundle_files(repo: Path = REPO) -> list[str]:
    """The repository files the bundle copies, relative posix paths, sorted.

    Raises
    ------
    FileNotFoundError
        A package or ``pyproject.toml`` is missing from ``repo``.
    """
    files: list[str] = []
    for name in _PACKAGES:
        if not (repo / name / "__init__.py").is_file():
            raise FileNotFoundError(f"{repo / name} is not a package: the bundle needs it")
        files += _walk(repo, name)
    for name in _TOP_FILES:
        if not (repo / name).is_file():
            raise FileNotFoundError(f"{repo / name} is missing: the bundle needs it")
        files.append(name)
    return sorted(files)


def _config(notebooks: list[str], limits: Limits, feedback: str) -> dict[str, Any]:
    return {
        "format": BUNDLE_FORMAT,
        "notebooks": notebooks,
        "limits": dataclasses.asdict(limits),
        "feedback": feedback,
    }


def _add(z: zipfile.ZipFile, name: str, data: bytes, executable: bool = False) -> None:
    info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    mode = 0o755 if executable else 0o644
    info.external_attr = (stat.S_IFREG | mode) << 16
    info.create_system = 3  # unix: the modes above are honoured by unzip
    z.writestr(info, data)


def build_bundle(
    out: str | os.PathLike[str] = DEFAULT_OUT,
    *,
    notebooks: Sequence[str] | None = None,
    limits: Limits | None = None,
    repo: Path = REPO,
    feedback: str = DEFAULT_LEVEL,
) -> Path:
    """Write the Gradescope autograder zip; its path.

    Parameters
    ----------
    out : path
        The zip to write (its folder is created); replaced atomically if it exists.
    notebooks : sequence of str, optional
        The notebooks this assignment grades, e.g. ``["01_grids_and_bresenham"]``; a
        submission that lacks one gets 0 for each of its exercises, with a message. Default:
        every notebook with hidden tests, and only those submitted are graded.
    limits : Limits, optional
        The jail's limits per notebook (default :class:`~autograder.jail.Limits`).
    repo : path
        The repository to bundle.
    feedback : {"reasons", "full"}
        What each test's ``output`` tells the student (:mod:`autograder.reasons`).

    Raises
    ------
    ValueError
        ``out`` does not end in ``.zip``, a notebook has no hidden tests, or ``feedback`` is
        not a level.
    FileNotFoundError
        The repository lacks something the bundle needs.
    """
    from autograder.grade import GradingError, hidden_test_file
    from autograder.reports import NOTEBOOKS

    out = Path(out)
    check_level(feedback)
    if out.suffix != ".zip":
        raise ValueError(f"out must be a .zip file, found {str(out)!r}")
    chosen = list(dict.fromkeys(notebooks or []))
    for nb in chosen:
        try:
            hidden_test_file(nb, Path(repo) / "autograder" / "hidden")
        except GradingError:
            raise ValueError(
                f"notebook {nb!r} has no hidden tests; expected one of {', '.join(NOTEBOOKS)}"
            ) from None
    limits = limits or Limits()
    pyproject = tomllib.loads((Path(repo) / "pyproject.toml").read_text(encoding="utf-8"))
    files = bundle_files(Path(repo))
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w") as z:
            _add(z, "setup.sh", SETUP_SH.encode(), executable=True)
            script = run_autograder_script(feedback)
            _add(z, "run_autograder", script.encode(), executable=True)
            _add(z, "requirements.txt", ("\n".join(_requirements(pyproject)) + "\n").encode())
            config = json.dumps(_config(chosen, limits, feedback), indent=1) + "\n"
            _add(z, CONFIG_NAME, config.encode())
            for rel in files:
                _add(z, rel, (Path(repo) / rel).read_bytes())
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


# ----------------------------------------------------------------------------- running
def _load_config(source: Path) -> tuple[list[str], Limits, str]:
    """The bundle's notebooks, limits and feedback level (``reasons`` if it names none)."""
    path = source / CONFIG_NAME
    data = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("format") != BUNDLE_FORMAT:
        raise ValueError(f"{path}: not a {BUNDLE_FORMAT} configuration")
    fields = {f.name for f in dataclasses.fields(Limits)}
    limits = Limits(**{k: v for k, v in data.get("limits", {}).items() if k in fields})
    feedback = check_level(str(data.get("feedback", DEFAULT_LEVEL)))
    return [str(n) for n in data.get("notebooks", [])], limits, feedback


def _submitted(folder: Path) -> tuple[list[Path], list[str]]:
    """The submission's notebooks, and the names of its other files (for the message).

    Walked without following links (:func:`autograder.intake.find_notebooks`): a linked
    notebook is kept for grading to refuse with a reason, a linked folder is not entered.
    """
    if not folder.is_dir():
        return [], []
    found = find_notebooks(folder)
    return list(found.notebooks), [
        *found.others,
        *(f"{d}/ (a link, refused)" for d in found.refused),
    ]


def results_for(
    record: dict[str, Any] | None,
    notebooks: Sequence[str],
    notes: Sequence[str] = (),
    feedback: str = DEFAULT_LEVEL,
) -> dict[str, Any]:
    """Gradescope's ``results.json`` for a graded submission (``record`` of batch).

    One test per hidden test that ran (its output at level ``feedback``); for each notebook of
    ``notebooks`` (the assignment's) that was not graded, one zero test per exercise with its
    points, so that Gradescope's maximum is the assignment's (a bonus exercise's test has
    ``max_score`` 0). ``score`` is the sum of the tests' scores.
    """
    from autograder.reports import gradescope_results, gradescope_test
    from labkit.exercises import exercises_in

    base: dict[str, Any]
    if record is None:
        base = {"execution_time": 0, "output": "", "tests": []}
        graded: dict[str, Any] = {}
    else:
        base = gradescope_results(record, feedback)
        graded = record["notebooks"]
    tests = [t for t in base["tests"] if not notebooks or t["name"].split(" / ", 1)[0] in notebooks]
    lines = [*notes, *(line for line in base["output"].splitlines() if line)]
    if notebooks:
        extra = [n for n in graded if n not in notebooks]
        if extra:
            lines.append(f"not part of this assignment, not graded: {', '.join(extra)}")
    for nb in notebooks:
        done = graded.get(nb)
        if done is not None and "grading_error" not in done:
            continue
        why = "not submitted" if done is None else "grading failed on the grader's side"
        if done is None:
            lines.append(f"{nb}: no notebook of yours is {nb} ({why}, 0 points)")
        for e in exercises_in(nb):
            name = f"{nb} / {e.name}{' (bonus)' if e.bonus else ''} ({why})"
            tests.append(
                gradescope_test(
                    name, 0, float(e.points), why, [e.name], passed=False, bonus=e.bonus
                )
            )
    return {
        "score": sum(t["score"] for t in tests),
        "execution_time": base["execution_time"],
        "output": "\n".join(lines),
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
    }


def _failure(reason: str, notebooks: Sequence[str], seconds: float) -> dict[str, Any]:
    result = results_for(None, notebooks, [reason])
    result["execution_time"] = round(seconds, 3)
    return result


def run(root: str | os.PathLike[str] | None = None, feedback: str | None = None) -> dict[str, Any]:
    """Grade the submission of a Gradescope layout and write its ``results/results.json``.

    Parameters
    ----------
    root : path, optional
        The layout's root (``source/``, ``submission/``, ``results/``); default
        ``$GRADESCOPE_ROOT`` or ``/autograder``.
    feedback : {"reasons", "full"}, optional
        The feedback level; default the bundle's (``gradescope.json``), else ``reasons``.

    Returns
    -------
    dict
        What was written. Never raises for a bad submission or a failing grader: the reason
        goes into the results (and the traceback to stdout, which only instructors see).
    """
    from autograder.batch import write_atomic

    t0 = time.monotonic()
    root = Path(root if root is not None else os.environ.get("GRADESCOPE_ROOT", "/autograder"))
    source = root / "source"
    results_path = root / "results" / "results.json"
    notebooks: list[str] = []
    try:
        import autograder

        print(f"labkit autograder: grader code at {Path(autograder.__file__).parent}", flush=True)
        notebooks, limits, level = _load_config(source)
        level = check_level(feedback) if feedback is not None else level
        result = _grade_submission(root / "submission", notebooks, limits, t0, level)
    except Exception as exc:  # the grader's own failure: still a results.json, with a reason
        traceback.print_exc(file=sys.stdout)
        reason = (
            f"The autograder failed ({type(exc).__name__}) before it could grade this "
            "submission. This is not your fault; please tell your instructor."
        )
        result = _failure(reason, notebooks, time.monotonic() - t0)
    write_atomic(results_path, json.dumps(result, indent=1) + "\n", public=True)
    print(
        f"labkit autograder: score {result['score']:g} over {len(result['tests'])} tests, "
        f"{time.monotonic() - t0:.1f} s; wrote {results_path}",
        flush=True,
    )
    return result


def _grade_submission(
    folder: Path, notebooks: list[str], limits: Limits, t0: float, feedback: str = DEFAULT_LEVEL
) -> dict[str, Any]:
    from autograder.batch import Submission, grade_student

    files, others = _submitted(folder)
    if not files:
        shown = ", ".join(others[:10]) + (", ..." if len(others) > 10 else "")
        reason = (
            "Your submission holds no Jupyter notebook (.ipynb), so nothing could be graded. "
            "Upload the notebook file itself"
            + (f" (found: {shown})." if others else " (the submission is empty).")
        )
        return _failure(reason, notebooks, time.monotonic() - t0)
    with tempfile.TemporaryDirectory(prefix="labkit-gradescope-") as out:
        record = grade_student(
            Submission("submission", tuple(files)),
            Path(out),
            limits,
            None,
            None,
            "gradescope",
            feedback=feedback,
        )
    for name, nb in record["notebooks"].items():
        jail = nb.get("jail") or {}
        print(
            terminal_text(
                f"labkit autograder: {name} ({nb['file']}): "
                f"{out_of(nb.get('total', 0), nb.get('max_total', 0), nb.get('max_bonus', 0))}, "
                f"jail {jail.get('mode', '?')}, "
                f"{jail.get('crashes', 0)} crashes, {jail.get('timeouts', 0)} timeouts"
            ),
            flush=True,
        )
        if "grading_error" in nb:
            print(
                terminal_text(f"labkit autograder: grading error in {name}:\n{nb['grading_error']}")
            )
    result = results_for(record, notebooks, feedback=feedback)
    result["execution_time"] = round(time.monotonic() - t0, 3)
    return result


# ----------------------------------------------------------------------------- the commands
def main(argv: Sequence[str] | None = None) -> int:
    """``python -m autograder.gradescope run [--root DIR]``: what ``run_autograder`` calls."""
    parser = argparse.ArgumentParser(prog="python -m autograder.gradescope")
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="grade a Gradescope layout's submission")
    r.add_argument("--root", type=Path, default=None, help="the layout (default /autograder)")
    r.add_argument(
        "--feedback",
        choices=LEVELS,
        default=None,
        help="what students are told about a failed test (default: the bundle's, else reasons)",
    )
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    run(args.root, args.feedback)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
