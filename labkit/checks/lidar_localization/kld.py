"""Public checks of KLD-sampling (notebook 05): ``kld_bin_count`` and ``kld_sample_size``.

``kld_bin_count`` on the hand-worked sets of ``lidar_localization.json`` (bins counted, not
particles; ``floor`` on both sides of 0, where ``int()`` and rounding merge bins; the heading
binned too) and on a spread cloud whose count the fixture builder stored. ``kld_sample_size``
against the stored Wilson-Hilferty bounds (the exact chi-square quantile is accepted as well),
naming AMCL's own slip (``kld_z`` itself where the normal quantile ``norm.ppf(kld_z)`` goes), a
bound rounded down, ``k`` degrees of freedom instead of ``k - 1``; and the clamp.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text, crash, returned_none
from labkit.checks.lidar_localization.common import hand, quiet, rows_text, stored
from labkit.checks.recurring import expect_refusals, expect_unchanged, refusal

BIN = (0.5, 0.5, math.radians(10.0))
"""AMCL's bin: 0.5 m x 0.5 m x 10 degrees."""
CLOUD: FloatArray = np.asarray(
    np.round(
        np.column_stack(
            [
                np.random.default_rng(31).normal(1.0, 0.9, 120),
                np.random.default_rng(32).normal(-0.5, 0.6, 120),
                np.random.default_rng(33).uniform(-math.pi, math.pi, 120),
            ]
        ),
        2,
    ),
    dtype=np.float64,
)
"""A spread cloud of 120 particles (fixed seeds; rounded to 2 digits)."""
INT_HINT = "return k as an int (a count), e.g. int(len(np.unique(...)))"


def _count(fn: Fn, particles: FloatArray, bin_size: Any, shown: Text, want: int) -> int:
    got = quiet(fn, particles.copy(), bin_size)
    returned_none(got, shown, want)
    if isinstance(got, bool) or not isinstance(got, int | np.integer):
        raise Mismatch(shown, want, got, INT_HINT)
    return int(got)


def _bins_case(fn: Fn, name: str) -> None:
    case = hand("kld_bin_count", name)
    p = stored_floats(case["particles"])
    bins = tuple(float(b) for b in case["bin_size"])
    want = int(case["expected"])
    shown = Text(f"particles={rows_text(p, 4)}, bin_size={bins}")
    got = _count(fn, p, bins, shown, want)
    if got == want:
        return
    if got == p.shape[0]:
        hint = (
            "k counts the occupied bins, not the particles: particles that share a bin count "
            "once (np.unique of the bins' integer triples, axis=0)"
        )
    elif name == "around_zero":
        hint = (
            "a particle's bin is floor(x / bx), also below 0: int() truncates towards 0 and "
            "round() goes to the nearest, both merge the bins on either side of 0 (np.floor)"
        )
    elif name == "headings":
        hint = "the heading is binned too: bins are (x, y, theta) cells, floor(theta / btheta)"
    else:
        hint = "k = the number of distinct (floor(x / bx), floor(y / by), floor(theta / bt))"
    raise Mismatch(shown, want, got, hint)


@public_check(
    "kld_bin_count",
    "k counts the occupied bins, not the particles: 5 particles in 3 bins, 5000 in one bin",
)
def check_bins_counted(fn: Fn) -> None:
    """The hand-worked five particles; 5000 particles inside one bin."""
    _bins_case(fn, "five_particles")
    rng = np.random.default_rng(34)
    one = np.column_stack(
        [rng.uniform(0.55, 0.95, 5000), rng.uniform(1.05, 1.45, 5000), rng.uniform(0.2, 0.33, 5000)]
    )
    shown = Text(
        "5000 particles with x in [0.55, 0.95], y in [1.05, 1.45], theta in [0.2, 0.33], "
        f"bin_size={BIN}"
    )
    got = _count(fn, one, BIN, shown, 1)
    if got != 1:
        raise Mismatch(
            shown,
            1,
            got,
            "all 5000 particles lie in bin (1, 2, 1): k is the number of occupied bins, 1",
        )


@public_check(
    "kld_bin_count",
    "bins are floor(x / bx), floor(y / by), floor(theta / btheta), also below 0",
)
def check_bins_floor(fn: Fn) -> None:
    """Particles on both sides of x = 0 and y = 0."""
    _bins_case(fn, "around_zero")


@public_check("kld_bin_count", "the heading is binned too: one place, five headings, five bins")
def check_bins_heading(fn: Fn) -> None:
    """Five headings at one position."""
    _bins_case(fn, "headings")


@public_check(
    "kld_bin_count", "a spread cloud of 120 particles; an int comes back; the particles unchanged"
)
def check_bins_cloud(fn: Fn) -> None:
    """The stored count of the cloud's bins."""
    want = int(stored("kld_bin_count", "cloud", particles=CLOUD)["expected"])
    shown = Text(f"120 particles, x ~ N(1, 0.9), y ~ N(-0.5, 0.6), theta uniform, bin_size={BIN}")
    got = _count(fn, CLOUD, BIN, shown, want)
    if got != want:
        raise Mismatch(
            shown,
            want,
            got,
            "k = the number of distinct bins (floor(x / bx), floor(y / by), floor(theta / bt))",
        )
    given = CLOUD.copy()
    quiet(fn, given, BIN)
    expect_unchanged(CLOUD, given, shown, "particles")


