"""The stored cases of notebook 02's checks, and the model that gives their expected maps.

``labkit/data/fixtures/occupancy_mapping.json`` (:data:`FIXTURE`) lists, for each scan, every beam
with its kind and its Bresenham cells. :func:`add_beams` adds their increments to a map, as a
right answer does or (``variant``) as a typical wrong one does, so :func:`expected_map` and
:meth:`LogCase.expected` are the oracles of ``integrate_scan`` and ``build_map``, and their
variants the mistakes the feedback can name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.checks.helpers import FIXTURES_DIR, Text, load_fixture
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

__all__ = [
    "ATOL",
    "FIXTURE",
    "Beam",
    "FloatArray",
    "Fn",
    "LogCase",
    "MapCase",
    "add_beams",
    "counts_map",
    "expected_map",
    "fixture",
    "floats",
    "log_case",
    "map_case",
]

FIXTURE = FIXTURES_DIR / "occupancy_mapping.json"
"""The hand-computed cases of notebook 02's checks."""

ATOL = 1e-9
"""Absolute tolerance of log-odds and probability comparisons."""

Fn = Callable[..., Any]
FloatArray = NDArray[np.float64]


def fixture() -> dict[str, Any]:
    """The stored cases of notebook 02, by exercise (cached: do not modify them)."""
    return load_fixture(FIXTURE)


def floats(values: list[Any]) -> FloatArray:
    """Stored numbers as floats; the strings ``"nan"``, ``"inf"``, ``"-inf"`` stand for those."""
    return np.array([float(v) for v in values], dtype=np.float64)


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
    """Add the increments of ``beams`` (one scan) to ``out`` in place, as ``variant`` would."""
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


class MapCase:
    """One stored ``integrate_scan`` case, with fresh inputs on every construction."""

    def __init__(self, name: str, raw: dict[str, Any]) -> None:
        self.name, self.comment = name, raw["comment"]
        self.grid = GridSpec(**raw["grid"])
        self.pose = np.array(raw["pose"], dtype=np.float64)
        self.geometry = ScanGeometry(**raw["geometry"])
        self.ranges = floats(raw["ranges"])
        self.params = MappingParams(**raw["params"])
        start = np.full(self.grid.shape, float(raw["start"]["fill"]))
        for ix, iy, v in raw["start"]["cells"]:
            start[iy, ix] = v
        self.start = start
        self.beams = [Beam(b) for b in raw["beams"]]
        self.mistakes: dict[str, list[list[float]]] = raw.get("likely_mistakes", {})

    def args(self) -> tuple[Any, ...]:
        """The arguments of ``integrate_scan``, copies the student may not harm."""
        return (
            self.start.copy(),
            self.grid,
            self.pose.copy(),
            self.ranges.copy(),
            self.geometry,
            self.params,
        )

    def shown(self) -> Text:
        """The case as the report shows it: grid, pose, ranges, geometry, parameters."""
        g, geo = self.grid, self.geometry
        ranges = ", ".join(f"{v:g}" for v in self.ranges)
        x, y, th = self.pose
        u = self.params.usable_range
        usable = f"; usable_range {u:g}" if math.isfinite(u) else ""
        return Text(
            f"case {self.name!r} (labkit/data/fixtures/occupancy_mapping.json): grid {g.width} x "
            f"{g.height} cells of {g.resolution:g} m, origin ({g.origin_x:g}, {g.origin_y:g}); "
            f"pose ({x:g}, {y:g}, {th:.4g}); ranges [{ranges}]; beams from {geo.angle_min:.4g} "
            f"every {geo.angle_increment:.4g} rad, valid in [{geo.range_min:g}, "
            f"{geo.range_max:g}]; l_occ {self.params.l_occ:.4g}, l_free {self.params.l_free:.4g},"
            f" clamp [{self.params.l_min:g}, {self.params.l_max:g}]{usable}"
        )


