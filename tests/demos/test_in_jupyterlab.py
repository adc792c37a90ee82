"""The six demos run as widgets: in a real Jupyter kernel, and in JupyterLab in a browser.

Two layers, each the way a student meets the demos:

1. **Kernel** (always runs). A small notebook makes each demo with the reference functions on
   small inputs (one cell each), then moves one control of each from a later cell, as a student
   dragging a slider would (the cells of :mod:`benchmarks._jupyterlab`: ``SETUP``,
   ``demo_cell``, ``move_cell``). It runs through nbclient with a real ipykernel and
   ``store_widget_state=True``: nbclient plays the frontend's part (it keeps every widget model's
   state from the comm messages and captures what an ``ipywidgets.Output`` shows into that
   model's ``outputs``, as JupyterLab's widget manager does). The oracles are the frontend's
   view of the protocol, nothing the demos compute: each cell's result is a
   ``application/vnd.jupyter.widget-view+json`` view of a ``VBoxModel``; the widget tree below
   it holds the controls the demo documents (its ``Attributes`` section); the Output model
   shows exactly one PNG image, a different one after the control moved, and the moved
   control's model holds the new value.
2. **Browser** (skips with the reason when Chromium or Playwright is missing; must run when
   ``LABKIT_REQUIRE_BROWSER=1``, as in CI once ``.ci/run`` installed Chromium). JupyterLab is
   started on a free port with a token in a temporary folder holding a generated notebook of
   three demos, opened in headless Chromium (Debian's ``/usr/bin/chromium`` through
   Playwright's Python API; no ``playwright install``), all cells are run with JupyterLab's own
   command, the widget DOM is waited for (``.jupyter-widgets``, ``.widget-slider``, an
   ``<img>`` in each Output area), then a slider is moved with the keyboard and the image's
   ``src`` must change. The time from key press to new image is printed, not asserted (it is
   ``make bench``'s ``demos.redraw_ms``, measured for all six demos by
   ``benchmarks/bench_demos.py`` with the same machinery, :mod:`benchmarks._jupyterlab`).
   Notebook 05's global-localization demo gets a notebook of its own: its scan slider moved by
   key, its kidnap button and a toggle clicked, each a new image, and its status line saying
   what the kidnap did (``-k global`` runs it with the kernel layer's tests of that demo).
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import struct
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import nbformat
import pytest
from nbformat.v4 import new_code_cell

from benchmarks import _jupyterlab as browser

REPO = Path(__file__).resolve().parents[2]
VIEW_MIME = "application/vnd.jupyter.widget-view+json"
STATE_MIME = "application/vnd.jupyter.widget-state+json"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@dataclass(frozen=True)
class Demo:
    """One demo of the notebook: which controls it documents, what is moved.

    The demo is made by ``browser.demo_cell(name)`` and moved by ``browser.move_cell(name)``.
    ``controls`` counts the widget models of the demo's tree by model name, from the
    ``Attributes`` section of its widget class and of ``FigureWidget`` (the layout boxes are not
    counted). The control moved is the one of ``moved_model`` whose ``description`` is
    ``moved_description``; it must end with ``moved_value``.
    """

    controls: dict[str, int]
    moved_model: str
    moved_description: str
    moved_value: float


DEMOS: dict[str, Demo] = {
    "drive": Demo(
        controls={
            "FloatSliderModel": 2,
            "ButtonModel": 3,
            "CheckboxModel": 1,
            "LabelModel": 1,
            "OutputModel": 1,
        },
        moved_model="FloatSliderModel",
        moved_description="v [m/s]",
        moved_value=0.5,
    ),
    "bresenham_explorer": Demo(
        controls={"IntSliderModel": 4, "CheckboxModel": 1, "LabelModel": 1, "OutputModel": 1},
        moved_model="IntSliderModel",
        moved_description="x1",
        moved_value=-6,
    ),
    "mapping_player": Demo(
        controls={
            "PlayModel": 1,
            "IntSliderModel": 2,
            "FloatSliderModel": 3,
            "CheckboxModel": 1,
            "LabelModel": 1,
            "OutputModel": 1,
        },
        moved_model="IntSliderModel",
        moved_description="scan",
        moved_value=25,
    ),
    "motion_clouds": Demo(
        controls={"FloatSliderModel": 9, "IntSliderModel": 2, "OutputModel": 1},
        moved_model="FloatSliderModel",
        moved_description="α1",
        moved_value=0.5,
    ),
    "resampling_wheel": Demo(
        controls={
            "PlayModel": 1,
            "IntSliderModel": 1,
            "ButtonModel": 1,
            "DropdownModel": 1,
            "OutputModel": 1,
        },
        moved_model="IntSliderModel",
        moved_description="draws",
        moved_value=3,
    ),
    "tracking": Demo(
        controls={
            "IntSliderModel": 2,
            "FloatSliderModel": 3,
            "PlayModel": 1,
            "LabelModel": 1,
            "OutputModel": 1,
        },
        moved_model="IntSliderModel",
        moved_description="reading",
        moved_value=5,
    ),
    "global_localization": Demo(
        controls={
            "IntSliderModel": 2,
            "PlayModel": 1,
            "ToggleButtonsModel": 3,
            "ButtonModel": 1,
            "LabelModel": 1,
            "OutputModel": 1,
        },
        moved_model="IntSliderModel",
        moved_description="scan",
        moved_value=20,
    ),
}

# The kernel's own record of the last frame of each demo, to check that what reached the
# frontend is byte for byte what the demo drew (read after everything else ran).
FINGERPRINTS = f"""\
import hashlib, json
print(json.dumps({{name: hashlib.sha256(globals()[name + "_box"].demo.last_png).hexdigest()
                  for name in {list(DEMOS)!r}}}))
