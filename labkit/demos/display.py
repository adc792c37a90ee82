"""How every demo puts a frame on screen: a figure as PNG bytes into an ``ipywidgets.Output``.

A demo draws its frame on one matplotlib figure that it keeps, turns it into PNG bytes with
:func:`figure_png` (fast compression: a frame is shown once) and shows it with
:func:`show_png`, or renders and shows it with :func:`show_frame` (which also puts what the
rendering printed, say attempt()'s "not implemented yet" line, above the image). Without a
running kernel (a script, a test, the grader) nothing is displayed, so a demo stays inert
instead of printing ``<IPython.core.display.Image object>``.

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
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import ipywidgets
    from matplotlib.figure import Figure

__all__ = ["display_png", "figure_png", "image_output", "in_kernel", "show_frame", "show_png"]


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
