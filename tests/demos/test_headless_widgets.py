"""Headless runs of the notebooks cannot stall on a widget cell.

The hang: under nbclient (``jupyter nbconvert --execute``, every NotebookClient run of the kit)
a cell that draws into an ``ipywidgets.Output`` with ``with output:`` sets the widget's
``msg_id``; nbclient's Output-widget stand-in then answers each captured output with a
``comm_msg`` that it sends to the kernel on the shell socket, while it awaits that same cell's
``execute_reply`` on that socket. jupyter_client sends through a plain-zmq shadow of the
asyncio socket, which drains the socket's edge-triggered wake-up if the reply has just arrived:
nbclient then sleeps until the cell's timeout (forever without one) and carries on without an
error. A race of a few milliseconds: 2 to 6 of 150 widget cells under load.

So the oracles do not wait for the race. In process (``test_display.py``), no demo may capture
output into its Output widget. In a real kernel through nbclient (here), the student notebooks
and the six demos (made, then moved, several times: the cells of :mod:`benchmarks._jupyterlab`)
run with no client-to-kernel message on the shell socket but the execute and kernel-info
requests, no cell slower than a bound far below the timeout, and every demo's Output model
showing a PNG.
"""

from __future__ import annotations

import os
import time
from collections import Counter
from pathlib import Path
from typing import Any

import nbformat
import pytest

from benchmarks import _jupyterlab as cells

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((REPO / "notebooks").glob("[0-9][0-9]_*.ipynb"))
VIEW_MIME = "application/vnd.jupyter.widget-view+json"

# A cell that stalls waits for the whole timeout; a healthy one takes a few seconds at most here.
TIMEOUT = 120
CELL_BOUND_S = 30.0
# What a headless client may send on the shell socket while running cells; an Output-widget
# stand-in syncing captured output back to the kernel sends "comm_msg".
CLIENT_REQUESTS = {"execute_request", "kernel_info_request"}
REPEAT = 3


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
        assert cells.png_images(outs[0]["outputs"][-1:]), outs[0]["outputs"]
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


def test_six_demos_made_and_moved_repeatedly_run_headless_without_stalling() -> None:
    demos = list(cells.SMALL_DEMOS)
    made_and_moved = [(cells.demo_cell(n), cells.move_cell(n)) for n in demos] * REPEAT
    nb = cells.notebook_of([cells.SETUP, *(cell for pair in made_and_moved for cell in pair)])
    run = run_headless(nb, REPO)
    assert check_headless_run(nb, run) == REPEAT * len(demos)
