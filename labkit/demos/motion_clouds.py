"""Sample clouds of a motion model, with sliders for its noise parameters and its command.

The logic lives in :class:`MotionClouds`, plain Python that needs no browser: it holds a
sampling function (the student's ``sample_motion_velocity`` or ``sample_motion_odometry``, or
the reference in a lecture), a command and the alphas, and returns the particle clouds after
one or more steps of the same command from one start pose. The widget
(:class:`MotionCloudsWidget`, built by :func:`motion_clouds`) is a thin layer over it: one
slider per alpha, sliders for the command, the particle count and the number of steps, and an
``ipywidgets.Output`` in which the clouds are redrawn.

Two kinds of model, told apart by ``kind``:

``"velocity"``
    ``fn(poses, v, omega, dt, alphas, rng)`` with six alphas (Probabilistic Robotics, table 5.3);
    the command is ``(v, omega, dt)``.
``"odometry"``
    ``fn(poses, odom_prev, odom_now, alphas, rng)`` with four alphas (table 5.6); the command is
    the odometry displacement ``(dx, dy, dtheta)`` measured in the robot's frame at the start,
    so ``odom_prev = (0, 0, 0)`` and ``odom_now = (dx, dy, dtheta)``. Each step applies the same
    displacement again, each particle in its own frame.

Every cloud is drawn with one generator, ``np.random.default_rng(seed)``, passed to each step in
turn: the same seed gives the same clouds, so moving a slider changes only what it controls.

Examples
--------
>>> def no_noise(poses, odom_prev, odom_now, alphas, rng):  # a toy sampler: x += dx
...     out = np.array(poses, dtype=float)
...     out[:, 0] += odom_now[0] - odom_prev[0]
...     return out
>>> clouds = MotionClouds(no_noise, kind="odometry", command=(0.5, 0.0, 0.0), n=4, steps=2)
>>> [c[:, 0].tolist() for c in clouds.clouds()]
[[0.5, 0.5, 0.5, 0.5], [1.0, 1.0, 1.0, 1.0]]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.demos.controls import slider
from labkit.demos.display import FigureWidget

if TYPE_CHECKING:
    import ipywidgets
    from matplotlib.axes import Axes

__all__ = ["KINDS", "MotionClouds", "MotionCloudsWidget", "motion_clouds"]

FloatArray = NDArray[np.float64]

#: Per kind: number of alphas, the default alphas, the default command and its labels.
KINDS: dict[str, dict[str, Any]] = {
    "velocity": {
        "n_alphas": 6,
        "alphas": (0.05, 0.01, 0.01, 0.05, 0.01, 0.01),
        "command": (0.5, 0.6, 2.0),
        "labels": ("v [m/s]", "ω [rad/s]", "dt [s]"),
    },
    "odometry": {
        "n_alphas": 4,
        "alphas": (0.2, 0.2, 0.2, 0.2),  # ROS AMCL's odom_alpha1..4 defaults
        "command": (1.0, 0.3, 0.5),
        "labels": ("dx [m]", "dy [m]", "dθ [rad]"),
    },
}


def _finite_vector(value: ArrayLike, n: int, name: str, nonnegative: bool = False) -> FloatArray:
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"MotionClouds: {name} must be {n} numbers, found {value!r}") from None
    if a.shape != (n,) or not np.all(np.isfinite(a)) or (nonnegative and np.any(a < 0)):
        what = "finite numbers >= 0" if nonnegative else "finite numbers"
        raise ValueError(f"MotionClouds: {name} must be {n} {what}, found {value!r}")
    return a


class MotionClouds:
    """Particle clouds of a sampled motion model: the logic behind :func:`motion_clouds`.

    Parameters
    ----------
    fn : callable
        The sampling function, ``fn(poses, v, omega, dt, alphas, rng)`` for
        ``kind="velocity"`` or ``fn(poses, odom_prev, odom_now, alphas, rng)`` for
        ``kind="odometry"``; it gets poses of shape ``(n, 3)`` and returns the same shape.
    kind : {"velocity", "odometry"}
        Which signature ``fn`` has (see the module docstring).
    alphas : array_like of float, shape (6,) or (4,), optional
        Noise parameters, ``>= 0`` (default :data:`KINDS` ``[kind]["alphas"]``).
    command : array_like of float, shape (3,), optional
        ``(v m/s, omega rad/s, dt s)`` or the odometry displacement ``(dx m, dy m, dtheta rad)``.
    n : int
        Particles per cloud, ``>= 1``.
    steps : int
        How many times the command is applied, ``>= 1``; one cloud per step.
    start : array_like of float, shape (3,)
        The start pose of every particle, ``(x m, y m, theta rad)``.
    seed : int
        Seed of the generator given to ``fn``.

    Attributes
    ----------
    calls : int
        How many times ``fn`` was called (a cache avoids repeated calls for the same settings).
    """

    def __init__(
        self,
        fn: Callable[..., Any],
        kind: str = "velocity",
        alphas: ArrayLike | None = None,
        command: ArrayLike | None = None,
        n: int = 1000,
        steps: int = 1,
        start: ArrayLike = (0.0, 0.0, 0.0),
        seed: int = 0,
    ) -> None:
        if kind not in KINDS:
            raise ValueError(f"MotionClouds: kind must be one of {sorted(KINDS)}, found {kind!r}")
        if not callable(fn):
            raise TypeError(f"MotionClouds: fn must be a function, found {type(fn).__name__}")
        self.fn = fn
        self.kind = kind
        spec = KINDS[kind]
        self.alphas = _finite_vector(
            spec["alphas"] if alphas is None else alphas, spec["n_alphas"], "alphas", True
        )
        self.command = _finite_vector(spec["command"] if command is None else command, 3, "command")
        if kind == "velocity" and self.command[2] < 0:
            raise ValueError(f"MotionClouds: dt must be >= 0 s, found {self.command[2]!r}")
        for name, value in (("n", n), ("steps", steps)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(f"MotionClouds: {name} must be an integer >= 1, found {value!r}")
        self.n, self.steps = int(n), int(steps)
        self.start = _finite_vector(start, 3, "start")
        self.seed = int(seed)
        self.calls = 0
        self._cache: tuple[tuple[Any, ...], list[FloatArray]] | None = None

    def _key(self) -> tuple[Any, ...]:
        return (
            self.fn,
            self.kind,
            tuple(self.alphas),
            tuple(self.command),
            self.n,
            self.steps,
            tuple(self.start),
            self.seed,
        )

    def step_args(self) -> tuple[Any, ...]:
        """The arguments of ``fn`` after the poses and before ``rng``, for one step."""
        alphas = tuple(float(a) for a in self.alphas)
        c = self.command
        if self.kind == "velocity":
            return (float(c[0]), float(c[1]), float(c[2]), alphas)
        return (np.zeros(3), c.copy(), alphas)

    def clouds(self) -> list[FloatArray] | None:
        """The clouds after each step, ``steps`` arrays of shape ``(n, 3)``.

        Returns None (after :func:`labkit.exercises.attempt` printed why) when ``fn`` is not
        implemented yet.

        Raises
        ------
        ValueError
            ``fn`` returned something that is not ``n`` finite poses.
        """
        from labkit.exercises import attempt

        key = self._key()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        rng = np.random.default_rng(self.seed)
        poses = np.tile(self.start, (self.n, 1))
        out: list[FloatArray] = []
        for _ in range(self.steps):
            self.calls += 1
            got = attempt(self.fn, poses.copy(), *self.step_args(), rng)
            if got is None:
                return None
            poses = np.asarray(got, dtype=np.float64)
            if poses.shape != (self.n, 3) or not np.all(np.isfinite(poses)):
                name = getattr(self.fn, "__name__", "fn")
                raise ValueError(
                    f"{name} should return {self.n} finite poses of shape ({self.n}, 3), "
                    f"found shape {poses.shape}"
                )
            out.append(poses)
        self._cache = (key, out)
        return out

    def view_limits(
        self,
        clouds: Sequence[FloatArray] | None,
        keep: tuple[float, float, float, float] | None = None,
    ) -> tuple[float, float, float, float]:
        """A square view ``(x0, x1, y0, y1)``, m, around the start pose and ``clouds``.

        The centre and the half-width are multiples of half a power of ten, the half-width at
        least 0.5 m. A view ``keep`` (the previous frame's) is kept while every point is inside
        it and the points span at least 40 % of it, so that moving a slider a little keeps the
        view (and a redraw keeps its background).

        Examples
        --------
        >>> def still(poses, v, omega, dt, alphas, rng):
        ...     return poses
        >>> clouds = MotionClouds(still, n=2)
        >>> clouds.view_limits(None)
        (-0.5, 0.5, -0.5, 0.5)
        >>> clouds.view_limits([np.array([[1.9, 0.1, 0.0], [2.0, 0.2, 0.0]])])
        (-0.5, 2.5, -1.5, 1.5)
        >>> clouds.view_limits([np.array([[1.7, 0.1, 0.0]])], keep=(-0.5, 2.5, -1.5, 1.5))
        (-0.5, 2.5, -1.5, 1.5)
        >>> clouds.view_limits([np.array([[0.3, 0.1, 0.0]])], keep=(-0.5, 2.5, -1.5, 1.5))
        (-0.35, 0.65, -0.45, 0.55)
        """
        points = [self.start[None, :2], *(c[:, :2] for c in clouds or [])]
        xy = np.concatenate(points)
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        need = max(0.55 * float(np.max(hi - lo)), 0.5)  # half the widest side and a margin
        if keep is not None:
            x0, x1, y0, y1 = keep
            inside = x0 <= lo[0] and hi[0] <= x1 and y0 <= lo[1] and hi[1] <= y1
            if inside and need >= 0.4 * (x1 - x0) / 2:
                return keep
        step = 10.0 ** math.floor(math.log10(need)) / 2
        centre = np.round((lo + hi) / 2 / step) * step
        need = max(need, 1.05 * float(np.max(np.maximum(hi - centre, centre - lo))))
        half = math.ceil(need / step - 1e-9) * step
        cx, cy = (float(c) for c in centre)
        x0, x1, y0, y1 = (round(v, 9) + 0.0 for v in (cx - half, cx + half, cy - half, cy + half))
        return (x0, x1, y0, y1)

    def draw(self, ax: Axes, show_headings: int = 60) -> None:
        """Draw the start pose and each step's cloud (position dots, a few heading ticks).

        The same as :meth:`draw_static` then :meth:`draw_state` (its ``show_headings``).
        """
        self.draw_static(ax)
        self.draw_state(ax, show_headings=show_headings)

    def draw_static(self, ax: Axes) -> None:
        """Set what every frame shares: equal aspect (a square box) and the axis labels."""
        ax.set_aspect("equal", adjustable="box")
        ax.set(xlabel="x [m]", ylabel="y [m]")

    def draw_state(
        self,
        ax: Axes,
        show_headings: int = 60,
        keep: tuple[float, float, float, float] | None = None,
    ) -> tuple[float, float, float, float]:
        """Draw the start pose, each step's cloud and a title, in a square view of them.

        When ``fn`` is not implemented yet the axes say so in a box, and nothing else is drawn.

        Parameters
        ----------
        ax : matplotlib Axes
            Where to draw, after :meth:`draw_static`; its limits are set to :meth:`view_limits`.
        show_headings : int
            Draw the heading of this many particles of the last cloud as short lines.
        keep : (x0, x1, y0, y1), optional
            A view to keep if the clouds still fit it (see :meth:`view_limits`).

        Returns
        -------
        (x0, x1, y0, y1)
            The view drawn, m.
        """
        import matplotlib as mpl

        from labkit.plotting import draw_robot

        clouds = self.clouds()
        view = self.view_limits(clouds, keep=keep)
        ax.set(xlim=view[:2], ylim=view[2:])
        if clouds is None:
            name = getattr(self.fn, "__name__", "fn")
            ax.text(
                0.5, 0.5, f"{name}\nis not implemented yet:\nfill in its cell above,\n"
                "then run this cell again", transform=ax.transAxes, ha="center", va="center",
                fontsize=11, color="0.25", linespacing=1.5,
                bbox={"boxstyle": "round,pad=0.8", "facecolor": "#fff8e1", "edgecolor": "0.6"},
            )  # fmt: skip
            ax.set_title(f"{name} is not implemented yet", fontsize=9)
            return view
        draw_robot(self.start, ax=ax, radius=0.05, color="0.6")
        colors = mpl.colormaps["viridis"](np.linspace(0.15, 0.85, len(clouds)))
        for color, cloud in zip(colors, clouds, strict=True):
            ax.plot(cloud[:, 0], cloud[:, 1], ".", ms=1.5, alpha=0.5, color=color)
        last = clouds[-1][:show_headings]
        ticks = 0.04 * np.stack([np.cos(last[:, 2]), np.sin(last[:, 2])], axis=1)
        segs: Any = np.stack([last[:, :2], last[:, :2] + ticks], axis=1)
        ax.add_collection(
            mpl.collections.LineCollection(segs, colors="k", linewidths=0.6), autolim=False
        )
        labels = KINDS[self.kind]["labels"]
        cmd = ", ".join(
            f"{lab.split()[0]} = {c:g}" for lab, c in zip(labels, self.command, strict=True)
        )
        ax.set_title(
            f"{self.kind} model, {self.n} particles, {self.steps} step(s): {cmd}", fontsize=9
        )
        return view


class MotionCloudsWidget(FigureWidget):
    """The widget over a :class:`MotionClouds`: alpha and command sliders and a figure.

    Parameters
    ----------
    clouds : MotionClouds
        The clouds shown (the widget's :attr:`~labkit.demos.display.FigureWidget.model`); the
        sliders start at its alphas, command, particle count and steps.
    figsize, dpi
        As for :class:`~labkit.demos.display.FigureWidget`.

    Attributes
    ----------
    alpha_sliders : list of ipywidgets.FloatSlider
        ``alpha1..alpha6`` (velocity) or ``alpha1..alpha4`` (odometry).
    command_sliders : list of ipywidgets.FloatSlider
        The three components of the command.
    n, steps : ipywidgets.IntSlider
        Particle count and number of steps.

    Notes
    -----
    The axes, ticks and labels are the background (:class:`~labkit.demos.display.FigureWidget`,
    whose ``output``, ``widget``, ``frames`` and ``last_png`` it has too), drawn again only
    when the snapped view (:meth:`MotionClouds.view_limits`) changes. It has no status line.
    """

    margins: ClassVar[dict[str, float]] = {"left": 0.12, "right": 0.97, "bottom": 0.1, "top": 0.92}

    def __init__(
        self, clouds: MotionClouds, figsize: tuple[float, float] = (6.0, 5.0), dpi: int = 80
    ) -> None:
        import ipywidgets as w

        super().__init__(figsize, dpi, status=False, model=clouds)
        self.clouds = clouds
        self._view: tuple[float, float, float, float] | None = None
        opts: dict[str, Any] = {"live": False, "style": {"description_width": "70px"}}
        self.alpha_sliders = [
            slider(f"α{i + 1}", a, 0.0, max(1.0, a), 0.005, readout_format=".3f", **opts)
            for i, a in enumerate(map(float, clouds.alphas))
        ]
        ranges = (
            [(-0.7, 0.7), (-3.14, 3.14), (0.0, 5.0)]
            if clouds.kind == "velocity"
            else [(-2.0, 2.0), (-2.0, 2.0), (-math.pi, math.pi)]
        )
        labels = KINDS[clouds.kind]["labels"]
        self.command_sliders = [
            slider(label, c, min(lo, c), max(hi, c), 0.05, **opts)
            for c, (lo, hi), label in zip(map(float, clouds.command), ranges, labels, strict=True)
        ]
        self.n = slider("particles", clouds.n, 50, max(5000, clouds.n), 50, **opts)
        self.steps = slider("steps", clouds.steps, 1, max(10, clouds.steps), **opts)
        for s in [*self.alpha_sliders, *self.command_sliders, self.n, self.steps]:
            s.observe(lambda _change: self.update(), names="value")
        self.layout(
            w.HBox(
                [w.VBox(self.alpha_sliders), w.VBox([*self.command_sliders, self.n, self.steps])]
            )
        )
        self.redraw()

    def update(self) -> None:
        """Copy the sliders into the clouds' settings and redraw."""
        c = self.clouds
        c.alphas = np.array([s.value for s in self.alpha_sliders], dtype=np.float64)
        c.command = np.array([s.value for s in self.command_sliders], dtype=np.float64)
        c.n, c.steps = int(self.n.value), int(self.steps.value)
        self.redraw()

    def draw_frame(self) -> None:
        """The start pose and the clouds (or the "not implemented yet" box); no status line."""
        self._view = self.clouds.draw_state(self.figure.axes[0], keep=self._view)


def motion_clouds(
    fn: Callable[..., Any],
    kind: str = "velocity",
    alphas: Sequence[float] | None = None,
    command: Sequence[float] | None = None,
    n: int = 1000,
    steps: int = 1,
    seed: int = 0,
) -> ipywidgets.VBox:
    """A widget of motion-model sample clouds with sliders for the alphas and the command.

    Parameters
    ----------
    fn : callable
        ``sample_motion_velocity`` (``kind="velocity"``) or ``sample_motion_odometry``
        (``kind="odometry"``): yours, or any function with the same signature.
    kind, alphas, command, n, steps, seed
        As for :class:`MotionClouds`.

    Returns
    -------
    ipywidgets.VBox
        Display it. The :class:`MotionCloudsWidget` behind it is its ``demo`` attribute,
        ``demo.clouds`` the :class:`MotionClouds` drawn (``demo.clouds.clouds()``: the poses).
    """
    clouds = MotionClouds(fn, kind, alphas, command, n=n, steps=steps, seed=seed)
    return MotionCloudsWidget(clouds).boxed()
