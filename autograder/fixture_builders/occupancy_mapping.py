"""The derived fixture of notebook 02's checks: expected maps and the maps of typical mistakes.

The hand-made ``labkit/data/fixtures/occupancy_mapping.json`` lists every beam of its scans as
traced (its kind and its Bresenham cells). :func:`add_beams` turns those lists into map
increments, as a right answer does or, with ``variant``, as a typical wrong one does; the
checks compare a student's map with the expected map and, when it is wrong, with the variants,
to name the mistake. That model computes ``integrate_scan``'s answer, so it lives here, on the
instructors' side, and the checks read only the maps it wrote (``occupancy_mapping.derived.
json``). ``tests/checks/test_mapping_checks.py`` compares the expected maps with the reference
solutions, and ``tests/checks/test_fixture_builders.py`` rebuilds the file and compares it with
the committed one.

Also here: the expected values of ``logodds_to_prob`` on its two fixed inputs.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from autograder.fixture_builders.encoding import changes_json, floats_json, grid_json
from labkit.checks.occupancy_mapping.cases import (
    ATOL,
    LogCase,
    MapCase,
    beam_strides,
    fixture,
    log_case,
    map_case,
)
from labkit.checks.occupancy_mapping.logodds import L2P_GRID, L2P_STABLE
from labkit.mapping import MappingParams

__all__ = ["DERIVED", "Beam", "add_beams", "build", "log_map", "scan_map"]

FloatArray = NDArray[np.float64]

DERIVED = (
    "hit_free",
    "hit_both",
    "no_return_hit",
    "no_return_ignored",
    "range_max_exclusive",
    "beyond_usable_hit",
    "beyond_usable_ignored",
    "usable_range_exclusive",
    "endpoint_excluded",
    "robot_cell_skipped",
    "seed_uncleared",
    "duplicates_once",
    "wrap_around",
    "per_beam_clamp",
    "no_clamp",
)
"""The typical mistakes of ``integrate_scan`` that :func:`add_beams` models, in hint order."""


class Beam:
    """One traced beam of a fixture case: its kind and its cells ``(n, 2)`` ``[ix, iy]``.

    Kinds: ``hit`` (a valid reading up to the usable range, its last cell occupied),
    ``beyond_usable`` (a valid reading beyond ``params.usable_range``, traced to it, all free),
    ``no_return`` (traced to ``min(range_max, usable_range)``, all free), ``invalid``.
    """

    def __init__(self, raw: dict[str, Any]) -> None:
        self.kind: str = raw["kind"]
        self.cells = np.array(raw["cells"], dtype=np.int64).reshape(-1, 2)
        self.at_range_max: bool = bool(raw.get("at_range_max", False))
        self.at_usable_range: bool = bool(raw.get("at_usable_range", False))

    @property
    def hit(self) -> bool:
        """Whether the beam's last cell is occupied."""
        return self.kind == "hit"


def add_beams(
    out: FloatArray,
    beams: list[Beam],
    params: MappingParams,
    *,
    variant: str = "",
) -> FloatArray:
    """Add the increments of ``beams`` (one scan) to ``out`` in place, as ``variant`` would.

    Parameters
    ----------
    out : ndarray of float64, shape (height, width)
        The map, indexed ``[iy, ix]``; changed in place.
    beams : list of Beam
        One scan's beams, as traced.
    params : MappingParams
        ``l_occ``, ``l_free`` and (for ``per_beam_clamp``) the clamp.
    variant : str
        ``""`` for the right answer, else one of :data:`DERIVED` but ``no_clamp`` (the
        caller's clamp); ``wrap_around`` raises IndexError where numpy would.

    Returns
    -------
    ndarray
        ``out``.
    """
    h, w = out.shape
    earlier: list[NDArray[Any]] = []  # the seed's never-cleared vectors (cells, int)
    last_seen: dict[tuple[int, int], float] = {}
    for beam in beams:
        cells, hit = beam.cells, beam.hit
        if beam.kind == "invalid" or (variant == "no_return_ignored" and beam.kind == "no_return"):
            continue
        if variant == "beyond_usable_ignored" and beam.kind == "beyond_usable":
            continue
        if variant == "no_return_hit" and beam.kind == "no_return":
            hit = True
        if variant == "beyond_usable_hit" and beam.kind == "beyond_usable":
            hit = True
        if variant == "range_max_exclusive" and beam.at_range_max:
            hit = False
        if variant == "usable_range_exclusive" and beam.at_usable_range:
            hit = False
        if variant == "endpoint_excluded":
            cells = cells[:-1]
        if variant == "robot_cell_skipped":
            cells = cells[1:]
        inc = np.full(cells.shape[0], params.l_free)
        if hit and inc.size:
            inc[-1] = params.l_free if variant == "hit_free" else params.l_occ
            if variant == "hit_both":
                inc[-1] += params.l_free
        if variant == "seed_uncleared":
            earlier.append(cells)
            cells = np.concatenate(earlier)
            inc = np.full(cells.shape[0], params.l_free)
            if hit:
                inc[-1] = params.l_occ
        ix, iy = cells[:, 0], cells[:, 1]
        if variant == "wrap_around":
            if np.any(ix >= w) or np.any(iy >= h):
                raise IndexError("outside")
            ix, iy = ix % w, iy % h
        keep = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
        if variant == "duplicates_once":
            for x, y, v in zip(ix[keep], iy[keep], inc[keep], strict=True):
                last_seen[(int(x), int(y))] = float(v)
            continue
        np.add.at(out, (iy[keep], ix[keep]), inc[keep])
        if variant == "per_beam_clamp":
            np.clip(out, params.l_min, params.l_max, out=out)
    for (x, y), v in last_seen.items():
        out[y, x] += v
    return out


