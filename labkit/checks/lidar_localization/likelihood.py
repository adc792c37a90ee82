"""Public checks of ``scan_log_likelihood`` (notebook 05): the likelihood-field scan model.

The cases run on the room's grid with a made-up field (any map of distances is a field: its
values differ from cell to cell, so that a wrong cell shows), a few particles near the room's
centre and short scans. The expected log-likelihoods, and those of typical mistakes, are stored
by the fixture builder: sigma squared where sigma goes (or the other way round), the density's
``1 / (sigma sqrt(2 pi))`` or ``z_rand / z_max`` left out, the likelihood instead of its log,
the laser's mounting offset forgotten or not turned with the particle, max-range readings
scored as hits, every beam used instead of ``max_beams``, the tempering power ignored, end
points off the map clipped onto its border. Rows and columns swapped in the look-up
(``field[ix, iy]``) usually crash on this map, which is wider than it is high: the check says so.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.core import Mismatch, public_check
from labkit.checks.fixtures import stored_floats
from labkit.checks.helpers import FloatArray, Fn, Text, crash
from labkit.checks.lidar_localization.common import (
    PI,
    ROOM_GRID,
    as_floats,
    expect_shape,
    grid_text,
    quiet,
    rows_text,
    stored,
)
from labkit.checks.recurring import expect_refusals, expect_unchanged, refusal
from labkit.localization import MCLParams
from labkit.scan import ScanGeometry

_IX, _IY = np.meshgrid(np.arange(ROOM_GRID.width), np.arange(ROOM_GRID.height))
SCAN_FIELD = np.round(((7 * _IX + 3 * _IY) % 11) * 0.17, 2)
"""A made-up field on the room's grid, metres in [0, 1.7]: neighbouring cells differ."""
FAR_FIELD = np.minimum(SCAN_FIELD + 1.2, 2.0)
"""The field of the log-space check: every end point 1.2 m or more from an obstacle."""
PARTICLES = np.array(
    [
        [0.53, 1.46, 0.0],
        [0.62, 1.41, 0.4],
        [0.38, 1.6, -1.1],
        [0.55, 1.37, 2.9],
        [0.44, 1.55, -2.6],
    ]
)
"""Five particles near the room's centre (0.5, 1.5)."""
GEOMETRY = ScanGeometry(-PI, PI / 4, 8, 0.1, 3.5)
RANGES = np.array([0.31, 0.52, 0.58, 0.44, 0.56, 0.27, 0.49, 0.4])
"""An 8-beam scan whose end points stay inside the room from every particle."""
LASER = np.array([0.2, -0.1, 0.3])
"""The mounting case's laser: 0.2 m ahead, 0.1 m to the right, turned 0.3 rad left."""
SHORT_GEOMETRY = ScanGeometry(-PI, PI / 4, 8, 0.1, 1.0)
INVALID_RANGES = np.array([0.4, math.nan, 1.0, math.inf, 0.05, 0.6, 1.7, -math.inf])
"""Two hits (beams 0 and 5); a dropout, a max-range reading (exactly range_max 1.0), +inf,
a reading below range_min, one beyond range_max, -inf: none of these carries a hit."""
GEOMETRY60 = ScanGeometry(-PI, 2 * PI / 60, 60, 0.1, 3.5)
RANGES60 = np.round(0.45 + 0.15 * np.sin(np.arange(60) * 0.7), 3)
PARAMS60 = MCLParams(z_rand=0.0, max_beams=60)
GEOMETRY36 = ScanGeometry(-PI, 2 * PI / 36, 36, 0.1, 3.5)
RANGES36 = np.round(0.4 + 0.12 * np.cos(np.arange(36) * 1.3), 3)
PARAMS36 = MCLParams(max_beams=9, likelihood_power=0.5)
EDGE_PARTICLES = np.array(
    [[-0.85, 0.62, PI / 2], [1.88, 2.4, 0.0], [0.513, 0.55, -PI / 2], [1.91, 0.61, PI / 4]]
)
"""Particles near the room's border: some end points leave the map on every side."""
NO_LASER = np.zeros(3)

