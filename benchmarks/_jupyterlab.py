"""The demo notebooks of the widget tests and the bench, and JupyterLab to run them in Chromium.

One home for what ``tests/demos/test_in_jupyterlab.py``, ``tests/demos/test_headless_widgets.py``,
``tests/demos/test_display.py`` and ``benchmarks/bench_demos.py`` share:

* the notebooks: :data:`SETUP` (the first cell: imports, with the reference functions of
  ``solutions`` standing in for the student's, and the recorded runs), :data:`SMALL_DEMOS` (each
  demo made on small inputs, for the tests), :data:`MOVES` (one control of each moved, as a
  student would), :func:`demo_cell` and :func:`move_cell` (the two as notebook cells),
  :func:`notebook_of` and :func:`png_images` (the frames a run of one shows);
* JupyterLab in headless Chromium, driven by Playwright: the tests check that the demos render
  and answer in a real browser, the bench times each demo from a control change to the new
  picture. :func:`jupyterlab` serves a generated notebook, opened in Debian's Chromium
  (:func:`chromium_path`, :func:`launch_chromium`; never ``playwright install``); every cell is
  run with JupyterLab's own command (:func:`open_and_run_all`) and a key press or a click is
  timed until the ``<img>`` in the cell's Output widget is a new one (:func:`press_and_time`,
  :func:`click_and_time`: in the page, from the input event to the first animation frame with
  the new image, and Playwright's round trip).

Cells are counted as ``document.querySelectorAll('.jp-CodeCell')`` counts them, from 0. Every
wait is bounded by :data:`WAIT_MS`; a failure raises (Playwright's ``Error`` or
:class:`LabError`, with the server's log).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import nbformat
from nbformat.v4 import new_code_cell, new_notebook

SETUP = """\
import numpy as np

from labkit.demos import (
    bresenham_explorer,
    drive_demo,
    global_localization_demo,
    mapping_player,
    motion_clouds,
    resampling_wheel_demo,
    tracking_demo,
)
from labkit.grid import GridSpec, seed_lab_grid
from labkit.mapping import MappingParams
from labkit.world import load_log
from labkit.world.make_logs import LOGS_DIR
from solutions import grids_and_bresenham as gb
from solutions import lidar_localization as ll
from solutions import motion_models as mm
from solutions import occupancy_mapping as om
from solutions import particle_filter as pf

lidar_run = load_log(LOGS_DIR / "lab_room_lidar.npz")
kinect_run = load_log(LOGS_DIR / "lab_room_kinect.npz")
fast_run = load_log(LOGS_DIR / "lab_room_fast.npz")
two_rooms_run = load_log(LOGS_DIR / "two_rooms_lidar.npz")
two_rooms_map = ll.world_map("two_rooms")
small_grid = GridSpec.covering(-3.0, -2.0, 6.0, 5.5, resolution=0.1)
few_w = np.random.default_rng(4).dirichlet(np.ones(15))
"""
"""The first cell of every demo notebook: the demo functions, the reference functions that stand
in for the student's, and the recorded runs the demos are made on."""

SMALL_DEMOS: dict[str, str] = {
    "drive": 'drive_demo("lab_room", seed=0, laser="lidar360")',
    "bresenham_explorer": "bresenham_explorer(gb.bresenham, gb.grid_traversal, end=(7, 3))",
    "mapping_player": "mapping_player(lidar_run, small_grid, om.integrate_scan, start=5)",
    "motion_clouds": "motion_clouds(mm.sample_motion_velocity, n=200, steps=2)",
    "resampling_wheel": (
        "resampling_wheel_demo(np.linspace(1.0, 3.0, 12), pf.resampling_wheel, "
        'others={"low variance": pf.low_variance_resample})'
    ),
    "tracking": (
        "tracking_demo(fast_run, pf.particle_filter_step, pf.init_particles, pf.estimate_pose, "
        "n_particles=100)"
    ),
    "global_localization": (
        "global_localization_demo(two_rooms_run, two_rooms_map, ll.mcl_step, "
        "ll.sample_free_poses, pf.estimate_pose, n_particles=1000)"
    ),
}
"""Each demo (by its module's name) as an expression, on small inputs (after :data:`SETUP`)."""

