"""Live tracking on a recorded run: a particle filter, its particles, true and estimated paths.

The logic lives in :class:`Tracker`, plain Python that needs no browser: it holds a recorded run
(:class:`~labkit.world.log.RunLog` with odometry and IPS), three filter functions (the
student's ``init_particles``, ``particle_filter_step`` and ``estimate_pose``, the references in
a lecture, or any functions with the same signatures, such as the seed lab's filter), a particle
count, :class:`~labkit.filtering.FilterParams` and a seed, and runs the filter over the whole
run, one step per IPS reading:

* ``rng = np.random.default_rng(seed)``, ``particles = init(n, bounds, rng)``, uniform weights;
* for each IPS reading ``k`` (from 0): ``odom_prev``, ``odom_now`` are the odometry poses at
  the readings ``k - 1`` and ``k`` (the same pose for ``k = 0``: no motion yet) and
  ``particles, weights = step(particles, weights, odom_prev, odom_now, ips_pose[k], params,
  rng)``;
* the estimate after step ``k`` is ``estimate(particles, weights)``.

It keeps the estimates, a subsample of the particles of every step for drawing, and the time
each step took. The widget (:class:`TrackerWidget`, built by :func:`tracking_demo`) is a thin
layer over a tracker: sliders for the particle count (50 to 5000), the IPS noise the filter
assumes and the odometry alphas (re-running the filter), a time slider with a play button, and
an ``ipywidgets.Output`` with the world, the true path (blue) and the estimate (green) as in the
seed lab's figure 5, the IPS readings and the particles.

Examples
--------
>>> from labkit.world.log import RunLog
>>> log = RunLog(name="still", source="test", odom_t=[0.0, 1.0], odom_pose=[[0, 0, 0]] * 2,
...              odom_twist=[[0, 0]] * 2, ips_t=[0.0, 1.0], ips_pose=[[1.0, 2.0, 0.0]] * 2,
...              true_t=[0.0, 1.0], true_pose=[[1.0, 2.0, 0.0]] * 2)
>>> def init(n, bounds, rng):
...     return np.zeros((n, 3))
>>> def step(particles, weights, odom_prev, odom_now, ips_pose, params, rng):  # jump to the IPS
...     return np.tile(ips_pose, (len(particles), 1)), weights
>>> def estimate(particles, weights):
...     return particles.mean(axis=0)
>>> tracker = Tracker(log, step, init, estimate, n_particles=10, bounds=(0, 0, 5, 5))
>>> tracker.run().estimates.tolist()
[[1.0, 2.0, 0.0], [1.0, 2.0, 0.0]]
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from labkit.angles import normalize_angle
from labkit.demos.controls import slider
from labkit.demos.display import FigureWidget
from labkit.filtering import FilterParams
from labkit.world.log import RunLog

if TYPE_CHECKING:
    import ipywidgets
    from matplotlib.axes import Axes

__all__ = ["Tracker", "TrackerWidget", "TrackingResult", "odometry_at", "tracking_demo"]

FloatArray = NDArray[np.float64]


def odometry_at(log: RunLog, t: FloatArray) -> FloatArray:
    """The latest odometry pose at or before each time ``t`` (s), shape ``(len(t), 3)``.

    Times before the first odometry sample get the first one. A 1 microsecond allowance makes
    a reading stamped at the same time as an odometry sample (5 Hz IPS, 20 Hz odometry) get
    that sample, whatever the rounding of the two clocks.
    """
    if len(log.odom_t) == 0:
        raise ValueError(f"Tracker: the run {log.name!r} has no odometry")
    i = np.searchsorted(log.odom_t, np.asarray(t, dtype=np.float64) + 1e-6, side="right") - 1
    return log.odom_pose[np.clip(i, 0, len(log.odom_t) - 1)]


@dataclass(frozen=True)
class TrackingResult:
    """One run of the filter over a recorded run.

    Attributes
    ----------
    t : ndarray (K,)
        Times of the IPS readings, one filter step each, s.
    estimates : ndarray (K, 3)
        The pose estimate after each step.
    truth : ndarray (K, 3)
        The true pose at each reading.
    particles : list of ndarray (m, 3)
        A subsample (every ``stride``-th row) of the particles after each step, for drawing.
    step_seconds : ndarray (K,)
        Wall time of each ``step`` call, s.
    """

    t: FloatArray
    estimates: FloatArray
    truth: FloatArray
    particles: list[FloatArray]
    step_seconds: FloatArray

    def errors(self) -> tuple[FloatArray, FloatArray]:
        """Position error (m) and wrapped yaw error (rad) of each estimate, shapes (K,)."""
        pos = np.hypot(*(self.estimates[:, :2] - self.truth[:, :2]).T)
        yaw = normalize_angle(self.estimates[:, 2] - self.truth[:, 2])
        return pos, yaw

    def rmse(self, after: float = 3.0) -> tuple[float, float]:
        """Position and yaw RMSE over the readings at ``t >= after`` s (after convergence)."""
        pos, yaw = self.errors()
        keep = self.t >= after
        if not keep.any():
            return float("nan"), float("nan")
        return float(np.sqrt(np.mean(pos[keep] ** 2))), float(np.sqrt(np.mean(yaw[keep] ** 2)))


class Tracker:
    """A particle filter run over a recorded run: the logic behind :func:`tracking_demo`.

    Parameters
    ----------
    log : RunLog
        A recorded run with odometry, IPS readings and ground truth.
    step : callable
        ``step(particles, weights, odom_prev, odom_now, ips_pose, params, rng)`` returning
        ``(particles (n, 3), weights (n,))``: ``particle_filter_step``.
    init : callable
        ``init(n, bounds, rng)`` returning ``(n, 3)`` particles: ``init_particles``.
    estimate : callable
        ``estimate(particles, weights)`` returning a pose ``(3,)``: ``estimate_pose``.
    n_particles : int
        Particle count, ``>= 1`` (the seed lab used 600).
    params : FilterParams, optional
        Noise model and resampling policy given to ``step`` (default ``FilterParams()``).
    seed : int
        Seed of the one generator used for ``init`` and every step.
    bounds : (xmin, ymin, xmax, ymax), optional
        Where ``init`` spreads the particles, m; default the whole area of the run's world
        (``log.metadata["world"]``): the filter does not know where the floor is.
    keep : int
        At most this many particles of each step are kept for drawing.

    Attributes
    ----------
    calls : int
        How many filter runs were made (a cache avoids re-running for the same settings).
    """

    def __init__(
        self,
        log: RunLog,
        step: Callable[..., Any],
        init: Callable[..., Any],
        estimate: Callable[..., Any],
        n_particles: int = 600,
        params: FilterParams | None = None,
        seed: int = 0,
        bounds: Sequence[float] | None = None,
        keep: int = 400,
    ) -> None:
        for name, fn in (("step", step), ("init", init), ("estimate", estimate)):
            if not callable(fn):
                raise TypeError(f"Tracker: {name} must be a function, found {type(fn).__name__}")
        if len(log.ips_t) == 0 or len(log.true_t) == 0:
            raise ValueError(f"Tracker: the run {log.name!r} needs IPS readings and ground truth")
        self.log = log
        self.step, self.init, self.estimate = step, init, estimate
        self.n_particles = n_particles
        self.params = params or FilterParams()
        self.seed = int(seed)
        if bounds is None:
            from labkit.world.worlds import load_world

            world = log.metadata.get("world")
            if not world:
                raise ValueError("Tracker: give bounds; the run does not name its world")
            bounds = load_world(world).bounds
        self.bounds = tuple(float(b) for b in bounds)
        if len(self.bounds) != 4 or not (
            self.bounds[0] < self.bounds[2] and self.bounds[1] < self.bounds[3]
        ):
            raise ValueError(f"Tracker: bounds must be (xmin, ymin, xmax, ymax), found {bounds!r}")
        self.keep = int(keep)
        self.calls = 0
        self._odom = odometry_at(log, log.ips_t)
        self._cache: tuple[tuple[Any, ...], TrackingResult | None] | None = None

    @property
    def n_particles(self) -> int:
        """Particle count."""
        return self._n

    @n_particles.setter
    def n_particles(self, n: int) -> None:
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"Tracker: n_particles must be an integer >= 1, found {n!r}")
        self._n = int(n)

    def _key(self) -> tuple[Any, ...]:
        return (self.step, self.init, self.estimate, self._n, self.params, self.seed, self.bounds)

    def run(self) -> TrackingResult | None:
        """Run the filter over the whole run (or return the cached result of the same settings).

        Returns None, after :func:`labkit.exercises.attempt` printed which function is not
        implemented yet, when one of the three is a stub.
        """
        from labkit.exercises import attempt

        key = self._key()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        self.calls += 1
        result = self._run(attempt)
        self._cache = (key, result)
        return result

    def _run(self, attempt: Callable[..., Any]) -> TrackingResult | None:
        log, n = self.log, self._n
        rng = np.random.default_rng(self.seed)
        particles = attempt(self.init, n, self.bounds, rng)
        if particles is None:
            return None
        weights = np.full(n, 1.0 / n)
        stride = max(1, -(-n // self.keep))
        estimates, kept, seconds = [], [], []
        for k in range(len(log.ips_t)):
            prev = self._odom[max(k - 1, 0)].copy()
            now = self._odom[k].copy()
            t0 = time.perf_counter()
            got = attempt(
                self.step, particles, weights, prev, now, log.ips_pose[k].copy(), self.params, rng
            )
            seconds.append(time.perf_counter() - t0)
            if got is None:
                return None
            particles, weights = got
            est = attempt(self.estimate, particles, weights)
            if est is None:
                return None
            estimates.append(np.asarray(est, dtype=np.float64).reshape(3))
            kept.append(np.array(particles[::stride], dtype=np.float64))
        return TrackingResult(
            t=log.ips_t.copy(),
            estimates=np.array(estimates),
            truth=log.pose_at(log.ips_t),
            particles=kept,
            step_seconds=np.array(seconds),
        )

    def draw(self, ax: Axes, k: int | None = None) -> None:
        """Draw the world, the IPS readings, true and estimated paths up to step ``k``.

        The same as :meth:`draw_static` then :meth:`draw_state` (its ``k``).
        """
        self.draw_static(ax)
        self.draw_state(ax, k=k)

    def draw_static(self, ax: Axes) -> None:
        """Draw what the run fixes: its world (walls, obstacles, boxes at the start), a legend.

        Without a world named in the run, the limits are the filter's :attr:`bounds`.
        """
        from matplotlib.lines import Line2D

        from labkit.plotting import draw_world

        world = self.log.metadata.get("world")
        if world:
            from labkit.world.worlds import load_world

            draw_world(load_world(world), ax=ax, show_start=False)
            ax.set_title("")  # draw_state's titles say what is shown
        else:
            x0, y0, x1, y1 = self.bounds
            ax.set(xlim=(x0, x1), ylim=(y0, y1), aspect="equal", xlabel="x [m]", ylabel="y [m]")
        handles = [
            Line2D([], [], color="tab:blue", lw=1.5, label="true"),
            Line2D([], [], color="tab:green", lw=1.5, label="estimate"),
            Line2D([], [], ls="", marker=".", color="tab:purple", label="IPS"),
            Line2D([], [], ls="", marker=".", color="tab:red", label="particles"),
        ]
        ax.legend(
            handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=4, fontsize=7,
            frameon=False,
        )  # fmt: skip

    def draw_state(self, ax: Axes, k: int | None = None) -> None:
        """Draw the IPS readings, the true and estimated paths up to step ``k``, the particles.

        Parameters
        ----------
        ax : matplotlib Axes
            Where to draw, after :meth:`draw_static` (the axis limits are left as they are).
        k : int, optional
            The step to show (default the last); its particles and the true robot are drawn.
        """
        from labkit.plotting import draw_robot, draw_trajectory

        result = self.run()
        K = len(self.log.ips_t)
        k = K - 1 if k is None else int(np.clip(k, 0, K - 1))
        t_k = float(self.log.ips_t[k])
        upto = self.log.true_t <= t_k + 1e-9
        ax.plot(*self.log.ips_pose[: k + 1, :2].T, ".", ms=2, color="tab:purple", alpha=0.4)
        draw_trajectory(self.log.true_pose[upto], ax=ax, color="tab:blue", lw=1.5, label="true")
        if result is None:
            ax.set_title("the filter functions are not all implemented yet", fontsize=9)
            ax.set_title("", loc="left")
            ax.set_title("", loc="right")
            return
        p = result.particles[k]
        ax.plot(p[:, 0], p[:, 1], ".", ms=1.5, color="tab:red", alpha=0.5)
        draw_trajectory(
            result.estimates[: k + 1], ax=ax, color="tab:green", lw=1.5, label="estimate"
        )
        draw_robot(result.truth[k], ax=ax, radius=0.177, color="tab:blue", alpha=0.5)
        est = result.estimates[k]
        ax.plot(
            [est[0], est[0] + 0.35 * np.cos(est[2])],
            [est[1], est[1] + 0.35 * np.sin(est[2])],
            color="tab:green",
            lw=2,
        )
        pos_rmse, yaw_rmse = result.rmse()
        ax.set_title(f"t = {t_k:.1f} s", loc="left", fontsize=9)
        ax.set_title(
            f"{self._n} particles: RMSE after 3 s {pos_rmse:.3f} m, {yaw_rmse:.3f} rad",
            loc="right",
            fontsize=9,
        )


class TrackerWidget(FigureWidget):
    """The widget over a :class:`Tracker`: particle count, noise and time sliders, a figure.

    Parameters
    ----------
    tracker : Tracker
        The filter run shown (the widget's :attr:`~labkit.demos.display.FigureWidget.model`);
        the sliders start at its particle count and noise.
    figsize, dpi
        As for :class:`~labkit.demos.display.FigureWidget`.

    Attributes
    ----------
    n : ipywidgets.IntSlider
        Particle count, 50 to 5000.
    sigma_xy, sigma_yaw, alpha : ipywidgets.FloatSlider
        The IPS noise the filter assumes (m, rad) and the four odometry alphas (one value).
    time : ipywidgets.IntSlider
        The IPS reading shown; ``play`` steps it.
    status : ipywidgets.Label
        RMSE and time per step, or an error.

    Notes
    -----
    The world and the legend are the background (:class:`~labkit.demos.display.FigureWidget`,
    whose ``output``, ``widget``, ``frames`` and ``last_png`` it has too): a frame draws the
    readings, the paths, the particles and the robot. Moving the time slider only draws; the
    other sliders run the filter again first.
    """

    margins: ClassVar[dict[str, float]] = {"left": 0.1, "right": 0.98, "bottom": 0.14, "top": 0.93}

    def __init__(
        self, tracker: Tracker, figsize: tuple[float, float] = (6.0, 5.0), dpi: int = 80
    ) -> None:
        import ipywidgets as w

        super().__init__(figsize, dpi, model=tracker)
        self.tracker = tracker
        p = tracker.params
        opts: dict[str, Any] = {"live": False, "style": {"description_width": "80px"}}
        self.n = slider("particles", tracker.n_particles, 50, 5000, 50, **opts)
        self.sigma_xy = slider("σ_xy [m]", p.sigma_xy, 0.02, 1.5, 0.02, **opts)
        self.sigma_yaw = slider("σ_yaw [rad]", p.sigma_yaw, 0.02, 1.5, 0.02, **opts)
        self.alpha = slider("α1..α4", p.alphas[0], 0.0, 1.0, 0.01, **opts)
        K = len(tracker.log.ips_t)
        self.time = slider("reading", K - 1, 0, K - 1, **opts)
        self.play = w.Play(value=K - 1, min=0, max=K - 1, step=1, interval=200)
        w.jslink((self.play, "value"), (self.time, "value"))
        for s in (self.n, self.sigma_xy, self.sigma_yaw, self.alpha):
            s.observe(lambda _c: self.update(), names="value")
        self.time.observe(lambda _c: self.redraw(), names="value")
        self.layout(
            w.HBox([w.VBox([self.n, self.alpha]), w.VBox([self.sigma_xy, self.sigma_yaw])]),
            w.HBox([self.play, self.time]),
        )
        self.redraw()

    def update(self) -> None:
        """Copy the sliders into the tracker (re-running the filter) and redraw.

        Settings the tracker refuses are shown on the status line, and nothing changes.
        """
        self.apply(self._copy_sliders)

    def _copy_sliders(self) -> None:
        params = dataclasses.replace(
            self.tracker.params,
            sigma_xy=float(self.sigma_xy.value),
            sigma_yaw=float(self.sigma_yaw.value),
            alphas=(float(self.alpha.value),) * 4,
        )
        self.tracker.n_particles = int(self.n.value)  # checked first: all or nothing
        self.tracker.params = params

    def background_key(self) -> Hashable:
        """The run (its world is the background)."""
        return id(self.tracker.log)

    def draw_frame(self) -> str | None:
        """The tracker at the time slider's step, running the filter first if needed.

        The status line: RMSE and the median time per step.
        """
        self.tracker.draw_state(self.figure.axes[0], k=int(self.time.value))
        result = self.tracker.run()  # cached: the result just drawn
        if result is None:
            return None
        pos, yaw = result.rmse()
        ms = 1e3 * float(np.median(result.step_seconds))
        return f"RMSE after 3 s: {pos:.3f} m, {yaw:.3f} rad; median step {ms:.2f} ms"


def tracking_demo(
    log: RunLog,
    step: Callable[..., Any],
    init: Callable[..., Any],
    estimate: Callable[..., Any],
    n_particles: int = 600,
    params: FilterParams | None = None,
    seed: int = 0,
) -> ipywidgets.VBox:
    """A widget that runs a particle filter on a recorded run and draws what it tracks.

    Parameters
    ----------
    log : RunLog
        A recorded run (``load_log(LOGS_DIR / "lab_room_fast.npz")``, say).
    step, init, estimate : callable
        Your ``particle_filter_step``, ``init_particles`` and ``estimate_pose``, or any
        functions with their signatures.
    n_particles, params, seed
        As for :class:`Tracker`.

    Returns
    -------
    ipywidgets.VBox
        Display it. Its ``demo`` attribute is the :class:`TrackerWidget` behind it, and
        ``demo.tracker.run()`` the filter's run (estimates, errors, time per step).
    """
    tracker = Tracker(log, step, init, estimate, n_particles=n_particles, params=params, seed=seed)
    return TrackerWidget(tracker).boxed()
