"""How every demo puts a frame on screen: a figure as PNG bytes into an ``ipywidgets.Output``.

Every demo's widget is a :class:`FigureWidget`: it keeps one matplotlib figure, draws what stays
(axes, ticks, walls) once as a background and each frame only what changed on top of it
(blitting), turns the pixels into PNG bytes with :func:`rgba_png` and shows them with
:func:`show_frame`, which also puts what the frame printed (say attempt()'s "not implemented
yet" line) above the image. :func:`figure_png` saves a whole figure, :func:`show_png` shows
given PNG bytes. Without a running kernel (a script, a test, the grader) nothing is displayed,
so a demo stays inert instead of printing ``<IPython.core.display.Image object>``.

A frame replaces the Output widget's ``outputs`` in one update from the kernel; the demos never
capture output with ``with output:``. That context manager sets the widget's ``msg_id``, so the
frontend routes the cell's output messages into the widget, and a headless frontend
(nbclient, hence ``jupyter nbconvert --execute`` and the kit's own notebook runs) answers every
captured output with a ``comm_msg`` it sends to the kernel on the shell socket while it awaits
the cell's ``execute_reply`` on that socket. jupyter_client sends through a plain-zmq shadow of
the asyncio socket, which drains the socket's edge-triggered wake-up when the reply has just
arrived: the client then sleeps until the cell's timeout (forever without one) and goes on as
if nothing happened. Setting ``outputs`` makes the frontend send nothing, so it cannot happen.

Examples
--------
>>> from matplotlib.figure import Figure
>>> png = figure_png(Figure(figsize=(1, 1)))
>>> png[:4] == b"\\x89PNG"
True
>>> in_kernel()
False
>>> image_output(png)["output_type"], sorted(image_output(png)["data"])
('display_data', ['image/png', 'text/plain'])
"""

from __future__ import annotations

import contextlib
import io
import struct
import time
import traceback
import zlib
from collections.abc import Callable, Hashable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

if TYPE_CHECKING:
    import ipywidgets
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "FRAME_RAYS",
    "FigureWidget",
    "display_png",
    "figure_png",
    "image_output",
    "in_kernel",
    "rgba_png",
    "show_frame",
    "show_png",
]


FRAME_RAYS = 120
"""At most this many rays of a scan in a demo's frame (:func:`labkit.plotting.draw_scan`'s
``max_rays``): hundreds cost a frame tens of milliseconds and look the same, a solid fan."""


def in_kernel() -> bool:
    """Whether an IPython kernel (a notebook frontend) is running, so that widgets can show."""
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython comes with ipywidgets
        return False
    shell = get_ipython()
    return shell is not None and getattr(shell, "kernel", None) is not None


