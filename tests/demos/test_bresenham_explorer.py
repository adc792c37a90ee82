"""Tests of the Bresenham explorer (no browser): its cells, its checks and its widget.

Oracle: a naive line written here with exact rational arithmetic (one cell per step of the
major axis, the minor coordinate rounded half up), independent of the kit and of ``solutions``;
its properties (end cells, ``max(|dx|, |dy|) + 1`` cells, 8-connected steps) are what
:func:`cell_problems` must accept, and each single corruption of it is what it must reject.
"""

from __future__ import annotations

from fractions import Fraction

import ipywidgets as widgets
import numpy as np
import pytest
from matplotlib.figure import Figure

from labkit.demos import BresenhamExplorer, BresenhamExplorerWidget, bresenham_explorer
from labkit.demos.bresenham_explorer import cell_problems


def naive_line(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    """One cell per major step; the minor coordinate is the ideal one rounded half up, exactly."""
    dx, dy = x1 - x0, y1 - y0
    m = max(abs(dx), abs(dy))
    if m == 0:
        return np.array([[x0, y0]])
    rows = []
    for t in range(m + 1):
        fx, fy = Fraction(x0) + Fraction(t * dx, m), Fraction(y0) + Fraction(t * dy, m)
        rows.append([int(np.floor(fx + Fraction(1, 2))), int(np.floor(fy + Fraction(1, 2)))])
    return np.array(rows, dtype=np.int64)


def stub(*args: object) -> None:
    raise NotImplementedError


# ----------------------------------------------------------------------------- cell_problems
ENDS = [(0, 0, 7, 3), (0, 0, -7, 3), (2, -1, -3, -9), (0, 0, 0, 5), (4, 4, 4, 4), (-5, 2, 5, -2)]


@pytest.mark.parametrize("ends", ENDS, ids=str)
def test_cell_problems_accepts_a_correct_line(ends: tuple[int, int, int, int]) -> None:
    assert cell_problems(naive_line(*ends), ends[:2], ends[2:]) == []


def test_cell_problems_names_each_corruption() -> None:
    good = naive_line(0, 0, 7, 3)
    assert any("ends at" in p for p in cell_problems(good[:-1], (0, 0), (7, 3)))
    assert any("starts at" in p for p in cell_problems(good[1:], (0, 0), (7, 3)))
    gap = np.delete(good, 3, axis=0)
    problems = cell_problems(gap, (0, 0), (7, 3))
    assert any("max(|dx|, |dy|) + 1 = 8" in p for p in problems)
    assert any("not to a neighbour" in p for p in problems)
    assert cell_problems(good[:, :1], (0, 0), (7, 3)) == [
        "returned shape (8, 1), expected (n, 2) rows [ix, iy]"
    ]
    assert cell_problems(good + 0.5, (0, 0), (7, 3)) == ["returned cells that are not integers"]


# ----------------------------------------------------------------------------- explorer
def test_explorer_cells_are_the_given_implementations() -> None:
    calls = []

    def spy(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        calls.append((x0, y0, x1, y1))
        return naive_line(x0, y0, x1, y1)

    ex = BresenhamExplorer(spy, start=(1, 2), end=(-6, 9), span=10)
    for ends in ENDS:
        ex.set_endpoints(*ends)
        np.testing.assert_array_equal(ex.cells(), naive_line(*ends))
        assert calls[-1] == ends
        assert ex.problems() == []


def test_explorer_reports_a_wrong_implementation() -> None:
    def horizontal(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        return np.array([[x, y0] for x in range(x0, x1 + 1)])

    ex = BresenhamExplorer(horizontal, start=(0, 0), end=(3, 2))
    assert ex.problems() == ["ends at [3, 0], not at the end cell [3, 2]"]


def test_explorer_calls_the_traversal_with_the_cell_centres() -> None:
    seen = []

    def traversal(start, end, origin, resolution):
        seen.append((tuple(start), tuple(end), tuple(origin), resolution))
        return np.array([[0, 0]])

    ex = BresenhamExplorer(naive_line, traversal, start=(-2, 3), end=(4, -1))
    assert ex.traversal() is not None and ex.traversal_note == ""
    assert seen == [((-1.5, 3.5), (4.5, -0.5), (0.0, 0.0), 1.0)]
    ex_stub = BresenhamExplorer(naive_line, stub)
    assert ex_stub.traversal() is None
    assert ex_stub.traversal_note == "stub is not implemented yet"
    assert BresenhamExplorer(naive_line).traversal() is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"bresenham_fn": 3}, "bresenham"),
        ({"bresenham_fn": naive_line, "traversal_fn": "no"}, "traversal_fn"),
        ({"bresenham_fn": naive_line, "span": 0}, "span"),
        ({"bresenham_fn": naive_line, "end": (11, 0)}, "x1"),
        ({"bresenham_fn": naive_line, "start": (0, 1.5)}, "y0"),
    ],
)
def test_explorer_rejects_bad_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises((TypeError, ValueError), match=match):
        BresenhamExplorer(**kwargs)


