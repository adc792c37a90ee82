"""The derived fixture of notebook 01's checks: the random segments of ``grid_traversal``.

``grid_traversal``'s property check runs 100 random segments and needs the cells of their ends
(``world_to_cell`` of each end, which the check must not compute: it is an exercise). They are
drawn and computed here and stored, segments and cells, in ``grids_and_bresenham.derived.json``.
``tests/checks/test_fixture_builders.py`` re-derives the cells in exact arithmetic and rebuilds
the file.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from autograder.fixture_builders.encoding import floats_json
from labkit.checks.grids_and_bresenham.traversal import RANDOM_ORIGIN, RANDOM_RESOLUTION

__all__ = ["SEED", "build"]

SEED = 104
"""The seed of the 100 random segments, uniform in [-4, 4]^2 (metres)."""


def random_segments() -> dict[str, Any]:
    """The 100 segments ``(start, end)`` and the cells ``[ix, iy]`` of their ends.

    Returns
    -------
    dict
        ``origin``, ``resolution``, ``segments`` (100, 2, 2) and ``end_cells`` (100, 2, 2).
    """
    segments = np.random.default_rng(SEED).uniform(-4.0, 4.0, size=(100, 2, 2))
    cells = np.floor((segments - RANDOM_ORIGIN) / RANDOM_RESOLUTION).astype(np.int64)
    return {
        "origin": floats_json(RANDOM_ORIGIN),
        "resolution": RANDOM_RESOLUTION,
        "segments": floats_json(segments),
        "end_cells": cells.tolist(),
    }


def build() -> dict[str, Any]:
    """The whole ``grids_and_bresenham.derived.json``.

    Returns
    -------
    dict
        ``comment`` and ``grid_traversal``.
    """
    return {
        "comment": (
            "Derived by autograder/fixture_builders/grids_and_bresenham.py (python -m "
            "autograder.fixture_builders): do not edit. grid_traversal.random: 100 segments "
            f"drawn uniformly in [-4, 4]^2 (seed {SEED}) and the cells of their ends, "
            "floor((p - origin) / resolution)."
        ),
        "grid_traversal": {"random": random_segments()},
    }
