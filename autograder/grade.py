"""Grade a submitted notebook: run it, then run its hidden tests on the namespace it left.

:func:`grade_notebook` is the whole loop. It is two halves on purpose:

1. untrusted: :func:`autograder.notebook.run_notebook` executes the submission and returns its
   namespace (a jailed process replaces it in the later autograder issue);
2. trusted: :func:`run_hidden_tests` runs ``autograder/hidden/test_<notebook>.py`` with pytest,
   in-process, with the plugin :mod:`autograder.plugin`. The tests only call the namespace's
   functions with copies of their inputs and compare with :mod:`solutions`.

The inner pytest run is sealed from its surroundings: no configuration file (``-c``
``os.devnull``), no conftest above the hidden tests, no auto-loaded plugins, no cache, no
``PYTEST_ADDOPTS``; so it behaves the same from a shell, from ``make`` and from inside the kit's
own test run. Same submission, same result.

Examples
--------
>>> result = grade_notebook("submissions/00_robot_world.ipynb")  # doctest: +SKIP
>>> result.total, result.max_total  # doctest: +SKIP
(7, 10)
>>> result.max_bonus  # a bonus exercise's points come on top of max_total  # doctest: +SKIP
0
>>> result.by_exercise()  # doctest: +SKIP
{'wrap_angle': (3, 4), 'scan_to_points': (4, 6)}
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import os
import sys
from collections import Counter
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import nbformat
import pytest

from autograder.cells import Place
from autograder.intake import MAX_NOTEBOOK_MB, TRUSTED_SECONDS, load_notebook, time_budget
from autograder.jail import Jail, JailHost, Limits, jail_namespace
from autograder.notebook import CellError, NotebookError, code_of, run_notebook
from autograder.places import CodeCells, defined_exercises
from autograder.plugin import GradingSession, TestOutcome
from labkit.exercises import CATALOGUE, METADATA_KEY, exercises_in, get_exercise

__all__ = [
    "HIDDEN_DIR",
    "MAX_NOTEBOOK_MB",
    "CodeCells",
    "GradeResult",
    "GradingError",
    "Limits",
    "Prepared",
    "TestOutcome",
    "grade_jailed",
    "grade_notebook",
    "hidden_points",
    "hidden_test_file",
    "identify_notebook",
    "notebook_cells",
    "prepare_notebook",
    "run_hidden_tests",
]

HIDDEN_DIR = Path(__file__).resolve().parent / "hidden"
"""Where the hidden tests live: ``test_<notebook>.py`` for each notebook."""

_ENV_CLEARED = ("PYTEST_ADDOPTS", "PYTEST_PLUGINS")


class GradingError(RuntimeError):
    """Grading itself failed (missing or malformed hidden tests, a pytest error).

    Never the student's fault: a submission that scores 0 is a successful grading.
    """


@dataclass(frozen=True)
class GradeResult:
    """The grade of one submission.

    Attributes
    ----------
    notebook : str
        Which notebook it is, e.g. ``"00_robot_world"``.
    tests : list of TestOutcome
        One per hidden test, in the order they ran.
    cell_errors : list of CellError
        The cells that raised while the submission ran.
    jail : dict or None
        How the jail went (``mode`` "bubblewrap" or "fallback", ``restarts``, ``crashes``,
        ``timeouts``); ``None`` when graded in-process. Not compared: the grade is the tests.
    places : dict
        ``{cell index: Place}``: where the student sees each cell of :attr:`cell_errors`
        (its ``[n]``, its exercise, the line); not compared.
    """

    notebook: str
    tests: list[TestOutcome] = field(default_factory=list)
    cell_errors: list[CellError] = field(default_factory=list)
    jail: dict[str, Any] | None = field(default=None, compare=False)
    places: dict[int, Place] = field(default_factory=dict, compare=False)

    @property
    def total(self) -> float:
        """Points earned, bonus points included (so it may exceed :attr:`max_total`)."""
        return sum(t.points for t in self.tests)

    @property
    def max_total(self) -> float:
        """What the notebook is marked out of: the points of its tests, bonus tests excluded."""
        return sum(t.max_points for t in self.tests if not t.bonus)

    @property
    def max_bonus(self) -> float:
        """The bonus points on offer, on top of :attr:`max_total` (the bonus exercises' tests)."""
        return sum(t.max_points for t in self.tests if t.bonus)

    def by_exercise(self) -> dict[str, tuple[float, float]]:
        """``{exercise: (points, max_points)}``, in catalogue order (every exercise listed)."""
        out: dict[str, tuple[float, float]] = {e.name: (0, 0) for e in exercises_in(self.notebook)}
        for t in self.tests:
            points, top = out.get(t.exercise, (0, 0))
            out[t.exercise] = (points + t.points, top + t.max_points)
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable form: totals, exercises, tests and cell errors."""
        return {
            "notebook": self.notebook,
            "total": self.total,
            "max_total": self.max_total,
            "max_bonus": self.max_bonus,
            "exercises": {
                name: {"points": points, "max_points": top}
                for name, (points, top) in self.by_exercise().items()
            },
            "tests": [dataclasses.asdict(t) for t in self.tests],
            "cell_errors": [
                {**dataclasses.asdict(e), "place": _as_dict(self.places.get(e.index))}
                for e in self.cell_errors
            ],
            "jail": self.jail,
        }


def _as_dict(place: Place | None) -> dict[str, Any] | None:
    return dataclasses.asdict(place) if place is not None else None


# ----------------------------------------------------------------------------- which notebook
def identify_notebook(
    nb: nbformat.NotebookNode, filename: str | os.PathLike[str] | None = None
) -> str:
    """Which notebook of the kit a submission is, e.g. ``"00_robot_world"``.

    Tried in order: the exercise cells' metadata (``{"labkit": {"exercise": NAME}}``), the file
    name (``00_robot_world.ipynb``, or a name starting with it such as
    ``00_robot_world-jdoe.ipynb``), and the exercise functions its code cells define.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The submission.
    filename : str or path-like, optional
        Its file name, if any.

    Raises
    ------
    NotebookError
        Nothing identifies it, or its exercise cells come from several notebooks.
    """
    label = str(filename) if filename is not None else "the notebook"
    known = list(dict.fromkeys(e.notebook for e in CATALOGUE))
    tagged: dict[str, list[str]] = {}
    for cell in nb.cells:
        tag = cell.get("metadata", {}).get(METADATA_KEY)
        name = tag.get("exercise") if isinstance(tag, dict) else None
        if isinstance(name, str):
            with contextlib.suppress(KeyError):
                tagged.setdefault(get_exercise(name).notebook, []).append(name)
    if len(tagged) == 1:
        return next(iter(tagged))
    if len(tagged) > 1:
        parts = "; ".join(f"{k}: {', '.join(v)}" for k, v in tagged.items())
        raise NotebookError(f"{label} has exercise cells of several notebooks ({parts})")
    if filename is not None:
        stem = Path(filename).name.removesuffix(".ipynb")
        matches = [k for k in known if stem == k or stem.startswith(k)]
        if matches:
            return max(matches, key=len)
    counts = Counter(get_exercise(name).notebook for name in defined_exercises(nb))
    ranked = counts.most_common()
    if ranked and (len(ranked) == 1 or ranked[0][1] > ranked[1][1]):
        return ranked[0][0]
    raise NotebookError(
        f"cannot tell which notebook {label} is: it has no exercise cells (cell metadata "
        f'{{"{METADATA_KEY}": {{"exercise": ...}}}}), its file name starts with none of '
        f"{', '.join(known)}, and it defines no exercise function unambiguously"
    )


# ----------------------------------------------------------------------------- grading
def hidden_test_file(notebook: str, hidden_dir: str | os.PathLike[str] | None = None) -> Path:
    """The hidden tests of a notebook: ``<hidden_dir>/test_<notebook>.py``.

    Raises
    ------
    GradingError
        There is no such file.
    """
    path = Path(hidden_dir if hidden_dir is not None else HIDDEN_DIR) / f"test_{notebook}.py"
    if not path.is_file():
        raise GradingError(f"no hidden tests for notebook {notebook!r} (looked for {path})")
    return path.resolve()


def grade_notebook(
    path: str | os.PathLike[str],
    *,
    hidden_dir: str | os.PathLike[str] | None = None,
    isolation: str = "jail",
    limits: Limits | None = None,
    sandbox: bool | None = None,
) -> GradeResult:
    """Run a submission top to bottom, then its hidden tests; its grade.

    Parameters
    ----------
    path : str or path-like
        The submitted ``.ipynb``.
    hidden_dir : str or path-like, optional
        Folder of the hidden tests; default :data:`HIDDEN_DIR`.
    isolation : {"jail", "inprocess"}, optional
        ``"jail"`` (the default): the submission runs in :class:`autograder.jail.Jail`, in an
        empty temporary working folder, and the hidden tests' calls cross the plain-data
        boundary. ``"inprocess"``: in this process, with the notebook's folder as working
        folder; for trusted notebooks only (the kit's own tests, debugging hidden tests).
    limits : Limits, optional
        The jail's limits (default :class:`autograder.jail.Limits`).
    sandbox : bool, optional
        Passed to :class:`~autograder.jail.Jail`: force or refuse bubblewrap.

    Returns
    -------
    GradeResult
        Points per test and per exercise, and the cells that raised.

    Raises
    ------
    NotebookError
        The file is not a readable notebook, or not one of the kit's.
    GradingError
        The hidden tests are missing or malformed.
    """
    if isolation not in ("jail", "inprocess"):
        raise ValueError(f"isolation must be 'jail' or 'inprocess', found {isolation!r}")
    path = Path(path)
    prepared = prepare_notebook(path, label=str(path))  # the instructor's own path: say it
    notebook = prepared.notebook
    hidden_test_file(notebook, hidden_dir)  # fail before running anything
    if isolation == "inprocess":
        run = run_notebook(prepared.nb, cwd=path.resolve().parent)
        tests = run_hidden_tests(notebook, run.namespace, hidden_dir=hidden_dir)
        errors = list(run.errors)
        tests, places = CodeCells(prepared.nb).locate(tests, errors)
        return GradeResult(notebook=notebook, tests=tests, cell_errors=errors, places=places)
    return grade_jailed(prepared, hidden_dir=hidden_dir, limits=limits, sandbox=sandbox)


@dataclass(frozen=True)
class Prepared:
    """A submitted notebook the trusted side has read, checked and identified.

    Attributes
    ----------
    nb : nbformat.NotebookNode
        The notebook as read.
    notebook : str
        Which of the kit's notebooks it is (:func:`identify_notebook`).
    cells : list of (int, str)
        Its code cells to run, magics neutralised (:func:`notebook_cells`).
    """

    nb: nbformat.NotebookNode
    notebook: str
    cells: list[tuple[int, str]]


def prepare_notebook(
    path: str | os.PathLike[str],
    *,
    budget: float | None = TRUSTED_SECONDS,
    label: str | None = None,
) -> Prepared:
    """Read a submitted file safely, identify it and neutralise its magics, within a budget.

    The grader's own work before any student code runs (:mod:`autograder.intake`): at most
    ``budget`` seconds, after which the notebook is refused with a reason.

    Raises
    ------
    NotebookError
        Whatever is wrong with the file, naming it as ``label`` (default: its file name, never
        the grader's folders).
    """
    path = Path(path)
    label = label or path.name
    with time_budget(budget, label):
        nb = load_notebook(path, label=label)
        notebook = identify_notebook(nb, filename=path.name)
        cells = notebook_cells(nb)
    return Prepared(nb=nb, notebook=notebook, cells=cells)


def notebook_cells(nb: nbformat.NotebookNode) -> list[tuple[int, str]]:
    """``(index, source)`` of each non-empty code cell, magics neutralised (:func:`code_of`)."""
    cells = []
    for index, cell in enumerate(nb.cells):
        if cell.get("cell_type") == "code":
            source = code_of(cell)
            if source.strip():
                cells.append((index, source))
    return cells


def grade_jailed(
    prepared: Prepared,
    *,
    hidden_dir: str | os.PathLike[str] | None = None,
    limits: Limits | None = None,
    sandbox: bool | None = None,
    host: JailHost | None = None,
    deadline: float | None = None,
) -> GradeResult:
    """Grade a prepared notebook through the jail (see :func:`grade_notebook`).

    ``host``: the submission's :class:`~autograder.jail.JailHost`, shared by all of one
    student's notebooks (the kit is then imported once per student); by default the
    notebook gets a sandbox of its own. ``deadline``: a ``time.monotonic()`` past which
    nothing of the student's runs (:class:`~autograder.jail.Jail`).
    """
    notebook = prepared.notebook
    with Jail(prepared.cells, limits, sandbox=sandbox, host=host, deadline=deadline) as jail:
        run = jail.run()
        tests = run_hidden_tests(notebook, jail_namespace(jail), hidden_dir=hidden_dir)
        info = {
            "mode": "bubblewrap" if jail.sandbox else "fallback",
            "restarts": jail.restarts,
            "crashes": jail.crashes,
            "timeouts": jail.timeouts,
            "protections": dict(jail.protections),
        }
    errors = [CellError(index=i, exc_type=t, message=m, line=ln) for i, t, m, ln in run.errors]
    tests, places = CodeCells(prepared.nb).locate(tests, errors)
    return GradeResult(notebook=notebook, tests=tests, cell_errors=errors, jail=info, places=places)


def run_hidden_tests(
    notebook: str,
    namespace: Mapping[str, Any],
    *,
    hidden_dir: str | os.PathLike[str] | None = None,
) -> list[TestOutcome]:
    """The trusted half: run a notebook's hidden tests on a namespace of functions.

    Parameters
    ----------
    notebook : str
        Which notebook, e.g. ``"00_robot_world"``; selects the tests and ``ref``.
    namespace : mapping
        Name -> object; the tests call its functions by name.
    hidden_dir : str or path-like, optional
        Folder of the hidden tests; default :data:`HIDDEN_DIR`.

    Returns
    -------
    list of TestOutcome
        One per test, in run order.

    Raises
    ------
    GradingError
        The hidden tests are missing, malformed, or pytest failed to run them.
    """
    test_file = hidden_test_file(notebook, hidden_dir)
    session = GradingSession(notebook=notebook, namespace=namespace)
    code, log = _run_pytest(test_file, session)
    if session.problems:
        raise GradingError(f"{test_file}: " + "; ".join(session.problems))
    if code not in (pytest.ExitCode.OK, pytest.ExitCode.TESTS_FAILED):
        raise GradingError(f"pytest could not run {test_file} (exit code {code}):\n{log[-3000:]}")
    if len(session.outcomes) != len(session.collected):
        raise GradingError(
            f"{test_file}: {len(session.collected)} tests collected but "
            f"{len(session.outcomes)} results recorded:\n{log[-3000:]}"
        )
    return list(session.outcomes)


def hidden_points(
    notebook: str, *, hidden_dir: str | os.PathLike[str] | None = None
) -> dict[str, float]:
    """Points per exercise of a notebook's hidden tests, as collected (nothing runs).

    Unlike grading, this does not insist that they match the catalogue: it is how a kit test
    checks that they do.
    """
    test_file = hidden_test_file(notebook, hidden_dir)
    session = GradingSession(notebook=notebook, namespace={}, enforce_catalogue=False)
    code, log = _run_pytest(test_file, session, "--collect-only")
    if session.problems or code != pytest.ExitCode.OK:
        raise GradingError(f"cannot collect {test_file}: {'; '.join(session.problems) or log}")
    totals: dict[str, float] = {}
    for _, exercise, points in session.collected:
        totals[exercise] = totals.get(exercise, 0) + points
    return totals


def _run_pytest(test_file: Path, session: GradingSession, *extra: str) -> tuple[int, str]:
    """Run pytest in-process on one hidden test file, sealed from any outer configuration."""
    folder = test_file.parent
    args = [
        str(test_file),
        "-q",
        "--no-header",
        "-p",
        "autograder.plugin",
        "-p",
        "no:cacheprovider",
        # unraisableexception ends every session with gc.collect() twice (0.2 s with a
        # grader's heap); the hidden tests raise no unraisable exceptions and start no threads
        "-p",
        "no:unraisableexception",
        "-p",
        "no:threadexception",
        "-p",
        "no:doctest",
        "-p",
        "no:junitxml",
        "-p",
        "no:pastebin",
        "-c",
        os.devnull,
        "--rootdir",
        str(folder),
        "--confcutdir",
        str(folder),
        "--import-mode=importlib",
        "--capture=sys",
        "--strict-markers",
        "--tb=no",  # messages come from the plugin; formatting tracebacks costs ~0.2 s each
        "-o",
        "addopts=",
        *extra,
    ]
    log = io.StringIO()
    with _sealed_environment(), _fresh_modules(folder), contextlib.redirect_stdout(log):
        code = pytest.main(args, plugins=[session])
    return int(code), log.getvalue()


@contextlib.contextmanager
def _sealed_environment() -> Iterator[None]:
    """No auto-loaded plugins, no PYTEST_ADDOPTS, for the inner run only."""
    saved = {k: os.environ.get(k) for k in (*_ENV_CLEARED, "PYTEST_DISABLE_PLUGIN_AUTOLOAD")}
    try:
        for k in _ENV_CLEARED:
            os.environ.pop(k, None)
        os.environ["PYTEST_DISABLE_PLUGIN_AUTOLOAD"] = "1"
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def _fresh_modules(folder: Path) -> Iterator[None]:
    """Import the hidden test modules afresh, and forget them afterwards."""

    def forget() -> None:
        for name, module in list(sys.modules.items()):
            file = getattr(module, "__file__", None)
            if isinstance(file, str) and os.path.dirname(os.path.abspath(file)) == str(folder):
                del sys.modules[name]

    forget()
    try:
        yield
    finally:
        forget()
