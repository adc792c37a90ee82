"""The pytest plugin of the hidden tests: fixtures ``student`` and ``ref``, points, results.

A hidden test is an ordinary pytest test with two markers and two fixtures::

    @pytest.mark.exercise("wrap_angle")
    @pytest.mark.points(1)
    def test_wrap_range(student, ref):
        got = student.wrap_angle(4.0)  # the submission's function, called on a copy
        want = ref.wrap_angle(4.0)  # the reference solution (solutions.robot_world)
        assert abs(got - want) < 1e-12, "wrap_angle(4.0) is wrong"

- ``student`` has one attribute per function of the graded namespace. Calling it passes deep
  copies of the arguments; :meth:`StudentFunction.call` also returns the copies as the function
  left them (to test that inputs are not mutated). A missing function fails the test with
  ``the notebook defines no function named X``. An exception from the student's code becomes a
  :class:`StudentError` (:class:`NotImplementedByStudent` for ``NotImplementedError``): plain
  data, as the jail of the later autograder issue will send back.
- ``ref`` is the notebook's module in :mod:`solutions` (:func:`solutions_module`).
- ``@pytest.mark.points(n)`` is what the test is worth; ``@pytest.mark.exercise(name)`` (or a
  module-level ``pytestmark``) names the exercise. Both are required. When grading, the points
  per exercise must add up to the catalogue's (:mod:`labkit.exercises`).
- Optional, for the feedback and the class summary: ``@pytest.mark.misconception(text)`` (the
  typical mistake a failure of the test is the sign of, e.g. ``"round() instead of floor()"``),
  ``@pytest.mark.hint(text)`` (a hint for the student, without hidden values) and
  ``@pytest.mark.visibility(v)`` with Gradescope's values (:data:`VISIBILITIES`; default
  ``"visible"``). The first line (or first sentence) of the test's docstring is its title for
  students: the property it checks, in words, without hidden inputs (:func:`title_of`). What a
test's run leaves is a :class:`~autograder.outcome.TestOutcome` (re-exported here).

The grader (:func:`autograder.grade.grade_notebook`) runs pytest in-process with
``-p autograder.plugin`` and passes a :class:`GradingSession` as a plugin object: it carries the
namespace in, and the :class:`TestOutcome` records out. Nothing is kept at module level, so
successive gradings in one process cannot see each other. For debugging hidden tests by hand::

    pytest -p autograder.plugin -c /dev/null autograder/hidden/test_00_robot_world.py \\
        --labkit-notebook path/to/submission.ipynb
"""

from __future__ import annotations

import copy
import importlib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import pytest

from autograder.cells import MESSAGE_LIMIT, exc_message, first_line, parse_where, where
from autograder.jail.limits import Kind
from autograder.outcome import NOT_IMPLEMENTED, VISIBILITIES, TestOutcome, title_of
from labkit.exercises import exercises_in, get_exercise

__all__ = [
    "MESSAGE_LIMIT",
    "NOT_IMPLEMENTED",
    "VISIBILITIES",
    "GradingSession",
    "NotImplementedByStudent",
    "Student",
    "StudentCall",
    "StudentError",
    "StudentFunction",
    "TestOutcome",
    "failure_message",
    "solutions_module",
    "title_of",
]


@dataclass
class GradingSession:
    """A pytest plugin object that carries one grading's namespace in and its results out.

    Attributes
    ----------
    notebook : str
        The notebook being graded, e.g. ``"00_robot_world"`` (selects ``ref``).
    namespace : mapping
        The submission's final namespace (:attr:`autograder.notebook.RunResult.namespace`).
    enforce_catalogue : bool
        Refuse to run when the hidden tests' points per exercise differ from the catalogue's.
    collected : list of tuple
        ``(nodeid, exercise, max_points)`` of every collected test, filled by the plugin.
    outcomes : list of TestOutcome
        One per test, in run order, filled by the plugin.
    problems : list of str
        What is wrong with the hidden tests themselves (missing markers, points that do not add
        up), filled by the plugin; a grading with problems fails.
    """

    notebook: str
    namespace: Mapping[str, Any]
    enforce_catalogue: bool = True
    collected: list[tuple[str, str, float]] = field(default_factory=list)
    outcomes: list[TestOutcome] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    def pytest_configure(self, config: pytest.Config) -> None:
        """Pytest hook: keep this session in the config's stash for the fixtures."""
        config.stash[_SESSION] = self


_SESSION = pytest.StashKey[GradingSession]()
_STATE = pytest.StashKey[dict[str, Any]]()


