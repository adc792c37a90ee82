"""Public checks of ``inverse_sensor_model`` (notebook 02): the increments of one beam's cells."""

from __future__ import annotations

from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.helpers import FloatArray, Fn, Text, crash
from labkit.checks.occupancy_mapping.cases import ATOL
from labkit.checks.occupancy_mapping.logodds import array_result
from labkit.checks.recurring import expect_unchanged

ISM_RULE = (
    "every cell of the beam gets l_free, except the last one, which gets l_occ when hit is true "
    "(the beam ended on an obstacle there)"
)


def _ism(fn: Fn, cells: Any, hit: Any, l_occ: float, l_free: float, expected: FloatArray) -> None:
    shown = Text(
        f"ray_cells={np.asarray(cells).tolist()}, hit={hit}, l_occ={l_occ}, l_free={l_free}"
    )
    got = fn(cells, hit, l_occ, l_free)
    got = array_result(got, shown, expected)
    if np.allclose(got, expected, rtol=0, atol=ATOL):
        return
    n = expected.size
    hint = ISM_RULE
    if hit and n and np.allclose(got[-1], l_free) and np.allclose(got[:-1], expected[:-1]):
        hint = "the hit cell gets l_occ, not l_free: " + ISM_RULE
    elif hit and n and np.isclose(got[-1], l_free + l_occ):
        hint = "a beam counts each cell once: the hit cell gets l_occ only, not l_free + l_occ"
    elif not hit and n and np.isclose(got[-1], l_occ):
        hint = (
            "hit is False (a no-return reading: nothing was hit), so the last cell is free too: "
            "no l_occ anywhere"
        )
    elif hit and n > 1 and np.isclose(got[0], l_occ):
        hint = "the hit is the last cell (the end of the beam), not the first (the robot's cell)"
    elif np.allclose(got, np.where(expected == l_occ, 2.1972245773, -0.4054651081), atol=1e-6):
        hint = "use the l_occ and l_free arguments, not fixed numbers (the seed lab's 0.9 and 0.4)"
    raise Mismatch(shown, expected, got, hint)


@public_check(
    "inverse_sensor_model",
    "a hit: 3 cells give [l_free, l_free, l_occ] (here l_occ 1.25, l_free -0.75)",
)
def check_ism_hit(fn: Fn) -> None:
    """The hit is the last cell."""
    cells = np.array([[0, 0], [1, 0], [2, 1]])
    _ism(fn, cells, True, 1.25, -0.75, np.array([-0.75, -0.75, 1.25]))
    _ism(fn, cells, np.bool_(True), 2.0, -0.5, np.array([-0.5, -0.5, 2.0]))


@public_check("inverse_sensor_model", "no hit (a no-return beam): every cell gets l_free")
def check_ism_no_hit(fn: Fn) -> None:
    """A beam that hit nothing frees all its cells."""
    cells = np.array([[5, 5], [4, 5], [3, 6], [2, 6]])
    _ism(fn, cells, False, 1.25, -0.75, np.full(4, -0.75))


@public_check(
    "inverse_sensor_model",
    "a one-cell beam gives [l_occ] (hit) or [l_free]; an empty beam (0, 2) gives shape (0,)",
)
def check_ism_short(fn: Fn) -> None:
    """The robot's own cell as the whole beam, and no cells at all."""
    one = np.array([[3, -1]])
    _ism(fn, one, True, 1.25, -0.75, np.array([1.25]))
    _ism(fn, one, False, 1.25, -0.75, np.array([-0.75]))
    empty = np.empty((0, 2), dtype=np.int64)
    for hit in (True, False):
        try:
            _ism(fn, empty, hit, 1.25, -0.75, np.empty(0))
        except IndexError as exc:
            raise Mismatch(
                Text(f"ray_cells of shape (0, 2), hit={hit}"),
                np.empty(0),
                crash(exc),
                "an empty beam has no last cell: only mark the last cell when there is one "
                "(if hit and n > 0)",
            ) from None


@public_check(
    "inverse_sensor_model",
    "float64 array of shape (n,); ray_cells may be a list; the cells are not changed",
)
def check_ism_types(fn: Fn) -> None:
    """Type and shape of the increments."""
    cells = [[0, 0], [1, 1], [2, 1], [3, 2]]
    expected = np.array([-0.75, -0.75, -0.75, 1.25])
    _ism(fn, cells, True, 1.25, -0.75, expected)
    arr = np.array(cells)
    before = arr.copy()
    got = fn(arr, True, 1.25, -0.75)
    expect_unchanged(
        before,
        arr,
        before,
        "ray_cells",
        expected="ray_cells left as they were",
        got=f"they became {arr.tolist()}",
        hint="do not change the caller's array: build a new array of increments",
    )
    if got.dtype != np.float64:
        raise Mismatch(
            before,
            expected,
            got,
            f"return float64 increments, not {got.dtype}: np.full(n, l_free, dtype=float)",
        )
