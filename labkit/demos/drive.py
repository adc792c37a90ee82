"""Teleoperate the simulated TurtleBot: sliders for ``(v, omega)``, buttons to drive.

The logic lives in :class:`DriveSession`, plain Python that needs no browser: it owns a
:class:`~labkit.world.sim.Simulator`, drives it for a given time, resets it and draws it. The
widget (:class:`DriveDemo`, built by :func:`drive_demo`) is a thin layer over a session: two
sliders, three buttons, a checkbox and an ``ipywidgets.Output`` in which a small matplotlib
figure is redrawn after every action.

Simulated time only advances while the robot drives. The velocity ramp carries over from one
:meth:`DriveSession.drive` call to the next, as on the real base: after a drive the robot is
still moving at the commanded speed, and the next command starts from that speed.

Examples
--------
>>> s = DriveSession("lab_room", seed=0)
>>> start = s.pose
>>> s.drive(0.5, 0.0, 2.0)  # 2 s at 0.5 m/s, ramping up at 1 m/s^2 first
>>> round(float(np.hypot(*(s.pose - start)[:2])), 3)  # v t - v^2 / (2 a) = 0.875
0.874
>>> s.reset()
>>> bool(np.array_equal(s.pose, start))
True
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Hashable
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.patches import Polygon
from numpy.typing import NDArray

from labkit.demos.controls import slider
from labkit.demos.display import FRAME_RAYS, FigureWidget
from labkit.plotting import MOVABLE_COLOR, draw_robot, draw_scan, draw_trajectory, draw_world
from labkit.scan import ScanGeometry
from labkit.world.robot import RobotConfig
from labkit.world.sensors import LaserConfig, kinect_config, lidar360_config
from labkit.world.sim import Simulator
from labkit.world.worlds import World, load_world

if TYPE_CHECKING:
    import ipywidgets
    from matplotlib.axes import Axes

__all__ = ["DriveDemo", "DriveSession", "drive_demo"]

FloatArray = NDArray[np.float64]

#: Laser presets by name, for :class:`DriveSession` and :func:`drive_demo`.
LASERS = {"lidar360": lidar360_config, "kinect": kinect_config}


def _laser(laser: str | LaserConfig | None) -> LaserConfig | None:
    if laser is None or isinstance(laser, LaserConfig):
        return laser
    if laser not in LASERS:
        raise ValueError(
            f"laser must be one of {sorted(LASERS)}, a LaserConfig or None, found {laser!r}"
        )
    return LASERS[laser]()


class DriveSession:
    """A robot in a world that you drive step by step: the logic behind :func:`drive_demo`.

    Parameters
    ----------
    world : World or str
        A world or the name of a shipped one.
    seed : int
        Seed of the sensor noise (``np.random.default_rng(seed)``). :meth:`reset` starts the
        same noise stream again, so a reset session replays identically.
    laser : {"lidar360", "kinect"}, LaserConfig or None
        The range sensor: a preset name, a configuration, or None for no laser.
    robot : RobotConfig, optional
        Robot size and limits (default ``RobotConfig()``).

    Attributes
    ----------
    world : World
        The world driven in.
    robot : RobotConfig
        Its limits; the widget's sliders span them.
    sim : Simulator
        The current simulator (replaced by :meth:`reset`).
    """

    def __init__(
        self,
        world: World | str = "lab_room",
        seed: int = 0,
        laser: str | LaserConfig | None = "lidar360",
        robot: RobotConfig | None = None,
    ) -> None:
        self.world = load_world(world) if isinstance(world, str) else world
        self.seed = int(seed)
        self.laser = _laser(laser)
        self.robot = robot or RobotConfig()
        self.reset()

    def reset(self) -> None:
        """Put the robot back at the start pose, at rest, with boxes and noise stream reset."""
        self.sim = Simulator(
            self.world,
            rng=np.random.default_rng(self.seed),
            robot=self.robot,
            laser=self.laser,
        )
        self._start = self.sim.pose()
        self._path: list[FloatArray] = [self._start]

    # ------------------------------------------------------------------ state
    @property
    def t(self) -> float:
        """Simulated time since the start (or the last reset), s."""
        return self.sim.t

    @property
    def pose(self) -> FloatArray:
        """True pose ``(x, y, theta)``, shape (3,), m and rad, theta in ``[-pi, pi)``."""
        return self.sim.pose()

    @property
    def start_pose(self) -> FloatArray:
        """The pose :meth:`reset` returns to, shape (3,)."""
        return self._start.copy()

    @property
    def path(self) -> FloatArray:
        """Every true pose since the last reset, one per physics tick, shape (N, 3)."""
        return np.array(self._path, dtype=np.float64).reshape(-1, 3)

    def scan(self) -> tuple[FloatArray, ScanGeometry] | None:
        """The latest laser scan ``(ranges (n_beams,), geometry)``, or None without a laser."""
        obs = self.sim.observation()
        if obs.ranges is None or obs.geometry is None:
            return None
        return obs.ranges, obs.geometry

    # ------------------------------------------------------------------ driving
    def drive(self, v: float, omega: float, seconds: float) -> None:
        """Command the twist ``(v, omega)`` for ``seconds`` of simulated time.

        Parameters
        ----------
        v : float
            Forward speed, m/s (clipped to ``robot.max_speed``, with a warning, by the
            simulator).
        omega : float
            Turn rate, rad/s, counter-clockwise positive (clipped to ``robot.max_turn_rate``).
        seconds : float
            How long to hold the command, s, ``>= 0``; rounded to whole physics ticks.

        Raises
        ------
        ValueError
            If ``seconds`` is negative or not finite, or a command is not a finite number.
        """
        ok = isinstance(seconds, numbers.Real) and not isinstance(seconds, bool)
        if not (ok and math.isfinite(seconds) and seconds >= 0):
            raise ValueError(
                f"DriveSession.drive: seconds must be a finite number >= 0, found {seconds!r}"
            )
        for _ in range(round(seconds * self.sim.physics_hz)):
            self.sim.step(v, omega)
            self._path.append(self.sim.pose())

    # ------------------------------------------------------------------ drawing
    def draw(self, ax: Axes, show_scan: bool = True, zoom: bool = True) -> None:
        """Draw the world (boxes where they are now), the path so far, the robot and its scan.

        The same as :meth:`draw_static` then :meth:`draw_state`.

        Parameters
        ----------
        ax : matplotlib Axes
            Where to draw.
        show_scan : bool
            Draw the latest scan (when there is a laser).
        zoom : bool
            Zoom to the world's solids (:meth:`World.content_bounds`) instead of its whole area.
        """
        self.draw_static(ax, zoom=zoom)
        self.draw_state(ax, show_scan=show_scan)

    def draw_static(self, ax: Axes, zoom: bool = True) -> None:
        """Draw what never moves: walls, fixed obstacles, the start pose; set the limits.

        Parameters
        ----------
        ax : matplotlib Axes
            Where to draw.
        zoom : bool
            Zoom to the world's solids (:meth:`World.content_bounds`) instead of its whole area.
        """
        draw_world(
            self.world, ax=ax, movable_polygons=[], show_start=True,
            limits="content" if zoom else "area",
        )  # fmt: skip

    def draw_state(self, ax: Axes, show_scan: bool = True) -> None:
        """Draw what moves: the boxes where they are now, the path, the robot, its scan, a title.

        The scan's hits are all drawn, its rays thinned to about a hundred
        (:data:`~labkit.demos.display.FRAME_RAYS`); the title says the time, the status line of
        the widget the pose.

        Parameters
        ----------
        ax : matplotlib Axes
            Where to draw, after :meth:`draw_static` (the axis limits are left as they are).
        show_scan : bool
            Draw the latest scan (when there is a laser).
        """
        boxes = [Polygon(p, closed=True) for p in self.sim.box_polygons()]
        if boxes:
            ax.add_collection(
                PatchCollection(boxes, facecolor=MOVABLE_COLOR, edgecolor="0.2", linewidth=0.8)
            )
        draw_trajectory(self.path, ax=ax, color="tab:blue", lw=1.0)
        pose = self.pose
        scan = self.scan() if show_scan else None
        if scan is not None and self.laser is not None:
            draw_scan(
                pose, scan[0], scan[1], ax=ax, mount_x=self.laser.mount_x, max_rays=FRAME_RAYS
            )
        draw_robot(pose, ax=ax, radius=self.robot.radius)
        ax.set_title(f"{self.world.name}, t = {self.t:.1f} s", fontsize=9)


class DriveDemo(FigureWidget):
    """The widget over a :class:`DriveSession`: sliders, buttons, a checkbox and a figure.

    Parameters
    ----------
    session : DriveSession
        What to drive (the widget's :attr:`~labkit.demos.display.FigureWidget.model`).
    figsize, dpi
        As for :class:`~labkit.demos.display.FigureWidget`.

    Attributes
    ----------
    v, omega : ipywidgets.FloatSlider
        Commanded speed (m/s) and turn rate (rad/s), spanning the robot's limits.
    drive_short, drive_long, reset : ipywidgets.Button
        "drive 0.5 s", "drive 2 s" and "reset".
    show_scan : ipywidgets.Checkbox
        Whether the scan is drawn.
    status : ipywidgets.Label
        The pose, or the message of an error.

    Notes
    -----
    The walls and the start pose are the background (:class:`~labkit.demos.display.FigureWidget`,
    whose ``output``, ``widget``, ``frames`` and ``last_png`` it has too): a frame draws only
    the boxes, the path, the scan and the robot.
    """

    margins: ClassVar[dict[str, float]] = {"left": 0.12, "right": 0.97, "bottom": 0.1, "top": 0.93}

    def __init__(
        self, session: DriveSession, figsize: tuple[float, float] = (5.5, 5.0), dpi: int = 80
    ) -> None:
        import ipywidgets as w

        super().__init__(figsize, dpi, model=session)
        self.session = session
        v, omega = session.robot.max_speed, session.robot.max_turn_rate
        self.v = slider("v [m/s]", 0.3, -v, v, 0.05, live=False)
        self.omega = slider("ω [rad/s]", 0.0, -omega, omega, 0.05, live=False)
        self.drive_short = w.Button(description="drive 0.5 s", icon="play")
        self.drive_long = w.Button(description="drive 2 s", icon="forward")
        self.reset = w.Button(description="reset", icon="undo")
        self.show_scan = w.Checkbox(value=True, description="show scan")
        self.drive_short.on_click(lambda _b: self._drive(0.5))
        self.drive_long.on_click(lambda _b: self._drive(2.0))
        self.reset.on_click(lambda _b: self._reset())
        self.show_scan.observe(lambda _change: self.redraw(), names="value")
        self.layout(
            w.HBox([self.v, self.omega]),
            w.HBox([self.drive_short, self.drive_long, self.reset, self.show_scan]),
        )
        self.redraw()

    def _drive(self, seconds: float) -> None:
        self.apply(
            lambda: self.session.drive(float(self.v.value), float(self.omega.value), seconds)
        )

    def _reset(self) -> None:
        self.session.reset()
        self.redraw()

    def background_key(self) -> Hashable:
        """The world (a new one after ``session.world`` is replaced)."""
        return id(self.session.world)

    def draw_frame(self) -> str:
        """The boxes, the path, the scan and the robot; the pose as the status line."""
        self.session.draw_state(self.figure.axes[0], show_scan=bool(self.show_scan.value))
        x, y, th = self.session.pose
        return f"t = {self.session.t:.1f} s, pose = ({x:.2f} m, {y:.2f} m, {th:.2f} rad)"


def drive_demo(
    world: World | str = "lab_room", seed: int = 0, laser: str | LaserConfig | None = "lidar360"
) -> ipywidgets.VBox:
    """A teleoperation widget: set ``v`` and ``omega``, drive 0.5 s or 2 s, reset.

    Parameters
    ----------
    world : World or str
        A world or the name of a shipped one.
    seed : int
        Seed of the sensor noise.
    laser : {"lidar360", "kinect"}, LaserConfig or None
        The range sensor.

    Returns
    -------
    ipywidgets.VBox
        Display it (make it the last expression of a cell). The :class:`DriveDemo` behind it is
        its ``demo`` attribute, the :class:`DriveSession` driven is ``demo.session``.
    """
    return DriveDemo(DriveSession(world, seed=seed, laser=laser)).boxed()
