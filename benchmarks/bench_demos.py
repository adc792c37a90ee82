"""Demo benchmarks: from a control change to the new picture, in JupyterLab in headless Chromium.

The six demos are made as the student notebooks make them (the reference functions of
``solutions`` standing in for the student's), in one notebook that JupyterLab serves to headless
Chromium (:mod:`benchmarks._jupyterlab`, with its first cell :data:`~benchmarks._jupyterlab.SETUP`:
the machinery of ``tests/demos/test_in_jupyterlab.py``).
Each demo's control (:data:`CONTROLS`) is moved with the keyboard, or clicked, ``WARMUP``
times untimed and ``REPEAT`` times timed, the kernel left idle between two changes. A change is
timed in the page, from the ``keydown`` (``mousedown``) event to the first animation frame after
the ``<img>`` of the demo's Output widget became the new one
(:class:`benchmarks._jupyterlab.Change`). The drive demo's sliders only set the next command,
so its control is the "drive 0.5 s" button (0.5 s of simulation, then a frame); the mapping
player's scan slider moves forward one scan at a time (one ``integrate_scan`` call, a frame), and
so does the global-localization demo's (one ``mcl_step`` call with up to 5000 particles, a frame).

* ``demos.redraw_ms.<demo>`` (``<demo>`` the module: ``drive``, ``bresenham_explorer``,
  ``mapping_player``, ``motion_clouds``, ``resampling_wheel``, ``tracking``,
  ``global_localization``): the median time
  from change to new picture, ms; ``demos.redraw_p90_ms.<demo>`` the 90th percentile;
  ``demos.roundtrip_ms.<demo>`` the median as Playwright sees it (its own messages to and from
  the browser included).
* ``demos.redraw_ms``: the worst demo's median (target: at most 150 ms on the 2 shared cores
  of the lab machine).

Baselines without a browser, in this process, measured in the same run:

* ``demos.kernel_ms.<demo>``: median time of the same change made from Python (the control's
  value set, or the button clicked): what the kernel spends per change, frame included.
* ``demos.full_draw_ms.<demo>``: median time to draw the plain class (``DriveSession``,
  ``BresenhamExplorer``, ...) from scratch on a new figure of the widget's size with its
  ``draw`` and save it as PNG (``figure_png``): what every frame cost before the widgets kept
  their figure and blitted a cached background (:class:`labkit.demos.display.FigureWidget`).

Run ``python -m benchmarks.bench_demos`` (``make bench`` runs it with the others). Without
Chromium, Playwright or JupyterLab the browser figures are skipped with the reason.
"""

from __future__ import annotations

import functools
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import _jupyterlab as browser
from benchmarks._common import record

WARMUP = 3
REPEAT = 15
TARGET_MS = 150.0

DEMOS: dict[str, str] = {
    "drive": 'drive_demo(world="lab_room", seed=0, laser="lidar360")',
    "bresenham_explorer": "bresenham_explorer(gb.bresenham, gb.grid_traversal, end=(7, 3))",
    "mapping_player": (
        "mapping_player(kinect_run, seed_lab_grid(), om.integrate_scan, "
        "params=MappingParams(), start=100)"
    ),
    "motion_clouds": 'motion_clouds(mm.sample_motion_velocity, kind="velocity", n=1000, steps=3)',
    "resampling_wheel": (
        'resampling_wheel_demo(few_w, pf.low_variance_resample, others={"resampling_wheel": '
        "pf.resampling_wheel})"
    ),
    "tracking": (
        "tracking_demo(fast_run, pf.particle_filter_step, pf.init_particles, pf.estimate_pose, "
        "n_particles=600)"
    ),
    "global_localization": (
        "global_localization_demo(two_rooms_run, two_rooms_map, ll.mcl_step, "
        "ll.sample_free_poses, pf.estimate_pose)"
    ),
}
"""Each demo as its notebook makes it (notebooks 00 to 05), with the reference functions (after
:data:`benchmarks._jupyterlab.SETUP`; the tests make smaller ones, its ``SMALL_DEMOS``)."""


@dataclass(frozen=True)
class Control:
    """The control moved: a slider by its label and the keys pressed in turn, or a button."""

    label: str
    keys: tuple[str, ...] = ()  # empty: a button, clicked

    def move(self, demo: Any, i: int) -> None:
        """The same change made from Python on the demo's widget object, ``i``-th time."""
        if not self.keys:
            next(b for b in _buttons(demo) if b.description == self.label).click()
            return
        slider = next(s for s in _sliders(demo) if s.description == self.label)
        step = slider.step if self.keys[i % len(self.keys)] == "ArrowRight" else -slider.step
        slider.value = slider.value + step


CONTROLS: dict[str, Control] = {
    "drive": Control("drive 0.5 s"),
    "bresenham_explorer": Control("x1", ("ArrowLeft", "ArrowRight")),
    "mapping_player": Control("scan", ("ArrowRight",)),
    "motion_clouds": Control("α1", ("ArrowRight", "ArrowLeft")),
    "resampling_wheel": Control("draws", ("ArrowLeft", "ArrowRight")),
    "tracking": Control("reading", ("ArrowLeft", "ArrowRight")),
    "global_localization": Control("scan", ("ArrowRight",)),
}


def _walk(widget: Any) -> list[Any]:
    out = [widget]
    for child in getattr(widget, "children", ()):
        out += _walk(child)
    return out


def _sliders(demo: Any) -> list[Any]:
    import ipywidgets as w

    return [x for x in _walk(demo.widget) if isinstance(x, w.IntSlider | w.FloatSlider)]


def _buttons(demo: Any) -> list[Any]:
    import ipywidgets as w

    return [x for x in _walk(demo.widget) if isinstance(x, w.Button)]


