"""Headless runs of the notebooks cannot stall on a widget cell.

The hang: under nbclient (``jupyter nbconvert --execute``, every NotebookClient run of the kit)
a cell that draws into an ``ipywidgets.Output`` with ``with output:`` sets the widget's
``msg_id``; nbclient's Output-widget stand-in then answers each captured output with a
``comm_msg`` that it sends to the kernel on the shell socket, while it awaits that same cell's
``execute_reply`` on that socket. jupyter_client sends through a plain-zmq shadow of the
asyncio socket, which drains the socket's edge-triggered wake-up if the reply has just arrived:
nbclient then sleeps until the cell's timeout (forever without one) and carries on without an
error. A race of a few milliseconds: 2 to 6 of 150 widget cells under load.

So the oracles do not wait for the race. In process, with a kernel faked, no demo may enter
``with output:`` or call ``clear_output``: a frame replaces the Output's ``outputs`` in one
update from the kernel (:mod:`labkit.demos.display`). In a real kernel through nbclient, the
student notebooks and the six demos (made, then moved, several times) run with no
client-to-kernel message on the shell socket but the execute and kernel-info requests, no
cell slower than a bound far below the timeout, and every demo's Output model showing a PNG.

The frames themselves are blitted (:class:`labkit.demos.display.FigureWidget`: a kept
background, only what changed drawn on it): each demo's frame after a change must be, pixel for
pixel, matplotlib's own full draw of the same figure, while the background is drawn once.
"""

from __future__ import annotations

import base64
import io
import os
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import ipywidgets
import nbformat
import numpy as np
import pytest
from nbformat.v4 import new_code_cell, new_notebook

import labkit.demos.display as display
from labkit.demos import (
    bresenham_explorer,
    drive_demo,
    mapping_player,
    motion_clouds,
    resampling_wheel_demo,
    tracking_demo,
)
from labkit.grid import GridSpec
from labkit.world import load_log
from labkit.world.make_logs import LOGS_DIR
from solutions import grids_and_bresenham as gb
from solutions import motion_models as mm
from solutions import occupancy_mapping as om
from solutions import particle_filter as pf

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((REPO / "notebooks").glob("[0-9][0-9]_*.ipynb"))
VIEW_MIME = "application/vnd.jupyter.widget-view+json"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# A cell that stalls waits for the whole timeout; a healthy one takes a few seconds at most here.
TIMEOUT = 120
CELL_BOUND_S = 30.0
# What a headless client may send on the shell socket while running cells; an Output-widget
# stand-in syncing captured output back to the kernel sends "comm_msg".
CLIENT_REQUESTS = {"execute_request", "kernel_info_request"}
REPEAT = 3


# ----------------------------------------------------------------------------- in process
def stub_named(name: str) -> Callable[..., Any]:
    """A student's stub: ``name(...)`` raises NotImplementedError."""

    def stub(*args: Any, **kwargs: Any) -> Any:
        raise NotImplementedError

    stub.__name__ = stub.__qualname__ = name
    return stub


def _mapping() -> Any:
    run = load_log(LOGS_DIR / "lab_room_lidar.npz")
    grid = GridSpec.covering(-3.0, -2.0, 6.0, 5.5, resolution=0.1)
    return mapping_player(run, grid, om.integrate_scan, start=5)


def _tracking(step: Callable[..., Any] = pf.particle_filter_step) -> Any:
    fast = load_log(LOGS_DIR / "lab_room_fast.npz")
    return tracking_demo(fast, step, pf.init_particles, pf.estimate_pose, n_particles=100)


# name -> (make the demo, move one control of it)
DEMOS: dict[str, tuple[Callable[[], Any], Callable[[Any], None]]] = {
    "drive_demo": (
        lambda: drive_demo("lab_room", seed=0, laser="lidar360"),
        lambda d: d.drive_short.click(),
    ),
    "bresenham_explorer": (
        lambda: bresenham_explorer(gb.bresenham, gb.grid_traversal, end=(7, 3)),
        lambda d: setattr(d.x1, "value", -6),
    ),
    "mapping_player": (_mapping, lambda d: setattr(d.scan, "value", 25)),
    "motion_clouds": (
        lambda: motion_clouds(mm.sample_motion_velocity, n=200, steps=2),
        lambda d: setattr(d.alpha_sliders[0], "value", 0.5),
    ),
    "resampling_wheel_demo": (
        lambda: resampling_wheel_demo(np.linspace(1.0, 3.0, 12), pf.resampling_wheel),
        lambda d: setattr(d.draw_slider, "value", 3),
    ),
    "tracking_demo": (_tracking, lambda d: setattr(d.time, "value", 5)),
}


