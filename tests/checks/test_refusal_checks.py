"""The public checks show every kind of thing the hidden tests grade (issue 14).

Refusals: every exercise whose hidden tests call ``assert_refuses`` has a public check that asks
for a ValueError, and the reference with its ValueErrors swallowed fails exactly those checks.
The hints of the checks added for issue 14 quote the stub's Raises section, read from the
notebook; a check that asks for any ValueError takes one whose message names nothing, one that
asks for the argument's name does not. The public bad calls are not the hidden ones (the hidden
tests stay hidden): both are recorded, the hidden ones by running the hidden test on a student
whose every call is refused.

Agreement with the grade: every variant of the hidden tests' matrices of notebooks 03 and 04
(``tests/autograder/test_hidden_03.py`` and ``_04.py``, read by path) passes the public bad-input
check exactly when it passes the hidden bad-input test, and the wheel's public random-start check
exactly when the hidden random-start test; the variants they accept pass every public check.
"""

from __future__ import annotations

import ast
import importlib.util
import inspect
import json
import math
import re
import textwrap
import warnings
from collections.abc import Callable
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

import solutions.grids_and_bresenham as ref01
import solutions.lidar_localization as ref05
import solutions.motion_models as ref03
import solutions.occupancy_mapping as ref02
import solutions.particle_filter as ref04
from autograder.plugin import StudentError
from labkit.checks import registered, run_checks
from labkit.checks.core import CheckReport, PublicCheck
from labkit.exercises import METADATA_KEY, get_exercise
from labkit.filtering import FilterParams

REPO = Path(__file__).resolve().parents[2]
REFS = (ref01, ref02, ref03, ref04, ref05)
NEW = [
    "grid_traversal",
    "velocity_motion",
    "sample_motion_velocity",
    "sample_motion_odometry",
    "ips_likelihood",
    "effective_sample_size",
    "estimate_pose",
    "particle_filter_step",
]
"""The exercises whose public bad-input check came with issue 14."""
NAMING = {"grid_traversal", "sample_motion_odometry", "ips_likelihood", "particle_filter_step"}
"""Those whose docstring (and hidden test) asks for a message naming the argument."""


def reference(name: str) -> Callable[..., Any]:
    return next(getattr(m, name) for m in REFS if hasattr(m, name))


def report_of(fn: Callable[..., Any], name: str) -> CheckReport:
    fn.__name__ = name
    return run_checks(fn, helpers=False)


def refusal_checks(name: str) -> list[tuple[str, PublicCheck]]:
    """The exercise's public checks that ask for a ValueError."""
    return [(t, f) for t, f in registered(name) if "ValueError" in t]