MOVES: dict[str, str] = {
    "drive": "demo.v.value = 0.5\ndemo.drive_short.click()",
    "bresenham_explorer": "demo.x1.value = -6",
    "mapping_player": "demo.scan.value = 25",
    "motion_clouds": "demo.alpha_sliders[0].value = 0.5",
    "resampling_wheel": "demo.draw_slider.value = 3",
    "tracking": "demo.time.value = 5",
    "global_localization": "demo.time.value = 20",
}
"""One control of each demo moved, as statements on ``demo``, the demo's widget object
(``box.demo``); each draws a new frame."""


def demo_cell(name: str) -> str:
    """A cell that makes the small demo ``name`` as ``<name>_box`` and displays it."""
    return f"{name}_box = {SMALL_DEMOS[name]}\n{name}_box"


def move_cell(name: str) -> str:
    """A cell that makes the move of :data:`MOVES` on the demo :func:`demo_cell` made."""
    return f"demo = {name}_box.demo\n{MOVES[name]}"


WAIT_MS = 90_000
"""Bound of every wait in the browser, ms: generous, two cores shared with other jobs."""

LAB_SETTINGS = {
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {
        "fetchNews": "false",
        "checkForUpdates": False,
    },
}
"""JupyterLab user settings: every cell rendered (no windowing, so a cell below the fold has its
DOM too) and no news or update toasts over the notebook."""

TOKEN = "labkit-widgets-token"


class LabError(RuntimeError):
    """JupyterLab did not start or answer; the message ends with the server's log."""


def chromium_path() -> str | None:
    """Debian's Chromium, or ``LABKIT_CHROMIUM`` when set; None when there is none."""
    if "LABKIT_CHROMIUM" in os.environ:
        given = os.environ["LABKIT_CHROMIUM"]
        return given if os.access(given, os.X_OK) else None
    for candidate in (shutil.which("chromium"), shutil.which("chromium-browser")):
        if candidate:
            return candidate
    return "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None


def missing() -> str | None:
    """Why the browser cannot be driven here (no Chromium, Playwright or JupyterLab), or None."""
    if chromium_path() is None:
        return "no Chromium found (apt-get install chromium, or set LABKIT_CHROMIUM)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright is not installed (pip install playwright, the [dev] extra)"
    try:
        import jupyterlab  # noqa: F401
    except ImportError:
        return "JupyterLab is not installed (the [lab] extra)"
    return None


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def notebook_of(cells: list[str | nbformat.NotebookNode]) -> nbformat.NotebookNode:
    """A notebook of ``cells`` (sources of code cells, or cells) with the ``python3`` kernel."""
    nb = new_notebook(cells=[new_code_cell(c) if isinstance(c, str) else c for c in cells])
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3 (ipykernel)",
        "language": "python",
    }
    return nb


def png_images(outputs: Any) -> list[bytes]:
    """The PNG images among notebook outputs, or an Output widget's, decoded.

    ``outputs`` is a cell's or an ``ipywidgets.Output``'s list of output dicts; the images are
    those of its ``display_data`` and ``execute_result`` outputs, in order.
    """
    import base64

    return [
        base64.b64decode(out["data"]["image/png"])
        for out in outputs
        if out.get("output_type") in ("display_data", "execute_result")
        and "image/png" in out.get("data", {})
    ]


@dataclass
class Lab:
    """A running JupyterLab serving one notebook.

    Attributes
    ----------
    url : str
        The notebook's address, token included.
    log : pathlib.Path
        The server's output.
    proc : subprocess.Popen
        The server (its own process group).
    """

    url: str
    log: Path
    proc: subprocess.Popen[bytes]

    def log_tail(self, n: int = 3000) -> str:
        """The last ``n`` characters of the server's log."""
        try:
            return self.log.read_text(errors="replace")[-n:]
        except OSError:
            return "(no server log)"


