"""Mapping benchmarks: one scan into a log-odds grid, a whole real log, vectorising's gain.

* ``mapping.integrate_scan_ms``: median time of the reference ``integrate_scan`` for one
  360-beam lidar scan of the shipped ``office_lidar`` run (poses cycling along the run) into a
  400 x 400 grid at 0.05 m centred on the office world (target: at most 1 ms on one core).
* ``mapping.intel_map_s``: ``build_map`` of the whole Intel Research Lab log (910 scans of 180
  beams, read with ``read_carmen``'s defaults) into a 0.05 m grid covering the robot's path
  with a 10 m margin (target: at most 1.5 s). The log ships with the kit
  (``labkit.data.INTEL_LOG``).
* ``mapping.speedup_vs_loop``: the same scans as ``integrate_scan_ms`` integrated by a plain
  per-beam Python loop (below: per beam, the reference ``bresenham`` and
  ``inverse_sensor_model``, then a masked ``np.add.at``; what a straightforward student solution
  does) divided by the reference's time (target: at least 15x). The loop's own time is recorded
  as ``mapping.integrate_scan_loop_ms``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from benchmarks._common import median_seconds, record
from labkit.data import INTEL_LOG
from labkit.grid import GridSpec
from labkit.mapping import MappingParams
from labkit.scan import ScanGeometry
from labkit.world import load_log, load_world
from labkit.world.make_logs import LOGS_DIR
from solutions.grids_and_bresenham import bresenham
from solutions.occupancy_mapping import build_map, integrate_scan, inverse_sensor_model


def loop_integrate_scan(
    logodds: np.ndarray,
    grid: GridSpec,
    pose: np.ndarray,
    ranges: np.ndarray,
    geometry: ScanGeometry,
    params: MappingParams,
) -> np.ndarray:
    """Baseline: ``integrate_scan`` one beam at a time (same result as the reference)."""
    out = np.array(logodds, dtype=np.float64)
    x, y, theta = (float(v) for v in pose)
    res = grid.resolution
    ix0 = math.floor((x - grid.origin_x) / res)
    iy0 = math.floor((y - grid.origin_y) / res)
    angles = geometry.angles()
    for i, r in enumerate(ranges):
        if not (r >= geometry.range_min):  # nan, -inf, too close
            continue
        hit = r <= geometry.range_max
        d = r if hit else geometry.range_max
        a = theta + angles[i]
        ix1 = math.floor((x + d * math.cos(a) - grid.origin_x) / res)
        iy1 = math.floor((y + d * math.sin(a) - grid.origin_y) / res)
        cells = bresenham(ix0, iy0, ix1, iy1)
        inc = inverse_sensor_model(cells, hit, params.l_occ, params.l_free)
        inside = (
            (cells[:, 0] >= 0)
            & (cells[:, 0] < grid.width)
            & (cells[:, 1] >= 0)
            & (cells[:, 1] < grid.height)
        )
        np.add.at(out, (cells[inside, 1], cells[inside, 0]), inc[inside])
    return np.clip(out, params.l_min, params.l_max)


def _office_setup() -> tuple:
    log = load_log(LOGS_DIR / "office_lidar.npz")
    xmin, ymin, xmax, ymax = load_world(log.metadata["world"]).bounds
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    grid = GridSpec(0.05, 400, 400, cx - 10.0, cy - 10.0)
    return log, grid


def bench_scan() -> None:
    log, grid = _office_setup()
    params = MappingParams()
    logodds = np.zeros(grid.shape)
    poses, scans, geometry = log.scan_pose, log.scan_ranges, log.scan_geometry
    ours_state, loop_state = {"i": 0}, {"i": 0}

    def ours() -> None:
        i = ours_state["i"] % len(poses)
        ours_state["i"] += 1
        integrate_scan(logodds, grid, poses[i], scans[i], geometry, params)

    def loop() -> None:
        i = loop_state["i"] % len(poses)
        loop_state["i"] += 1
        loop_integrate_scan(logodds, grid, poses[i], scans[i], geometry, params)

    for i in range(0, len(poses), 97):  # the baseline computes the same map
        a = integrate_scan(logodds, grid, poses[i], scans[i], geometry, params)
        b = loop_integrate_scan(logodds, grid, poses[i], scans[i], geometry, params)
        assert np.allclose(a, b, rtol=0, atol=1e-9), f"baseline differs at scan {i}"

    t_ours = median_seconds(ours, repeat=1000)
    record("mapping.integrate_scan_ms", t_ours * 1e3, "ms", "<= 1 ms")
    t_loop = median_seconds(loop, repeat=100)
    record("mapping.integrate_scan_loop_ms", t_loop * 1e3, "ms")
    record("mapping.speedup_vs_loop", t_loop / t_ours, "x", ">= 15x")


def bench_intel() -> None:
    from labkit.world.carmen import read_carmen

    log = read_carmen(INTEL_LOG)
    xy = log.scan_pose[:, :2]
    grid = GridSpec.covering(*(xy.min(axis=0) - 10.0), *(xy.max(axis=0) + 10.0), resolution=0.05)
    params = MappingParams()
    build_map(log, grid, params)  # warm-up
    times = []
    for _ in range(3):
        start = time.perf_counter()
        build_map(log, grid, params)
        times.append(time.perf_counter() - start)
    record("mapping.intel_map_s", float(np.median(times)), "s", "<= 1.5 s")


def main() -> None:
    bench_scan()
    bench_intel()


if __name__ == "__main__":
    main()
