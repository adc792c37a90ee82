"""Tests of labkit.demos.display: how a demo's frame reaches the screen, and how it is drawn.

A frame must not stall a headless run of a notebook (``test_headless_widgets.py`` tells the
hang and runs the demos in a real kernel): in process, with a kernel faked, no demo may enter
``with output:`` or call ``clear_output``; a frame replaces the Output's ``outputs`` in one
update from the kernel, with what it printed above its image.

The frames themselves are blitted (:class:`labkit.demos.display.FigureWidget`: a kept
background, only what changed drawn on it): each demo's frame after a change must be, pixel for
pixel, matplotlib's own full draw of the same figure, while the background is drawn once. The
six demos are made as :data:`benchmarks._jupyterlab.SMALL_DEMOS` makes them and moved by its
``MOVES``, as in the notebooks of the kernel and browser tests.
"""

from __future__ import annotations

import functools
import io
from collections.abc import Callable
from typing import Any, ClassVar

import ipywidgets
import numpy as np
import pytest

import labkit.demos.display as display
from benchmarks import _jupyterlab as cells
from labkit.demos import motion_clouds, resampling_wheel_demo, tracking_demo
from labkit.world import load_log
from labkit.world.make_logs import LOGS_DIR
from solutions import particle_filter as pf

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
DEMOS = list(cells.SMALL_DEMOS)
shown_pngs = cells.png_images


@functools.cache
def setup_namespace() -> dict[str, Any]:
    """The names the notebooks' first cell defines (the runs loaded once)."""
    namespace: dict[str, Any] = {}
    exec(cells.SETUP, namespace)
    return namespace


def make(name: str) -> Any:
    """The small demo ``name``'s widget object (``box.demo``), made as its notebook cell does."""
    return eval(cells.SMALL_DEMOS[name], setup_namespace()).demo


def move(name: str, demo: Any) -> None:
    """The move ``cells.MOVES[name]`` made on ``demo``."""
    exec(cells.MOVES[name], {"demo": demo})


def stub_named(name: str) -> Callable[..., Any]:
    """A student's stub: ``name(...)`` raises NotImplementedError."""

    def stub(*args: Any, **kwargs: Any) -> Any:
        raise NotImplementedError

    stub.__name__ = stub.__qualname__ = name
    return stub


def stub_tracking(step: Callable[..., Any]) -> Any:
    """The small tracking demo with ``step`` for ``particle_filter_step``."""
    fast = load_log(LOGS_DIR / "lab_room_fast.npz")
    return tracking_demo(fast, step, pf.init_particles, pf.estimate_pose, n_particles=100)


@pytest.fixture
def fake_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """The demos believe a frontend is there; capturing output into a widget is refused."""

    def refused(*args: Any, **kwargs: Any) -> None:
        raise AssertionError(
            "a demo captured output into its Output widget (with output: / clear_output): "
            "a headless frontend answers that on the shell socket, which can stall the cell"
        )

    monkeypatch.setattr(display, "in_kernel", lambda: True)
    monkeypatch.setattr(ipywidgets.Output, "__enter__", refused)
    monkeypatch.setattr(ipywidgets.Output, "clear_output", refused)


@pytest.mark.parametrize("name", DEMOS)
def test_a_frame_replaces_the_outputs_without_capturing(fake_kernel: None, name: str) -> None:
    demo = make(name)
    first = shown_pngs(demo.output.outputs)
    assert len(first) == 1 and first[0] == demo.last_png
    assert first[0].startswith(PNG_SIGNATURE)
    move(name, demo)
    after = shown_pngs(demo.output.outputs)
    assert len(after) == 1 and after[0] == demo.last_png  # replaced, not appended
    assert demo.frames >= 2 and after[0] != first[0]


def test_a_stub_line_is_shown_above_the_frame(fake_kernel: None) -> None:
    wheel = resampling_wheel_demo(np.ones(5), stub_named("resampling_wheel")).demo
    clouds = motion_clouds(stub_named("sample_motion_velocity"), n=20).demo
    track = stub_tracking(stub_named("particle_filter_step")).demo
    for demo, name in (
        (wheel, "resampling_wheel"),
        (clouds, "sample_motion_velocity"),
        (track, "particle_filter_step"),
    ):
        kinds = [(o["output_type"], o.get("name")) for o in demo.output.outputs]
        assert kinds == [("stream", "stdout"), ("display_data", None)], demo.output.outputs
        assert f"{name} is not implemented yet" in demo.output.outputs[0]["text"]