MODEL_HINT = (
    "log p(z | x) = sum over the used beams of log(z_hit N(d; 0, sigma_hit) + z_rand / z_max), "
    "with N the normal density exp(-d^2 / (2 sigma^2)) / (sigma sqrt(2 pi)), d = field[iy, ix] "
    "at the beam's end point and z_max = geometry.range_max"
)
MISTAKE_HINTS = {
    "sigma_squared_normaliser": (
        "the normal density is exp(-d^2 / (2 sigma^2)) / (sigma sqrt(2 pi)): sigma, not sigma^2, "
        "in front"
    ),
    "sigma_in_exponent": (
        "the exponent is -d^2 / (2 sigma^2): divide by the variance sigma^2, not by sigma"
    ),
    "variance_for_sigma": (
        "sigma_hit is a standard deviation (metres), not a variance: exp(-d^2 / (2 sigma^2)) / "
        "(sigma sqrt(2 pi))"
    ),
    "no_normaliser": (
        "the hit part is z_hit times the normal *density*, with its 1 / (sigma sqrt(2 pi)): "
        "without it the hits weigh too little against z_rand / z_max"
    ),
    "no_random_part": (
        "add the random-reading part z_rand / z_max to each beam's likelihood before the log: it "
        "keeps one bad beam from ruling out a good pose"
    ),
    "z_rand_not_divided": "the random part is a density over [0, z_max]: z_rand / z_max",
    "mean_over_beams": "sum the beams' log-likelihoods, do not average them",
    "likelihood": (
        "return the log-likelihood: the sum of the beams' logs, not the product of their "
        "likelihoods (which underflows to 0 for a few dozen beams)"
    ),
    "rounded_cells": (
        "an end point's cell is floor((x - origin_x) / resolution), not the nearest integer"
    ),
    "heading_ignored": (
        "a beam points at the particle's heading plus its angle: theta + laser yaw + angle"
    ),
    "mount_ignored": (
        "the laser sits at laser_pose on the robot, not at its centre: a beam ends at (lx + r "
        "cos(lyaw + a), ly + r sin(lyaw + a)) in the robot frame, then that point is turned "
        "by the particle's heading and moved to its position"
    ),
    "mount_unrotated": (
        "the laser's offset (lx, ly) is in the robot frame: turn it with the particle's heading "
        "before adding it, (x + c lx - s ly, y + s lx + c ly)"
    ),
    "mount_yaw_ignored": "the laser's yaw turns every beam: the direction is theta + lyaw + a",
    "max_range_counted": (
        "a reading r >= range_max is a max-range reading: nothing was hit, so skip it (AMCL "
        "does); only finite readings in [range_min, range_max) carry a hit"
    ),
    "invalid_scored": (
        "skip every reading that carries no hit (nan, inf, below range_min, at or beyond "
        "range_max): it says nothing about where the walls are, so it adds nothing"
    ),
    "beyond_clipped": (
        "a reading at or beyond range_max carries no hit: skip it instead of ending the beam "
        "at range_max"
    ),
    "all_beams": (
        "use params.max_beams beams of the scan, evenly spaced: beam_indices(geometry.n_beams, "
        "params.max_beams) from labkit.localization"
    ),
    "first_beams": (
        "take the max_beams beams evenly spaced over the whole scan (beam_indices), not the first "
        "max_beams of them"
    ),
    "stride_max_beams": (
        "max_beams is how many beams to use, not a stride: beam_indices(n_beams, max_beams)"
    ),
    "power_ignored": (
        "multiply the sum by params.likelihood_power (the tempering: the product of the beams' "
        "likelihoods raised to that power)"
    ),
    "power_divided": "the tempered log-likelihood is likelihood_power * sum, not sum / power",
    "clipped_to_edge": (
        "an end point outside the map is params.max_dist from any obstacle as far as the map "
        "knows: use d = max_dist there, not the value of the border cell"
    ),
    "int_truncation": (
        "an end point's cell is np.floor((x - origin_x) / resolution): int() and astype(int) "
        "truncate towards 0, so an end point just left of or below the map lands in cell 0 "
        "instead of off the map"
    ),
}
"""The hints of the stored mistakes' log-likelihoods, tried in order."""
SWAPPED_HINT = (
    "an index went out of range: the field is indexed field[iy, ix] (rows are y), and an end "
    "point outside the map gets d = params.max_dist instead of a look-up"
)


