"""Particle-filter benchmarks: one full filter step, and the gain of vectorising over particles.

* ``pf.step_10k_ms``: median time of one reference ``particle_filter_step`` (predict with the
  odometry model, IPS weighting, low-variance resampling forced by ``resample_threshold=1``)
  with 10,000 particles, on odometry and IPS readings of the shipped ``lab_room_fast`` run
  (target: at most 2 ms on one core). ``pf.step_1k_ms``: the same with 1,000 particles.
* ``pf.speedup_vs_loop``: the same step with 10,000 particles done by a plain per-particle
  Python loop, divided by the reference's time, measured in the same run (target: at least
  50x). The loop (below: table 5.6 per particle, the Gaussian likelihood, Thrun's resampling
  wheel) is the exercise solved one particle at a time, so it keeps the exercise's contract:
  every random number comes from the step's ``numpy.random.Generator`` (``rng.normal``,
  ``rng.uniform``, ``rng.integers`` per draw). The same loop drawing from the standard
  library's ``random`` instead (faster per draw, but it ignores the ``rng`` argument, so the
  hidden test that demands the same result for the same seed fails it) is recorded too:
  ``pf.step_10k_loop_stdlib_ms`` and ``pf.speedup_vs_stdlib_loop``.

  Fair conditions: all filters start from one particle set that the reference has tracked
  for 100 steps (a converged filter: the wheel's walk, which is slow on very unequal weights,
  then costs what it costs in use), and the timings alternate in rounds (the mean of two
  steps of each loop, then of 40 reference steps); each ratio is the median of the rounds'
  ratios, so that a burst of load on a shared machine slows both sides of a ratio, not one.
  The loops' median times are ``pf.step_10k_loop_ms`` and ``pf.step_10k_loop_stdlib_ms``.
"""

from __future__ import annotations

import math
import random
import statistics
import time
from collections.abc import Callable

import numpy as np

from benchmarks._common import median_seconds, record
from labkit.filtering import FilterParams
from labkit.world import load_log
from labkit.world.make_logs import LOGS_DIR
from solutions.particle_filter import init_particles, particle_filter_step

ROUNDS = 9
"""Alternating timing rounds for the loop-versus-reference ratios."""


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Draws:
    """The three kinds of random draw the loop makes, one number per call."""

    def __init__(
        self,
        gauss: Callable[[float, float], float],
        uniform: Callable[[float, float], float],
        index: Callable[[int], int],
    ) -> None:
        self.gauss, self.uniform, self.index = gauss, uniform, index

    @classmethod
    def from_generator(cls, rng: np.random.Generator) -> Draws:
        """Per-draw calls on a numpy Generator: what the exercise's signature asks for."""
        return cls(rng.normal, rng.uniform, lambda n: int(rng.integers(n)))

    @classmethod
    def from_stdlib(cls, rnd: random.Random) -> Draws:
        """The standard library's generator (faster per draw; ignores the step's ``rng``)."""
        return cls(rnd.gauss, rnd.uniform, rnd.randrange)


def loop_step(
    particles: list[list[float]],
    weights: list[float],
    odom_prev: np.ndarray,
    odom_now: np.ndarray,
    ips: np.ndarray,
    params: FilterParams,
    draws: Draws,
) -> tuple[list[list[float]], list[float]]:
    """Baseline: the whole step one particle at a time (always resamples, like the timed run)."""
    a1, a2, a3, a4 = params.alphas
    dx, dy = odom_now[0] - odom_prev[0], odom_now[1] - odom_prev[1]
    trans = math.hypot(dx, dy)
    rot1 = _wrap(math.atan2(dy, dx) - odom_prev[2]) if trans > 1e-6 else 0.0
    rot2 = _wrap(odom_now[2] - odom_prev[2] - rot1)
    s1 = math.sqrt(a1 * rot1**2 + a2 * trans**2)
    st = math.sqrt(a3 * trans**2 + a4 * (rot1**2 + rot2**2))
    s2 = math.sqrt(a1 * rot2**2 + a2 * trans**2)
    sxy2, syaw2 = params.sigma_xy**2, params.sigma_yaw**2
    gauss = draws.gauss
    moved, logw = [], []
    for (x, y, th), w in zip(particles, weights, strict=True):
        r1 = rot1 - gauss(0.0, s1)
        t = trans - gauss(0.0, st)
        r2 = rot2 - gauss(0.0, s2)
        x, y = x + t * math.cos(th + r1), y + t * math.sin(th + r1)
        th = _wrap(th + r1 + r2)
        moved.append([x, y, th])
        d2 = ((ips[0] - x) ** 2 + (ips[1] - y) ** 2) / sxy2 + _wrap(ips[2] - th) ** 2 / syaw2
        logw.append(math.log(w) - 0.5 * d2)
    top = max(logw)
    ws = [math.exp(v - top) for v in logw]
    total = sum(ws)
    ws = [v / total for v in ws]
    n = len(ws)
    index, beta, wmax, out = draws.index(n), 0.0, max(ws), []
    for _ in range(n):
        beta += draws.uniform(0.0, 2.0 * wmax)
        while ws[index] < beta:
            beta -= ws[index]
            index = (index + 1) % n
        out.append(list(moved[index]))
    return out, [1.0 / n] * n