"""


# ----------------------------------------------------------------------------- helpers
def children_tree(state: dict[str, dict[str, Any]], model_id: str) -> dict[str, dict[str, Any]]:
    """Every model below ``model_id`` through ``children`` references, by model id.

    ``state`` maps model ids to ``{"model_name": ..., "state": {...}}`` as in the saved
    widget state (``@jupyter-widgets/schema``); a reference is ``"IPY_MODEL_<id>"``.
    """
    found: dict[str, dict[str, Any]] = {}
    for ref in state[model_id]["state"].get("children", []):
        child = ref.removeprefix("IPY_MODEL_")
        assert child in state, f"{model_id} refers to {child}, which has no saved state"
        found[child] = state[child]
        found.update(children_tree(state, child))
    return found


def png_size(png: bytes) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk (the first chunk, by the PNG standard)."""
    assert png[:8] == PNG_SIGNATURE, f"not a PNG: starts with {png[:8]!r}"
    assert png[12:16] == b"IHDR", "a PNG's first chunk must be IHDR"
    return struct.unpack(">II", png[16:24])


def view_model_id(cell: Any) -> str:
    """The model id of the widget view a cell displayed (its only widget view)."""
    views = [out["data"][VIEW_MIME] for out in cell.outputs if VIEW_MIME in out.get("data", {})]
    assert len(views) == 1, f"expected one widget view, found outputs {cell.outputs!r}"[:500]
    return views[0]["model_id"]


def build_kernel_notebook() -> nbformat.NotebookNode:
    """Setup, one cell per demo, one cell per change, the fingerprints."""
    return browser.notebook_of(
        [
            browser.SETUP,
            *(new_code_cell(browser.demo_cell(n), metadata={"demo": n}) for n in DEMOS),
            *(new_code_cell(browser.move_cell(n), metadata={"change": n}) for n in DEMOS),
            new_code_cell(FINGERPRINTS, metadata={"fingerprints": True}),
        ]
    )


@dataclass
class KernelRun:
    """The executed notebook, the widget state after each demo's cell, and timings."""

    nb: nbformat.NotebookNode
    state: dict[str, dict[str, Any]]  # the saved widget state (notebook metadata)
    before: dict[str, dict[str, dict[str, Any]]]  # demo -> live widget state after its cell
    fingerprints: dict[str, str]
    seconds: float


# ----------------------------------------------------------------------------- layer 1: kernel
@pytest.fixture(scope="module")
def kernel_run() -> KernelRun:
    from nbclient import NotebookClient

    nb = build_kernel_notebook()
    client = NotebookClient(
        nb,
        timeout=120,
        kernel_name="python3",
        store_widget_state=True,
        resources={"metadata": {"path": str(REPO)}},
    )
    before: dict[str, dict[str, dict[str, Any]]] = {}
    t0 = time.perf_counter()
    with client.setup_kernel(env={**os.environ, "MPLBACKEND": "Agg"}):
        for index, cell in enumerate(nb.cells):
            client.execute_cell(cell, index)
            if "demo" in cell.metadata:
                # the state a frontend holds right after the demo appeared
                before[cell.metadata["demo"]] = copy.deepcopy(client.widget_state)
        client.set_widgets_metadata()
    seconds = time.perf_counter() - t0
    state = nb.metadata["widgets"][STATE_MIME]["state"]
    printed = "".join(o.get("text", "") for o in nb.cells[-1].outputs if o.output_type == "stream")
    return KernelRun(nb, state, before, json.loads(printed), seconds)