def shown_pngs(outputs: Any) -> list[bytes]:
    """The PNG images among the outputs of an Output widget (or its saved state)."""
    return [
        base64.b64decode(o["data"]["image/png"])
        for o in outputs
        if o.get("output_type") == "display_data" and "image/png" in o.get("data", {})
    ]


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


@pytest.mark.parametrize("name", list(DEMOS))
def test_a_frame_replaces_the_outputs_without_capturing(fake_kernel: None, name: str) -> None:
    make, move = DEMOS[name]
    demo = make().demo
    first = shown_pngs(demo.output.outputs)
    assert len(first) == 1 and first[0] == demo.last_png
    assert first[0].startswith(PNG_SIGNATURE)
    move(demo)
    after = shown_pngs(demo.output.outputs)
    assert len(after) == 1 and after[0] == demo.last_png  # replaced, not appended
    assert demo.frames >= 2 and after[0] != first[0]


def test_a_stub_line_is_shown_above_the_frame(fake_kernel: None) -> None:
    wheel = resampling_wheel_demo(np.ones(5), stub_named("resampling_wheel")).demo
    clouds = motion_clouds(stub_named("sample_motion_velocity"), n=20).demo
    track = _tracking(stub_named("particle_filter_step")).demo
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
    "drive_demo": lambda d, i: d.drive_short.click(),
    "bresenham_explorer": lambda d, i: setattr(d.x1, "value", -6 + 2 * i),
    "mapping_player": lambda d, i: setattr(d.scan, "value", 25 + i),
    "motion_clouds": lambda d, i: setattr(d.alpha_sliders[0], "value", 0.06 + 0.005 * i),
    "resampling_wheel_demo": lambda d, i: setattr(d.draw_slider, "value", 3 + i),
    "tracking_demo": lambda d, i: setattr(d.time, "value", 5 + 3 * i),
}


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def full_draw(fig: Any) -> np.ndarray:
    """The figure drawn from scratch, every artist (savefig draws the animated ones too)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return pixels(buf.getvalue())


@pytest.mark.parametrize("name", list(DEMOS))
def test_a_blitted_frame_shows_what_a_full_draw_of_the_figure_shows(name: str) -> None:
    """Oracle: matplotlib's own full draw of the same figure, pixel for pixel."""
    make, _ = DEMOS[name]
    demo = make().demo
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


def test_a_thinned_scan_keeps_every_hit_and_some_of_draw_scans_rays() -> None:
    from matplotlib.figure import Figure

    from labkit.plotting import draw_scan
    from labkit.scan import ScanGeometry

    geometry = ScanGeometry(-0.5, 0.002, 640, 0.45, 4.0)
    ranges = np.random.default_rng(8).uniform(0.3, 5.0, 640)  # some too near, some too far
    pose, ax_all, ax_thin = (1.0, -2.0, 0.4), Figure().add_subplot(), Figure().add_subplot()
    rays, far, hits = draw_scan(pose, ranges, geometry, ax=ax_all, mount_x=0.1)
    thin = display.draw_scan_thinned(pose, ranges, geometry, ax_thin, mount_x=0.1, max_rays=100)
    np.testing.assert_allclose(thin[-1].get_offsets(), hits.get_offsets())
    kept = 0
    for ours, theirs in zip(thin[:2], (rays, far), strict=True):
        segments = {tuple(np.round(seg, 9).ravel()) for seg in theirs.get_segments()}
        assert all(tuple(np.round(seg, 9).ravel()) in segments for seg in ours.get_segments())
        assert ours.get_linestyle() == theirs.get_linestyle()
        np.testing.assert_allclose(ours.get_color(), theirs.get_color())
        kept += len(ours.get_segments())
    assert 90 <= kept <= 100


