"""How the builders write a derived fixture: JSON numbers, non-finite floats, sparse maps.

The checks read these files back with :mod:`labkit.checks.fixtures` (``stored_floats``,
``stored_grid``); the two sides are one format, tested round trip in
``tests/checks/test_fixture_builders.py``.

Examples
--------
>>> import numpy as np
>>> floats_json(np.array([1.5, np.inf]))
[1.5, 'inf']
>>> grid_json(np.array([[0.0, 2.0], [0.0, 0.0]]), 0.0)
{'fill': 0.0, 'cells': [[1, 0, 2.0]]}
>>> changes_json(np.array([[0.0, 2.0], [1.0, 0.0]]), np.array([[0.0, 2.0], [0.0, 0.0]]))
{'changed': [[0, 1, 1.0]]}
>>> print(render({"a": {"b": [1, 2]}}))
{
 "a": {
  "b": [1, 2]
 }
}
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["changes_json", "floats_json", "grid_json", "render"]


def floats_json(values: ArrayLike) -> Any:
    """Numbers as (nested) JSON lists; nan and the infinities as ``"nan"``, ``"inf"``, ``"-inf"``.

    Parameters
    ----------
    values : array_like of float
        Any shape; a 0-d value gives one number.

    Returns
    -------
    float, str or nested list of them
        Python floats, so that ``json`` writes their shortest exact ``repr``.
    """
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 0:
        v = float(arr)
        return v if math.isfinite(v) else str(v)
    return [floats_json(v) for v in arr]


def grid_json(grid: ArrayLike, fill: float) -> dict[str, Any]:
    """A map ``(height, width)`` as ``{"fill": fill, "cells": [[ix, iy, value], ...]}``.

    Parameters
    ----------
    grid : array_like of float, shape (height, width)
        Indexed ``[iy, ix]``, finite.
    fill : float
        The value of every cell not listed (the start map's or the prior's).

    Returns
    -------
    dict
        The cells whose value is not exactly ``fill``, row by row.
    """
    g = np.asarray(grid, dtype=np.float64)
    return {"fill": float(fill), "cells": _cells(g, g != fill)}


def changes_json(grid: ArrayLike, base: ArrayLike) -> dict[str, Any]:
    """A map as the cells in which it differs from ``base``: ``{"changed": [[ix, iy, v], ...]}``.

    Parameters
    ----------
    grid, base : array_like of float, shape (height, width)
        Indexed ``[iy, ix]``, finite; ``base`` is a map the reader has (the expected one).

    Returns
    -------
    dict
        The cells whose value is not exactly ``base``'s, row by row.
    """
    g = np.asarray(grid, dtype=np.float64)
    return {"changed": _cells(g, g != np.asarray(base, dtype=np.float64))}


def _cells(g: np.ndarray, where: np.ndarray) -> list[list[Any]]:
    iy, ix = np.nonzero(where)
    return [[int(x), int(y), float(g[y, x])] for y, x in zip(iy, ix, strict=True)]


def render(data: dict[str, Any], indent: int = 0) -> str:
    """The committed text of a derived fixture: objects one key a line, lists on one line.

    Parameters
    ----------
    data : dict
        JSON data (dicts, lists, numbers, strings).
    indent : int
        The nesting depth of ``data`` (one space per level).

    Returns
    -------
    str
        JSON text, without a final newline.
    """
    if not data:
        return "{}"
    pad = " " * (indent + 1)
    items = [
        f"{pad}{json.dumps(key)}: "
        + (render(value, indent + 1) if isinstance(value, dict) else json.dumps(value))
        for key, value in data.items()
    ]
    return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
