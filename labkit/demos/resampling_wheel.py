"""The resampling wheel: slices as wide as the weights, and the draws of a given resampler.

The logic lives in :class:`ResamplingWheel`, plain Python that needs no browser: it holds the
weights of ``N`` particles and a resampler ``fn(weights, rng) -> indices`` (the student's
``resampling_wheel`` or ``low_variance_resample``, or the reference in a lecture). Each
:meth:`~ResamplingWheel.spin` draws ``N`` indices with a fresh generator
``np.random.default_rng(seed + spin_number)``, so spin ``k`` is the same every time. The
figure draws the wheel (slice ``i`` spans ``w_i`` of the circle), marks the slice of each of the
first ``shown`` draws, and sets the counts of the whole spin against the multinomial
expectation ``N w_i`` and the low-variance bounds ``floor(N w_i) .. ceil(N w_i)``.

The widget (:class:`ResamplingWheelWidget`, built by :func:`resampling_wheel_demo`) adds a play
button and slider that step through the draws one at a time (the wheel "spinning"), a
"spin again" button and a choice of resampler.

Examples
--------
>>> def take_the_heaviest(weights, rng):  # a toy resampler
...     return np.full(len(weights), int(np.argmax(weights)))
>>> wheel = ResamplingWheel([0.1, 0.6, 0.3], take_the_heaviest)
>>> wheel.spin().tolist(), wheel.counts().tolist()
([1, 1, 1], [0, 3, 0])
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.demos.controls import slider
from labkit.demos.display import FigureWidget

if TYPE_CHECKING:
    import ipywidgets
    from matplotlib.axes import Axes

__all__ = ["ResamplingWheel", "ResamplingWheelWidget", "resampling_wheel_demo"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

NOT_IMPLEMENTED = "{name} is not implemented yet: fill in its cell above, then run this cell again."


def _weights(weights: ArrayLike) -> FloatArray:
    try:
        w = np.array(weights, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"ResamplingWheel: weights must be numbers, found {weights!r}") from None
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"ResamplingWheel: weights must have shape (N,), N >= 1, found {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise ValueError(
            "ResamplingWheel: weights must be finite, >= 0 and not all zero, found "
            f"{np.array2string(w, threshold=8)}"
        )
    return w / w.sum()


class ResamplingWheel:
    """Spins of a resampler over fixed weights: the logic behind :func:`resampling_wheel_demo`.

    Parameters
    ----------
    weights : array_like of float, shape (N,)
        Particle weights, ``>= 0``, not all zero; normalised to sum 1 here.
    resampler : callable
        ``resampler(weights, rng)`` returning ``N`` integer indices in ``[0, N)``.
    seed : int
        Spin ``k`` (from 0) uses ``np.random.default_rng(seed + k)``.

    Attributes
    ----------
    weights : ndarray of float64, shape (N,)
        The normalised weights.
    spins : int
        How many spins were drawn.
    indices : ndarray of int64, shape (N,) or None
        The latest spin's draws (None before the first spin, or when the resampler is not
        implemented yet).
    """

    def __init__(self, weights: ArrayLike, resampler: Callable[..., Any], seed: int = 0) -> None:
        if not callable(resampler):
            raise TypeError(
                f"ResamplingWheel: resampler must be a function, found {type(resampler).__name__}"
            )
        self.weights = _weights(weights)
        self.resampler = resampler
        self.seed = int(seed)
        self.spins = 0
        self.indices: IntArray | None = None

    @property
    def n(self) -> int:
        """Number of particles ``N``."""
        return int(self.weights.size)

    def spin(self) -> IntArray | None:
        """Draw ``N`` indices with the next generator; None if the resampler is a stub.

        Raises
        ------
        ValueError
            The resampler returned something other than ``N`` integers in ``[0, N)``.
        """
        rng = np.random.default_rng(self.seed + self.spins)
        self.spins += 1
        try:
            got = self.resampler(self.weights.copy(), rng)
        except NotImplementedError:  # the stub: the widget says so in one line
            self.indices = None
            return None
        idx = np.asarray(got)
        name = getattr(self.resampler, "__name__", "resampler")
        if idx.shape != (self.n,) or not np.issubdtype(idx.dtype, np.integer):
            raise ValueError(
                f"{name} should return {self.n} integer indices, found shape {idx.shape} "
                f"and dtype {idx.dtype}"
            )
        if idx.min() < 0 or idx.max() >= self.n:
            raise ValueError(
                f"{name} returned indices outside [0, {self.n}): {idx.min()} .. {idx.max()}"
            )
        self.indices = idx.astype(np.int64)
        return self.indices

    def counts(self) -> IntArray:
        """How many times each particle was drawn in the latest spin, shape (N,)."""
        if self.indices is None:
            return np.zeros(self.n, dtype=np.int64)
        return np.bincount(self.indices, minlength=self.n).astype(np.int64)

    def colors(self) -> NDArray[np.float64]:
        """The colour of each particle's slice and bar, RGBA, shape (N, 4)."""
        import matplotlib as mpl

        return np.asarray(mpl.colormaps["tab20"](np.arange(self.n) % 20), dtype=np.float64)

    def count_limit(self) -> float:
        """The top of the counts axis.

        Room for ``N w``, the spin's largest count and the legend above them. The same for
        every draw of a spin, and for most spins: a count above ``ceil(N max(w)) + 2`` is
        needed to raise it.
        """
        top = max(int(self.counts().max()), int(np.ceil(self.n * self.weights.max())) + 2)
        return 1.35 * top + 0.5

    def draw(self, ax_wheel: Axes, ax_counts: Axes, shown: int | None = None) -> None:
        """Draw the wheel with the first ``shown`` draws marked, and the counts of the spin.

        The same as :meth:`draw_static` then :meth:`draw_state`.

        Parameters
        ----------
        ax_wheel, ax_counts : matplotlib Axes
            Where the wheel and the count bars go.
        shown : int, optional
            How many of the spin's draws to mark (default all); the last one gets the pointer.
        """
        self.draw_static(ax_wheel, ax_counts)
        self.draw_state(ax_wheel, ax_counts, shown=shown)

    def draw_static(self, ax_wheel: Axes, ax_counts: Axes) -> None:
        """Draw what stays for the whole wheel: the axes, the particle ticks, the legend."""
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        ax_wheel.set(xlim=(-1.1, 1.1), ylim=(-1.1, 1.1), aspect="equal")
        ax_wheel.set_axis_off()
        n = self.n
        ax_counts.set(xlabel="particle", ylabel="copies", xlim=(-0.6, n - 0.4))
        if n <= 30:
            ax_counts.set_xticks(np.arange(n))
        drawn = Patch(facecolor=self.colors()[0], label="drawn so far")
        marks = Line2D([], [], ls="", marker="_", color="k", ms=12, mew=2, label="N w (expected)")
        ax_counts.legend(handles=[drawn, marks], fontsize=7, loc="upper right")

    def draw_state(self, ax_wheel: Axes, ax_counts: Axes, shown: int | None = None) -> None:
        """Draw the slices (drawn ones bright), the pointer, the counts against ``N w``, titles.

        Parameters
        ----------
        ax_wheel, ax_counts : matplotlib Axes
            Where the wheel and the count bars go, after :meth:`draw_static`.
        shown : int, optional
            How many of the spin's draws to mark (default all); the last one gets the pointer.
        """
        from matplotlib.collections import PatchCollection
        from matplotlib.patches import Rectangle, Wedge

        n = self.n
        edges = 360.0 * np.concatenate([[0.0], np.cumsum(self.weights)])
        colors = self.colors()
        drawn = np.zeros(n, dtype=np.int64)
        k = 0 if self.indices is None else (n if shown is None else int(np.clip(shown, 0, n)))
        if self.indices is not None and k:
            drawn = np.bincount(self.indices[:k], minlength=n)
        some = edges[1:] > edges[:-1]
        faces = colors.copy()
        faces[:, 3] = np.where(drawn > 0, 1.0, 0.45)
        wedges = [Wedge((0, 0), 1.0, edges[i], edges[i + 1]) for i in np.flatnonzero(some)]
        ax_wheel.add_collection(
            PatchCollection(wedges, facecolors=faces[some], edgecolors="w", linewidths=0.5),
            autolim=False,
        )
        ax_wheel.set_title("")
        if self.indices is not None and k:
            last = self.indices[k - 1]
            mid = np.radians(0.5 * (edges[last] + edges[last + 1]))
            ax_wheel.annotate(
                "", xy=(0.95 * np.cos(mid), 0.95 * np.sin(mid)), xytext=(0, 0),
                arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 2},
            )  # fmt: skip
            ax_wheel.set_title(f"draw {k} of {n}: particle {last}", fontsize=9)
        ax_counts.set_ylim(0.0, self.count_limit())
        x = np.arange(n)
        expected = n * self.weights
        bars = [Rectangle((i - 0.4, 0.0), 0.8, float(c)) for i, c in enumerate(drawn) if c]
        ax_counts.add_collection(
            PatchCollection(bars, facecolors=colors[drawn > 0], linewidths=0), autolim=False
        )  # as ax.bar draws them, without its per-bar update of the data limits
        ax_counts.plot(x, expected, "k_", ms=12, mew=2, label="N w (expected)")
        ax_counts.vlines(x, np.floor(expected), np.ceil(expected), colors="k", lw=0.8)
        name = getattr(self.resampler, "__name__", "resampler")
        ax_counts.set_title(f"{name}, spin {self.spins}", fontsize=9)