@contextmanager
def jupyterlab(nb: nbformat.NotebookNode, base: Path, startup_s: float = 90.0) -> Iterator[Lab]:
    """JupyterLab on a free port with a token, serving ``base/notebooks/widgets.ipynb`` (``nb``).

    Its configuration, runtime, settings and workspaces live in ``base/jupyter``; the kernel
    gets ``MPLBACKEND=Agg``. The server is stopped (its whole process group) on exit.

    Raises
    ------
    LabError
        The server exited, or did not answer within ``startup_s`` seconds.
    """
    root, home = base / "notebooks", base / "jupyter"
    root.mkdir(parents=True)
    nbformat.write(nb, root / "widgets.ipynb")
    for rel, data in LAB_SETTINGS.items():
        path = home / "settings" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(data))
    port = free_port()
    cmd = [
        sys.executable, "-m", "jupyterlab", "--no-browser",
        "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}",
        f"--IdentityProvider.token={TOKEN}", f"--ServerApp.root_dir={root}",
        "--LabApp.expose_app_in_browser=True",  # window.jupyterapp: run cells by command
    ]  # fmt: skip
    if os.geteuid() == 0:
        cmd.append("--allow-root")
    env = {
        **os.environ,
        "JUPYTER_CONFIG_DIR": str(home / "config"),
        "JUPYTER_RUNTIME_DIR": str(home / "runtime"),
        "JUPYTERLAB_SETTINGS_DIR": str(home / "settings"),
        "JUPYTERLAB_WORKSPACES_DIR": str(home / "workspaces"),
        "MPLBACKEND": "Agg",
    }
    log = base / "server.log"
    with log.open("wb") as sink:
        proc = subprocess.Popen(
            cmd, cwd=root, env=env, stdout=sink, stderr=subprocess.STDOUT, start_new_session=True
        )
    server = Lab(f"http://127.0.0.1:{port}/lab/tree/widgets.ipynb?token={TOKEN}", log, proc)
    try:
        status = f"http://127.0.0.1:{port}/api/status?token={TOKEN}"
        deadline = time.monotonic() + startup_s
        while True:
            if proc.poll() is not None:
                raise LabError(f"JupyterLab exited with {proc.returncode}:\n{server.log_tail()}")
            try:
                with urllib.request.urlopen(status, timeout=2):
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise LabError(
                        f"JupyterLab did not answer within {startup_s:.0f} s:\n{server.log_tail()}"
                    ) from None
                time.sleep(0.3)
        yield server
    finally:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=15)
        except ProcessLookupError:
            pass
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)


def launch_chromium(pw: Any, executable: str) -> Any:
    """Headless Chromium through Playwright (``pw``: ``sync_playwright()``'s value)."""
    args = ["--disable-dev-shm-usage"] + (["--no-sandbox"] if os.geteuid() == 0 else [])
    return pw.chromium.launch(executable_path=executable, headless=True, args=args)


def cell_image_src(page: Any, cell: int) -> str | None:
    """The ``src`` of the image in the Output widget of code cell ``cell`` (None if none)."""
    return page.evaluate(
        "(i) => { const c = document.querySelectorAll('.jp-CodeCell')[i];"
        " const img = c && c.querySelector('.widget-output img'); return img ? img.src : null; }",
        cell,
    )


def wait_for_new_image(page: Any, cell: int, old: str | None, timeout_ms: int = WAIT_MS) -> None:
    """Wait until code cell ``cell`` shows a PNG whose ``src`` is not ``old``.

    Checked every 25 ms (not on every animation frame, which would keep the browser busy
    while the kernel draws on the same cores); :class:`Change` has the exact time.
    """
    page.wait_for_function(
        "([i, old]) => { const c = document.querySelectorAll('.jp-CodeCell')[i];"
        " const img = c && c.querySelector('.widget-output img');"
        " return !!img && img.src.startsWith('data:image/png;base64,') && img.src !== old; }",
        arg=[cell, old],
        timeout=timeout_ms,
        polling=25,
    )


