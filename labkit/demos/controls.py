"""The demos' sliders, made one way: a range, a step, a start clipped into the range.

Every demo's widget builds its sliders with :func:`slider`: an ``IntSlider`` for an integer
step, a ``FloatSlider`` otherwise, starting at the given value clipped into ``lo .. hi`` (as
ipywidgets itself would clip it, said here where a reader sees it). A slider whose change costs
more than a frame (re-running a filter, rebuilding a map) sends only finished changes
(``live=False``: the end of a drag, one key press); one that only picks what to draw follows
the drag (``live=True``).

Examples
--------
>>> s = slider("p_occ", 1.2, 0.51, 0.99, 0.01, live=False)
>>> type(s).__name__, s.value, s.continuous_update
('FloatSlider', 0.99, False)
>>> type(slider("scan", 5, 1, 20)).__name__
'IntSlider'
"""

from __future__ import annotations

from typing import Any

__all__ = ["slider"]


def slider(
    description: str,
    value: float,
    lo: float,
    hi: float,
    step: float = 1,
    *,
    live: bool = True,
    **options: Any,
) -> Any:
    """A slider over ``lo .. hi`` by ``step``, labelled ``description``.

    Parameters
    ----------
    description : str
        The label shown beside it (units in brackets: ``"v [m/s]"``).
    value : float
        Where it starts, clipped into ``lo .. hi``.
    lo, hi : float
        Its range, ``lo <= hi``.
    step : int or float
        Its step: an ``int`` makes an ``IntSlider``, a ``float`` a ``FloatSlider``.
    live : bool
        Send every value of a drag (True) or only the finished change (False,
        ``continuous_update=False``).
    **options
        More traits of the slider (``style``, ``readout_format``...).

    Returns
    -------
    ipywidgets.IntSlider or ipywidgets.FloatSlider

    Raises
    ------
    ValueError
        When ``lo > hi``.
    """
    import ipywidgets as w

    if lo > hi:
        raise ValueError(f"slider {description!r}: lo must be <= hi, found {lo!r} > {hi!r}")
    kind = w.IntSlider if isinstance(step, int) else w.FloatSlider
    return kind(
        value=min(max(value, lo), hi),
        min=lo,
        max=hi,
        step=step,
        description=description,
        continuous_update=live,
        **options,
    )