def make_demos() -> dict[str, Any]:
    """The six demos' widget objects (``box.demo``), made in this process."""
    namespace: dict[str, Any] = {}
    exec(browser.SETUP, namespace)  # the notebook's first cell
    return {name: eval(make, namespace).demo for name, make in DEMOS.items()}


def full_draw(name: str, demo: Any) -> bytes:
    """The plain class behind ``demo`` drawn from scratch on a new figure of the same size."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from labkit.demos.display import figure_png

    src = demo.figure
    fig = Figure(figsize=src.get_size_inches(), dpi=src.dpi)
    FigureCanvasAgg(fig)
    if name == "resampling_wheel":
        ax_wheel, ax_counts = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.4]})
        demo.wheel.draw(ax_wheel, ax_counts, shown=int(demo.draw_slider.value))
        return figure_png(fig)
    if name == "global_localization":
        from labkit.demos.localization_view import localization_axes

        demo.localization.draw(localization_axes(fig), i=int(demo.time.value))
        return figure_png(fig)
    ax = fig.add_subplot()
    if name == "drive":
        demo.session.draw(ax, show_scan=bool(demo.show_scan.value))
    elif name == "bresenham_explorer":
        demo.explorer.draw(ax)
    elif name == "mapping_player":
        demo.player.draw(ax, k=int(demo.scan.value) - 1)
    elif name == "motion_clouds":
        demo.clouds.draw(ax)
    elif name == "tracking":
        demo.tracker.draw(ax, k=int(demo.time.value))
    else:  # pragma: no cover - every demo is listed above
        raise KeyError(name)
    return figure_png(fig)


def _move(control: Control, demo: Any, i: int) -> None:
    control.move(demo, i)


def _full_draw(name: str, demo: Any, _i: int) -> None:
    full_draw(name, demo)


def _median_ms(fn: Callable[[int], object], warmup: int = WARMUP, repeat: int = REPEAT) -> float:
    for i in range(warmup):
        fn(i)
    times = []
    for i in range(warmup, warmup + repeat):
        t0 = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def bench_in_process() -> None:
    """``demos.kernel_ms.<demo>`` and ``demos.full_draw_ms.<demo>``, without a browser."""
    demos = make_demos()
    for name, demo in demos.items():
        kernel = _median_ms(functools.partial(_move, CONTROLS[name], demo))
        full = _median_ms(functools.partial(_full_draw, name, demo))
        record(f"demos.kernel_ms.{name}", kernel, "ms")
        record(f"demos.full_draw_ms.{name}", full, "ms")


def browser_times(warmup: int = WARMUP, repeat: int = REPEAT) -> dict[str, list[browser.Change]]:
    """Each timed change and how long its new picture took, per demo, in JupyterLab in Chromium.

    Raises
    ------
    RuntimeError
        When Chromium, Playwright or JupyterLab is missing (:func:`browser.missing`).
    """
    reason = browser.missing()
    if reason is not None:
        raise RuntimeError(reason)
    from playwright.sync_api import sync_playwright

    names = list(DEMOS)
    nb = browser.notebook_of([browser.SETUP, *(DEMOS[n] for n in names)])
    times: dict[str, list[browser.Change]] = {}
    with tempfile.TemporaryDirectory(prefix="bench-demos-") as tmp:
        with browser.jupyterlab(nb, Path(tmp)) as lab, sync_playwright() as pw:
            chrome = browser.launch_chromium(pw, str(browser.chromium_path()))
            try:
                page = chrome.new_page(viewport={"width": 1400, "height": 1000})
                page.set_default_timeout(browser.WAIT_MS)
                cells = list(range(1, len(names) + 1))
                browser.open_and_run_all(page, lab.url, cells)
                browser.wait_until_idle(page)
                for cell, name in zip(cells, names, strict=True):
                    times[name] = _time_control(page, cell, CONTROLS[name], warmup, repeat)
            finally:
                chrome.close()
    return times


def _time_control(
    page: Any, cell: int, control: Control, warmup: int, repeat: int
) -> list[browser.Change]:
    out = []
    for i in range(warmup + repeat):
        if control.keys:
            slider = browser.slider_in(page, cell, control.label)
            handle = slider.locator(".noUi-handle")
            key = control.keys[i % len(control.keys)]
            change = browser.press_and_time(page, cell, handle, key)
        else:
            where = page.locator(".jp-CodeCell").nth(cell)
            button = where.get_by_role("button", name=control.label)
            change = browser.click_and_time(page, cell, button)
        browser.wait_until_idle(page)
        if i >= warmup:
            out.append(change)
    return out


def bench_browser() -> None:
    """``demos.redraw_ms.<demo>``, ``demos.redraw_p90_ms.<demo>`` and ``demos.redraw_ms``."""
    try:
        times = browser_times()
    except RuntimeError as exc:
        print(f"demos.redraw_ms: skipped, {exc}", file=sys.stderr)
        return
    medians = {}
    for name, changes in times.items():
        ms = 1e3 * np.array([c.seconds for c in changes])
        medians[name] = float(np.median(ms))
        record(f"demos.redraw_ms.{name}", medians[name], "ms")
        record(f"demos.redraw_p90_ms.{name}", float(np.percentile(ms, 90)), "ms")
        roundtrip = 1e3 * np.median([c.roundtrip for c in changes])
        record(f"demos.roundtrip_ms.{name}", float(roundtrip), "ms")
    worst = max(medians, key=medians.__getitem__)
    record("demos.redraw_ms", medians[worst], "ms", f"<= {TARGET_MS:g} ms; worst: {worst}")


def main() -> None:
    bench_in_process()
    bench_browser()


if __name__ == "__main__":
    main()