def solutions_module(notebook: str) -> ModuleType:
    """The reference solutions of a notebook: ``"00_robot_world"`` -> ``solutions.robot_world``.

    The rule is the notebook's name without its two-digit prefix.

    Raises
    ------
    LookupError
        The name does not look like ``NN_name`` or there is no such solutions module.
    """
    m = re.fullmatch(r"\d\d_([a-z][a-z0-9_]*)", notebook)
    if m is None:
        raise LookupError(f"{notebook!r} is not a notebook name like '00_robot_world'")
    name = f"solutions.{m.group(1)}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name not in (name, "solutions"):
            raise
        raise LookupError(f"no reference solutions for notebook {notebook!r} ({name})") from None


# ----------------------------------------------------------------------------- student side
class StudentError(Exception):
    """The student's function raised: its exception, as plain data.

    Attributes
    ----------
    function : str
        The student function's name.
    exc_type : str
        The name of the exception's class.
    message : str
        Its message (first line, cut at :data:`MESSAGE_LIMIT` characters).
    where : str
        ``"cell 5, line 3"`` when the exception came from a notebook cell, else ``""``.
    cell, line : int or None
        The same place as numbers (:func:`autograder.cells.parse_where`), or ``None``.
    """

    kind = Kind.ERROR

    def __init__(
        self, function: str, exc_type: str, message: str, where: str = "", kind: str = ""
    ) -> None:
        self.function, self.exc_type, self.message, self.where = function, exc_type, message, where
        self.cell, self.line = parse_where(where)
        if kind:
            self.kind = Kind(kind)
        super().__init__(self.describe())

    def describe(self) -> str:
        """One line for feedback."""
        if self.kind in (Kind.TIMEOUT, Kind.CRASH, Kind.BOUNDARY, Kind.MISSING):
            return self.message  # the jail's own words: they name the function
        text = f"{self.function} raised {self.exc_type}"
        text += f": {self.message}" if self.message else ""
        return text + (f" ({self.where})" if self.where else "")


class NotImplementedByStudent(StudentError):
    """The student's function raised ``NotImplementedError``: the exercise is not done yet."""

    kind = Kind.NOT_IMPLEMENTED

    def describe(self) -> str:
        """One line for feedback: the exercise is not implemented yet."""
        return NOT_IMPLEMENTED


@dataclass(frozen=True)
class StudentCall:
    """One call of a student function: the result, and the argument copies after the call."""

    result: Any
    args: tuple[Any, ...]
    kwargs: dict[str, Any]


class StudentFunction:
    """A function of the graded namespace, called only with deep copies of its arguments."""

    def __init__(self, name: str, fn: Callable[..., Any]) -> None:
        self.__name__ = name
        self._fn = fn

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        """Call the student's function on copies of ``args``; its result.

        Raises
        ------
        StudentError
            The function raised (``NotImplementedByStudent`` for ``NotImplementedError``).
        """
        remote = getattr(self._fn, "remote_call", None)
        if remote is not None:  # only the result comes back: half the data to encode
            return self._call_remote(remote, args, kwargs, return_args=False).result
        return self.call(*args, **kwargs).result

    def call(self, *args: Any, **kwargs: Any) -> StudentCall:
        """Like calling it, and also return the argument copies as the function left them."""
        remote = getattr(self._fn, "remote_call", None)
        if remote is not None:  # a function in the jail: the boundary copies both ways
            return self._call_remote(remote, args, kwargs, return_args=True)
        args, kwargs = copy.deepcopy(args), copy.deepcopy(kwargs)
        try:
            result = self._fn(*args, **kwargs)
        except KeyboardInterrupt:
            raise
        except NotImplementedError:
            raise NotImplementedByStudent(self.__name__, "NotImplementedError", "") from None
        except BaseException as exc:  # whatever it is, it is the student's failure
            raise _student_error(self.__name__, exc) from None
        return StudentCall(result, args, kwargs)

    def _call_remote(
        self,
        remote: Callable[..., Any],
        args: tuple[Any, ...],
        kwargs: dict[str, Any],
        *,
        return_args: bool,
    ) -> StudentCall:
        """Call through the jail (:class:`autograder.jail.RemoteFunction`): results as data.

        With ``return_args=False`` the argument copies do not come back (``args`` and
        ``kwargs`` of the :class:`StudentCall` are then empty).
        """
        out = remote(args, kwargs, return_args=return_args)
        if out.ok:
            return StudentCall(out.result, tuple(out.args), dict(out.kwargs))
        if out.kind == Kind.NOT_IMPLEMENTED:
            raise NotImplementedByStudent(self.__name__, "NotImplementedError", "")
        raise StudentError(
            self.__name__, out.exc_type, first_line(out.message), out.where, kind=out.kind
        )

    def __repr__(self) -> str:
        return f"<student function {self.__name__}>"