def map_case(name: str) -> MapCase:
    """A stored ``integrate_scan`` case by name (``"one_beam"``, ``"two_beams"``, ...)."""
    cases = fixture()["integrate_scan"]
    if name not in cases:
        raise KeyError(f"no integrate_scan case {name!r} in {FIXTURE} (known: {sorted(cases)})")
    return MapCase(name, cases[name])


def expected_map(case: MapCase, variant: str = "") -> FloatArray:
    """The map after ``case``'s scan (``variant``: what a typical wrong answer gives)."""
    out = case.start.copy()
    add_beams(out, case.beams, case.params, variant=variant)
    if variant != "no_clamp":
        np.clip(out, case.params.l_min, case.params.l_max, out=out)
    return out


def counts_map(case: MapCase, counts: list[list[float]]) -> FloatArray:
    """The map after ``case``'s scan from stored ``[ix, iy, n_free, n_occ]`` counts, clamped."""
    out = case.start.copy()
    for ix, iy, n_free, n_occ in counts:
        out[int(iy), int(ix)] += n_free * case.params.l_free + n_occ * case.params.l_occ
    return np.clip(out, case.params.l_min, case.params.l_max)


class LogCase:
    """One stored ``build_map`` case: a tiny RunLog and the beams of every scan."""

    def __init__(self, name: str, raw: dict[str, Any]) -> None:
        self.name, self.comment = name, raw["comment"]
        self.grid = GridSpec(**raw["grid"])
        self.geometry = ScanGeometry(**raw["geometry"])
        self.params = MappingParams(**raw["params"])
        self.scans = raw["scans"]
        self.mistakes: dict[str, list[list[dict[str, Any]]]] = raw.get("likely_mistakes", {})

    def log(self) -> RunLog:
        """A fresh tiny RunLog of the stored scans, 0.1 s apart."""
        n = len(self.scans)
        return RunLog(
            name=f"check-{self.name}",
            source="labkit.checks",
            scan_geometry=self.geometry,
            scan_t=np.arange(n, dtype=np.float64) * 0.1,
            scan_ranges=np.array([floats(s["ranges"]) for s in self.scans]),
            scan_pose=np.array([s["pose"] for s in self.scans], dtype=np.float64),
            scan_odom_pose=np.array([s["odom_pose"] for s in self.scans], dtype=np.float64),
        )

    def shown(self, stride: int | None = None) -> Text:
        """The case as the report shows it (with ``beam_stride``, when given)."""
        g = self.grid
        st = "" if stride is None else f", beam_stride={stride}"
        return Text(
            f"case {self.name!r} (labkit/data/fixtures/occupancy_mapping.json): {len(self.scans)} "
            f"scan(s) of {self.geometry.n_beams} beam(s); grid {g.width} x {g.height} cells of "
            f"{g.resolution:g} m; p_prior {self.params.p_prior}, clamp [{self.params.l_min:g}, "
            f"{self.params.l_max:g}]{st}"
        )

    def expected(
        self,
        scans: list[list[dict[str, Any]]] | None = None,
        *,
        stride: int = 1,
        offset: int = 0,
        prior: bool = True,
        clamp: str = "scan",
    ) -> FloatArray:
        """The map after the stored beams (or ``scans``), as ``build_map`` (or a mistake) gives."""
        p = self.params
        out = np.full(self.grid.shape, p.l_prior if prior else 0.0)
        lists = scans if scans is not None else [s["beams"] for s in self.scans]
        for beams in lists:
            add_beams(out, [Beam(b) for b in beams[offset::stride]], p)
            if clamp == "scan":
                np.clip(out, p.l_min, p.l_max, out=out)
        if clamp == "end":
            np.clip(out, p.l_min, p.l_max, out=out)
        return out


def log_case(name: str) -> LogCase:
    """A stored ``build_map`` case by name (``"one_scan"``, ``"sequence"``, ...)."""
    cases = fixture()["build_map"]
    if name not in cases:
        raise KeyError(f"no build_map case {name!r} in {FIXTURE} (known: {sorted(cases)})")
    return LogCase(name, cases[name])
