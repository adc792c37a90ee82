"""Public checks of notebook 05 (lidar Monte Carlo localization, as ROS AMCL).

Each check runs the student's function on a small case defined here (the room: a 12 x 8 map of
0.25 m cells off the origin, a few particles, short scans) and compares the answer with a
property (obstacles exactly where the distance is 0, poses inside free cells, chi-square and
Kolmogorov-Smirnov for uniform poses, a binomial test of augmented MCL's injections) or with the
values stored for the case: worked out by hand in ``lidar_localization.json`` or computed once
by the kit's fixture builder in ``lidar_localization.derived.json`` (distances, log-likelihoods,
the noiselessly moved particles, weights, KLD bounds). When the answer is wrong a check names
the likely mistake: distances in cells, a step count instead of the Euclidean distance, sigma
where sigma squared goes, the likelihood in probability space underflowing to 0 for 60 beams,
the laser's mounting offset forgotten, rows and columns swapped in the look-up, max-range
readings scored as hits, bins counted over the particles instead of the occupied bins, AMCL's
``kld_z`` in place of the normal quantile, resampling at the wrong time, random particles
injected when they should not be; and inputs changed in place, ``np.random`` instead of
``rng``, bad input not refused.

Nothing here uses the hidden solutions, and the hidden tests use other cases. Statistical checks
use fixed seeds, so a given function always gets the same report. What the checks share is in
:mod:`~labkit.checks.lidar_localization.common`; ``likelihood_field`` is checked in
:mod:`~labkit.checks.lidar_localization.field`, ``scan_log_likelihood`` in
:mod:`~labkit.checks.lidar_localization.likelihood`, ``augmented_mcl_update`` and
``sample_free_poses`` in :mod:`~labkit.checks.lidar_localization.augmented`, the two
KLD functions in :mod:`~labkit.checks.lidar_localization.kld` and ``mcl_step`` (after its
helpers: :mod:`labkit.checks.dependencies`) in :mod:`~labkit.checks.lidar_localization.step`.

Examples
--------
>>> from labkit.checks import run_checks
>>> def kld_bin_count(particles, bin_size):
...     return len(particles)  # the particles, not the bins
>>> report = run_checks(kld_bin_count)
>>> report.passed, "occupied bins, not the particles" in str(report)
(False, True)
"""

from labkit.checks.lidar_localization import (  # noqa: F401  (each registers its checks)
    augmented,
    field,
    kld,
    likelihood,
    step,
)
from labkit.checks.lidar_localization.common import ROOM_GRID, room

__all__ = ["ROOM_GRID", "room"]
