"""Statistical asserts for the sensor-model tests (laser, odometry, IPS).

Tolerances come from the sampling distributions (standard errors, chi-square and binomial
quantiles) at a two-sided level of about :data:`ALPHA`, with fixed seeds in the tests, so every
check is deterministic and still fails for a wrong mean or spread.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

ALPHA = 1e-4  # two-sided significance of each statistical check


def assert_mean(samples: np.ndarray, mean: float, std: float) -> None:
    """Sample mean within 4 standard errors of ``mean`` (known ``std``)."""
    se = std / math.sqrt(samples.size)
    assert abs(samples.mean() - mean) <= 4.0 * se, (samples.mean(), mean, se)


def assert_std(samples: np.ndarray, std: float) -> None:
    """Sample variance consistent with ``std**2`` by the chi-square distribution."""
    n = samples.size
    stat = (n - 1) * samples.var(ddof=1) / std**2
    lo, hi = stats.chi2.ppf([ALPHA / 2, 1 - ALPHA / 2], n - 1)
    assert lo <= stat <= hi, (samples.std(ddof=1), std)


def assert_fraction(hits: int, n: int, p: float) -> None:
    """A count consistent with Binomial(n, p)."""
    lo, hi = stats.binom.ppf([ALPHA / 2, 1 - ALPHA / 2], n, p)
    assert lo <= hits <= hi, (hits, n, p, lo, hi)
