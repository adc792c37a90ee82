"""Lidar MCL benchmarks (notebook 05): one filter step, and the gain of vectorising it.

* ``mcl.step_10k_60beams_ms``: median time of one reference
  :func:`solutions.lidar_localization.mcl_step` with 10,000 particles: the odometry motion
  model, the likelihood field with 60 beams (Nav2's ``max_beams``) and low-variance resampling,
  the update and the resampling forced at every step (``update_min_d = update_min_a = 0``,
  ``resample_interval = 1``, ``resample_threshold = 1``: the worst case), on consecutive scans
  of the shipped ``office_lidar`` run (10 Hz) and its ground-truth map (target: at most 10 ms).
* ``mcl.speedup_vs_loop``: the same step done one particle (and one beam) at a time in plain
  Python, divided by the reference's time, measured in the same run (target: at least 50x).
  The loop (:func:`loop_step`: table 5.6 per particle, the likelihood field per beam, the
  normalisation, table 4.4's low-variance loop) keeps the exercise's contract: every random
  number comes from the step's ``numpy.random.Generator``.

  Fair conditions, as in :mod:`benchmarks.bench_filter`: both filters start from one particle
  set that the reference has tracked for 50 scans, and the timings alternate in rounds (one
  step of the loop, then the mean of 20 reference steps); the ratio is the median of the
  rounds' ratios, so that a burst of load on a shared machine slows both sides of a ratio.
  ``mcl.step_10k_60beams_loop_ms`` is the loop's median time. The spread (quartiles of the
  reference's steps, range of the rounds' ratios) is printed.

Run alone with ``python -m benchmarks.bench_mcl`` (BLAS pinned to one thread, as ``make
bench`` does).
"""

from __future__ import annotations

from benchmarks._common import single_core

single_core()

import math  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from benchmarks._common import record  # noqa: E402
from labkit.grid import GridSpec  # noqa: E402
from labkit.localization import MCLMap, MCLParams, MCLState, gaussian_poses  # noqa: E402
from labkit.scan import ScanGeometry  # noqa: E402
from labkit.world import RunLog, load_log  # noqa: E402
from labkit.world.make_logs import LOGS_DIR  # noqa: E402
from solutions.lidar_localization import mcl_step, world_map  # noqa: E402
from solutions.motion_models import _odometry_deltas  # noqa: E402

N = 10_000
ROUNDS = 7
"""Alternating timing rounds for the loop-versus-reference ratio."""

PARAMS = MCLParams(
    max_beams=60,
    update_min_d=0.0,
    update_min_a=0.0,
    resample_interval=1,
    resample_threshold=1.0,
)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def loop_step(
    particles: list[list[float]],
    odom_prev: np.ndarray,
    odom_now: np.ndarray,
    ranges: np.ndarray,
    geometry: ScanGeometry,
    field: list[list[float]],
    grid: GridSpec,
    params: MCLParams,
    rng: np.random.Generator,
) -> list[list[float]]:
    """Baseline: the whole step one particle at a time (equal weights in, resampled out)."""
    a1, a2, a3, a4 = params.alphas
    rot1, trans, rot2 = _odometry_deltas(odom_prev, odom_now)  # once per step: scalars
    s1 = math.sqrt(a1 * rot1**2 + a2 * trans**2)
    st = math.sqrt(a3 * trans**2 + a4 * (rot1**2 + rot2**2))
    s2 = math.sqrt(a1 * rot2**2 + a2 * trans**2)
    n_beams = geometry.n_beams
    m = min(n_beams, params.max_beams)
    beams = []
    for k in range(m):
        j = k * n_beams // m
        r = float(ranges[j])
        if math.isfinite(r) and geometry.range_min <= r < geometry.range_max:
            beams.append((r, geometry.angle_min + j * geometry.angle_increment))
    sigma, res = params.sigma_hit, grid.resolution
    norm = params.z_hit / (sigma * math.sqrt(2.0 * math.pi))
    floor = params.z_rand / geometry.range_max
    moved, logw = [], []
    for x, y, th in particles:
        r1 = rot1 - rng.normal(0.0, s1)
        t = trans - rng.normal(0.0, st)
        r2 = rot2 - rng.normal(0.0, s2)
        x, y = x + t * math.cos(th + r1), y + t * math.sin(th + r1)
        th = _wrap(th + r1 + r2)
        moved.append([x, y, th])
        total = 0.0
        for r, a in beams:
            ix = math.floor((x + r * math.cos(th + a) - grid.origin_x) / res)
            iy = math.floor((y + r * math.sin(th + a) - grid.origin_y) / res)
            inside = 0 <= ix < grid.width and 0 <= iy < grid.height
            d = field[iy][ix] if inside else params.max_dist
            total += math.log(norm * math.exp(-d * d / (2.0 * sigma * sigma)) + floor)
        logw.append(total)
    top = max(logw)
    ws = [math.exp(v - top) for v in logw]
    total = sum(ws)
    n = len(ws)
    u, c, i, out = rng.random() / n, ws[0] / total, 0, []
    for k in range(n):
        pointer = u + k / n
        while pointer > c and i < n - 1:
            i += 1
            c += ws[i] / total
        out.append(list(moved[i]))
    return out


