"""The committed fixtures of the public checks: reading them, finding a case, decoding values.

Every notebook's checks read their stored cases through this module, from ``labkit/data/
fixtures/`` (:data:`FIXTURES_DIR`, package data). Two kinds of files live there:

- ``<notebook>.json``, written by hand: the inputs of small cases, worked out in a ``comment``
  each, and their expected values (:func:`stored_case`);
- ``<notebook>.derived.json``, written by the kit's fixture builder (``python -m
  autograder.fixture_builders`` in the kit's repository; it does not ship with labkit): the
  expected values, and the values of typical mistakes, that the checks of a notebook need but
  must not compute themselves (a check that computes an exercise's answer would hand it to
  anyone who imports it). :func:`derived_case` reads one case and checks that it was built
  from the inputs the check uses, so a stale file fails loudly instead of misleading a student.

JSON has no literal for nan and the infinities: the strings ``"nan"``, ``"inf"`` and ``"-inf"``
stand for them (:func:`stored_floats`). A stored map is ``{"fill": v, "cells": [[ix, iy, v],
...]}``: every cell ``v`` but the listed ones (:func:`stored_grid`), or ``{"changed": [[ix, iy,
v], ...]}``: another map but the listed cells (:func:`stored_changes`, for the maps of mistakes,
which differ from the expected map in a few cells).

Examples
--------
>>> stored_floats([1, "inf", "-inf"]).tolist()
[1.0, inf, -inf]
>>> base = stored_grid({"fill": 0.5, "cells": [[2, 0, -1.0]]}, (2, 3))
>>> base.tolist()
[[0.5, 0.5, -1.0], [0.5, 0.5, 0.5]]
>>> stored_changes({"changed": [[0, 1, 2.0]]}, base).tolist()
[[0.5, 0.5, -1.0], [2.0, 0.5, 0.5]]
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import KitError
from labkit.data import FIXTURES_DIR

__all__ = [
    "FIXTURES_DIR",
    "REBUILD",
    "FixtureError",
    "derived_case",
    "load_fixture",
    "stored_case",
    "stored_changes",
    "stored_floats",
    "stored_grid",
]

REBUILD = "python -m autograder.fixture_builders"
"""The command (in the kit's repository) that rewrites the ``*.derived.json`` files."""


class FixtureError(KitError):
    """The committed fixture file of the public checks is missing, unreadable or stale."""


def load_fixture(path: Path | str) -> dict[str, Any]:
    """The fixture cases in a JSON file of ``labkit/data/fixtures/``, read once per path.

    Parameters
    ----------
    path : Path or str
        The JSON file, e.g. ``FIXTURES_DIR / "robot_world.json"``.

    Returns
    -------
    dict
        The file's content as stored (cached: do not modify it).

    Raises
    ------
    FixtureError
        When the file is missing or not valid JSON; the message says where it was looked for.
    """
    return _load(Path(path))


@lru_cache(maxsize=8)
def _load(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FixtureError(
            f"the public checks' fixture file is missing: {path}. It is part of the kit "
            "(labkit/data/fixtures/); reinstall labkit or restore the file from the kit's "
            "repository."
        ) from None
    try:
        data: dict[str, Any] = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FixtureError(f"the fixture file {path} is not valid JSON: {exc}") from None
    return data


def stored_case(path: Path, exercise: str, name: str) -> dict[str, Any]:
    """One stored case of a fixture file, by exercise and name.

    Parameters
    ----------
    path : Path
        The fixture file, e.g. ``FIXTURES_DIR / "grids_and_bresenham.json"``.
    exercise, name : str
        The exercise's section of the file (``"world_to_cell"``) and the case's key in it.

    Returns
    -------
    dict
        The case as stored (cached: do not modify it).

    Raises
    ------
    KeyError
        When there is no such case; the message lists the known ones.
    """
    cases = load_fixture(path)[exercise]
    if name not in cases:
        raise KeyError(f"no {exercise} case {name!r} in {path} (known: {sorted(cases)})")
    case: dict[str, Any] = cases[name]
    return case


def derived_case(notebook: str, exercise: str, name: str, **inputs: Any) -> dict[str, Any]:
    """One case of ``<notebook>.derived.json``, checked against the inputs the check uses.

    Parameters
    ----------
    notebook : str
        The notebook's fixture name, e.g. ``"particle_filter"``.
    exercise, name : str
        The exercise's section of the file and the case's key in it.
    **inputs
        The case's inputs as the check has them (arrays, numbers); each must equal the value
        the builder stored under the same key (nan equal to nan).

    Returns
    -------
    dict
        The stored case (cached: do not modify it).

    Raises
    ------
    FixtureError
        When the file, the case or an input is missing, or an input differs from the stored
        one: the file is stale and :data:`REBUILD` rewrites it.
    """
    path = FIXTURES_DIR / f"{notebook}.derived.json"
    try:
        case = stored_case(path, exercise, name)
    except KeyError as exc:
        raise FixtureError(f"{exc.args[0]}: run `{REBUILD}`") from None
    for key, value in inputs.items():
        if key not in case or not _same(stored_floats(case[key]), value):
            raise FixtureError(
                f"{path.name} is stale: its {exercise} case {name!r} was built from another "
                f"{key} than the check's; rebuild it with `{REBUILD}`"
            )
    return case


def _same(stored: NDArray[np.float64], value: Any) -> bool:
    want = np.asarray(value, dtype=np.float64)
    return stored.shape == want.shape and np.array_equal(stored, want, equal_nan=True)


def stored_floats(values: Any) -> NDArray[np.float64]:
    """Stored numbers (nested lists too) as a float array; ``"nan"``, ``"inf"``, ``"-inf"`` too.

    Parameters
    ----------
    values : number, str or (nested) list of them

    Returns
    -------
    ndarray of float64
        The shape of the nesting.
    """
    return np.array(_decode(values), dtype=np.float64)


def _decode(value: Any) -> Any:
    if isinstance(value, list):
        return [_decode(v) for v in value]
    return float(value)


def stored_grid(raw: dict[str, Any], shape: tuple[int, int]) -> NDArray[np.float64]:
    """A stored map: ``raw["fill"]`` everywhere but the listed ``[ix, iy, value]`` cells.

    Parameters
    ----------
    raw : dict
        ``{"fill": float, "cells": [[ix, iy, value], ...]}``.
    shape : tuple of int
        ``(height, width)``; the map is indexed ``[iy, ix]``.

    Returns
    -------
    ndarray of float64, shape ``shape``
        A new array.
    """
    return _set_cells(np.full(shape, float(raw["fill"])), raw["cells"])


def stored_changes(raw: dict[str, Any], base: NDArray[np.float64]) -> NDArray[np.float64]:
    """A stored map given as changes: ``base`` but the listed ``[ix, iy, value]`` cells.

    Parameters
    ----------
    raw : dict
        ``{"changed": [[ix, iy, value], ...]}``.
    base : ndarray of float64, shape (height, width)
        The map it differs from (not modified).

    Returns
    -------
    ndarray of float64
        A new array of ``base``'s shape.
    """
    return _set_cells(base.copy(), raw["changed"])


def _set_cells(out: NDArray[np.float64], cells: list[list[Any]]) -> NDArray[np.float64]:
    for ix, iy, v in cells:
        out[int(iy), int(ix)] = float(v)
    return out