def test_an_error_while_drawing_is_shown_and_raised(fake_kernel: None) -> None:
    output = ipywidgets.Output()

    def render() -> bytes:
        print("drawing")
        raise ZeroDivisionError("boom")

    with pytest.raises(ZeroDivisionError):
        display.show_frame(output, render)
    assert [o["output_type"] for o in output.outputs] == ["stream", "error"]
    assert output.outputs[0]["text"] == "drawing\n"
    assert output.outputs[1]["ename"] == "ZeroDivisionError"


def test_without_a_kernel_nothing_is_shown_and_lines_are_printed(capsys) -> None:
    output = ipywidgets.Output()
    display.show_png(output, b"png")
    assert display.show_frame(output, lambda: print("line") or b"png") == b"png"
    assert output.outputs == () and capsys.readouterr().out == "line\n"


# ----------------------------------------------------------------------------- blitted frames
# name -> the i-th change of one control (a different value each time)
CHANGES: dict[str, Callable[[Any, int], None]] = {
    "drive": lambda d, i: d.drive_short.click(),
    "bresenham_explorer": lambda d, i: setattr(d.x1, "value", -6 + 2 * i),
    "mapping_player": lambda d, i: setattr(d.scan, "value", 25 + i),
    "motion_clouds": lambda d, i: setattr(d.alpha_sliders[0], "value", 0.06 + 0.005 * i),
    "resampling_wheel": lambda d, i: setattr(d.draw_slider, "value", 3 + i),
    "tracking": lambda d, i: setattr(d.time, "value", 5 + 3 * i),
    "global_localization": lambda d, i: setattr(d.time, "value", 5 + 3 * i),
}


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def full_draw(fig: Any) -> np.ndarray:
    """The figure drawn from scratch, every artist (savefig draws the animated ones too)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return pixels(buf.getvalue())


@pytest.mark.parametrize("name", DEMOS)
def test_a_blitted_frame_shows_what_a_full_draw_of_the_figure_shows(name: str) -> None:
    """Oracle: matplotlib's own full draw of the same figure, pixel for pixel."""
    demo = make(name)
    for i in range(4):
        CHANGES[name](demo, i)
        shown, full = pixels(demo.last_png), full_draw(demo.figure)
        assert shown.shape == full.shape
        assert np.any(shown != full, axis=2).mean() < 1e-3, f"frame {demo.frames} of {name}"
    assert demo.frames == 5 and demo.backgrounds == 1  # each change drew on the kept background


class Dots(display.FigureWidget):
    """A toy demo: dots at ``xs`` (autoscaled), a title, a background that depends on ``key``."""

    def __init__(self) -> None:
        super().__init__(figsize=(3, 2), dpi=60)
        self.xs, self.key, self.title = [0.0, 1.0], 0, "dots"
        self.redraw()

    def draw_background(self) -> None:
        self.figure.add_subplot().set_ylabel(f"key {self.key}")

    def background_key(self) -> int:
        return self.key

    def draw_frame(self) -> str:
        ax = self.figure.axes[0]
        ax.plot(self.xs, [0.5] * len(self.xs), "o")
        ax.set_title(self.title)
        return f"{len(self.xs)} dots"


def test_the_background_is_drawn_again_only_for_a_new_key_or_new_limits() -> None:
    dots = Dots()
    assert (dots.frames, dots.backgrounds, dots.status.value) == (1, 1, "2 dots")
    dots.xs = [0.2, 0.8]  # inside the autoscaled view: blitted
    dots.redraw()
    assert dots.backgrounds == 1 and len(dots.figure.axes[0].lines) == 1
    dots.xs = [0.0, 5.0]  # the view grows: the ticks must follow
    dots.redraw()
    assert dots.backgrounds == 2 and dots.figure.axes[0].get_xlim()[1] > 5.0
    dots.key = 1
    dots.redraw()
    assert dots.backgrounds == 3 and dots.figure.axes[0].get_ylabel() == "key 1"
    dots.invalidate()
    dots.redraw()
    assert dots.backgrounds == 4
    np.testing.assert_array_equal(pixels(dots.last_png), full_draw(dots.figure))


