"""The stored cases of notebook 02's checks, with their expected maps and mistakes' maps.

``labkit/data/fixtures/occupancy_mapping.json`` (:data:`FIXTURE`, written by hand) holds the
inputs: for each scan, every beam with its kind and its Bresenham cells.
``occupancy_mapping.derived.json`` holds the maps the kit's fixture builder computed from those
beams (:mod:`labkit.checks.fixtures`): the expected map of each case (:func:`expected_map`,
:meth:`LogCase.expected`) and the maps of typical wrong answers (:func:`mistake_maps`,
:meth:`LogCase.variants`), so that the feedback can name the mistake. Nothing here computes a
map.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from labkit.checks.fixtures import (
    FIXTURES_DIR,
    derived_case,
    load_fixture,
    stored_case,
    stored_changes,
    stored_floats,
    stored_grid,
)
from labkit.checks.helpers import FloatArray, Text
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

__all__ = [
    "ATOL",
    "BEAM_STRIDES",
    "FIXTURE",
    "LogCase",
    "MapCase",
    "beam_strides",
    "expected_map",
    "fixture",
    "log_case",
    "map_case",
    "mistake_maps",
]

FIXTURE = FIXTURES_DIR / "occupancy_mapping.json"
"""The hand-computed cases of notebook 02's checks."""

ATOL = 1e-9
"""Absolute tolerance of log-odds and probability comparisons."""

BEAM_STRIDES = {"stride": (1, 2, 3, 5)}
"""The beam strides a ``build_map`` case is checked with, when not 1 alone (its maps are
stored for each)."""


def fixture() -> dict[str, Any]:
    """The stored cases of notebook 02, by exercise (cached: do not modify them)."""
    return load_fixture(FIXTURE)


class MapCase:
    """One stored ``integrate_scan`` case, with fresh inputs on every construction."""

    def __init__(self, name: str, raw: dict[str, Any]) -> None:
        self.name, self.comment = name, raw["comment"]
        self.grid = GridSpec(**raw["grid"])
        self.pose = np.array(raw["pose"], dtype=np.float64)
        self.geometry = ScanGeometry(**raw["geometry"])
        self.ranges = stored_floats(raw["ranges"])
        self.params = MappingParams(**raw["params"])
        self.start = stored_grid(raw["start"], self.grid.shape)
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
    return MapCase(name, stored_case(FIXTURE, "integrate_scan", name))


def _derived_maps(exercise: str, name: str) -> dict[str, Any]:
    return derived_case("occupancy_mapping", exercise, name)


def expected_map(case: MapCase) -> FloatArray:
    """The map after ``case``'s scan, from the derived fixture (a new array)."""
    return stored_grid(_derived_maps("integrate_scan", case.name)["expected"], case.grid.shape)


def mistake_maps(case: MapCase, which: str) -> dict[str, FloatArray]:
    """The maps typical wrong answers give on ``case``, by mistake, in hint order.

    Parameters
    ----------
    case : MapCase
    which : str
        ``"likely_mistakes"``: the case's own, listed by hand as counts of increments per
        cell; ``"variants"``: the mistakes the fixture builder models on every case (those
        whose map differs from the expected one), then ``default_params``.

    Returns
    -------
    dict of str to ndarray of float64, shape (height, width)
    """
    maps = _derived_maps("integrate_scan", case.name)
    expected = stored_grid(maps["expected"], case.grid.shape)
    return {name: stored_changes(m, expected) for name, m in maps[which].items()}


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
            scan_ranges=np.array([stored_floats(s["ranges"]) for s in self.scans]),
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

    def _maps(self, stride: int) -> dict[str, Any]:
        strides: dict[str, Any] = _derived_maps("build_map", self.name)["strides"]
        if str(stride) not in strides:
            raise KeyError(f"no maps for beam_stride {stride} in case {self.name!r}")
        maps: dict[str, Any] = strides[str(stride)]
        return maps

    def expected(self, stride: int = 1) -> FloatArray:
        """The map ``build_map`` gives with ``beam_stride`` ``stride`` (of :func:`beam_strides`)."""
        return stored_grid(self._maps(stride)["expected"], self.grid.shape)

    def variants(self, stride: int = 1) -> dict[str, FloatArray]:
        """The maps typical wrong answers give with ``stride``, by mistake, in hint order."""
        expected = self.expected(stride)
        raw = self._maps(stride)["variants"]
        return {name: stored_changes(m, expected) for name, m in raw.items()}


def beam_strides(name: str) -> tuple[int, ...]:
    """The beam strides the ``build_map`` case ``name`` is checked with (see BEAM_STRIDES)."""
    return BEAM_STRIDES.get(name, (1,))


def log_case(name: str) -> LogCase:
    """A stored ``build_map`` case by name (``"one_scan"``, ``"sequence"``, ...)."""
    return LogCase(name, stored_case(FIXTURE, "build_map", name))
