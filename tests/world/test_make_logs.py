"""Tests for labkit.world.make_logs: every run is shipped, documented and regenerates exactly."""

from __future__ import annotations

import math
import re

import pytest

from labkit.world import Scripted, load_log
from labkit.world.make_logs import LOGS_DIR, RUNS, Kidnap, RunSpec


def test_shipped_log_regenerates_bit_identically():
    spec = min(RUNS, key=lambda r: r.duration)
    path = LOGS_DIR / f"{spec.name}.npz"
    assert spec.simulate().same_data(load_log(path))


def test_every_run_is_shipped():
    for spec in RUNS:
        log = load_log(LOGS_DIR / f"{spec.name}.npz")
        assert log.name == spec.name
        assert log.metadata["world"] == spec.world
        assert log.duration == pytest.approx(spec.duration)


def test_every_run_is_documented_and_small_and_no_file_is_stale():
    readme = (LOGS_DIR / "README.md").read_text(encoding="utf-8")
    names = {spec.name for spec in RUNS}
    for name in names:
        assert f"`{name}`" in readme, f"run {name} is not described in labkit/data/logs/README.md"
        assert (LOGS_DIR / f"{name}.npz").stat().st_size < 2.5e6, name  # package data
    assert {p.stem for p in LOGS_DIR.glob("*.npz")} == names  # each file comes from a RunSpec


def test_notes_and_kidnaps_reach_the_metadata():
    for spec in RUNS:
        meta = load_log(LOGS_DIR / f"{spec.name}.npz").metadata
        assert meta.get("notes", {}) == dict(spec.notes), spec.name
        if spec.kidnap is None:
            assert "kidnaps" not in meta, spec.name
        else:
            (k,) = meta["kidnaps"]
            assert (k["t"], k["to"]) == (spec.kidnap.t, list(spec.kidnap.to)), spec.name


@pytest.mark.parametrize(
    ("t", "to", "words"),
    [
        (0.0, (1.0, 1.0, 0.0), "t must be a finite time > 0 s, found 0.0"),
        (math.nan, (1.0, 1.0, 0.0), "t must be a finite time > 0 s, found nan"),
        (1.0, (1.0, 1.0), "to must be a finite pose"),
        (1.0, (1.0, math.inf, 0.0), "to must be a finite pose"),
    ],
)
def test_kidnap_refuses_a_bad_time_or_pose(t, to, words):
    with pytest.raises(ValueError, match=re.escape(words)):
        Kidnap(t, to)


def test_a_kidnap_must_happen_during_the_run():
    with pytest.raises(ValueError, match=r"'late': kidnap.t must fall within the run's duration"):
        RunSpec("late", "office", lambda: Scripted([]), 10.0, 0, kidnap=Kidnap(10.0, (16, 8, 0)))


def test_a_kidnap_to_a_solid_is_refused_when_simulated():
    spec = RunSpec(
        "into_desk", "office", lambda: Scripted([]), 0.2, 0, kidnap=Kidnap(0.1, (2.5, 1, 0))
    )
    with pytest.raises(ValueError, match=r"Simulator.carry: .*overlapping 'obstacles\[0\]'"):
        spec.simulate()