def figure_png(fig: Figure) -> bytes:
    """The figure ``fig`` as PNG bytes (zlib level 1: a widget frame is shown once)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", pil_kwargs={"compress_level": 1})
    return buf.getvalue()


def rgba_png(rgba: Any) -> bytes:
    """An RGBA pixel buffer of shape ``(height, width, 4)``, uint8, as an RGB PNG.

    Alpha is dropped (an opaque figure, with the default white face, loses nothing), the rows
    are stored unfiltered and deflated at zlib level 1: about twice as fast as Pillow's
    encoder on a demo's frame, for a file of about the same size.

    Examples
    --------
    >>> import numpy as np
    >>> from PIL import Image
    >>> rgba = np.arange(2 * 3 * 4, dtype=np.uint8).reshape(2, 3, 4)
    >>> image = Image.open(io.BytesIO(rgba_png(rgba)))
    >>> image.mode, image.size, image.getpixel((2, 1))  # x = 2, y = 1: rgba[1, 2, :3]
    ('RGB', (3, 2), (20, 21, 22))
    """
    pixels = np.asarray(rgba)
    height, width = pixels.shape[:2]
    rows = np.empty((height, 1 + 3 * width), dtype=np.uint8)
    rows[:, 0] = 0  # filter type 0 (None) for every row
    rows[:, 1:] = pixels[:, :, :3].reshape(height, 3 * width)

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8-bit RGB
    return b"".join(
        (
            b"\x89PNG\r\n\x1a\n",
            chunk(b"IHDR", header),
            chunk(b"IDAT", zlib.compress(rows.tobytes(), 1)),
            chunk(b"IEND", b""),
        )
    )


def image_output(png: bytes) -> dict[str, Any]:
    """The notebook output (``display_data``) that shows the image ``png``, as ``display`` has it.

    The same mime bundle as ``display(Image(png))``: base64 PNG and a ``text/plain`` stand-in.
    """
    import base64

    return {
        "output_type": "display_data",
        "data": {
            "image/png": base64.b64encode(png).decode("ascii"),
            "text/plain": "<IPython.core.display.Image object>",
        },
        "metadata": {},
    }


def _stream_outputs(stdout: str, stderr: str) -> tuple[dict[str, Any], ...]:
    return tuple(
        {"output_type": "stream", "name": name, "text": text}
        for name, text in (("stdout", stdout), ("stderr", stderr))
        if text
    )


def _error_output(exc: BaseException) -> dict[str, Any]:
    try:
        from IPython import get_ipython

        lines = get_ipython().InteractiveTB.structured_traceback(type(exc), exc, exc.__traceback__)
    except Exception:  # pragma: no cover - plain text if IPython cannot format it
        lines = traceback.format_exception(exc)
    return {
        "output_type": "error",
        "ename": type(exc).__name__,
        "evalue": str(exc),
        "traceback": list(lines),
    }


def display_png(png: bytes) -> None:
    """Display the image ``png`` where output currently goes; nothing without a kernel.

    For a cell's own output. Not inside ``with output:`` of a widget (see the module docstring):
    use :func:`show_png` or :func:`show_frame` for an Output widget.
    """
    if not in_kernel():
        return
    from IPython.display import Image, display

    display(Image(data=png, format="png"))


def show_png(output: ipywidgets.Output, png: bytes) -> None:
    """Replace what ``output`` shows with the image ``png`` in one update; nothing without kernel.

    The Output widget's ``outputs`` are set from the kernel: no ``with output:`` capture (see
    the module docstring) and no clear-then-draw flicker.
    """
    if not in_kernel():
        return
    output.outputs = (image_output(png),)


def show_frame(output: ipywidgets.Output, render: Callable[[], bytes]) -> bytes:
    """Run ``render()`` and show what it printed, then its PNG, in ``output``; the PNG.

    In a kernel, what ``render`` prints (stdout, stderr) is captured and shown above the image,
    as ``with output:`` would have shown it; if ``render`` raises, ``output`` shows what it
    printed and the traceback, and the exception propagates. Without a kernel ``render`` just
    runs: its lines go to ``sys.stdout`` and nothing is displayed.
    """
    if not in_kernel():
        return render()
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            png = render()
    except Exception as exc:
        output.outputs = (*_stream_outputs(out.getvalue(), err.getvalue()), _error_output(exc))
        raise
    output.outputs = (*_stream_outputs(out.getvalue(), err.getvalue()), image_output(png))
    return png


def _titles(ax: Axes) -> list[Any]:
    """The three title texts of an axes: centre, left, right (``set_title``'s ``loc``)."""
    return [ax.title, ax._left_title, ax._right_title]  # type: ignore[attr-defined]


class FigureWidget:
    """The base of the demos' widgets: one figure kept from frame to frame, shown in an Output.

    A demo's widget class builds its controls, calls ``FigureWidget.__init__`` with the plain
    class it shows (its ``model``), lays out :attr:`widget` (with :meth:`layout`) and calls
    :meth:`redraw` once; its demo function returns :meth:`boxed`. It fills in:

    * :meth:`draw_frame`: add to the axes what this frame shows (its artists are removed
      before the next frame) and set the titles; return the status line, or None to leave it
      as it is;
    * :attr:`margins`, where the one axes of the default :meth:`draw_background` sits: that
      axes gets what stays from frame to frame (limits, ticks, labels, a world's walls) from
      ``model.draw_static(ax)``; or :meth:`draw_background` itself, for other axes;
    * :meth:`background_key` (optional): a value that changes when the background must be
      drawn again (default: never, the background is drawn once).

    Controls that change the model go through :meth:`apply`, which shows a setting the model
    refuses on the status line instead of drawing.

    A frame is blitted: the background is drawn in full once and its pixels kept; each frame
    restores them and draws only the axes' titles (a title that says the same as in the last
    frame is restored from its pixels: text is the slowest thing matplotlib draws), then its
    own artists and the spines on top (each axes in turn, by ``zorder``). When a frame moves
    an axes' limits (autoscaling to new data, say), the background is drawn again, so a frame
    always shows what a full draw of the same figure would. A frame must not change what the
    background drew (set a label, move a wall): :meth:`background_key` or :meth:`invalidate`
    then has to say so. The pixels become an RGB PNG (:func:`rgba_png`) that
    :func:`show_frame` puts in :attr:`output` from the kernel, with what the frame printed
    above it (attempt()'s "not implemented yet" line).

    Parameters
    ----------
    figsize : tuple of float
        Figure size, inches.
    dpi : int
        Figure resolution, dots per inch; small keeps a frame fast.
    status : bool
        Whether the widget has a status line (:attr:`status`).
    model : object, optional
        The plain class the widget shows (a ``DriveSession``, a ``MappingPlayer``...), with
        ``draw_static(ax)`` for the default :meth:`draw_background`.

    Attributes
    ----------
    model : object or None
        The plain class shown (each demo's widget also names it: ``session``, ``player``...).
    figure : matplotlib Figure
        The figure drawn on, with an Agg canvas.
    output : ipywidgets.Output
        Where the frame is shown.
    status : ipywidgets.Label or None
        The status line (None when ``status`` is false): what is shown, or an error.
    widget : ipywidgets.VBox
        The whole widget, controls, status line and output (set by :meth:`layout`).
    frames : int
        How many frames were drawn.
    backgrounds : int
        How many of them drew the background in full.
    last_png : bytes
        The latest frame as PNG.
    last_seconds : float
        Wall time of the latest :meth:`render`, s.

    Examples
    --------
    >>> class Dot(FigureWidget):
    ...     x = 0.0
    ...     def draw_background(self):
    ...         self.figure.add_subplot().set(xlim=(0, 1), ylim=(0, 1))
    ...     def draw_frame(self):
    ...         self.figure.axes[0].plot([self.x], [0.5], "o")
    ...         return f"x = {self.x}"
    >>> dot = Dot(figsize=(2, 2), dpi=50)
    >>> dot.redraw(); dot.x = 0.5; dot.redraw()
    >>> dot.frames, dot.backgrounds, dot.status.value, len(dot.figure.axes[0].lines)
    (2, 1, 'x = 0.5', 1)
    """

    margins: ClassVar[dict[str, float]] = {}
    """``Figure.subplots_adjust``'s keywords for the one axes of :meth:`draw_background`."""

    def __init__(
        self,
        figsize: tuple[float, float],
        dpi: int = 72,
        *,
        status: bool = True,
        model: Any = None,
    ) -> None:
        import ipywidgets as w
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.model = model
        self.figure = Figure(figsize=figsize, dpi=dpi)
        self._canvas = FigureCanvasAgg(self.figure)
        self.output = w.Output()
        self.status: Any = w.Label() if status else None
        self.widget: Any = None
        self.frames = 0
        self.backgrounds = 0
        self.last_png = b""
        self.last_seconds = 0.0
        self._pixels: Any = None  # the background's pixels, from copy_from_bbox
        self._key: Any = None
        self._dynamic: list[Any] = []
        self._sprites: dict[int, tuple[Any, Any]] = {}  # title -> (what it says, its pixels)

    # ------------------------------------------------------------------ filled in by a demo
    def draw_background(self) -> None:
        """Draw what stays from frame to frame on :attr:`figure` (empty, or just cleared).

        By default: nothing without a :attr:`model`; with one, one axes placed by
        :attr:`margins`, on which the model draws its static part (``model.draw_static(ax)``).
        """
        if self.model is None:
            return
        ax = self.figure.add_subplot()
        self.figure.subplots_adjust(**self.margins)
        self.model.draw_static(ax)

    def draw_frame(self) -> str | None:
        """Add this frame's artists and set the titles; the status line, or None."""
        raise NotImplementedError

    def background_key(self) -> Hashable:
        """A value that changes when the background must be drawn again (default: never)."""
        return None

    # ------------------------------------------------------------------ provided
    def layout(self, *rows: Any) -> Any:
        """Set :attr:`widget` to a VBox of ``rows``, then the status line and the output."""
        import ipywidgets as w

        tail = [self.status, self.output] if self.status is not None else [self.output]
        self.widget = w.VBox([*rows, *tail])
        return self.widget

    def boxed(self) -> Any:
        """:attr:`widget`, with this object as its ``demo`` attribute: what a demo returns.

        Display the box (make it the last expression of a cell); ``box.demo`` is the widget
        object, its controls and :attr:`model`.
        """
        box: Any = self.widget
        box.demo = self
        return box

    def apply(self, change: Callable[[], object]) -> None:
        """Run ``change`` (say, copy the controls into the model), then :meth:`redraw`.

        A ``ValueError`` of ``change`` (a setting the model refuses) is shown on the status
        line instead, as ``"error: <its message>"``, and nothing is drawn.
        """
        try:
            change()
        except ValueError as exc:  # shown to the student instead of vanishing in a log
            if self.status is None:
                raise
            self.status.value = f"error: {exc}"
            return
        self.redraw()

    def render(self) -> tuple[bytes, str | None]:
        """Draw a frame: ``(PNG bytes, status line or None)``.

        The previous frame's artists are removed; the background is drawn again when there is
        none yet or :meth:`background_key` changed (the figure is cleared, then
        :meth:`draw_background`), or when :meth:`draw_frame` moved an axes' limits. Exceptions
        of :meth:`draw_frame` propagate; the artists it added are removed at the next frame.

        Raises
        ------
        RuntimeError
            When :meth:`draw_frame` added or removed axes.
        """
        t0 = time.perf_counter()
        fig = self.figure
        key = self.background_key()
        full = self._pixels is None or key != self._key
        for artist in self._dynamic:
            artist.remove()
        self._dynamic = []
        if full:
            fig.clear()
            self.draw_background()
            self._key = key
        axes = list(fig.axes)
        limits = [(ax.get_xlim(), ax.get_ylim()) for ax in axes]
        before = {id(a) for ax in axes for a in ax.get_children()}
        try:
            status = self.draw_frame()
        finally:
            self._dynamic = [a for ax in axes for a in ax.get_children() if id(a) not in before]
        if fig.axes != axes:
            raise RuntimeError(f"{type(self).__name__}.draw_frame must not add or remove axes")
        full = full or limits != [(ax.get_xlim(), ax.get_ylim()) for ax in axes]
        added = set(map(id, self._dynamic))
        titles, on_top = [], []
        for ax in axes:
            titles += [t for t in _titles(ax) if t.get_text()]
            fixed = list(ax.spines.values()) if ax.axison and ax.get_frame_on() else []
            mine = [a for a in ax.get_children() if id(a) in added]
            on_top.append(sorted([*fixed, *mine], key=lambda a: a.get_zorder()))
        for artist in (*titles, *(a for group in on_top for a in group)):
            artist.set_animated(True)
        canvas = self._canvas
        if full:
            for ax in axes:  # an emptied title is not drawn in the background either
                for t in _titles(ax):
                    t.set_animated(True)
            canvas.draw()  # everything but the animated artists
            self._pixels = canvas.copy_from_bbox(fig.bbox)
            self._sprites = {}
            self.backgrounds += 1
        else:
            canvas.restore_region(self._pixels)
        self._draw_titles(titles)
        for artist in (a for group in on_top for a in group):
            fig.draw_artist(artist)
        png = rgba_png(canvas.buffer_rgba())
        self.last_seconds = time.perf_counter() - t0
        return png, status

    def _draw_titles(self, titles: list[Any]) -> None:
        """Draw the axes' titles on the background, each from its last pixels when unchanged.

        Titles come first, on the background alone: the other artists of a frame are clipped
        to their axes, so a title's pixels are its own and can be kept for the next frame.
        """
        from matplotlib.transforms import Bbox

        canvas = self._canvas
        renderer = canvas.get_renderer()
        sprites: dict[int, tuple[Any, Any]] = {}
        for title in titles:
            key = (
                title.get_text(), title.get_fontsize(), str(title.get_color()),
                title.get_fontweight(), title.get_position(),
            )  # fmt: skip
            kept = self._sprites.get(id(title))
            if kept is not None and kept[0] == key:
                canvas.restore_region(kept[1])
                sprites[id(title)] = kept
                continue
            self.figure.draw_artist(title)
            box = title.get_window_extent(renderer)
            x0, y0, x1, y1 = (int(v) for v in (box.x0 - 2, box.y0 - 2, box.x1 + 3, box.y1 + 3))
            fx1, fy1 = self.figure.bbox.x1, self.figure.bbox.y1
            region = Bbox.from_extents(max(x0, 0), max(y0, 0), min(x1, fx1), min(y1, fy1))
            sprites[id(title)] = (key, canvas.copy_from_bbox(region))
        self._sprites = sprites

    def redraw(self) -> None:
        """Draw a frame and show it in :attr:`output`; update :attr:`status` when one is given.

        Without a running kernel (a script, the grader) the frame is drawn but not shown.
        """
        status: list[str | None] = [None]

        def frame() -> bytes:
            png, status[0] = self.render()
            return png

        self.last_png = show_frame(self.output, frame)
        self.frames += 1
        if status[0] is not None and self.status is not None:
            self.status.value = status[0]

    def invalidate(self) -> None:
        """Draw the background again at the next frame.

        For a change that :meth:`background_key` does not see.
        """
        self._pixels = None
