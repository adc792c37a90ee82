"""Public self-checks: ``check(my_function)`` in a notebook gives instant, friendly feedback.

The checks of each notebook live in a subpackage named like the notebook (one module per
exercise or pair of exercises, beside the cases and helpers they share) and register themselves
with :func:`~labkit.checks.core.public_check`. What the notebooks' checks share is in
:mod:`labkit.checks.helpers` (types, report texts, calling the student, what came back),
:mod:`labkit.checks.fixtures` (the stored cases) and :mod:`labkit.checks.recurring` (the input
is unchanged, randomness comes from ``rng``, bad input raises ValueError: the last in
:mod:`labkit.checks.refusals`, whose hints quote the stub's Raises section). They use properties
and small committed fixtures (``labkit/data/fixtures/``), never the hidden solutions, and they
differ from the hidden tests. No check computes an exercise's answer: expected values that are
not worked out by hand or given by a property are stored, computed once by the kit's fixture
builder. A function that calls the student's other exercises is checked after them
(:mod:`labkit.checks.dependencies`): its report says first which helper fails.
"""

from labkit.checks import (
    grids_and_bresenham,  # noqa: F401  (registers the checks of notebook 01)
    lidar_localization,  # noqa: F401  (registers the checks of notebook 05)
    motion_models,  # noqa: F401  (registers the checks of notebook 03)
    occupancy_mapping,  # noqa: F401  (registers the checks of notebook 02)
    particle_filter,  # noqa: F401  (registers the checks of notebook 04)
    robot_world,  # noqa: F401  (registers the checks of notebook 00)
)
from labkit.checks.core import CheckReport, KitError, Mismatch, check, registered, run_checks

__all__ = ["CheckReport", "KitError", "Mismatch", "check", "registered", "run_checks"]