def demo_cell(run: KernelRun, name: str) -> Any:
    return next(c for c in run.nb.cells if c.metadata.get("demo") == name)


def output_model(state: dict[str, dict[str, Any]], view_id: str) -> tuple[str, dict[str, Any]]:
    """The one OutputModel below ``view_id``: ``(model id, its state)``."""
    tree = children_tree(state, view_id)
    outs = [i for i, m in tree.items() if m["model_name"] == "OutputModel"]
    assert len(outs) == 1, f"expected one OutputModel in the demo, found {len(outs)}"
    return outs[0], state[outs[0]]["state"]


def test_no_cell_raised(kernel_run: KernelRun, capsys) -> None:
    with capsys.disabled():  # a figure, not asserted: the machine is shared
        print(f"\nnbclient + ipykernel: the six demos' notebook ran in {kernel_run.seconds:.1f} s")
    errors = [o for c in kernel_run.nb.cells for o in c.outputs if o.output_type == "error"]
    assert errors == []
    # the Output areas hold images only: no "not implemented" line, no traceback text
    for view_id in (view_model_id(demo_cell(kernel_run, n)) for n in DEMOS):
        _, out = output_model(kernel_run.state, view_id)
        assert [o["output_type"] for o in out["outputs"]] == ["display_data"], out["outputs"]


@pytest.mark.parametrize("name", list(DEMOS))
def test_demo_cell_displays_a_widget_view(kernel_run: KernelRun, name: str) -> None:
    cell = demo_cell(kernel_run, name)
    results = [o for o in cell.outputs if o.output_type == "execute_result"]
    assert len(results) == 1 and VIEW_MIME in results[0]["data"], cell.outputs
    view = results[0]["data"][VIEW_MIME]
    assert view["version_major"] == 2
    assert kernel_run.state[view["model_id"]]["model_name"] == "VBoxModel"
    assert kernel_run.state[view["model_id"]]["model_module"] == "@jupyter-widgets/controls"


@pytest.mark.parametrize("name", list(DEMOS))
def test_saved_widget_state_holds_the_demos_controls(kernel_run: KernelRun, name: str) -> None:
    view_id = view_model_id(demo_cell(kernel_run, name))
    tree = children_tree(kernel_run.state, view_id)
    counts = Counter(m["model_name"] for m in tree.values())
    layout = {"VBoxModel", "HBoxModel"}
    assert {k: v for k, v in counts.items() if k not in layout} == DEMOS[name].controls
    for m in tree.values():  # every control names the frontend code that draws it
        assert m["model_module"] in ("@jupyter-widgets/controls", "@jupyter-widgets/output")


@pytest.mark.parametrize("name", list(DEMOS))
def test_moving_a_control_puts_a_fresh_png_in_the_output(kernel_run: KernelRun, name: str) -> None:
    demo = DEMOS[name]
    view_id = view_model_id(demo_cell(kernel_run, name))
    out_id, out_after = output_model(kernel_run.state, view_id)
    before = browser.png_images(kernel_run.before[name][out_id]["outputs"])
    after = browser.png_images(out_after["outputs"])
    # one image at a time: a redraw replaces the frame (clear_output), it does not append
    assert len(before) == 1 and len(after) == 1
    for png in (before[0], after[0]):
        width, height = png_size(png)
        assert width >= 200 and height >= 200
    assert after[0] != before[0], "the frame did not change after the control moved"
    # the moved control's model holds the new value, as a frontend would show it
    tree = children_tree(kernel_run.state, view_id)
    moved = [
        m["state"]
        for m in tree.values()
        if m["model_name"] == demo.moved_model
        and m["state"].get("description") == demo.moved_description
    ]
    assert len(moved) == 1 and moved[0]["value"] == pytest.approx(demo.moved_value)
    # what reached the frontend is byte for byte the frame the demo drew last
    assert hashlib.sha256(after[0]).hexdigest() == kernel_run.fingerprints[name]


# ----------------------------------------------------------------------------- layer 2: browser
BROWSER_DEMOS = ("bresenham_explorer", "motion_clouds", "resampling_wheel")
REQUIRE_BROWSER = os.environ.get("LABKIT_REQUIRE_BROWSER") == "1"