# ------------------------------------------------------------------------------ integrate_scan
def _scan_beams(case: MapCase) -> list[Beam]:
    return [Beam(b) for b in fixture()["integrate_scan"][case.name]["beams"]]


def scan_map(case: MapCase, variant: str = "", params: MappingParams | None = None) -> FloatArray:
    """The map after ``case``'s scan, as a right answer (or ``variant``) gives it.

    Parameters
    ----------
    case : MapCase
    variant : str
        One of :data:`DERIVED`, or ``""``.
    params : MappingParams, optional
        Instead of the case's own (the mistake of ignoring them).

    Returns
    -------
    ndarray of float64, shape (height, width)
    """
    p = case.params if params is None else params
    out = case.start.copy()
    add_beams(out, _scan_beams(case), p, variant=variant)
    if variant != "no_clamp":
        np.clip(out, p.l_min, p.l_max, out=out)
    return out


def _counts_map(case: MapCase, counts: list[list[float]]) -> FloatArray:
    """The map after ``case``'s scan from stored ``[ix, iy, n_free, n_occ]`` counts, clamped."""
    out = case.start.copy()
    for ix, iy, n_free, n_occ in counts:
        out[int(iy), int(ix)] += n_free * case.params.l_free + n_occ * case.params.l_occ
    return np.clip(out, case.params.l_min, case.params.l_max)


def integrate_scan_case(name: str) -> dict[str, Any]:
    """The stored maps of one ``integrate_scan`` case.

    Returns
    -------
    dict
        ``expected`` (``{fill, cells}``); ``likely_mistakes``, the maps of the case's
        hand-listed mistakes; ``variants``, the maps of :data:`DERIVED` that differ from the
        expected one (in that order), then ``default_params`` (the case's parameters
        ignored) when the case has its own; the mistakes' maps as their changes from the
        expected map.
    """
    case = map_case(name)
    fill = float(fixture()["integrate_scan"][name]["start"]["fill"])
    expected = scan_map(case)
    variants = {}
    for variant in DERIVED:
        try:
            alt = scan_map(case, variant)
        except IndexError:
            continue
        if not np.allclose(alt, expected, atol=ATOL):
            variants[variant] = changes_json(alt, expected)
    default = MappingParams()
    if case.params != default:
        variants["default_params"] = changes_json(scan_map(case, params=default), expected)
    return {
        "expected": grid_json(expected, fill),
        "likely_mistakes": {
            mistake: changes_json(_counts_map(case, counts), expected)
            for mistake, counts in case.mistakes.items()
        },
        "variants": variants,
    }