class Student:
    """The graded namespace's functions as attributes: ``student.wrap_angle(x)``."""

    def __init__(self, namespace: Mapping[str, Any]) -> None:
        self._namespace = namespace

    def __getattr__(self, name: str) -> StudentFunction:
        if name.startswith("_"):
            raise AttributeError(name)
        if name not in self._namespace:
            message = f"the notebook defines no function named {name}"
            raise StudentError(name, "NameError", message, kind=Kind.MISSING)
        fn = self._namespace[name]
        if not callable(fn):
            kind = getattr(fn, "labkit_type_name", type(fn).__name__)
            message = f"the notebook's {name} is a {kind}, not a function"
            raise StudentError(name, "TypeError", message, kind=Kind.MISSING)
        return StudentFunction(name, fn)

    def __dir__(self) -> list[str]:
        return sorted(k for k, v in self._namespace.items() if callable(v) and k[:1] != "_")


def _student_error(function: str, exc: BaseException) -> StudentError:
    return StudentError(function, type(exc).__name__, exc_message(exc), where(exc)[0])


# ----------------------------------------------------------------------------- pytest hooks
def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--labkit-notebook",
        default=None,
        help="grade this notebook (for running hidden tests by hand; the grader passes a "
        "GradingSession instead)",
    )


def pytest_configure(config: pytest.Config) -> None:
    """Register the hidden tests' markers and the error-carried-forward plugin."""
    for line in _MARKERS:
        config.addinivalue_line("markers", line)
    if not config.pluginmanager.has_plugin("autograder.carry_forward"):
        config.pluginmanager.import_plugin("autograder.carry_forward")


_MARKERS = (
    "points(n): what a hidden test is worth",
    "exercise(name): the exercise a hidden test grades",
    "misconception(text): the typical mistake a failure of a hidden test is the sign of",
    "hint(text): a hint for the student when a hidden test fails, without hidden values",
    "visibility(v): Gradescope's visibility of a hidden test: " + ", ".join(VISIBILITIES),
)
"""The hidden tests' markers (the grader runs them with ``--strict-markers``)."""


def _session(config: pytest.Config) -> GradingSession | None:
    """The grading session: the grader's, or one made from ``--labkit-notebook``."""
    session = config.stash.get(_SESSION, None)
    path = config.getoption("--labkit-notebook", default=None)
    if session is None and path:
        from autograder.grade import identify_notebook
        from autograder.notebook import read_notebook, run_notebook

        nb = read_notebook(path)
        name = identify_notebook(nb, filename=path)
        session = GradingSession(name, run_notebook(path).namespace)
        config.stash[_SESSION] = session
    return session


def pytest_collection_modifyitems(
    session: pytest.Session, config: pytest.Config, items: list[pytest.Item]
) -> None:
    grading = _session(config)
    problems: list[str] = []
    totals: dict[str, float] = {}
    for item in items:
        exercise = item.get_closest_marker("exercise")
        points = item.get_closest_marker("points")
        if exercise is None or len(exercise.args) != 1 or not isinstance(exercise.args[0], str):
            problems.append(f"{item.nodeid}: needs @pytest.mark.exercise('name')")
            continue
        if points is None or len(points.args) != 1 or not _is_points(points.args[0]):
            problems.append(f"{item.nodeid}: needs @pytest.mark.points(n) with n > 0")
            continue
        name, value = exercise.args[0], points.args[0]
        try:
            get_exercise(name)
        except KeyError as exc:
            problems.append(f"{item.nodeid}: {exc.args[0]}")
            continue
        about = _about(item, problems)
        if about is None:
            continue
        item.stash[_STATE] = {
            "exercise": name,
            "points": value,
            "passed": None,
            "message": "",
            "about": about,
        }
        totals[name] = totals.get(name, 0) + value
        if grading is not None:
            grading.collected.append((item.nodeid, name, value))
    if grading is not None and grading.enforce_catalogue:
        for name in totals:
            if get_exercise(name).notebook != grading.notebook:
                problems.append(f"exercise {name!r} is not in notebook {grading.notebook!r}")
        for ex in exercises_in(grading.notebook):
            if totals.get(ex.name, 0) != ex.points:
                problems.append(
                    f"the hidden tests give {ex.name} {totals.get(ex.name, 0)} points, "
                    f"the catalogue {ex.points}"
                )
    if problems:
        if grading is not None:
            grading.problems.extend(problems)
        raise pytest.UsageError("hidden tests are malformed:\n  " + "\n  ".join(problems))


