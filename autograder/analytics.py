"""What an instructor learns from a class: scores per exercise and the mistakes the class made.

:func:`class_summary` reads the students' records (as :mod:`autograder.batch` writes them) and
counts, per notebook and per exercise, the students who handed it in, their mean and median
points, the distribution of their points, and the **misconceptions**: each hidden test that
targets a typical mistake names it (``@pytest.mark.misconception("round() instead of
floor()")``), and a student who failed such a test with a wrong answer counts once for that
mistake ("world_to_cell: 9 of 40 students: round() instead of floor()"). A test failed for
another reason (not implemented, an exception, a timeout) is not a misconception.

:func:`distribution_png` draws one exercise's distribution as a small bar chart (matplotlib's
Agg canvas, no pyplot state), returned as an inline ``data:image/png`` URI: the summary page
needs no network and no script. Same points, same bytes (cached: the summary is rewritten as
each student finishes, and only the exercises of that student's notebooks change).

Examples
--------
>>> record = {"student": "ann", "notebooks": {"00_robot_world": {"tests": [
...     {"name": "t1", "exercise": "wrap_angle", "points": 0, "max_points": 4,
...      "passed": False, "kind": "failed", "misconception": "degrees instead of radians"}]}}}
>>> s = class_summary([record])
>>> wrap = s["exercises"]["wrap_angle"]
>>> wrap["students"], wrap["mean"], wrap["misconceptions"]
(1, 0.0, [{'text': 'degrees instead of radians', 'students': 1}])
>>> distribution_png((0.0, 4.0, 4.0), 4.0).startswith("data:image/png;base64,")
True
"""

from __future__ import annotations

import base64
import functools
import io
import statistics
from collections import Counter
from collections.abc import Iterable
from typing import Any

from autograder.jail.limits import Kind
from autograder.plugin import TestOutcome
from labkit.exercises import CATALOGUE, get_exercise

__all__ = ["class_summary", "distribution_png", "misconception_lines", "plot_of"]


def _graded(record: dict[str, Any]) -> Iterable[tuple[str, list[TestOutcome]]]:
    """``(notebook, its tests)`` of each notebook of a record that was graded."""
    for name, nb in record.get("notebooks", {}).items():
        if "grading_error" not in nb:
            yield name, [TestOutcome.from_dict(t) for t in nb.get("tests", [])]


def _stats(values: list[float]) -> dict[str, Any]:
    if not values:
        return {"students": 0, "mean": None, "median": None}
    return {
        "students": len(values),
        "mean": round(statistics.fmean(values), 2),
        "median": round(statistics.median(values), 2),
    }


def class_summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per notebook and per exercise of the catalogue: who handed it in, how they did.

    Returns
    -------
    dict
        ``notebooks``: ``{notebook: {students, mean, median, max, bonus}}`` (points of the
        notebook, bonus included in the student's points); ``exercises``: ``{exercise:
        {notebook, students, mean, median, max, bonus, distribution, misconceptions}}`` where
        ``distribution`` is ``[[points, students], ...]`` (ascending) and ``misconceptions``
        ``[{text, students}, ...]`` (most frequent first); ``course``: the students' totals
        over every notebook (``students``, ``mean``, ``median``). JSON-serialisable; only
        notebooks and exercises someone handed in are listed. Every string is as the hidden
        tests and the catalogue wrote it (no student text).
    """
    per_exercise: dict[str, list[float]] = {}
    mistakes: dict[str, Counter[str]] = {}
    per_notebook: dict[str, list[float]] = {}
    totals: list[float] = []
    for record in records:
        total = 0.0
        for notebook, tests in _graded(record):
            points: dict[str, float] = {}
            made: dict[str, set[str]] = {}
            for t in tests:
                points[t.exercise] = points.get(t.exercise, 0.0) + t.points
                if not t.passed and t.kind == Kind.FAILED and t.misconception:
                    made.setdefault(t.exercise, set()).add(t.misconception)
            for exercise, value in points.items():
                per_exercise.setdefault(exercise, []).append(value)
            for exercise, texts in made.items():
                mistakes.setdefault(exercise, Counter()).update(texts)
            per_notebook.setdefault(notebook, []).append(sum(points.values()))
            total += sum(points.values())
        totals.append(total)
    exercises: dict[str, Any] = {}
    for e in CATALOGUE:
        values = per_exercise.get(e.name)
        if not values:
            continue
        counted = mistakes.get(e.name, Counter())
        exercises[e.name] = {
            "notebook": e.notebook,
            **_stats(values),
            "max": e.points,
            "bonus": e.bonus,
            "distribution": [[v, n] for v, n in sorted(Counter(values).items())],
            "misconceptions": [
                {"text": text, "students": n}
                for text, n in sorted(counted.items(), key=lambda kv: (-kv[1], kv[0]))
            ],
        }
    notebooks: dict[str, Any] = {}
    for notebook in dict.fromkeys(e.notebook for e in CATALOGUE):
        if notebook in per_notebook:
            listed = [e for e in CATALOGUE if e.notebook == notebook]
            notebooks[notebook] = {
                **_stats(per_notebook[notebook]),
                "max": sum(e.points for e in listed if not e.bonus),
                "bonus": sum(e.points for e in listed if e.bonus),
            }
    return {"notebooks": notebooks, "exercises": exercises, "course": _stats(totals)}


def misconception_lines(summary: dict[str, Any]) -> list[str]:
    """One line per misconception counted: ``world_to_cell: 9 of 40 students: round() ...``."""
    lines = []
    for name, e in summary["exercises"].items():
        for m in e["misconceptions"]:
            lines.append(f"{name}: {m['students']} of {e['students']} students: {m['text']}")
    return lines


@functools.lru_cache(maxsize=256)
def distribution_png(values: tuple[float, ...], top: float, step: float = 0.5) -> str:
    """A small bar chart of how many students got each score, as a ``data:image/png`` URI.

    Parameters
    ----------
    values : tuple of float
        One score per student, points.
    top : float
        The exercise's points (the x axis runs from 0 to it).
    step : float
        The width of one bar, points (scores are rounded to it; every hidden test of the kit
        is worth a multiple of 0.5).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    bins = [round(i * step, 6) for i in range(round(top / step) + 1)]
    counts = Counter(round(round(v / step) * step, 6) for v in values)
    fig = Figure(figsize=(2.6, 1.35), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.bar(bins, [counts.get(b, 0) for b in bins], width=step * 0.8, color="#3b6ea5")
    ax.set_xlim(-step, top + step)
    ax.set_xlabel("points", fontsize=7, labelpad=1)
    ax.set_ylabel("students", fontsize=7, labelpad=1)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True, nbins=4))
    ax.xaxis.set_major_locator(MaxNLocator(integer=True, nbins=6))
    ax.tick_params(labelsize=6, length=2, pad=1)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    fig.subplots_adjust(left=0.16, right=0.97, bottom=0.27, top=0.95)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": None})
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def plot_of(name: str, exercise: dict[str, Any]) -> str:
    """The distribution plot of one exercise of :func:`class_summary`, a data URI."""
    values = tuple(float(v) for v, n in exercise["distribution"] for _ in range(n))
    return distribution_png(values, float(get_exercise(name).points))