# ---------------------------------------------------------------------------------- build_map
def log_map(
    case: LogCase,
    scans: list[list[dict[str, Any]]] | None = None,
    *,
    stride: int = 1,
    offset: int = 0,
    prior: bool = True,
    clamp: str = "scan",
) -> FloatArray:
    """The map after the stored beams (or ``scans``), as ``build_map`` (or a mistake) gives it.

    Parameters
    ----------
    case : LogCase
    scans : list of list of dict, optional
        The beams of each scan (a stored mistake's); the case's own by default.
    stride, offset : int
        Keep the beams ``offset``, ``offset + stride``, ... of every scan.
    prior : bool
        Start from ``params.l_prior`` (else from 0).
    clamp : str
        ``"scan"`` after every scan, ``"end"`` once at the end, ``"none"``.

    Returns
    -------
    ndarray of float64, shape (height, width)
    """
    p = case.params
    out = np.full(case.grid.shape, p.l_prior if prior else 0.0)
    lists = scans if scans is not None else [s["beams"] for s in case.scans]
    for beams in lists:
        add_beams(out, [Beam(b) for b in beams[offset::stride]], p)
        if clamp == "scan":
            np.clip(out, p.l_min, p.l_max, out=out)
    if clamp == "end":
        np.clip(out, p.l_min, p.l_max, out=out)
    return out


def _log_variants(case: LogCase, stride: int) -> dict[str, FloatArray]:
    """The maps of ``build_map``'s typical mistakes, in the order their hints are tried."""
    scans = [s["beams"] for s in case.scans]
    variants = {
        "prior_ignored": log_map(case, stride=stride, prior=False),
        "clamp_end": log_map(case, stride=stride, clamp="end"),
        "no_clamp": log_map(case, stride=stride, clamp="none"),
        "last_scan_only": log_map(case, scans[-1:], stride=stride),
        "first_scan_only": log_map(case, scans[:1], stride=stride),
    }
    if stride > 1:
        variants["stride_ignored"] = log_map(case)
        variants["stride_offset"] = log_map(case, stride=stride, offset=stride - 1)
    for name, beams in case.mistakes.items():  # "odom_pose", "stride_ignored_2", ...
        key = name.rsplit("_", 1)[0] if name[-1].isdigit() else name
        if name[-1].isdigit() and int(name.rsplit("_", 1)[1]) != stride:
            continue
        variants[key] = log_map(case, beams)
    return variants


def build_map_case(name: str) -> dict[str, Any]:
    """The stored maps of one ``build_map`` case, for each stride it is checked with.

    Returns
    -------
    dict
        ``{"strides": {"1": {"expected": map, "variants": {name: changes}}, ...}}``; the
        variants that differ from the expected map only, in the order their hints are tried.
    """
    case = log_case(name)
    fill = case.params.l_prior
    strides = {}
    for stride in beam_strides(name):
        expected = log_map(case, stride=stride)
        strides[str(stride)] = {
            "expected": grid_json(expected, fill),
            "variants": {
                key: changes_json(alt, expected)
                for key, alt in _log_variants(case, stride).items()
                if not np.allclose(alt, expected, atol=ATOL)
            },
        }
    return {"strides": strides}


# ---------------------------------------------------------------------------- logodds_to_prob
def logodds_to_prob_cases() -> dict[str, Any]:
    """Probabilities of the two fixed inputs of ``logodds_to_prob``'s checks.

    Returns
    -------
    dict
        ``stable`` (huge log-odds, computed on the input clipped to +-700, where the logistic
        is 0 or 1 to the last bit) and ``grid`` (201 log-odds in [-30, 30]).
    """
    stable = 1.0 / (1.0 + np.exp(-np.clip(L2P_STABLE, -700, 700)))
    grid = 1.0 / (1.0 + np.exp(-L2P_GRID))
    return {
        "stable": {"logodds": floats_json(L2P_STABLE), "expected": floats_json(stable)},
        "grid": {"expected": floats_json(grid)},  # of np.linspace(-30, 30, 201)
    }


def build() -> dict[str, Any]:
    """The whole ``occupancy_mapping.derived.json``.

    Returns
    -------
    dict
        ``comment``, ``logodds_to_prob``, ``integrate_scan`` and ``build_map``.
    """
    data = fixture()
    return {
        "comment": (
            "Derived from occupancy_mapping.json by autograder/fixture_builders/"
            "occupancy_mapping.py (python -m autograder.fixture_builders): do not edit. Maps "
            "are {fill, cells: [[ix, iy, value], ...]}, every cell fill but those listed. "
            "integrate_scan: the expected map, the maps of the case's likely_mistakes and of "
            "the typical mistakes the builder models (variants, those that differ from the "
            "expected map), as their changes from the expected map. build_map: the same for "
            "each beam stride a case is checked with. "
            "logodds_to_prob: the probabilities of the checks' two fixed inputs."
        ),
        "logodds_to_prob": logodds_to_prob_cases(),
        "integrate_scan": {name: integrate_scan_case(name) for name in data["integrate_scan"]},
        "build_map": {name: build_map_case(name) for name in data["build_map"]},
    }
