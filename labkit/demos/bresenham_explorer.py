"""Explore Bresenham's line (and the exact grid traversal) with sliders for the end points.

The logic lives in :class:`BresenhamExplorer`, plain Python that needs no browser: it holds the
two end cells and the functions to explore (any implementation: the student's, or the reference
in a lecture), asks them for their cells, checks those cells for the properties every Bresenham
line has, and draws everything on a matplotlib axes. The widget (:class:`BresenhamExplorerWidget`,
built by :func:`bresenham_explorer`) is a thin layer over it: four integer sliders, a checkbox,
a status line and an ``ipywidgets.Output`` in which the figure is redrawn.

Cells are drawn on a grid of unit cells with its origin at ``(0, 0)``: cell ``[ix, iy]`` is the
square ``[ix, ix + 1] x [iy, iy + 1]``. The ideal line joins the centres of the two end cells;
the exact traversal (optional) is asked for every cell that line passes through.

Examples
--------
>>> def horizontal(x0, y0, x1, y1):  # a (wrong) "line" that ignores y1
...     return np.array([[x, y0] for x in range(x0, x1 + 1)])
>>> ex = BresenhamExplorer(horizontal, start=(0, 0), end=(3, 1))
>>> ex.cells().tolist()
[[0, 0], [1, 0], [2, 0], [3, 0]]
>>> ex.problems()
['ends at [3, 0], not at the end cell [3, 1]']
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.patches import Rectangle
from matplotlib.ticker import MaxNLocator
from numpy.typing import ArrayLike, NDArray

from labkit.demos.controls import slider
from labkit.demos.display import FigureWidget

if TYPE_CHECKING:
    import ipywidgets
    from matplotlib.axes import Axes

__all__ = [
    "BresenhamExplorer",
    "BresenhamExplorerWidget",
    "bresenham_explorer",
    "cell_problems",
    "draw_cell_lines",
    "draw_cells",
]

BresenhamFn = Callable[[int, int, int, int], Any]
"""``bresenham(x0, y0, x1, y1) -> cells (n, 2)``, as in notebook 01."""

TraversalFn = Callable[[Any, Any, Any, float], Any]
"""``grid_traversal(start, end, origin, resolution) -> cells (n, 2)``, as in notebook 01."""

BRESENHAM_COLOR = "tab:orange"
TRAVERSAL_COLOR = "tab:blue"


def draw_cells(
    cells: ArrayLike,
    ax: Axes,
    origin: Sequence[float] = (0.0, 0.0),
    resolution: float = 1.0,
    color: str = BRESENHAM_COLOR,
    alpha: float = 0.6,
    fill: bool = True,
    label: str | None = None,
    **kwargs: Any,
) -> PatchCollection:
    """Draw grid cells as squares.

    Parameters
    ----------
    cells : array_like of int, shape (n, 2)
        Cell indices ``[ix, iy]``.
    ax : matplotlib Axes
        Where to draw.
    origin : (float, float)
        World position of the lower-left corner of cell ``(0, 0)``, metres.
    resolution : float
        Cell side, metres.
    color : str
        Face colour (edge colour when ``fill`` is false).
    alpha : float
        Opacity of the faces.
    fill : bool
        Filled squares (default) or outlines only.
    label : str, optional
        Legend label (a proxy patch is added, so that ``ax.legend()`` shows it).
    **kwargs
        Passed to :class:`~matplotlib.collections.PatchCollection`.

    Returns
    -------
    matplotlib.collections.PatchCollection
    """
    c = np.asarray(cells, dtype=float).reshape(-1, 2)
    ox, oy = float(origin[0]), float(origin[1])
    squares = [
        Rectangle((ox + ix * resolution, oy + iy * resolution), resolution, resolution)
        for ix, iy in c
    ]
    style: dict[str, Any]
    if fill:
        style = {"facecolor": color, "edgecolor": "0.25", "alpha": alpha, "linewidth": 0.6}
    else:
        style = {"facecolor": "none", "edgecolor": color, "linewidth": 2.0}
    style.update(kwargs)
    collection = PatchCollection(squares, **style)
    ax.add_collection(collection)
    if label is not None:
        proxy = {k: v for k, v in style.items() if k in ("facecolor", "edgecolor", "alpha")}
        ax.add_patch(Rectangle((np.nan, np.nan), 0, 0, label=label, **proxy))
    return collection


def draw_cell_lines(
    ax: Axes,
    ix_range: tuple[int, int],
    iy_range: tuple[int, int],
    origin: Sequence[float] = (0.0, 0.0),
    resolution: float = 1.0,
    color: str = "0.8",
) -> LineCollection:
    """Draw the borders of the cells ``ix_range[0] .. ix_range[1]`` x ``iy_range[0] .. [1]``.

    Both ranges are inclusive cell indices. Returns the :class:`LineCollection` of the borders.
    """
    ox, oy = float(origin[0]), float(origin[1])
    xs = ox + resolution * np.arange(ix_range[0], ix_range[1] + 2)
    ys = oy + resolution * np.arange(iy_range[0], iy_range[1] + 2)
    segments = [[(x, ys[0]), (x, ys[-1])] for x in xs] + [[(xs[0], y), (xs[-1], y)] for y in ys]
    lines = LineCollection(segments, colors=color, linewidths=0.6, zorder=0)
    ax.add_collection(lines)
    return lines


def cell_problems(cells: ArrayLike, start: Sequence[int], end: Sequence[int]) -> list[str]:
    """What is wrong with ``cells`` as a Bresenham line from ``start`` to ``end``, in words.

    Checks the shape ``(n, 2)``, the end points (both included), the number of cells
    ``max(|dx|, |dy|) + 1`` and that consecutive cells are 8-connected unit steps. An empty
    list means none of these properties is violated (ties are not checked).

    Examples
    --------
    >>> cell_problems([[0, 0], [1, 1], [2, 1]], (0, 0), (2, 1))
    []
    >>> for problem in cell_problems([[0, 0], [2, 1]], (0, 0), (2, 1)):
    ...     print(problem)
    2 cells, expected max(|dx|, |dy|) + 1 = 3
    the step from [0, 0] to [2, 1] is not to a neighbour
    """
    try:
        c = np.asarray(cells)
    except (TypeError, ValueError):
        return [f"returned {type(cells).__name__}, not an array of cells"]
    if c.ndim != 2 or c.shape[1:] != (2,):
        return [f"returned shape {c.shape}, expected (n, 2) rows [ix, iy]"]
    if c.shape[0] == 0:
        return ["returned no cells: both end cells belong to the line"]
    if not np.all(np.isfinite(c.astype(float))) or not np.all(c == np.round(c)):
        return ["returned cells that are not integers"]
    c = c.astype(np.int64)
    problems = []
    s, e = [int(v) for v in start], [int(v) for v in end]
    if c[0].tolist() != s:
        problems.append(f"starts at {c[0].tolist()}, not at the start cell {s}")
    if c[-1].tolist() != e:
        problems.append(f"ends at {c[-1].tolist()}, not at the end cell {e}")
    expected = max(abs(e[0] - s[0]), abs(e[1] - s[1])) + 1
    if len(c) != expected:
        problems.append(f"{len(c)} cells, expected max(|dx|, |dy|) + 1 = {expected}")
    steps = np.abs(np.diff(c, axis=0)).max(axis=1) if len(c) > 1 else np.empty(0)
    bad = np.flatnonzero(steps != 1)
    if bad.size:
        k = int(bad[0])
        problems.append(
            f"the step from {c[k].tolist()} to {c[k + 1].tolist()} is not to a neighbour"
        )
    return problems


class BresenhamExplorer:
    """Two end cells and a Bresenham function (and optionally an exact traversal) to compare.

    Parameters
    ----------
    bresenham_fn : callable
        ``bresenham_fn(x0, y0, x1, y1)`` returning the cells ``(n, 2)`` ``[ix, iy]`` of the line,
        any implementation.
    traversal_fn : callable, optional
        ``traversal_fn(start, end, origin, resolution)`` returning every cell ``(n, 2)`` the world
        segment passes through (notebook 01's ``grid_traversal``). It is called with the centres
        of the two end cells on a grid of unit cells with origin ``(0, 0)``.
    start, end : (int, int)
        The end cells ``[ix, iy]``.
    span : int
        The end points range over ``-span .. span`` (the widget's slider range and the view).

    Attributes
    ----------
    x0, y0, x1, y1 : int
        The current end cells; change them with :meth:`set_endpoints`.
    last_cells : ndarray or None
        What the latest :meth:`cells` call returned.
    traversal_note : str
        Why there is no traversal to show ("" when there is one).
    """

    def __init__(
        self,
        bresenham_fn: BresenhamFn,
        traversal_fn: TraversalFn | None = None,
        start: tuple[int, int] = (0, 0),
        end: tuple[int, int] = (7, 3),
        span: int = 10,
    ) -> None:
        if not callable(bresenham_fn):
            raise TypeError(
                f"BresenhamExplorer needs a function bresenham(x0, y0, x1, y1), found "
                f"{type(bresenham_fn).__name__}"
            )
        if traversal_fn is not None and not callable(traversal_fn):
            raise TypeError(
                "BresenhamExplorer: traversal_fn must be a function "
                f"grid_traversal(start, end, origin, resolution) or None, found "
                f"{type(traversal_fn).__name__}"
            )
        if int(span) != span or span < 1:
            raise ValueError(f"BresenhamExplorer: span must be a positive integer, found {span!r}")
        self.bresenham_fn = bresenham_fn
        self.traversal_fn = traversal_fn
        self.span = int(span)
        self.traversal_note = ""
        self.last_cells: NDArray[Any] | None = None
        self.x0 = self.y0 = self.x1 = self.y1 = 0
        self.set_endpoints(*start, *end)

    def set_endpoints(self, x0: int, y0: int, x1: int, y1: int) -> None:
        """Move the end cells, each coordinate in ``-span .. span``.

        Raises
        ------
        ValueError
            For a coordinate that is not an integer in that range.
        """
        values = []
        for name, v in (("x0", x0), ("y0", y0), ("x1", x1), ("y1", y1)):
            if isinstance(v, bool) or int(v) != v or not -self.span <= v <= self.span:
                raise ValueError(
                    f"BresenhamExplorer: {name} must be an integer in [-{self.span}, "
                    f"{self.span}], found {v!r}"
                )
            values.append(int(v))
        self.x0, self.y0, self.x1, self.y1 = values

    @property
    def start(self) -> tuple[int, int]:
        """The start cell ``(x0, y0)``."""
        return (self.x0, self.y0)

    @property
    def end(self) -> tuple[int, int]:
        """The end cell ``(x1, y1)``."""
        return (self.x1, self.y1)

    def cells(self) -> NDArray[Any]:
        """What ``bresenham_fn(x0, y0, x1, y1)`` returns for the current end cells, as an array.

        Exceptions of the function (``NotImplementedError`` for a stub) propagate.
        """
        self.last_cells = np.asarray(self.bresenham_fn(self.x0, self.y0, self.x1, self.y1))
        return self.last_cells

    def traversal(self) -> NDArray[Any] | None:
        """The exact traversal's cells for the segment between the two cell centres, or None.

        None when there is no ``traversal_fn`` or it is not implemented yet
        (``NotImplementedError``); :attr:`traversal_note` then says which. Other exceptions
        propagate.
        """
        if self.traversal_fn is None:
            self.traversal_note = "no exact traversal given"
            return None
        try:
            result = self.traversal_fn(
                (self.x0 + 0.5, self.y0 + 0.5), (self.x1 + 0.5, self.y1 + 0.5), (0.0, 0.0), 1.0
            )
        except NotImplementedError:
            name = getattr(self.traversal_fn, "__name__", "the traversal")
            self.traversal_note = f"{name} is not implemented yet"
            return None
        self.traversal_note = ""
        return np.asarray(result)

    def problems(self) -> list[str]:
        """:func:`cell_problems` of the current :meth:`cells`."""
        return cell_problems(self.cells(), self.start, self.end)

    def draw(self, ax: Axes, show_traversal: bool = True) -> list[str]:
        """Draw the grid, the exact traversal (optional), Bresenham's cells and the ideal line.

        The same as :meth:`draw_static` then :meth:`draw_state` (its ``show_traversal``): the
        problems found with the Bresenham cells (see :func:`cell_problems`).
        """
        self.draw_static(ax)
        return self.draw_state(ax, show_traversal=show_traversal)

    def draw_static(self, ax: Axes) -> None:
        """Draw what does not depend on the end points: grid lines, limits, labels, a legend.

        The legend sits below the axes, where no cell can cover it.
        """
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        lo, hi = -self.span - 1, self.span + 1
        draw_cell_lines(ax, (lo, hi - 1), (lo, hi - 1))
        ax.set(xlim=(lo, hi), ylim=(lo, hi), aspect="equal", xlabel="ix", ylabel="iy")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        handles: list[Any] = [Patch(facecolor=BRESENHAM_COLOR, alpha=0.6, label="Bresenham")]
        if self.traversal_fn is not None:
            handles.append(Patch(fill=False, edgecolor=TRAVERSAL_COLOR, label="exact traversal"))
        handles += [
            Line2D([], [], color="k", lw=1.2, label="ideal line"),
            Line2D([], [], ls="", marker="o", color="tab:green", ms=6, label="start"),
            Line2D([], [], ls="", marker="s", color="tab:red", ms=6, label="end"),
        ]
        ax.legend(
            handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=len(handles),
            fontsize=7, frameon=False, handlelength=1.5, columnspacing=1.2,
        )  # fmt: skip

    def draw_state(self, ax: Axes, show_traversal: bool = True) -> list[str]:
        """Draw the exact traversal (optional), Bresenham's cells, the ideal line and a title.

        Parameters
        ----------
        ax : matplotlib Axes
            Where to draw, after :meth:`draw_static` (the axis limits are left as they are).
        show_traversal : bool
            Also outline the cells of the exact traversal (when there is one).

        Returns
        -------
        list of str
            The problems found with the Bresenham cells (see :func:`cell_problems`).
        """
        cells = self.cells()
        problems = cell_problems(cells, self.start, self.end)
        drawable = cells.ndim == 2 and cells.shape[1:] == (2,) and cells.dtype.kind in "iuf"
        if drawable and cells.size:
            draw_cells(cells, ax, label="Bresenham")
        traversal = self.traversal() if show_traversal else None
        if traversal is not None and traversal.ndim == 2 and traversal.shape[1:] == (2,):
            draw_cells(
                traversal,
                ax,
                color=TRAVERSAL_COLOR,
                fill=False,
                label="exact traversal",
            )
        c0 = (self.x0 + 0.5, self.y0 + 0.5)
        c1 = (self.x1 + 0.5, self.y1 + 0.5)
        ax.plot([c0[0], c1[0]], [c0[1], c1[1]], "k-", lw=1.2, label="ideal line")
        ax.plot(*c0, "o", color="tab:green", ms=6, label="start")
        ax.plot(*c1, "s", color="tab:red", ms=6, label="end")
        verdict = problems[0] if problems else "end cells included, 8-connected"
        if len(problems) > 1:
            verdict += f" (+{len(problems) - 1} more)"
        ax.set_title(verdict, fontsize=8)
        ax.set_title(f"{list(self.start)} -> {list(self.end)}", loc="left", fontsize=8)
        return problems


class BresenhamExplorerWidget(FigureWidget):
    """The widget over a :class:`BresenhamExplorer`: four sliders, a checkbox and a figure.

    Parameters
    ----------
    explorer : BresenhamExplorer
        What to explore (the widget's :attr:`~labkit.demos.display.FigureWidget.model`).
    figsize, dpi
        As for :class:`~labkit.demos.display.FigureWidget`.

    Attributes
    ----------
    x0, y0, x1, y1 : ipywidgets.IntSlider
        The end cells, each spanning ``-explorer.span .. explorer.span``.
    show_traversal : ipywidgets.Checkbox
        Outline the exact traversal's cells (disabled without a traversal function).
    status : ipywidgets.Label
        The cells found, the problems with them, or the message of an error.

    Notes
    -----
    The grid lines, ticks, labels and the legend are the background
    (:class:`~labkit.demos.display.FigureWidget`, whose ``output``, ``widget``, ``frames`` and
    ``last_png`` it has too): a frame draws only the cells, the lines and the title.
    """

    margins: ClassVar[dict[str, float]] = {"left": 0.1, "right": 0.97, "bottom": 0.13, "top": 0.93}

    def __init__(
        self, explorer: BresenhamExplorer, figsize: tuple[float, float] = (5.5, 5.5), dpi: int = 80
    ) -> None:
        import ipywidgets as w

        super().__init__(figsize, dpi, model=explorer)
        self.explorer = explorer
        s = explorer.span
        self.x0, self.y0, self.x1, self.y1 = (
            slider(name, getattr(explorer, name), -s, s) for name in ("x0", "y0", "x1", "y1")
        )
        self.show_traversal = w.Checkbox(
            value=explorer.traversal_fn is not None,
            description="exact traversal",
            disabled=explorer.traversal_fn is None,
        )
        for control in (self.x0, self.y0, self.x1, self.y1, self.show_traversal):
            control.observe(lambda _change: self._changed(), names="value")
        self.layout(w.HBox([self.x0, self.y0]), w.HBox([self.x1, self.y1]), self.show_traversal)
        explorer.cells()  # a stub raises NotImplementedError here, before anything is shown
        self.redraw()

    @property
    def _ax(self) -> Axes:
        return self.figure.axes[0]

    def _changed(self) -> None:
        self.explorer.set_endpoints(self.x0.value, self.y0.value, self.x1.value, self.y1.value)
        self.redraw()

    def background_key(self) -> Hashable:
        """The span of the end points (the grid drawn)."""
        return self.explorer.span

    def draw_frame(self) -> str:
        """The explorer's cells and lines; the cells found, their problems or an error."""
        ax = self._ax
        try:
            problems = self.explorer.draw_state(ax, show_traversal=bool(self.show_traversal.value))
        except Exception as exc:  # the explored function's error, shown instead of lost
            status = f"error: {type(exc).__name__}: {exc}"
            ax.set_title(status[:60], fontsize=8)
            ex = self.explorer
            ax.set_title(f"{list(ex.start)} -> {list(ex.end)}", loc="left", fontsize=8)
            return status
        n = len(self.explorer.last_cells) if self.explorer.last_cells is not None else 0
        status = f"{n} cells" + (f"; problems: {'; '.join(problems)}" if problems else "")
        if self.show_traversal.value and self.explorer.traversal_note:
            status += f" ({self.explorer.traversal_note})"
        return status


def bresenham_explorer(
    bresenham_fn: BresenhamFn,
    traversal_fn: TraversalFn | None = None,
    start: tuple[int, int] = (0, 0),
    end: tuple[int, int] = (7, 3),
    span: int = 10,
) -> ipywidgets.VBox:
    """A widget to drag the end points of a Bresenham line and see the cells it returns.

    Parameters
    ----------
    bresenham_fn : callable
        ``bresenham_fn(x0, y0, x1, y1) -> cells (n, 2)``: yours, or any other implementation.
    traversal_fn : callable, optional
        ``traversal_fn(start, end, origin, resolution) -> cells (n, 2)``, the exact traversal to
        outline for comparison (one that is not implemented yet is simply not drawn).
    start, end : (int, int)
        The end cells at first.
    span : int
        The sliders range over ``-span .. span``.

    Returns
    -------
    ipywidgets.VBox
        Display it (make it the last expression of a cell). The
        :class:`BresenhamExplorerWidget` behind it is its ``demo`` attribute, the
        :class:`BresenhamExplorer` is ``demo.explorer``.

    Raises
    ------
    NotImplementedError
        When ``bresenham_fn`` is a stub (call it through :func:`labkit.exercises.attempt` to get
        one line instead).
    """
    explorer = BresenhamExplorer(bresenham_fn, traversal_fn, start=start, end=end, span=span)
    return BresenhamExplorerWidget(explorer).boxed()
