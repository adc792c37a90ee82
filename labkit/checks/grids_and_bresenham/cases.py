"""The stored cases of notebook 01's checks, and the helpers the checks of every exercise use.

The cases are hand-computed in ``labkit/data/fixtures/grids_and_bresenham.json`` (:data:`FIXTURE`),
each with what typical wrong answers give (``likely_mistakes``); :func:`name_mistake` finds the
one a wrong answer equals, :func:`int_cells` validates returned cell indices.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from labkit.checks.fixtures import FIXTURES_DIR, stored_case
from labkit.checks.helpers import IntArray, expect_array

__all__ = ["ATOL", "FIXTURE", "fixture_case", "int_cells", "name_mistake"]

FIXTURE = FIXTURES_DIR / "grids_and_bresenham.json"
"""The hand-computed cases of notebook 01's checks."""

ATOL = 1e-9
"""Absolute tolerance of every comparison of metres here."""


def fixture_case(exercise: str, name: str) -> dict[str, Any]:
    """A stored case of notebook 01 by exercise and name (``"world_to_cell"``, ``"inside"``)."""
    return stored_case(FIXTURE, exercise, name)


def int_cells(got: Any, shown: Any, expected: Any, shape: tuple[int, ...] | None) -> IntArray:
    """The returned cells as an int array, or a Mismatch naming what is wrong with the type."""

    def wrong_shape(found: tuple[int, ...]) -> str:
        if len(found) == 2 and found[::-1] == shape and shape[1] == 2:
            return f"one row per cell: shape {shape}, not {found}"
        return f"the result must have shape {shape}, yours has {found}"

    cells: IntArray = expect_array(
        got,
        shown,
        expected,
        not_array="return a numpy array, not a {type}: e.g. np.array(cells, dtype=np.int64)",
        shape=shape,
        wrong_shape=wrong_shape,
        kind=np.integer,
        wrong_kind="return integer cell indices (int64), not {dtype}: np.floor and np.round "
        "give floats, convert with .astype(np.int64)",
        as_dtype=np.int64,
    )
    return cells


def name_mistake(got: Any, mistakes: dict[str, Any], hints: dict[str, str], default: str) -> str:
    """The hint of the first stored wrong answer ``got`` equals, else ``default``."""
    arr = np.asarray(got)
    for name, value in mistakes.items():
        want = np.asarray(value)
        if name in hints and arr.shape == want.shape and np.allclose(arr, want, atol=ATOL):
            return hints[name]
    return default