class ResamplingWheelWidget(FigureWidget):
    """The widget over a :class:`ResamplingWheel`: play through the draws, spin again.

    Parameters
    ----------
    wheel : ResamplingWheel
        What to show (the widget's :attr:`~labkit.demos.display.FigureWidget.model`); it is
        spun once here.
    resamplers : mapping of str to callable, optional
        Resamplers to choose from by name (a dropdown); default only ``wheel.resampler``.
    figsize, dpi
        As for :class:`~labkit.demos.display.FigureWidget`.

    Attributes
    ----------
    draw_slider : ipywidgets.IntSlider
        How many draws are marked, 0..N.
    play : ipywidgets.Play
        Steps the slider, one draw at a time.
    spin_again : ipywidgets.Button
        A new spin (the next generator).
    choice : ipywidgets.Dropdown
        Which resampler.

    Notes
    -----
    The axes, the particle ticks and the legend are the background
    (:class:`~labkit.demos.display.FigureWidget`, whose ``output``, ``widget``, ``frames`` and
    ``last_png`` it has too), drawn again when a spin changes the height of the counts axis; a
    frame draws the slices, the pointer, the bars and ``N w``. It has no status line.
    """

    def __init__(
        self,
        wheel: ResamplingWheel,
        resamplers: Mapping[str, Callable[..., Any]] | None = None,
        figsize: tuple[float, float] = (9.0, 4.0),
        dpi: int = 80,
    ) -> None:
        import ipywidgets as w

        super().__init__(figsize, dpi, status=False, model=wheel)
        self.wheel = wheel
        default = getattr(wheel.resampler, "__name__", "resampler")
        self.resamplers = dict(resamplers) if resamplers else {default: wheel.resampler}
        n = wheel.n
        self.draw_slider = slider("draws", n, 0, n)
        self.play = w.Play(value=n, min=0, max=n, step=1, interval=300)
        w.jslink((self.play, "value"), (self.draw_slider, "value"))
        self.spin_again = w.Button(description="spin again", icon="refresh")
        self.choice = w.Dropdown(options=list(self.resamplers), description="resampler")
        if wheel.resampler in self.resamplers.values():
            names = [k for k, f in self.resamplers.items() if f is wheel.resampler]
            self.choice.value = names[0]
        self.draw_slider.observe(lambda _c: self.redraw(), names="value")
        self.spin_again.on_click(lambda _b: self._spin())
        self.choice.observe(lambda _c: self._choose(), names="value")
        self.layout(w.HBox([self.play, self.draw_slider, self.spin_again, self.choice]))
        self._spin()

    def _choose(self) -> None:
        self.wheel.resampler = self.resamplers[self.choice.value]
        self._spin()

    def _spin(self) -> None:
        self.wheel.spin()
        self.redraw()

    def draw_background(self) -> None:
        """The wheel's axes and the counts axes with the expectation and the legend."""
        ax_wheel, ax_counts = self.figure.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.4]})
        self.figure.subplots_adjust(left=0.02, right=0.98, bottom=0.13, top=0.9, wspace=0.15)
        self.wheel.draw_static(ax_wheel, ax_counts)

    def background_key(self) -> Hashable:
        """The weights (the expectation drawn) and the height of the counts axis."""
        return (self.wheel.weights.tobytes(), self.wheel.count_limit())

    def draw_frame(self) -> None:
        """The slices, the pointer and the bars; the stub's line above the (empty) wheel."""
        if self.wheel.indices is None:
            name = getattr(self.wheel.resampler, "__name__", "resampler")
            print(NOT_IMPLEMENTED.format(name=name))
        ax_wheel, ax_counts = self.figure.axes
        self.wheel.draw_state(ax_wheel, ax_counts, shown=int(self.draw_slider.value))


def resampling_wheel_demo(
    weights: ArrayLike,
    resampler: Callable[..., Any],
    others: Mapping[str, Callable[..., Any]] | None = None,
    seed: int = 0,
) -> ipywidgets.VBox:
    """A widget that spins a resampler over given weights and draws the wheel.

    Parameters
    ----------
    weights : array_like of float, shape (N,)
        Particle weights (yours, from ``normalize_log_weights``, or any); 10 to 30 particles
        make a readable wheel.
    resampler : callable
        ``resampler(weights, rng) -> indices``: your ``resampling_wheel``, say.
    others : mapping of str to callable, optional
        More resamplers to choose from by name, e.g. ``{"low variance": low_variance_resample}``.
    seed : int
        Seed of the first spin.

    Returns
    -------
    ipywidgets.VBox
        Display it. The :class:`ResamplingWheelWidget` behind it is its ``demo`` attribute;
        ``demo.wheel.indices`` are the latest spin's draws.
    """
    name = getattr(resampler, "__name__", "resampler")
    options = {name: resampler, **(dict(others) if others else {})}
    return ResamplingWheelWidget(ResamplingWheel(weights, resampler, seed=seed), options).boxed()
