"""Lidar Monte Carlo localization over a played run, scan by scan: the global-localization model.

:class:`GlobalLocalization` is the plain-Python logic of
:func:`~labkit.demos.global_localization.global_localization_demo`; it needs no browser. It
holds a :class:`~labkit.demos.kidnap.PlayedRun` (a recorded run, kidnaps included), the known
map (a :class:`~labkit.localization.MCLMap`), three functions (the student's ``mcl_step``,
``sample_free_poses`` and notebook 04's ``estimate_pose``, the references in a lecture),
:class:`~labkit.localization.MCLParams` and a seed, and runs the filter one played scan at a
time, as far as it is asked to:

* ``rng = np.random.default_rng(seed)``; the start is ``sample_free(n, map.free, map.grid,
  rng)`` (``start="global"``: uniform over the free cells) or ``gaussian_poses(truth[0],
  START_STD, n, rng)`` (``start="known"``); ``state = MCLState.start(particles, odometry[0])``;
* for each played scan ``i``: ``state = step(state, odometry[i], ranges[i], geometry,
  laser_mount(log), map, params, rng)``, with ``params.likelihood_power`` raised to 1 while the
  cloud is compact (:func:`~labkit.localization.is_compact`): tempering keeps several places
  alive while the cloud is spread over them; once it has collapsed onto one, the full
  likelihood lets KLD-sampling shrink the set (what
  :func:`solutions.lidar_localization.run_mcl` does with ``tracking``);
* when ``step`` returns a new state (an update), the estimate is ``estimate(particles,
  weights)``; between updates it follows the odometry
  (:func:`~labkit.demos.kidnap.follow_odometry`, as AMCL's ``map -> odom`` transform does).

It keeps, for every played scan, the cloud thinned to at most ``keep`` particles, the count,
the estimate, ``w_slow`` and ``w_fast``, and the generator's state; the full filter state only
every :data:`CHECKPOINT` scans and at the last one (a long run stays small in memory). A
kidnap (:meth:`GlobalLocalization.kidnap`) keeps the steps up to the carry and goes on from
there; new settings restart the filter on the same played run.

Examples
--------
>>> DEFAULT_PARAMS.max_beams, DEFAULT_PARAMS.kld, DEFAULT_PARAMS.likelihood_power
(60, True, 0.05)
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.angles import normalize_angle
from labkit.demos.kidnap import Kidnap, PlayedRun, follow_odometry
from labkit.demos.localization_view import draw_filter, draw_map
from labkit.localization import (
    MCLMap,
    MCLParams,
    MCLState,
    gaussian_poses,
    is_compact,
    laser_mount,
)
from labkit.world.log import RunLog

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "CHECKPOINT",
    "DEFAULT_PARAMS",
    "START_STD",
    "GlobalLocalization",
    "LocalizationHistory",
]

FloatArray = NDArray[np.float64]

START_STD: Final = (0.3, 0.3, 0.2)
"""The known start's spread in x, y (m) and heading (rad), as the kit's kidnap tests have it.

Tighter than AMCL's default (0.5 m, 0.5 m, 15 degrees) on purpose: the first update's average
likelihood sets ``w_slow``, which ``alpha_slow = 0.001`` then hardly moves; from a wider start it
stays so low that a kidnap's drop of ``w_fast`` does not reach it (measured on
``office_kidnap_lidar``) and augmented MCL never injects. From a uniform start the same holds for
the whole run, which the demo's ``w_fast / w_slow`` axis shows."""

DEFAULT_PARAMS: Final = MCLParams(max_beams=60, likelihood_power=0.05, kld=True)
"""Nav2's 60 beams, KLD from 5000 particles, the likelihood tempered (power 0.05) while the cloud
is spread: with the full likelihood of 60 beams, the first resampling keeps the few particles
that fit best by chance. Once the cloud is compact (:func:`~labkit.localization.is_compact`)
the steps take power 1."""

CHECKPOINT: Final = 25
"""The full filter state is kept every this many played scans (and at the last one)."""