def hidden_refusals() -> dict[str, tuple[Path, str]]:
    """Exercise -> (hidden test file, test) for every hidden test that calls assert_refuses."""
    found = {}
    for path in sorted((REPO / "autograder" / "hidden").glob("test_0*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.FunctionDef):
                continue
            for call in ast.walk(node):
                if (
                    isinstance(call, ast.Call)
                    and isinstance(call.func, ast.Name)
                    and call.func.id == "assert_refuses"
                    and isinstance(call.args[0], ast.Attribute)
                ):
                    found[call.args[0].attr] = (path, node.name)
    return found


HIDDEN = hidden_refusals()


def test_the_hidden_refusals_are_found() -> None:
    assert len(HIDDEN) == 25 and set(NEW) <= set(HIDDEN)


# ----------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("name", sorted(HIDDEN))
def test_every_graded_refusal_has_a_public_check(name: str) -> None:
    checks = refusal_checks(name)
    assert checks, f"{name}: no public check asks for a ValueError"
    ref = reference(name)

    def never_raises(*args: Any, **kwargs: Any) -> Any:
        try:
            return ref(*args, **kwargs)
        except ValueError:
            return np.zeros(3)

    report = report_of(never_raises, name)
    assert {r.title for r in report.results if not r.passed} == {t for t, _ in checks}, report
    assert run_checks(ref).passed


def raises_section(name: str) -> str:
    """The body of the Raises section of the stub's docstring, as one line."""
    notebook = REPO / "notebooks" / f"{get_exercise(name).notebook}.ipynb"
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    (source,) = [
        "".join(c["source"])
        for c in cells
        if c.get("metadata", {}).get(METADATA_KEY, {}).get("exercise") == name
    ]
    (fn,) = [n for n in ast.parse(source).body if isinstance(n, ast.FunctionDef)]
    doc = ast.get_docstring(fn) or ""
    body = doc.split("Raises\n------\nValueError\n")[1].split("\n\n")[0]
    return " ".join(body.replace("``", "").split()).removesuffix(".")


@pytest.mark.parametrize("name", NEW)
def test_the_hint_quotes_the_stubs_raises_section(name: str) -> None:
    def returns(*args: Any, **kwargs: Any) -> Any:
        return 0.0

    ((title, _),) = refusal_checks(name)
    (result,) = [r for r in report_of(returns, name).results if r.title == title]
    assert not result.passed
    promise = re.search(r"\(the docstring promises, under Raises: (.*)\)$", result.detail)
    assert promise, result.detail
    said = promise.group(1).removeprefix("ValueError ")
    assert said[0].upper() + said[1:] == raises_section(name)


@pytest.mark.parametrize("name", NEW)
def test_the_argument_is_asked_for_where_the_docstring_promises_it(name: str) -> None:
    ref = reference(name)

    def names_nothing(*args: Any) -> Any:
        try:
            return ref(*args)
        except ValueError:
            raise ValueError("invalid input") from None

    ((title, _),) = refusal_checks(name)
    (result,) = [r for r in report_of(names_nothing, name).results if r.title == title]
    assert ("naming the argument" in title) == (name in NAMING)
    assert result.passed == (name not in NAMING), result.detail
    if name in NAMING:
        assert "the message should name" in result.detail


# --------------------------------------------------------------- the hidden calls stay hidden
def recorder(name: str, calls: list[tuple[Any, ...]], error: type[Exception]) -> Any:
    """A function that records its arguments and refuses them, naming every argument."""
    names = " ".join(inspect.signature(reference(name)).parameters)

    def fn(*args: Any) -> Any:
        calls.append(args)
        if error is StudentError:
            raise StudentError(name, "ValueError", f"bad input: {names}")
        raise ValueError(f"bad input: {names}")

    fn.__name__ = name
    return fn


def same_value(a: Any, b: Any) -> bool:
    try:
        x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    except (TypeError, ValueError):
        return bool(a == b)
    return x.shape == y.shape and bool(np.array_equal(x, y, equal_nan=True))


def same_call(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    """The same arguments (generators aside); an empty array is nobody's secret.

    There is one empty weight vector: a call whose only array is empty hides nothing.
    """
    a, b = (tuple(v for v in c if not isinstance(v, np.random.Generator)) for c in (a, b))
    arrays = [v for v in a if isinstance(v, np.ndarray)]
    if arrays and all(v.size == 0 for v in arrays):
        return False
    return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b, strict=True))


@cache
def load(path: Path) -> ModuleType:
    """A test module loaded by path (hidden tests, the hidden tests' own tests).

    The grader's plugin registers the hidden tests' marks (points, hint); here they are unknown.
    """
    spec = importlib.util.spec_from_file_location(f"_loaded_{path.stem}", path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pytest.PytestUnknownMarkWarning)
        spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", NEW)
def test_the_public_bad_calls_are_not_the_hidden_ones(name: str) -> None:
    public: list[tuple[Any, ...]] = []
    ((_, run),) = refusal_checks(name)
    run(recorder(name, public, ValueError))
    hidden: list[tuple[Any, ...]] = []
    path, test = HIDDEN[name]
    student = type("Student", (), {name: staticmethod(recorder(name, hidden, StudentError))})
    getattr(load(path), test)(student)
    assert len(public) >= 5 and len(hidden) >= 5
    for call in public:
        assert not any(same_call(call, h) for h in hidden), (name, call)


# ------------------------------------------------------------- agreement with the hidden matrix
def matrix(notebook: str) -> list[tuple[str, str, str, set[str]]]:
    """(variant, exercise, source, hidden tests it fails) of a notebook's hidden-test matrix."""
    module = load(REPO / "tests" / "autograder" / f"test_hidden_{notebook}.py")
    rows = [(v, ex, src, set(lost)) for v, (ex, src, lost) in module.WRONG.items()]
    correct = module.CORRECT.items()
    if notebook == "03":
        return rows + [(f"correct {ex}", ex, src, set()) for ex, src in correct]
    return rows + [(v, ex, src, set()) for v, (ex, src) in correct]


def compiled(exercise: str, source: str) -> Callable[..., Any]:
    """The variant's function, defined as in a notebook after the kit's imports."""
    ns: dict[str, Any] = {
        "np": np,
        "math": math,
        "FilterParams": FilterParams,
        "sample_motion_odometry": ref03.sample_motion_odometry,
    }
    exec(compile(textwrap.dedent(source), "<notebook cell>", "exec"), ns)
    fn: Callable[..., Any] = ns[exercise]
    return fn


MATRIX = matrix("03") + matrix("04")
PUBLIC_FOR = {
    "resampling_wheel": {
        "test_wheel_random_start": "the walk starts at a random position",
    },
}
"""Hidden tests (beyond bad input) with a public check that targets what they grade."""


@pytest.mark.parametrize(
    ("variant", "exercise", "source", "lost"), MATRIX, ids=[m[0] for m in MATRIX]
)
def test_public_checks_agree_with_the_hidden_tests(
    variant: str, exercise: str, source: str, lost: set[str]
) -> None:
    fn = compiled(exercise, source)
    report = report_of(fn, exercise)
    if not lost:
        assert report.passed, str(report)
        return
    passed = {r.title: r.passed for r in report.results}
    ((refusal, _),) = refusal_checks(exercise)
    _, bad_input = HIDDEN[exercise]
    assert passed[refusal] == (bad_input not in lost), str(report)
    for test, title_part in PUBLIC_FOR.get(exercise, {}).items():
        (title,) = [t for t in passed if title_part in t]
        assert passed[title] == (test not in lost), str(report)
