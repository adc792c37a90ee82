"""The builders of the public checks' derived fixtures (``labkit/data/fixtures/*.derived.json``).

A public check must not compute an exercise's answer: a student could import it (and the check
would then only test the student against a copy of the answer written a second time). Where a
check needs the expected values of its fixed cases, or the values of typical mistakes to name
them, a builder here computes them once, on the instructors' side, and writes them to a derived
fixture that ships with labkit; the checks only read it (:mod:`labkit.checks.fixtures`). The
builders may use anything of the kit (the hand-made fixtures, the cases defined in the checks);
they are not part of the labkit package and never reach a student release.

Run ``python -m autograder.fixture_builders`` after changing a hand-made fixture or a check's
case; ``--check`` only says whether the committed files are current. ``tests/checks/
test_fixture_builders.py`` rebuilds every file in memory and compares it with the committed one.

=========================  ==============================================================
module                     writes
=========================  ==============================================================
``grids_and_bresenham``    ``grids_and_bresenham.derived.json``: grid_traversal's random
                           segments and the cells of their ends
``occupancy_mapping``      ``occupancy_mapping.derived.json``: expected maps of integrate_scan
                           and build_map, the maps of typical mistakes, logodds_to_prob values
``particle_filter``        ``particle_filter.derived.json``: expected values of notebook 04's
                           fixed cases, ips_likelihood's mistakes
``lidar_localization``     ``lidar_localization.derived.json``: notebook 05's distances,
                           log-likelihoods (the model beam by beam: ``lidar_scans``), KLD
                           bounds, filter steps, and their typical mistakes
``encoding``               (the JSON format they share)
=========================  ==============================================================
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from autograder.fixture_builders import (
    grids_and_bresenham,
    lidar_localization,
    occupancy_mapping,
    particle_filter,
)
from autograder.fixture_builders.encoding import render
from labkit.data import FIXTURES_DIR

__all__ = ["BUILDERS", "build_all", "derived_path", "stale", "write_all"]

BUILDERS: dict[str, Callable[[], dict[str, Any]]] = {
    "grids_and_bresenham": grids_and_bresenham.build,
    "occupancy_mapping": occupancy_mapping.build,
    "particle_filter": particle_filter.build,
    "lidar_localization": lidar_localization.build,
}
"""One builder per notebook with a derived fixture, by the fixture's name."""


def derived_path(name: str, folder: Path = FIXTURES_DIR) -> Path:
    """The derived fixture file of notebook ``name`` (``"occupancy_mapping"``)."""
    return folder / f"{name}.derived.json"


def build_all() -> dict[str, str]:
    """Every derived fixture's text, as it should be committed, by name."""
    return {name: render(build()) + "\n" for name, build in BUILDERS.items()}


def stale(folder: Path = FIXTURES_DIR) -> list[str]:
    """The names of the derived fixtures in ``folder`` that differ from a fresh build."""
    return [
        name
        for name, text in build_all().items()
        if not derived_path(name, folder).is_file()
        or derived_path(name, folder).read_text(encoding="utf-8") != text
    ]


def write_all(folder: Path = FIXTURES_DIR) -> list[Path]:
    """Write every derived fixture into ``folder``; the paths written (changed or not)."""
    written = []
    for name, text in build_all().items():
        path = derived_path(name, folder)
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written