def _mean_seconds(fn, calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


class _Reference:
    """The reference filter on the recorded run, one scan per call."""

    def __init__(self, log: RunLog, mcl_map: MCLMap, state: MCLState, start: int) -> None:
        self.log, self.map, self.state, self.i = log, mcl_map, state, start
        self.rng = np.random.default_rng(1)

    def __call__(self) -> None:
        log = self.log
        self.i = self.i % (log.n_scans - 1) + 1
        self.state = mcl_step(
            self.state,
            log.scan_odom_pose[self.i],
            log.scan_ranges[self.i],
            log.scan_geometry,
            np.zeros(3),
            self.map,
            PARAMS,
            self.rng,
        )


class _Loop:
    """The per-particle loop on the same run, one scan per call."""

    def __init__(self, log: RunLog, mcl_map: MCLMap, particles: np.ndarray, start: int) -> None:
        self.log, self.grid, self.i = log, mcl_map.grid, start
        self.field = mcl_map.distance.tolist()
        self.p = particles.tolist()
        self.rng = np.random.default_rng(2)

    def __call__(self) -> None:
        log = self.log
        self.i = self.i % (log.n_scans - 1) + 1
        i = self.i
        self.p = loop_step(
            self.p,
            log.scan_odom_pose[i - 1],
            log.scan_odom_pose[i],
            log.scan_ranges[i],
            log.scan_geometry,
            self.field,
            self.grid,
            PARAMS,
            self.rng,
        )


def bench_step() -> None:
    log = load_log(LOGS_DIR / "office_lidar.npz")
    mcl_map = world_map("office")
    start = 100
    rng = np.random.default_rng(0)
    particles = gaussian_poses(log.scan_pose[start], (0.3, 0.3, 0.1), N, rng)
    ours = _Reference(log, mcl_map, MCLState.start(particles, log.scan_odom_pose[start]), start)
    for _ in range(50):  # a tracking particle set for both contestants
        ours()
    loop = _Loop(log, mcl_map, ours.state.particles, ours.i)

    steps = []
    for _ in range(100):
        t0 = time.perf_counter()
        ours()
        steps.append(time.perf_counter() - t0)
    rounds: dict[str, list[float]] = {"loop": [], "ours": []}
    for _ in range(ROUNDS):
        rounds["loop"].append(_mean_seconds(loop, 1))
        rounds["ours"].append(_mean_seconds(ours, 20))
    ratios = [a / b for a, b in zip(rounds["loop"], rounds["ours"], strict=True)]

    q1, _, q3 = statistics.quantiles(steps, n=4)
    record("mcl.step_10k_60beams_ms", statistics.median(steps) * 1e3, "ms", "<= 10 ms")
    print(f"{'':32s} quartiles {q1 * 1e3:.2f} .. {q3 * 1e3:.2f} ms over {len(steps)} steps")
    record("mcl.step_10k_60beams_loop_ms", statistics.median(rounds["loop"]) * 1e3, "ms")
    record("mcl.speedup_vs_loop", statistics.median(ratios), "x", ">= 50x")
    print(f"{'':32s} rounds' ratios {min(ratios):.0f} .. {max(ratios):.0f}x ({ROUNDS} rounds)")


def main() -> None:
    """Run the benchmarks of this module."""
    bench_step()


if __name__ == "__main__":
    main()