def _shown(
    particles: FloatArray,
    ranges: FloatArray,
    geometry: ScanGeometry,
    laser: FloatArray,
    field: str,
    params: MCLParams,
) -> Text:
    g = geometry
    p = params
    return Text(
        f"particles={rows_text(particles, 3)}, ranges={rows_text(ranges, 3)}, "
        f"geometry=ScanGeometry({g.angle_min:.4g}, {g.angle_increment:.4g}, {g.n_beams}, "
        f"{g.range_min:g}, {g.range_max:g}), laser_pose={laser.tolist()}, field={field}, "
        f"grid={grid_text(ROOM_GRID)}, params=MCLParams(z_hit={p.z_hit}, z_rand={p.z_rand}, "
        f"sigma_hit={p.sigma_hit}, max_dist={p.max_dist}, max_beams={p.max_beams}, "
        f"likelihood_power={p.likelihood_power})"
    )


def _call(fn: Fn, args: tuple[Any, ...], shown: Text) -> FloatArray:
    """The student's log-likelihoods as floats, shape (N,); an IndexError explained."""
    n = args[0].shape[0]
    expected = Text(f"{n} log-likelihoods, shape ({n},)")
    fresh = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
    try:
        got = quiet(fn, *fresh)
    except IndexError as exc:
        raise Mismatch(shown, expected, crash(exc), SWAPPED_HINT) from None
    arr = as_floats(got, shown, expected, f"a float array of shape ({n},), one per particle")
    expect_shape(arr, (n,), shown, expected, got, "one log-likelihood per particle")
    return arr


def _mistake(got: FloatArray, want: FloatArray, candidates: dict[str, Any]) -> str:
    """The hint of the first stored mistake ``got`` equals, else the model's formula."""
    with np.errstate(all="ignore"):
        if np.all(got > 0) and np.allclose(np.log(got), want, rtol=0, atol=1e-6):
            return MISTAKE_HINTS["likelihood"]
    if np.any(np.isneginf(got)):
        return (
            "-inf: the product of the beams' likelihoods underflowed to 0 before the log. Sum "
            "the beams' log-likelihoods instead of multiplying their likelihoods"
        )
    if not np.all(np.isfinite(got)):
        return "some log-likelihoods are nan or inf: " + MODEL_HINT
    for name, values in candidates.items():
        if np.allclose(got, stored_floats(values), rtol=1e-9, atol=1e-9):
            return MISTAKE_HINTS[name]
    return MODEL_HINT


def _expect(
    fn: Fn,
    case: str,
    args: tuple[Any, ...],
    field: str,
) -> None:
    """Compare the student's log-likelihoods with the stored case (its inputs checked)."""
    particles, ranges, geometry, laser, field_values, _, params = args
    inputs = {"particles": particles, "ranges": ranges, "laser_pose": laser}
    if field_values is not SCAN_FIELD:  # the made-up field is defined once, here
        inputs["field"] = field_values
    stored_case = stored("scan_log_likelihood", case, **inputs)
    shown = _shown(particles, ranges, geometry, laser, field, params)
    got = _call(fn, args, shown)
    want = stored_floats(stored_case["expected"])
    if not np.allclose(got, want, rtol=1e-9, atol=1e-9):
        raise Mismatch(shown, want, got, _mistake(got, want, stored_case["mistakes"]))


def _args(
    particles: FloatArray = PARTICLES,
    ranges: FloatArray = RANGES,
    geometry: ScanGeometry = GEOMETRY,
    laser: FloatArray = NO_LASER,
    field: FloatArray = SCAN_FIELD,
    params: MCLParams | None = None,
) -> tuple[Any, ...]:
    return particles, ranges, geometry, laser, field, ROOM_GRID, params or MCLParams()


@public_check(
    "scan_log_likelihood",
    "one value per particle: the sum over the beams of log(z_hit N(d; 0, sigma_hit) + "
    "z_rand / z_max), d looked up at field[iy, ix]",
)
def check_scan_values(fn: Fn) -> None:
    """Five particles, an 8-beam scan, the laser at the robot's centre, AMCL's defaults."""
    _expect(fn, "values", _args(), "the made-up field")


@public_check(
    "scan_log_likelihood",
    "the laser's mounting offset: beams start at laser_pose in the robot frame, turned with the "
    "particle",
)
def check_scan_mount(fn: Fn) -> None:
    """The same scan from a laser 0.2 m ahead, 0.1 m right, turned 0.3 rad."""
    _expect(fn, "mount", _args(laser=LASER), "the made-up field")


@public_check(
    "scan_log_likelihood",
    "beams that carry no hit are skipped: nan, inf, below range_min and max-range readings "
    "(r >= range_max)",
)
def check_scan_invalid(fn: Fn) -> None:
    """Two hits among eight readings, range_max 1 m (one reading exactly 1.0)."""
    _expect(
        fn,
        "invalid",
        _args(ranges=INVALID_RANGES, geometry=SHORT_GEOMETRY),
        "the made-up field",
    )


