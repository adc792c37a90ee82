"""Public checks of notebook 01 (grids and Bresenham).

``world_to_cell``, ``cell_to_world``, ``bresenham`` and the bonus ``grid_traversal`` are each
checked on small hand-computed cases stored in ``labkit/data/fixtures/grids_and_bresenham.json``
(which also lists what typical wrong answers give, so that the feedback can name the mistake) and on
properties over many fixed random inputs (every point lies in its cell, every Bresenham row is a
unit step within half a cell of the ideal line, every traversed cell touches the segment).
Nothing here uses the hidden solutions, and the hidden tests use other cases.

The stored cases and the helpers every exercise's checks use are in
:mod:`~labkit.checks.grids_and_bresenham.cases`; the checks of ``world_to_cell`` and
``cell_to_world`` in :mod:`~labkit.checks.grids_and_bresenham.cells`, of ``bresenham`` in
:mod:`~labkit.checks.grids_and_bresenham.bresenham` and of ``grid_traversal`` in
:mod:`~labkit.checks.grids_and_bresenham.traversal`.

Examples
--------
>>> import numpy as np
>>> from labkit.checks import run_checks
>>> def world_to_cell(points, origin, resolution):
...     p = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
...     return np.round(p / resolution).astype(np.int64)
>>> report = run_checks(world_to_cell)
>>> report.passed
False
>>> "use floor, not round" in str(report)
True
"""

from labkit.checks.grids_and_bresenham import (  # noqa: F401  (each registers its checks)
    bresenham,
    cells,
    traversal,
)
from labkit.checks.grids_and_bresenham.cases import FIXTURE, fixture_case

__all__ = ["FIXTURE", "fixture_case"]
