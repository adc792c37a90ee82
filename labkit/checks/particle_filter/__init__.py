"""Public checks of notebook 04 (the particle filter).

Each check runs the student's function on a small case defined here and compares the answer
with a property (the weights' multinomial expectation, the floor/ceil bounds of systematic
resampling, Kolmogorov-Smirnov for uniform particles) or with the values stored for the case in
``particle_filter.derived.json`` (the Gaussian log-likelihood up to a constant, normalised
weights, a weighted and circular mean, the noiselessly moved particles: the kit's fixture builder
computed them, no check does) and, when the answer is wrong, names the likely mistake: the seed
lab's ``1 / (|dyaw| + d)`` weight, its ``|a| - pi`` angle wrap, weights normalised in linear
space (``0 / 0`` for log-weights of -1000), resamplers returning weights instead of indices or
starting one slot off, low-variance resampling with N random numbers, a yaw averaged
arithmetically (or not at all, as in the seed), a filter step that resamples always or never,
inputs changed in place, ``np.random`` instead of the ``rng`` argument.

Nothing here uses the hidden solutions, and the hidden tests use other cases. Statistical checks
use fixed seeds, so a given function always gets the same report.

What the checks of every exercise share is in :mod:`~labkit.checks.particle_filter.common`; the
checks of ``init_particles`` are in :mod:`~labkit.checks.particle_filter.initialisation`, of
``ips_likelihood`` in :mod:`~labkit.checks.particle_filter.likelihood`, of
``normalize_log_weights`` and ``effective_sample_size`` in
:mod:`~labkit.checks.particle_filter.weights`, of the two resamplers in
:mod:`~labkit.checks.particle_filter.resampling`, of ``estimate_pose`` in
:mod:`~labkit.checks.particle_filter.estimate` and of ``particle_filter_step`` in
:mod:`~labkit.checks.particle_filter.step`.

Examples
--------
>>> import numpy as np
>>> from labkit.checks import run_checks
>>> def effective_sample_size(weights):
...     return float(np.sum(np.asarray(weights) ** 2))
>>> report = run_checks(effective_sample_size)
>>> report.passed
False
>>> "reciprocal" in str(report)
True
"""

from labkit.checks.particle_filter import (  # noqa: F401  (each registers its checks)
    estimate,
    initialisation,
    likelihood,
    resampling,
    step,
    weights,
)
from labkit.checks.particle_filter.common import P_MIN
from labkit.checks.particle_filter.initialisation import BOUNDS_TEXT

__all__ = ["BOUNDS_TEXT", "P_MIN"]