@public_check(
    "scan_log_likelihood",
    "60 beams, each 1.2 m or more from an obstacle, z_rand 0: finite log-likelihoods (a product "
    "of likelihoods underflows to 0)",
)
def check_scan_log_space(fn: Fn) -> None:
    """The sum of 60 logs of about e^-30 each: a product would be 0 and its log -inf."""
    args = _args(ranges=RANGES60, geometry=GEOMETRY60, field=FAR_FIELD, params=PARAMS60)
    _expect(fn, "log_space", args, "the made-up field + 1.2 m, capped at 2")


@public_check(
    "scan_log_likelihood",
    "params.max_beams beams evenly spaced (labkit.localization.beam_indices), the sum times "
    "params.likelihood_power",
)
def check_scan_beams_and_power(fn: Fn) -> None:
    """A 36-beam scan, max_beams 9 (beams 0, 4, ..., 32), likelihood_power 0.5."""
    args = _args(ranges=RANGES36, geometry=GEOMETRY36, params=PARAMS36)
    _expect(fn, "beams_and_power", args, "the made-up field")


@public_check(
    "scan_log_likelihood",
    "an end point outside the map is params.max_dist from an obstacle (no look-up)",
)
def check_scan_off_map(fn: Fn) -> None:
    """Particles near the border: end points leave the map on all four sides."""
    _expect(fn, "off_map", _args(particles=EDGE_PARTICLES), "the made-up field")


@public_check(
    "scan_log_likelihood",
    "one particle works; a scan without a usable beam scores 0; the inputs are unchanged",
)
def check_scan_shape_and_inputs(fn: Fn) -> None:
    """N = 1; every reading invalid; no argument array modified."""
    _call(fn, _args(particles=PARTICLES[:1]), Text("one particle, the 8-beam scan"))
    none = np.array([math.nan, math.inf, 3.5, 0.01, -1.0, 7.0, math.nan, 3.5])
    args = _args(ranges=none)
    shown = _shown(PARTICLES, none, GEOMETRY, NO_LASER, "the made-up field", MCLParams())
    got = _call(fn, args, shown)
    if not np.array_equal(got, np.zeros(PARTICLES.shape[0])):
        raise Mismatch(
            shown,
            Text("[0, 0, 0, 0, 0]"),
            got,
            "without a single usable beam the scan says nothing: every particle scores 0 "
            "(sum over no beams), not nan",
        )
    args = _args(laser=LASER)
    given = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
    quiet(fn, *given)
    for name, k in (("particles", 0), ("ranges", 1), ("laser_pose", 3), ("field", 4)):
        expect_unchanged(args[k], given[k], Text("the mounting case"), name)


SCAN_RAISES = (
    "ValueError naming the argument: malformed or non-finite particles or laser pose, ranges of "
    "another length than the geometry's beams, a field not of the grid's shape or with negative "
    "or non-finite distances, arguments of the wrong type"
)
"""The stub's Raises section, in the hints of the bad-input check."""


@public_check(
    "scan_log_likelihood",
    "bad input raises ValueError naming the argument: particles (N, 2) or with nan, 7 readings "
    "for 8 beams, laser_pose (2,), a transposed or negative field, params=None",
)
def check_scan_bad_input(fn: Fn) -> None:
    """The errors of the docstring; the message names the argument."""
    with_nan = PARTICLES[:3].copy()
    with_nan[1, 0] = math.nan
    negative = SCAN_FIELD.copy()
    negative[3, 4] = -0.2
    good = dict(
        zip(
            ("particles", "ranges", "geometry", "laser_pose", "field", "grid", "params"),
            _args(particles=PARTICLES[:3]),
            strict=True,
        )
    )
    calls = [
        refusal("particles", good, particles=PARTICLES[:3, :2].copy()),
        refusal("particles", good, particles=with_nan),
        refusal("ranges", good, ranges=RANGES[:7].copy()),
        refusal("laser_pose", good, laser_pose=np.array([0.2, 0.0])),
        refusal("field", good, field=SCAN_FIELD.T.copy()),
        refusal("field", good, field=negative),
        refusal("params", good, params=None),
    ]
    expect_refusals(fn, calls, SCAN_RAISES)