def _readings() -> tuple[np.ndarray, np.ndarray]:
    log = load_log(LOGS_DIR / "lab_room_fast.npz")
    odom = np.column_stack(
        [np.interp(log.ips_t, log.odom_t, log.odom_pose[:, i]) for i in range(2)]
        + [np.interp(log.ips_t, log.odom_t, np.unwrap(log.odom_pose[:, 2]))]
    )
    return odom, log.ips_pose


class _Filter:
    """One filter's state on the recorded run, stepped by ``step(particles, weights, i)``."""

    def __init__(self, step: Callable, particles, weights, start: int, k: int) -> None:
        self.run, self.p, self.w, self.i, self.k = step, particles, weights, start, k

    def __call__(self) -> None:
        i = self.i % (self.k - 1) + 1
        self.p, self.w = self.run(self.p, self.w, i)
        self.i += 1


def _mean_seconds(fn: Callable[[], object], calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


def bench_step() -> None:
    odom, ips = _readings()
    params = FilterParams(resample_threshold=1.0)  # resample every step: the worst case
    k = len(ips)

    def reference(rng: np.random.Generator) -> Callable:
        return lambda p, w, i: particle_filter_step(p, w, odom[i - 1], odom[i], ips[i], params, rng)

    def looped(draws: Draws) -> Callable:
        return lambda p, w, i: loop_step(p, w, odom[i - 1], odom[i], ips[i], params, draws)

    times = {}
    for n in (1000, 10_000):
        rng = np.random.default_rng(0)
        ours = _Filter(
            reference(rng), init_particles(n, (-7.5, -7.5, 7.5, 7.5), rng), np.full(n, 1 / n), 1, k
        )
        times[n] = median_seconds(ours, repeat=200 if n == 10_000 else 500)

    # one converged particle set for every contestant
    rng = np.random.default_rng(2)
    ours = _Filter(
        reference(rng),
        init_particles(10_000, (-7.5, -7.5, 7.5, 7.5), rng),
        np.full(10_000, 1e-4),
        1,
        k,
    )
    for _ in range(100):
        ours()
    start = ours.i
    loop = _Filter(looped(Draws.from_generator(np.random.default_rng(3))), [], [], start, k)
    stdlib = _Filter(looped(Draws.from_stdlib(random.Random(3))), [], [], start, k)
    for contestant in (loop, stdlib):
        contestant.p, contestant.w = ours.p.tolist(), ours.w.tolist()
    rounds: dict[str, list[float]] = {"loop": [], "stdlib": [], "ours": []}
    for _ in range(ROUNDS):  # mean times within a round: a burst of load counts on every side
        rounds["loop"].append(_mean_seconds(loop, 2))
        rounds["stdlib"].append(_mean_seconds(stdlib, 2))
        rounds["ours"].append(_mean_seconds(ours, 40))

    def ratio(name: str) -> float:
        return statistics.median(a / b for a, b in zip(rounds[name], rounds["ours"], strict=True))

    record("pf.step_1k_ms", times[1000] * 1e3, "ms")
    record("pf.step_10k_ms", times[10_000] * 1e3, "ms", "<= 2 ms")
    record("pf.step_10k_loop_ms", statistics.median(rounds["loop"]) * 1e3, "ms")
    record("pf.step_10k_loop_stdlib_ms", statistics.median(rounds["stdlib"]) * 1e3, "ms")
    record("pf.speedup_vs_loop", ratio("loop"), "x", ">= 50x")
    record("pf.speedup_vs_stdlib_loop", ratio("stdlib"), "x")


def main() -> None:
    bench_step()


if __name__ == "__main__":
    main()