@dataclass(frozen=True)
class LocalizationHistory:
    """The filter so far, one row per played scan (``K`` rows).

    Attributes
    ----------
    t : ndarray (K,)
        Played times, s.
    truth, pose : ndarray (K, 3)
        The true pose and the estimate at each scan, metres and radians.
    n_particles : ndarray of int64 (K,)
        The particle count after each scan.
    w_slow, w_fast : ndarray (K,)
        Augmented MCL's averages after each scan.
    updated : ndarray of bool (K,)
        Whether the step returned a new state (an update).
    """

    t: FloatArray
    truth: FloatArray
    pose: FloatArray
    n_particles: NDArray[np.int64]
    w_slow: FloatArray
    w_fast: FloatArray
    updated: NDArray[np.bool_]

    def errors(self) -> tuple[FloatArray, FloatArray]:
        """Position error (m) and absolute heading error (rad) at each scan, shapes (K,)."""
        position = np.hypot(*(self.pose[:, :2] - self.truth[:, :2]).T)
        return position, np.abs(normalize_angle(self.pose[:, 2] - self.truth[:, 2]))


def _positive_int(value: object, name: str) -> int:
    ok = isinstance(value, int | np.integer) and not isinstance(value, bool)
    if not (ok and value >= 1):  # type: ignore[operator]
        raise ValueError(f"GlobalLocalization: {name} must be an integer >= 1, found {value!r}")
    return int(value)  # type: ignore[call-overload]


def _function(fn: object, name: str) -> Callable[..., Any]:
    if not callable(fn):
        raise TypeError(f"GlobalLocalization: {name} must be a function, found {type(fn).__name__}")
    return fn