# ----------------------------------------------------------------------------- real kernel
def run_headless(nb: nbformat.NotebookNode, cwd: Path) -> dict[str, Any]:
    """Run ``nb`` through nbclient as ``nbconvert --execute`` does; what the client sent."""
    from nbclient import NotebookClient

    client = NotebookClient(
        nb,
        timeout=TIMEOUT,
        kernel_name="python3",
        store_widget_state=True,
        resources={"metadata": {"path": str(cwd)}},
    )
    sent: Counter[str] = Counter()
    seconds: dict[int, float] = {}
    with client.setup_kernel(env={**os.environ, "MPLBACKEND": "Agg"}):
        channel = client.kc.shell_channel
        send = channel.send

        def recording_send(msg: dict[str, Any]) -> None:
            sent[msg["msg_type"]] += 1
            send(msg)

        channel.send = recording_send
        for index, cell in enumerate(nb.cells):
            if cell.cell_type != "code":
                continue
            t0 = time.perf_counter()
            client.execute_cell(cell, index)
            seconds[index] = time.perf_counter() - t0
    return {"sent": sent, "seconds": seconds, "state": client.widget_state}


def check_headless_run(nb: nbformat.NotebookNode, run: dict[str, Any]) -> int:
    """The run's oracles; the number of widget views checked."""
    assert set(run["sent"]) <= CLIENT_REQUESTS, (
        f"the client sent {dict(run['sent'])} on the shell socket while running cells"
    )
    slow = {i: round(s, 1) for i, s in run["seconds"].items() if s > CELL_BOUND_S}
    assert not slow, f"cells slower than {CELL_BOUND_S} s (timeout {TIMEOUT} s): {slow}"
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert [o for o in outputs if o.output_type == "error"] == []
    views = [
        o["data"][VIEW_MIME]["model_id"]
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if VIEW_MIME in o.get("data", {})
    ]
    state = run["state"]
    for view in views:
        outs = [
            s for s in subtree(state, view) if s.get("_model_name") == "OutputModel"
        ]  # every demo has one Output, its last output the frame
        assert len(outs) == 1
        assert shown_pngs(outs[0]["outputs"][-1:]), outs[0]["outputs"]
    return len(views)


def subtree(state: dict[str, dict[str, Any]], model_id: str) -> list[dict[str, Any]]:
    found = []
    for ref in state[model_id].get("children", []):
        child = ref.removeprefix("IPY_MODEL_")
        found.append(state[child])
        found += subtree(state, child)
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_student_notebook_runs_headless_without_stalling(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    run = run_headless(nb, path.parent)
    check_headless_run(nb, run)


SETUP = """\
import numpy as np
from labkit.demos import (
    bresenham_explorer, drive_demo, mapping_player, motion_clouds, resampling_wheel_demo,
    tracking_demo,
)
from labkit.grid import GridSpec
from labkit.world import load_log
from labkit.world.make_logs import LOGS_DIR
from solutions import grids_and_bresenham as gb
from solutions import motion_models as mm
from solutions import occupancy_mapping as om
from solutions import particle_filter as pf
run = load_log(LOGS_DIR / "lab_room_lidar.npz")
grid = GridSpec.covering(-3.0, -2.0, 6.0, 5.5, resolution=0.1)
fast = load_log(LOGS_DIR / "lab_room_fast.npz")
"""
MAKE = {
    "drive": 'drive_demo("lab_room", seed=0, laser="lidar360")',
    "bres": "bresenham_explorer(gb.bresenham, gb.grid_traversal, end=(7, 3))",
    "player": "mapping_player(run, grid, om.integrate_scan, start=5)",
    "clouds": "motion_clouds(mm.sample_motion_velocity, n=200, steps=2)",
    "wheel": "resampling_wheel_demo(np.linspace(1.0, 3.0, 12), pf.resampling_wheel)",
    "track": "tracking_demo(fast, pf.particle_filter_step, pf.init_particles, "
    "pf.estimate_pose, n_particles=100)",
}
MOVE = {
    "drive": "drive.demo.drive_short.click()",
    "bres": "bres.demo.x1.value = -6",
    "player": "player.demo.scan.value = 25",
    "clouds": "clouds.demo.alpha_sliders[0].value = 0.5",
    "wheel": "wheel.demo.draw_slider.value = 3",
    "track": "track.demo.time.value = 5",
}


def test_six_demos_made_and_moved_repeatedly_run_headless_without_stalling() -> None:
    cells = [new_code_cell(SETUP)]
    for _ in range(REPEAT):
        for name, make in MAKE.items():
            cells.append(new_code_cell(f"{name} = {make}\n{name}"))
            cells.append(new_code_cell(MOVE[name]))
    nb = new_notebook(cells=cells)
    run = run_headless(nb, REPO)
    assert check_headless_run(nb, run) == REPEAT * len(MAKE)