def test_an_unchanged_title_is_restored_not_drawn_again(monkeypatch: pytest.MonkeyPatch) -> None:
    import matplotlib.text

    dots = Dots()
    drawn: list[str] = []
    draw = matplotlib.text.Text.draw

    def counting(self: Any, renderer: Any) -> None:
        if self is dots.figure.axes[0].title:
            drawn.append(self.get_text())
        draw(self, renderer)

    monkeypatch.setattr(matplotlib.text.Text, "draw", counting)
    for xs in ([0.1, 0.9], [0.3, 0.7]):
        dots.xs = xs
        dots.redraw()
        np.testing.assert_array_equal(pixels(dots.last_png), full_draw(dots.figure))
    drawn.clear()
    dots.xs = [0.4]
    dots.redraw()  # same title: its pixels come back, the text is not laid out again
    assert drawn == []
    dots.title = "fewer dots"
    dots.redraw()
    assert drawn == ["fewer dots"]
    np.testing.assert_array_equal(pixels(dots.last_png), full_draw(dots.figure))


def test_a_frame_may_not_add_axes() -> None:
    class Greedy(Dots):
        def draw_frame(self) -> str:
            self.figure.add_subplot(212)
            return "more axes"

    with pytest.raises(RuntimeError, match="must not add or remove axes"):
        Greedy()


def test_rgba_png_is_the_pixels_without_alpha() -> None:
    rgba = np.random.default_rng(3).integers(0, 256, (37, 53, 4), dtype=np.uint8)
    png = display.rgba_png(rgba)
    assert png.startswith(PNG_SIGNATURE)
    np.testing.assert_array_equal(pixels(png), rgba[:, :, :3])


class Line:
    """A toy model: a line it draws on any axes, with limits it refuses to make empty."""

    def __init__(self) -> None:
        self.width, self.static_calls = 2.0, 0

    def set_width(self, width: float) -> None:
        if width <= 0:
            raise ValueError(f"width must be > 0, found {width}")
        self.width = width

    def draw_static(self, ax: Any) -> None:
        self.static_calls += 1
        ax.set(xlim=(0, 10), ylim=(0, 1), xlabel="x [m]")

    def draw_state(self, ax: Any) -> None:
        ax.plot([0, self.width], [0.5, 0.5])


class LineWidget(display.FigureWidget):
    """The widget of a :class:`Line`: the default background, on axes placed by margins."""

    margins: ClassVar[dict[str, float]] = {"left": 0.2, "right": 0.9, "bottom": 0.25, "top": 0.8}

    def __init__(self, line: Line, *, status: bool = True) -> None:
        super().__init__(figsize=(3, 2), dpi=60, status=status, model=line)
        self.layout()
        self.redraw()

    def draw_frame(self) -> str:
        self.model.draw_state(self.figure.axes[0])
        return f"width {self.model.width}"


def test_the_default_background_is_the_models_static_part_on_axes_placed_by_the_margins() -> None:
    line = Line()
    demo = LineWidget(line)
    (ax,) = demo.figure.axes
    assert line.static_calls == 1 and ax.get_xlabel() == "x [m]" and ax.get_xlim() == (0, 10)
    x0, y0, x1, y1 = ax.get_position().extents  # figure fractions, as subplots_adjust has them
    assert (x0, y0, x1, y1) == pytest.approx((0.2, 0.25, 0.9, 0.8))
    np.testing.assert_array_equal(pixels(demo.last_png), full_draw(demo.figure))
    assert display.FigureWidget(figsize=(2, 2)).figure.axes == []  # no model: nothing drawn


def test_apply_redraws_after_a_change_and_shows_a_refused_one_on_the_status_line() -> None:
    demo = LineWidget(Line())
    demo.apply(lambda: demo.model.set_width(5.0))
    assert demo.frames == 2 and demo.status.value == "width 5.0"
    demo.apply(lambda: demo.model.set_width(-1.0))
    assert demo.frames == 2 and demo.status.value == "error: width must be > 0, found -1.0"
    assert demo.model.width == 5.0
    silent = LineWidget(Line(), status=False)  # no status line to show it on: it propagates
    with pytest.raises(ValueError, match="width must be > 0"):
        silent.apply(lambda: silent.model.set_width(0.0))


def test_boxed_is_the_widget_with_the_demo_attached() -> None:
    demo = LineWidget(Line())
    box = demo.boxed()
    assert isinstance(box, ipywidgets.VBox) and box is demo.widget and box.demo is demo
    assert list(box.children) == [demo.status, demo.output]
