"""Public checks of notebook 02 (occupancy mapping with log-odds).

``prob_to_logodds`` and ``logodds_to_prob`` are checked on known values and properties (symmetry,
inverse of each other, any shape, no overflow for huge log-odds). ``inverse_sensor_model`` is
checked on tiny beams. ``integrate_scan`` and ``build_map`` are checked on small hand-traced
scans stored in ``labkit/data/fixtures/occupancy_mapping.json``: each beam is listed with its kind
(hit, beyond the usable range, no return, invalid) and its Bresenham cells, so the expected map
is the start map plus one increment per listed cell inside the grid, clamped. The kit's fixture
builder turned those lists into the expected maps and into the maps typical wrong answers
produce (the hit cell freed, no-return beams giving a hit, a hit beyond the usable range marked
occupied, the seed lab's never-cleared Bresenham vectors, clamping after each beam ...), stored
in ``occupancy_mapping.derived.json``; with a transposed or y-flipped map, they let the
feedback name the mistake. No check computes a map, nothing here uses the hidden solutions,
and the hidden tests use other cases.

The stored cases and their maps are in :mod:`~labkit.checks.occupancy_mapping.cases`; the
checks of the two conversions in :mod:`~labkit.checks.occupancy_mapping.logodds`, of
``inverse_sensor_model`` in :mod:`~labkit.checks.occupancy_mapping.sensor_model`, of
``integrate_scan`` in :mod:`~labkit.checks.occupancy_mapping.scans` and of ``build_map`` in
:mod:`~labkit.checks.occupancy_mapping.build`.

Examples
--------
>>> import numpy as np
>>> from labkit.checks import run_checks
>>> def prob_to_logodds(p):
...     p = np.asarray(p, dtype=float)
...     return np.log10(p / (1 - p))
>>> "natural logarithm" in str(run_checks(prob_to_logodds))
True
"""

from labkit.checks.occupancy_mapping import (  # noqa: F401  (each registers its checks)
    build,
    logodds,
    scans,
    sensor_model,
)