def skip_or_fail(reason: str) -> NoReturn:
    """Skip the browser layer, or fail it when ``LABKIT_REQUIRE_BROWSER=1`` (CI with Chromium)."""
    if REQUIRE_BROWSER:
        pytest.fail(f"LABKIT_REQUIRE_BROWSER=1 but {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def chromium() -> str:
    """The Chromium to drive, once Playwright and JupyterLab are known to be there."""
    reason = browser.missing()
    if reason is not None:
        skip_or_fail(reason)
    executable = browser.chromium_path()
    assert executable is not None
    return executable


def build_browser_notebook() -> nbformat.NotebookNode:
    return browser.notebook_of([browser.SETUP, *(browser.demo_cell(n) for n in BROWSER_DEMOS)])


@pytest.fixture(scope="module")
def lab(chromium: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[browser.Lab]:
    """JupyterLab on a free port with a token, serving a folder with one generated notebook."""
    try:
        with browser.jupyterlab(build_browser_notebook(), tmp_path_factory.mktemp("lab")) as lab:
            yield lab
    except browser.LabError as exc:
        pytest.fail(str(exc))


def check_widget_dom(page: Any) -> None:
    """Each demo cell shows a rendered widget box with its sliders and one image."""
    cells = page.locator(".jp-CodeCell")
    assert cells.count() == 1 + len(BROWSER_DEMOS)
    assert page.locator(".jupyter-widgets").count() > 3 * len(BROWSER_DEMOS)
    for i, name in enumerate(BROWSER_DEMOS, start=1):
        out = cells.nth(i).locator(".jp-OutputArea-output")
        # the cell's result is a rendered widget box, not the text repr of one
        assert out.locator(":scope > .jupyter-widgets.widget-vbox").count() == 1, name
        assert "VBox(" not in cells.nth(i).inner_text(), name
        documented = DEMOS[name].controls
        n_sliders = documented.get("IntSliderModel", 0) + documented.get("FloatSliderModel", 0)
        assert cells.nth(i).locator(".widget-slider").count() == n_sliders, name
        assert cells.nth(i).locator(".widget-output img").count() == 1, name


def test_widgets_run_in_jupyterlab_in_chromium(chromium: str, lab: browser.Lab, capsys) -> None:
    from playwright.sync_api import Error as PlaywrightError
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        try:
            chrome = browser.launch_chromium(pw, chromium)
        except PlaywrightError as exc:
            skip_or_fail(f"Playwright could not start {chromium}: {str(exc).splitlines()[0]}")
        try:
            page = chrome.new_page(viewport={"width": 1400, "height": 1000})
            page.set_default_timeout(browser.WAIT_MS)
            t0 = time.perf_counter()
            try:
                browser.open_and_run_all(page, lab.url, list(range(1, len(BROWSER_DEMOS) + 1)))
            except PlaywrightError as exc:
                shot = lab.log.parent / "failed.png"
                page.screenshot(path=str(shot))
                pytest.fail(f"{exc}\nscreenshot: {shot}\nserver log:\n{lab.log_tail()}")
            first_frames = time.perf_counter() - t0
            check_widget_dom(page)

            # an IntSlider moved with the keyboard (continuous updates): a new frame each step
            bres = 1 + BROWSER_DEMOS.index("bresenham_explorer")
            x1 = browser.slider_in(page, bres, "x1")
            assert x1.locator(".widget-readout").inner_text().strip() == "7"
            int_steps = []
            for expected in ("6", "5", "4"):
                handle = x1.locator(".noUi-handle")
                int_steps.append(browser.press_and_time(page, bres, handle, "ArrowLeft"))
                assert x1.locator(".widget-readout").inner_text().strip() == expected
            # a FloatSlider with continuous_update=False: the key press is a finished change
            clouds = 1 + BROWSER_DEMOS.index("motion_clouds")
            a1 = browser.slider_in(page, clouds, "α1")
            handle = a1.locator(".noUi-handle")
            float_step = browser.press_and_time(page, clouds, handle, "ArrowRight")
            assert a1.locator(".widget-readout").inner_text().strip() == "0.055"
            # a button clicked with the mouse
            wheel = 1 + BROWSER_DEMOS.index("resampling_wheel")
            button = (
                page.locator(".jp-CodeCell").nth(wheel).get_by_role("button", name="spin again")
            )
            click = browser.click_and_time(page, wheel, button)
        finally:
            chrome.close()
    for change in (*int_steps, float_step, click):  # the page saw the input, then the image
        assert 0 < change.seconds <= change.roundtrip + 0.05

    def ms(change: browser.Change) -> str:
        return f"{1e3 * change.seconds:.0f}"

    with capsys.disabled():
        print(
            f"\nJupyterLab + Chromium: page open to first frames {first_frames:.1f} s; "
            "change -> new image (in the page): x1 slider "
            + ", ".join(map(ms, int_steps))
            + f" ms; α1 slider {ms(float_step)} ms; button {ms(click)} ms"
        )


# ----------------------------------------------------------------------------- layer 2: notebook 05
@pytest.fixture(scope="module")
def global_lab(chromium: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[browser.Lab]:
    """JupyterLab serving a notebook of the global-localization demo alone (cell 1)."""
    nb = browser.notebook_of([browser.SETUP, browser.demo_cell("global_localization")])
    try:
        with browser.jupyterlab(nb, tmp_path_factory.mktemp("global-lab")) as lab:
            yield lab
    except browser.LabError as exc:
        pytest.fail(str(exc))


def test_global_localization_runs_in_jupyterlab_in_chromium(
    chromium: str, global_lab: browser.Lab, capsys
) -> None:
    """The scan slider by key, the kidnap button and a toggle by mouse: each a new frame.

    The status line must then say what the kidnap did (the filter is not told), and after the
    toggle restarted the filter that the played run is still the kidnapped one; the scan
    readout moves on to the scan after the carry.
    """
    from playwright.sync_api import Error as PlaywrightError
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        try:
            chrome = browser.launch_chromium(pw, chromium)
        except PlaywrightError as exc:
            skip_or_fail(f"Playwright could not start {chromium}: {str(exc).splitlines()[0]}")
        try:
            page = chrome.new_page(viewport={"width": 1400, "height": 1000})
            page.set_default_timeout(browser.WAIT_MS)
            try:
                browser.open_and_run_all(page, global_lab.url, [1])
            except PlaywrightError as exc:
                shot = global_lab.log.parent / "failed.png"
                page.screenshot(path=str(shot))
                pytest.fail(f"{exc}\nscreenshot: {shot}\nserver log:\n{global_lab.log_tail()}")
            cell = page.locator(".jp-CodeCell").nth(1)
            out = cell.locator(".jp-OutputArea-output")
            assert out.locator(":scope > .jupyter-widgets.widget-vbox").count() == 1
            assert cell.locator(".widget-slider").count() == 2  # scan, particles
            assert cell.locator(".widget-toggle-buttons").count() == 3
            assert cell.locator(".widget-output img").count() == 1
            browser.wait_until_idle(page)
            scan = browser.slider_in(page, 1, "scan")
            readout = scan.locator(".widget-readout")
            assert readout.inner_text().strip() == "0"
            steps = []
            for expected in ("1", "2"):
                handle = scan.locator(".noUi-handle")
                steps.append(browser.press_and_time(page, 1, handle, "ArrowRight"))
                assert readout.inner_text().strip() == expected
            browser.wait_until_idle(page)
            kidnap = browser.click_and_time(page, 1, cell.get_by_role("button", name="kidnap"))
            cell.locator(".widget-label", has_text="the filter is not told").wait_for()
            assert readout.inner_text().strip() == "3"  # the scan after the carry
            browser.wait_until_idle(page)
            toggle = cell.get_by_role("button", name="known start")  # a new picture, unlike
            restart = browser.click_and_time(page, 1, toggle)  # augmented MCL's at scan 3
            label = cell.locator(".widget-label", has_text="error")
            label.wait_for()
            assert "kidnapped after t = 0.2 s" in label.inner_text()  # the restart kept it
            assert "not implemented" not in cell.inner_text()
            shot = global_lab.log.parent / "global_localization.png"
            page.screenshot(path=str(shot))
        finally:
            chrome.close()
    for change in (*steps, kidnap, restart):
        assert 0 < change.seconds <= change.roundtrip + 0.05

    def ms(change: browser.Change) -> str:
        return f"{1e3 * change.seconds:.0f}"

    with capsys.disabled():
        print(
            "\nJupyterLab + Chromium, global localization: change -> new image (in the page): "
            f"scan slider {', '.join(map(ms, steps))} ms; kidnap {ms(kidnap)} ms; "
            f"start toggle (the filter run again) {ms(restart)} ms; screenshot {shot}"
        )