class GlobalLocalization:
    """Lidar MCL over a recorded run, scan by scan, with kidnaps: the logic of the demo.

    Parameters
    ----------
    log : RunLog
        A run with scans, their true poses (``scan_pose``) and odometry.
    mcl_map : MCLMap
        The known map: likelihood field and free cells.
    step : callable
        ``mcl_step(state, odom_now, ranges, geometry, laser_pose, mcl_map, params, rng)``
        returning an :class:`~labkit.localization.MCLState`.
    sample_free : callable
        ``sample_free_poses(n, free, grid, rng)`` returning ``(n, 3)`` poses (the uniform start).
    estimate : callable
        ``estimate_pose(particles, weights)`` returning a pose ``(3,)``.
    params : MCLParams, optional
        Every setting of the filter (default :data:`DEFAULT_PARAMS`).
    n_particles : int
        Particles at the start (the fixed count without KLD), ``>= 1``.
    start : {"global", "known"}
        Uniform over the free cells, or around the true start pose (:data:`START_STD`).
    seed : int
        Seed of the filter's generator (and of the kidnaps' destinations).
    keep : int
        At most this many particles of each scan are kept for drawing, ``>= 1``.
    odometry : array_like of float, shape (S, 3), optional
        The odometry at each scan (default ``log.scan_odom_pose``; see
        :meth:`~labkit.demos.kidnap.PlayedRun.of`).

    Attributes
    ----------
    played : PlayedRun
        The scans fed to the filter (:meth:`kidnap` changes it).
    missing : str or None
        The "not implemented yet" line of a stub function, once the filter met one.
    """

    def __init__(
        self,
        log: RunLog,
        mcl_map: MCLMap,
        step: Callable[..., Any],
        sample_free: Callable[..., Any],
        estimate: Callable[..., Any],
        params: MCLParams | None = None,
        n_particles: int = 5000,
        start: str = "global",
        seed: int = 0,
        keep: int = 2000,
        odometry: ArrayLike | None = None,
    ) -> None:
        self.played = PlayedRun.of(log, odometry)
        if not isinstance(mcl_map, MCLMap):
            raise ValueError(
                f"GlobalLocalization: mcl_map must be an MCLMap, found {type(mcl_map).__name__}"
            )
        self.log, self.map = log, mcl_map
        self.step = _function(step, "step")
        self.sample_free = _function(sample_free, "sample_free")
        self.estimate = _function(estimate, "estimate")
        self.params = DEFAULT_PARAMS if params is None else params
        self.n_particles, self.start, self.seed = n_particles, start, int(seed)
        self.keep = _positive_int(keep, "keep")
        self.mount = laser_mount(log)
        self._reset()

    # ------------------------------------------------------------------ settings
    @property
    def params(self) -> MCLParams:
        """The filter's settings; a new value restarts the filter."""
        return self._params

    @params.setter
    def params(self, params: MCLParams) -> None:
        if not isinstance(params, MCLParams):
            raise ValueError(f"params must be an MCLParams, found {type(params).__name__}")
        self._params = params

    @property
    def n_particles(self) -> int:
        """Particles at the start; a new value restarts the filter."""
        return self._n

    @n_particles.setter
    def n_particles(self, n: int) -> None:
        self._n = _positive_int(n, "n_particles")

    @property
    def start(self) -> str:
        """``"global"`` or ``"known"``; a new value restarts the filter."""
        return self._start

    @start.setter
    def start(self, start: str) -> None:
        if start not in ("global", "known"):
            raise ValueError(f"start must be 'global' or 'known', found {start!r}")
        self._start = start

    @property
    def length(self) -> int:
        """Scans in the played run."""
        return self.played.length

    @property
    def kidnaps(self) -> tuple[Kidnap, ...]:
        """The carries made, in played order."""
        return self.played.kidnaps

    def _settings(self) -> tuple[Any, ...]:
        return (self._params, self._n, self._start, self.step, self.sample_free, self.estimate)

    # ------------------------------------------------------------------ the filter
    def _reset(self) -> None:
        self._key = self._settings()
        self._rng = np.random.default_rng(self.seed)
        self.missing: str | None = None
        self._first: MCLState | None = None  # the start, before the first scan
        self._state: MCLState | None = None  # after the last scan run
        self._fix: tuple[FloatArray, FloatArray] | None = None  # estimate, odometry at update
        self._saved: dict[int, MCLState] = {}  # every CHECKPOINT-th state
        self._rngs: list[Mapping[str, Any]] = []
        self._fixes: list[tuple[FloatArray, FloatArray]] = []
        self._clouds: list[NDArray[np.float32]] = []
        self._counts: list[int] = []
        self._w: list[tuple[float, float]] = []
        self._poses: list[FloatArray] = []
        self._updated: list[bool] = []

    def _attempt(self, fn: Callable[..., Any], *args: Any) -> Any:
        from labkit.exercises import attempt

        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            got = attempt(fn, *args)
        if got is None:
            self.missing = out.getvalue().strip() or f"{fn.__name__} returned None"
        return got

    def _fixed(self, state: MCLState) -> tuple[FloatArray, FloatArray] | None:
        est = self._attempt(self.estimate, state.particles, state.weights)
        if est is None:
            return None
        return np.asarray(est, dtype=np.float64).reshape(3), np.array(state.odom)

    def _begin(self) -> None:
        n, rng = self._n, self._rng
        if self._start == "global":
            particles = self._attempt(self.sample_free, n, self.map.free, self.map.grid, rng)
        else:
            particles = gaussian_poses(self.played.truth[0], START_STD, n, rng)
        if particles is None:
            return
        self._first = self._state = MCLState.start(particles, self.played.odometry[0])
        self._fix = self._fixed(self._first)

    def _settings_for(self, state: MCLState) -> MCLParams:
        """The settings of a step from ``state``: untempered while its cloud is compact."""
        params = self._params
        if params.likelihood_power < 1.0 and is_compact(state.particles, state.weights):
            return dataclasses.replace(params, likelihood_power=1.0)
        return params

    def _step(self, state: MCLState, i: int, rng: np.random.Generator) -> MCLState | None:
        run = self.played
        params = self._settings_for(state)
        new = self._attempt(
            self.step, state, run.odometry[i].copy(), self.log.scan_ranges[run.schedule[i]],
            self.log.scan_geometry, self.mount.copy(), self.map, params, rng,
        )  # fmt: skip
        if new is not None and not isinstance(new, MCLState):
            name = getattr(self.step, "__name__", "step")
            raise TypeError(f"{name} must return an MCLState, found {type(new).__name__}")
        return new

    def _advance(self) -> None:
        i, before = len(self._counts), self._state
        assert before is not None
        new = self._step(before, i, self._rng)
        if new is None:
            return
        updated = new is not before
        if updated:
            self._fix = self._fixed(new)
            if self._fix is None:
                return
            self._clouds.append(self._thin(new))
        else:  # the same cloud: shared, not copied
            self._clouds.append(self._clouds[-1] if self._clouds else self._thin(new))
        assert self._fix is not None
        self._state = new
        if i % CHECKPOINT == 0:
            self._saved[i] = new
        self._rngs.append(self._rng.bit_generator.state)
        self._fixes.append(self._fix)
        self._counts.append(new.n_particles)
        self._w.append((new.w_slow, new.w_fast))
        self._poses.append(follow_odometry(*self._fix, self.played.odometry[i]))
        self._updated.append(updated)

    def _thin(self, state: MCLState) -> NDArray[np.float32]:
        stride = max(1, -(-state.n_particles // self.keep))
        return state.particles[::stride].astype(np.float32)

    def run(self, upto: int | None = None) -> bool:
        """Run the filter up to played scan ``upto`` (default the last), keeping every step.

        Settings changed since the last run restart it from the first scan (the kidnaps are
        kept). Returns False when a function is a stub (:attr:`missing` says which).
        """
        upto = self.length - 1 if upto is None else int(np.clip(upto, 0, self.length - 1))
        if self._key != self._settings():
            self._reset()
        if self.missing is None and self._first is None:
            self._begin()
        while self.missing is None and len(self._counts) <= upto:
            self._advance()
        return self.missing is None

    def state(self, i: int) -> MCLState | None:
        """The filter's full state after played scan ``i`` (None if a function is a stub).

        The last scan run, or a checkpoint's state run forward again with the generator as it
        was: the same state as the first time.
        """
        if not self.run(i):
            return None
        i = int(np.clip(i, 0, self.length - 1))
        if i == len(self._counts) - 1:
            return self._state
        c = CHECKPOINT * (i // CHECKPOINT)
        state, rng = self._saved[c], np.random.default_rng()
        for k in range(c + 1, i + 1):
            rng.bit_generator.state = self._rngs[k - 1]
            got = self._step(state, k, rng)
            assert got is not None  # it ran before
            state = got
        return state

    def cloud(self, i: int) -> NDArray[np.float32] | None:
        """The particles drawn at played scan ``i``: at most ``keep``, float32, shape (m, 3)."""
        return self._clouds[i] if self.run(i) else None

    def history(self, upto: int | None = None) -> LocalizationHistory | None:
        """The filter's rows up to played scan ``upto`` (default the last); None for a stub."""
        if not self.run(upto):
            return None
        k = self.length if upto is None else int(np.clip(upto, 0, self.length - 1)) + 1
        w = np.array(self._w[:k]).reshape(-1, 2)
        return LocalizationHistory(
            t=self.played.t[:k].copy(),
            truth=self.played.truth[:k].copy(),
            pose=np.array(self._poses[:k]).reshape(-1, 3),
            n_particles=np.array(self._counts[:k], dtype=np.int64),
            w_slow=w[:, 0].copy(),
            w_fast=w[:, 1].copy(),
            updated=np.array(self._updated[:k], dtype=bool),
        )

    def kidnap(self, at: int, to: int | None = None) -> Kidnap:
        """Carry the robot after played scan ``at`` (:meth:`PlayedRun.carried`); the filter goes on.

        The filter's steps up to ``at`` and its generator there are kept, the later ones
        dropped: the next scans run are those of the new played run. Nothing is said to the
        filter.

        Parameters
        ----------
        at : int
            A played scan, ``0 <= at < length``.
        to : int, optional
            The log scan to go on with; default :meth:`PlayedRun.destination`'s, drawn with
            ``np.random.default_rng([seed, number of kidnaps before at])``.

        Returns
        -------
        Kidnap
        """
        played = self.played
        if to is None:
            before = sum(k.at < at for k in played.kidnaps if isinstance(at, int | np.integer))
            to = played.destination(at, np.random.default_rng([self.seed, before]))
        self.played = played.carried(at, to)
        if not self.run(at) or len(self._counts) <= at:
            self._reset()  # a stub stopped the filter before ``at``: start again
            return self.kidnaps[-1]
        state = self.state(at)
        for rows in (self._rngs, self._fixes, self._clouds, self._counts, self._w, self._poses,
                     self._updated):  # fmt: skip
            del rows[at + 1 :]
        self._saved = {c: s for c, s in self._saved.items() if c <= at}
        self._state, self._fix = state, self._fixes[at]
        self._rng.bit_generator.state = self._rngs[at]
        return self.kidnaps[-1]

    # ------------------------------------------------------------------ readouts and drawing
    def status(self, i: int) -> str:
        """The readouts at played scan ``i``: time, particles, error, ``w_slow`` / ``w_fast``."""
        h = self.history(i)
        if h is None:
            return str(self.missing)
        pos, yaw = (e[-1] for e in h.errors())
        ws, wf = h.w_slow[-1], h.w_fast[-1]
        share = max(0.0, 1.0 - wf / ws) if ws > 0 else 0.0
        mode = f"augmented MCL injects {share:.0%}" if self._params.augmented else "plain MCL"
        text = (
            f"t = {h.t[-1]:.1f} s · {h.n_particles[-1]} particles · error {pos:.2f} m, "
            f"{math.degrees(yaw):.1f}° · w_slow {ws:.3g}, w_fast {wf:.3g} ({mode})"
        )
        carried = [k for k in self.kidnaps if k.at < i]
        if carried:
            text += f" · kidnapped after t = {carried[-1].t:.1f} s (the filter was not told)"
        return text

    def background_key(self) -> Hashable:
        """What the static part depends on: the time axis and the particle axis."""
        return (self.span(), self.count_limit())

    def span(self) -> tuple[float, float]:
        """The time axis: the log's duration or the played run's, rounded up to 5 s.

        A kidnap to a later part of the run keeps it (no background to draw again); one to an
        earlier part lengthens the run, and the axis when the run no longer fits.
        """
        t, s = self.played.t, self.log.scan_t
        longest = max(float(t[-1] - t[0]), float(s[-1] - s[0]))
        return float(t[0]), float(t[0]) + 5.0 * max(1, math.ceil(longest / 5.0 - 1e-9))

    def count_limit(self) -> float:
        """The particle axis's top: 8 % over the largest count the settings allow."""
        return 1.08 * max(self._n, self._params.max_particles if self._params.kld else 0)

    def draw(self, axes: tuple[Axes, ...], i: int | None = None) -> None:
        """:meth:`draw_static`, then :meth:`draw_state` at played scan ``i``."""
        self.draw_static(axes)
        self.draw_state(axes, i)

    def draw_static(self, axes: tuple[Axes, ...]) -> None:
        """The map, the time axes and a legend (:func:`~labkit.demos.localization_view.draw_map`).

        ``axes``: the map's and the three time axes
        (:func:`~labkit.demos.localization_view.localization_axes`).
        """
        draw_map(self, axes)

    def draw_state(self, axes: tuple[Axes, ...], i: int | None = None) -> None:
        """The filter at played scan ``i`` (default the last), run up to it first.

        The cloud, the true robot, the estimate with its scan, and the curves so far
        (:func:`~labkit.demos.localization_view.draw_filter`) on :meth:`draw_static`'s axes.
        """
        draw_filter(self, axes, i)