def test_explorer_draws_its_cells_and_the_ideal_line() -> None:
    ex = BresenhamExplorer(naive_line, start=(0, 0), end=(5, 2), span=6)
    ax = Figure().add_subplot()
    assert ex.draw(ax, show_traversal=False) == []
    ideal = [line for line in ax.lines if line.get_label() == "ideal line"]
    assert len(ideal) == 1
    np.testing.assert_allclose(ideal[0].get_xydata(), [[0.5, 0.5], [5.5, 2.5]])
    assert ax.get_xlim() == (-7.0, 7.0)
    assert "8-connected" in ax.get_title()


def test_explorer_widget_sliders_recompute_and_redraw() -> None:
    demo = BresenhamExplorerWidget(BresenhamExplorer(naive_line, start=(0, 0), end=(7, 3)))
    assert demo.frames == 1 and demo.last_png.startswith(b"\x89PNG")
    assert demo.status.value == "8 cells"  # max(7, 3) + 1
    demo.x1.value = -4
    demo.y1.value = 9  # steep: max(4, 9) + 1 = 10 cells
    assert demo.frames == 3
    assert demo.explorer.end == (-4, 9)
    np.testing.assert_array_equal(demo.explorer.last_cells, naive_line(0, 0, -4, 9))
    assert demo.status.value == "10 cells"


def test_explorer_widget_reuses_its_axes_and_leaves_no_stale_artists() -> None:
    demo = BresenhamExplorerWidget(BresenhamExplorer(naive_line, start=(0, 0), end=(7, 3)))
    ax = demo._ax
    n_children = len(ax.get_children())
    for x1 in (2, -3, 7):
        demo.x1.value = x1
    assert demo._ax is ax
    assert len(ax.get_children()) == n_children


def test_explorer_widget_shows_an_error_instead_of_raising() -> None:
    def broken(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        if x1 < 0:
            raise ZeroDivisionError("oops")
        return naive_line(x0, y0, x1, y1)

    demo = BresenhamExplorerWidget(BresenhamExplorer(broken))
    demo.x1.value = -2
    assert demo.status.value == "error: ZeroDivisionError: oops"
    demo.x1.value = 2  # and it recovers: (0, 0) -> (2, 3), max(2, 3) + 1 cells
    assert demo.status.value == "4 cells"


def test_explorer_with_a_stub_raises_before_anything_is_shown() -> None:
    with pytest.raises(NotImplementedError):
        bresenham_explorer(stub)


def test_explorer_factory_returns_a_vbox_with_its_demo() -> None:
    box = bresenham_explorer(naive_line, stub, start=(1, 1), end=(4, 3), span=5)
    assert isinstance(box, widgets.VBox)
    assert box.demo.explorer.start == (1, 1) and box.demo.x0.max == 5
    assert "not implemented yet" in box.demo.status.value  # the traversal stub


def test_redraws_print_nothing_without_a_kernel(capsys: pytest.CaptureFixture[str]) -> None:
    demo = BresenhamExplorerWidget(BresenhamExplorer(naive_line))
    demo.x1.value = 3
    assert capsys.readouterr().out == ""
