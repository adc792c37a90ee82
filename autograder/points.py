"""How points are counted and said: one bonus rule and one way of writing points, everywhere.

The rule (the notebooks state it): a bonus exercise's points come on top. A notebook is marked
out of the points of its other exercises; a total may exceed that by the bonus points. Notebook
01 is "11 points + 3 bonus": marked out of 11, a total may reach 14. The command line, the
feedback pages, the gradebook, the class summary, Gradescope's ``results.json`` and the
student README all say it the same way, through these functions.

Examples
--------
>>> out_of(14, 11, 3), out_of(7, 10)
('14 / 11 + 3 bonus', '7 / 10')
>>> points_phrase(1), points_phrase(0.5), points_phrase(3)
('1 point', '0.5 points', '3 points')
>>> from labkit.exercises import get_exercise
>>> exercise_points(get_exercise("grid_traversal")), exercise_points(get_exercise("bresenham"))
('bonus, 3 points', '6 points')
"""

from __future__ import annotations

from collections.abc import Iterable

from labkit.exercises import Exercise

__all__ = [
    "exercise_points",
    "max_text",
    "maximum",
    "out_of",
    "points_phrase",
    "pts",
    "total_phrase",
]


def pts(value: float) -> str:
    """A number of points as written: ``3``, ``0.5``, ``11``."""
    return f"{value:g}"


def points_phrase(value: float) -> str:
    """``"1 point"``, ``"0.5 points"``, ``"3 points"``: a number of points with its noun."""
    return f"{pts(value)} point" + ("" if value == 1 else "s")


def exercise_points(exercise: Exercise) -> str:
    """What an exercise is worth, as the notebooks say: ``"4 points"``, ``"bonus, 3 points"``."""
    return ("bonus, " if exercise.bonus else "") + points_phrase(exercise.points)


def maximum(exercises: Iterable[Exercise]) -> tuple[float, float]:
    """``(marked out of, bonus on top)`` of some exercises: their points, bonus ones apart."""
    top = bonus = 0.0
    for e in exercises:
        if e.bonus:
            bonus += e.points
        else:
            top += e.points
    return top, bonus


def max_text(top: float, bonus: float = 0) -> str:
    """``"11 + 3 bonus"``, ``"10"``: the maximum, and the bonus on offer on top of it."""
    return pts(top) + (f" + {pts(bonus)} bonus" if bonus else "")


def out_of(total: float, top: float, bonus: float = 0) -> str:
    """``"14 / 11 + 3 bonus"``: points earned, out of the maximum, and the bonus on offer."""
    return f"{pts(total)} / {max_text(top, bonus)}"


def total_phrase(top: float, bonus: float = 0) -> str:
    """``"11 points + 3 bonus"``, ``"10 points"``: what a notebook or a course is marked out of."""
    return points_phrase(top) + (f" + {pts(bonus)} bonus" if bonus else "")