BINS_RAISES = "ValueError naming the argument, for a malformed particle set or bin size"
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "kld_bin_count",
    "bad input raises ValueError naming the argument: particles (N, 2), no particles, a bin of 2 "
    "sides or of side 0",
)
def check_bins_bad_input(fn: Fn) -> None:
    """The errors of the docstring; the message names the argument."""
    p = stored_floats(hand("kld_bin_count", "five_particles")["particles"])
    good: dict[str, Any] = {"particles": p, "bin_size": np.array(BIN)}
    calls = [
        refusal("particles", good, particles=p[:, :2].copy()),
        refusal("particles", good, particles=np.zeros((0, 3))),
        refusal("bin_size", good, bin_size=np.array([0.5, 0.5])),
        refusal("bin_size", good, bin_size=np.array([0.5, 0.0, 0.2])),
    ]
    expect_refusals(fn, calls, BINS_RAISES)


# ----------------------------------------------------------------------------- sample size
SIZE_KS = (2, 5, 10, 50, 300)
"""The bin counts of the bound checks."""
SIZE_SETTINGS = ((0.01, 0.99), (0.05, 0.95))
"""(kld_err, kld_z) of the bound checks: AMCL's defaults, then a looser pair."""
SIZE_HINTS = {
    "z_is_kld_z": (
        "z is the upper 1 - delta quantile of the standard normal, z = scipy.stats.norm.ppf(kld_z) "
        "(2.326 for 0.99), not kld_z itself (AMCL's code has that slip)"
    ),
    "rounded_down": "round the bound up (math.ceil): fewer particles would break the guarantee",
    "k_degrees": (
        "the chi-square quantile has k - 1 degrees of freedom: (k - 1) / (2 kld_err) (1 - 2 / (9 "
        "(k - 1)) + sqrt(2 / (9 (k - 1))) z)^3"
    ),
}
BOUND_TEXT = "(k - 1) / (2 kld_err) (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) z)^3, rounded up"


def _size(fn: Fn, args: tuple[Any, ...], shown: Text, want: Any) -> int:
    got = quiet(fn, *args)
    returned_none(got, shown, want)
    if isinstance(got, bool) or not isinstance(got, int | np.integer):
        raise Mismatch(shown, want, got, "return the number of particles as an int (math.ceil)")
    return int(got)


@public_check(
    "kld_sample_size",
    "the Wilson-Hilferty bound " + BOUND_TEXT + ", z = norm.ppf(kld_z), for k = 2 to 300 bins",
)
def check_size_bound(fn: Fn) -> None:
    """Clamp limits 1 and 10**7 (no effect); two settings of kld_err and kld_z."""
    for err, z in SIZE_SETTINGS:
        case = stored("kld_sample_size", f"err_{err}_z_{z}", k=np.array(SIZE_KS), kld_err=err)
        wh, exact = stored_floats(case["wilson_hilferty"]), stored_floats(case["chi_square"])
        for j, k in enumerate(SIZE_KS):
            shown = Text(
                f"k={k}, kld_err={err}, kld_z={z}, min_particles=1, max_particles=10000000"
            )
            got = _size(fn, (k, err, z, 1, 10_000_000), shown, int(wh[j]))
            if got in (int(wh[j]), int(exact[j])):
                continue
            hint = f"n = {BOUND_TEXT}, with z = scipy.stats.norm.ppf(kld_z)"
            for name, values in case["mistakes"].items():
                if got == int(stored_floats(values)[j]):
                    hint = SIZE_HINTS[name]
                    break
            raise Mismatch(shown, int(wh[j]), got, hint)


@public_check(
    "kld_sample_size",
    "clamped to [min_particles, max_particles]; k = 0 and k = 1 need only min_particles; an int",
)
def check_size_clamp(fn: Fn) -> None:
    """AMCL's limits 500 and 5000."""
    for k, want in ((0, 500), (1, 500), (2, 500), (1000, 5000)):
        shown = Text(f"k={k}, kld_err=0.01, kld_z=0.99, min_particles=500, max_particles=5000")
        try:
            got = _size(fn, (k, 0.01, 0.99, 500, 5000), shown, want)
        except (ZeroDivisionError, ValueError) as exc:
            if k >= 2:
                raise
            raise Mismatch(
                shown,
                want,
                crash(exc),
                "k <= 1 bins need no particles beyond the minimum: return min_particles before "
                "dividing by 9 (k - 1)",
            ) from None
        if got != want:
            hint = (
                "the bound is clamped: max(min_particles, min(n, max_particles))"
                if k >= 2
                else "k = 0 or 1 occupied bins: the bound is 0, so min_particles"
            )
            raise Mismatch(shown, want, got, hint)


SIZE_RAISES = (
    "ValueError naming the argument, for a negative or non-integer k, kld_err <= 0, kld_z "
    "outside (0.5, 1), or limits out of order"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "kld_sample_size",
    "bad input raises ValueError naming the argument: k = -1, k = 2.5, kld_err = 0, kld_z = 1, "
    "min_particles > max_particles",
)
def check_size_bad_input(fn: Fn) -> None:
    """The errors of the docstring; the message names the argument."""
    good: dict[str, Any] = {
        "k": 12,
        "kld_err": 0.01,
        "kld_z": 0.99,
        "min_particles": 100,
        "max_particles": 2000,
    }
    calls = [
        refusal("k", good, k=-1),
        refusal("k", good, k=2.5),
        refusal("kld_err", good, kld_err=0.0),
        refusal("kld_z", good, kld_z=1.0),
        refusal("min_particles", good, min_particles=3000),
    ]
    expect_refusals(fn, calls, SIZE_RAISES)
