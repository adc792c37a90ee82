"""The stored cases of notebook 01's checks, and the helpers the checks of every exercise use.

The cases are hand-computed in ``labkit/data/fixtures/grids_and_bresenham.json`` (:data:`FIXTURE`),
each with what typical wrong answers give (``likely_mistakes``); :func:`name_mistake` finds the
one a wrong answer equals, :func:`int_cells` validates returned cell indices.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.core import Mismatch
from labkit.checks.helpers import FIXTURES_DIR, load_fixture, returned_none

__all__ = ["ATOL", "FIXTURE", "Fn", "IntArray", "fixture_case", "int_cells", "name_mistake"]

FIXTURE = FIXTURES_DIR / "grids_and_bresenham.json"
"""The hand-computed cases of notebook 01's checks."""

ATOL = 1e-9
"""Absolute tolerance of every comparison of metres here."""

Fn = Callable[..., Any]
IntArray = NDArray[np.int64]


def fixture_case(exercise: str, name: str) -> dict[str, Any]:
    """A stored case of notebook 01 by exercise and name (``"world_to_cell"``, ``"inside"``)."""
    cases = load_fixture(FIXTURE)[exercise]
    if name not in cases:
        raise KeyError(f"no {exercise} case {name!r} in {FIXTURE} (known: {sorted(cases)})")
    return cases[name]


def int_cells(got: Any, shown: Any, expected: Any, shape: tuple[int, ...] | None) -> IntArray:
    """The returned cells as an int array, or a Mismatch naming what is wrong with the type."""
    returned_none(got, shown, expected)
    if not isinstance(got, np.ndarray):
        raise Mismatch(
            shown,
            expected,
            got,
            f"return a numpy array, not a {type(got).__name__}: e.g. np.array(cells, "
            "dtype=np.int64)",
        )
    if shape is not None and got.shape != shape:
        if got.ndim == 2 and got.shape[::-1] == shape and shape[1] == 2:
            raise Mismatch(
                shown, expected, got, f"one row per cell: shape {shape}, not {got.shape}"
            )
        raise Mismatch(
            shown,
            expected,
            got,
            f"the result must have shape {shape}, yours has {got.shape}",
        )
    if not np.issubdtype(got.dtype, np.integer):
        raise Mismatch(
            shown,
            expected,
            got,
            f"return integer cell indices (int64), not {got.dtype}: np.floor and np.round "
            "give floats, convert with .astype(np.int64)",
        )
    return got.astype(np.int64)


def name_mistake(got: Any, mistakes: dict[str, Any], hints: dict[str, str], default: str) -> str:
    """The hint of the first stored wrong answer ``got`` equals, else ``default``."""
    arr = np.asarray(got)
    for name, value in mistakes.items():
        want = np.asarray(value)
        if name in hints and arr.shape == want.shape and np.allclose(arr, want, atol=ATOL):
            return hints[name]
    return default
