"""Tests for labkit.world.make_logs: every run is shipped, and a shipped run regenerates exactly."""

from __future__ import annotations

import pytest

from labkit.world import load_log
from labkit.world.make_logs import LOGS_DIR, RUNS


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