def open_and_run_all(page: Any, url: str, image_cells: list[int]) -> None:
    """Open the notebook, wait for its kernel, run every cell, wait for each cell's first image."""
    page.goto(url, wait_until="domcontentloaded")
    page.wait_for_function(
        "() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;"
        " const s = w && w.sessionContext && w.sessionContext.session;"
        " return !!(s && s.kernel && s.kernel.status === 'idle'); }",
        timeout=WAIT_MS,
    )
    page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
    for i in image_cells:
        wait_for_new_image(page, i, None)


def wait_until_idle(page: Any) -> None:
    """Wait until the notebook's kernel is idle (every queued message handled)."""
    page.wait_for_function(
        "() => { const w = window.jupyterapp.shell.currentWidget;"
        " return w.sessionContext.session.kernel.status === 'idle'; }",
        timeout=WAIT_MS,
    )


def slider_in(page: Any, cell: int, label: str) -> Any:
    """The slider labelled ``label`` in code cell ``cell`` (a Playwright locator)."""
    return (
        page.locator(".jp-CodeCell")
        .nth(cell)
        .locator(".widget-slider", has=page.locator("label", has_text=label))
    )


@dataclass(frozen=True)
class Change:
    """How long a change took to show: in the page, and as Playwright saw it.

    Attributes
    ----------
    seconds : float
        In the page, from the ``keydown`` (or ``mousedown``) event on the cell to the first
        animation frame after the cell's ``<img>`` became the new one: what a student waits.
    roundtrip : float
        From Playwright's call to its seeing the new image (adds its own messages to and from
        the browser, some 30 ms here).
    """

    seconds: float
    roundtrip: float


_ARM = """(i) => {
  const cell = document.querySelectorAll('.jp-CodeCell')[i];
  const img = () => cell.querySelector('.widget-output img');
  const old = img() ? img().src : null;
  const t = {start: null, shown: null};
  window._labkitChange = t;
  const started = (e) => { if (t.start === null) t.start = e.timeStamp; };
  cell.addEventListener('keydown', started, {capture: true, once: true});
  cell.addEventListener('mousedown', started, {capture: true, once: true});
  const seen = new MutationObserver(() => {
    const now = img();
    if (now && now.src !== old && now.src.startsWith('data:image/png;base64,')) {
      seen.disconnect();
      requestAnimationFrame((ts) => { t.shown = ts; });
    }
  });
  seen.observe(cell, {subtree: true, childList: true, attributes: true, attributeFilter: ['src']});
}"""


def _timed(page: Any, cell: int, act: Any) -> Change:
    old = cell_image_src(page, cell)
    page.evaluate(_ARM, cell)
    t0 = time.perf_counter()
    act()
    wait_for_new_image(page, cell, old)
    roundtrip = time.perf_counter() - t0
    page.wait_for_function("() => window._labkitChange.shown !== null", timeout=WAIT_MS, polling=5)
    t = page.evaluate("() => window._labkitChange")
    if t["start"] is None:
        raise RuntimeError(f"no keydown or mousedown reached code cell {cell}")
    return Change(seconds=(t["shown"] - t["start"]) / 1e3, roundtrip=roundtrip)


def press_and_time(page: Any, cell: int, handle: Any, key: str) -> Change:
    """Press ``key`` on a slider handle in code cell ``cell``; how long until its new image."""
    handle.focus()
    return _timed(page, cell, lambda: handle.press(key))


def click_and_time(page: Any, cell: int, button: Any) -> Change:
    """Click ``button`` in code cell ``cell``; how long until the cell's new image."""
    return _timed(page, cell, button.click)