def _text_marker(item: pytest.Item, name: str, problems: list[str]) -> str | None:
    """The one string argument of marker ``name`` (``""`` without it); None, with a problem."""
    marker = item.get_closest_marker(name)
    if marker is None:
        return ""
    if len(marker.args) != 1 or marker.kwargs or not isinstance(marker.args[0], str):
        problems.append(f"{item.nodeid}: @pytest.mark.{name} takes one string")
        return None
    return marker.args[0].strip()


def _about(item: pytest.Item, problems: list[str]) -> dict[str, Any] | None:
    """A test's title, misconception, hint and visibility; None (with a problem) if malformed."""
    values = {name: _text_marker(item, name, problems) for name in ("misconception", "hint")}
    visibility = _text_marker(item, "visibility", problems)
    if visibility and visibility not in VISIBILITIES:
        problems.append(
            f"{item.nodeid}: @pytest.mark.visibility({visibility!r}): expected one of "
            + ", ".join(VISIBILITIES)
        )
        return None
    if visibility is None or None in values.values():
        return None
    doc = getattr(getattr(item, "obj", None), "__doc__", None)
    return {
        "title": title_of(doc, item.name),
        "misconception": values["misconception"],
        "hint": values["hint"],
        "visibility": visibility or "visible",
    }


def _carried_note(item: pytest.Item, exercise: str) -> str:
    """The feedback line of a test that passed given the student's helpers, else ``""``."""
    from autograder.carry_forward import CARRIED

    carried = item.stash.get(CARRIED, None)
    return carried.describe(exercise) if carried is not None else ""


def _is_points(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and value > 0


@pytest.fixture
def student(request: pytest.FixtureRequest) -> Student:
    """The graded namespace's functions, called with copies of their inputs."""
    grading = _session(request.config)
    if grading is None:
        pytest.fail(
            "no submission to grade: run through autograder.grade (or --labkit-notebook)",
            pytrace=False,
        )
    return Student(grading.namespace)


@pytest.fixture
def ref(request: pytest.FixtureRequest) -> ModuleType:
    """The reference solutions of the graded notebook (a module of :mod:`solutions`)."""
    grading = _session(request.config)
    if grading is None:
        pytest.fail("no notebook to grade: run through autograder.grade", pytrace=False)
    return solutions_module(grading.notebook)


def failure_message(excinfo: pytest.ExceptionInfo[BaseException]) -> str:
    """One line saying why a test failed, at most :data:`MESSAGE_LIMIT` characters.

    ``not implemented yet`` for an unimplemented exercise; ``f raised ValueError: ...`` when the
    student's code raised; the first line of the assertion's message otherwise.
    """
    exc = excinfo.value
    if isinstance(exc, StudentError):
        return first_line(exc.describe())
    if isinstance(exc, pytest.fail.Exception | pytest.skip.Exception):
        return first_line(str(exc.msg)) or "failed"
    if isinstance(exc, AssertionError):
        return first_line(str(exc)) or "assertion failed"
    text = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    return first_line(text)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    """Record each test's outcome in the grading session (after its teardown)."""
    report = yield
    state = item.stash.get(_STATE, None)
    if state is None:
        return report
    if report.failed and state["passed"] is not False:
        state["passed"] = False
        exc = call.excinfo.value if call.excinfo else None
        state["kind"] = exc.kind if isinstance(exc, StudentError) else Kind.FAILED
        if isinstance(exc, StudentError):
            state["student"] = {
                "function": exc.function,
                "exc_type": exc.exc_type if exc.kind == Kind.ERROR else "",
                "exc_message": exc.message if exc.kind == Kind.ERROR else "",
                "cell": exc.cell,
                "line": exc.line,
            }
        reason = failure_message(call.excinfo) if call.excinfo else "failed"
        state["message"] = reason if report.when != "teardown" else f"teardown: {reason}"
    elif report.skipped and state["passed"] is None:
        state["passed"] = False
        state["kind"] = Kind.FAILED
        state["message"] = "skipped" + (f": {call.excinfo.value}" if call.excinfo else "")
    elif report.when == "call" and report.passed and state["passed"] is None:
        state["passed"] = True
    if report.when == "teardown":
        grading = item.config.stash.get(_SESSION, None)
        if grading is not None:
            passed = bool(state["passed"])
            grading.outcomes.append(
                TestOutcome(
                    name=item.name,
                    exercise=state["exercise"],
                    points=state["points"] if passed else 0,
                    max_points=state["points"],
                    passed=passed,
                    message="" if passed else state["message"] or "failed",
                    nodeid=item.nodeid,
                    kind=Kind.OK if passed else state.get("kind", Kind.FAILED),
                    carried_forward=_carried_note(item, state["exercise"]) if passed else "",
                    bonus=get_exercise(state["exercise"]).bonus,
                    **state["about"],
                    **({} if passed else state.get("student", {})),
                )
            )
    return report
