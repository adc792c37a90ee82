"""What the checks of every exercise of notebook 05 share: the small room, its grid, calls.

The room is a 12 x 8 map of 0.25 m cells whose lower-left corner is at (-1, 0.5): a wall along
its top and its left side, a 2 x 2 block and a pillar. It is not square and not at the origin,
so that rows and columns swapped, or the origin forgotten, show. The expected values of the
cases (distances, log-likelihoods, moved particles, weights, sample sizes) are stored in
``lidar_localization.derived.json`` by the kit's fixture builder, or worked out by hand in
``lidar_localization.json``: :func:`stored` and :func:`hand` read one case. No check computes
an exercise's answer.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.fixtures import FIXTURES_DIR, derived_case, stored_case
from labkit.checks.helpers import FloatArray, Fn, Text, quiet_call
from labkit.checks.particle_filter.common import as_floats, expect_shape
from labkit.grid import GridSpec

__all__ = [
    "ATOL",
    "PI",
    "P_MIN",
    "ROOM_GRID",
    "ROOM_OBSTACLES",
    "TAU",
    "as_floats",
    "expect_shape",
    "grid_text",
    "hand",
    "quiet",
    "room",
    "rows_text",
    "stored",
]

PI = math.pi
TAU = 2.0 * math.pi
ATOL = 1e-9
"""Absolute tolerance of the exact comparisons, in the units of the values compared."""
P_MIN = 1e-4
"""A statistical check fails when its p-value is below this (fixed seeds: always the same)."""

ROOM_GRID = GridSpec(resolution=0.25, width=12, height=8, origin_x=-1.0, origin_y=0.5)
"""The room's grid: x from -1 to 2 m, y from 0.5 to 2.5 m."""
ROOM_OBSTACLES = (
    [[ix, 7] for ix in range(12)]  # the top wall
    + [[0, iy] for iy in range(7)]  # the left wall
    + [[8, 2], [9, 2], [8, 3], [9, 3]]  # a block
    + [[3, 1]]  # a pillar
)
"""The room's obstacle cells, ``[ix, iy]``."""


def room() -> NDArray[np.bool_]:
    """The room as a boolean raster ``(8, 12)``, ``True`` on its obstacles (a new array)."""
    raster = np.zeros(ROOM_GRID.shape, dtype=bool)
    for ix, iy in ROOM_OBSTACLES:
        raster[iy, ix] = True
    return raster


def stored(exercise: str, name: str, **inputs: Any) -> dict[str, Any]:
    """A case of ``lidar_localization.derived.json``, built from these ``inputs``."""
    return derived_case("lidar_localization", exercise, name, **inputs)


def hand(exercise: str, name: str) -> dict[str, Any]:
    """A hand-worked case of ``lidar_localization.json``."""
    return stored_case(FIXTURES_DIR / "lidar_localization.json", exercise, name)


def quiet(fn: Fn, *args: Any) -> Any:
    """``fn(*args)`` with numpy's floating-point warnings silenced: the check explains them."""
    return quiet_call(fn, *args, ignore=RuntimeWarning)


def grid_text(grid: GridSpec) -> str:
    """A grid as a report shows it: ``GridSpec(0.25, 12, 8, origin (-1, 0.5))``."""
    return (
        f"GridSpec({grid.resolution:g}, {grid.width}, {grid.height}, origin ({grid.origin_x:g}, "
        f"{grid.origin_y:g}))"
    )


def rows_text(values: FloatArray, digits: int = 4) -> Text:
    """An array on one line, rounded: ``[[0.1, 0.2], [0.3, 0.4]]``."""
    with np.printoptions(precision=digits, suppress=True, threshold=40):
        return Text(np.array2string(np.asarray(values), separator=", ").replace("\n", ""))
