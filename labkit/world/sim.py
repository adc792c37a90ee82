"""The simulator: a pymunk world, the robot driven through joints, sensors at their rates.

Physics runs at a fixed ``physics_hz`` with ``substeps`` pymunk steps per tick. The robot is a
dynamic disc pulled by a kinematic *control body* through a pivot joint and a gear joint whose
forces are capped (pymunk's top-down "tank" technique). The control body carries the commanded
twist; contacts with walls and obstacles are solved by pymunk as hard constraints that the capped
joints cannot overpower, so the robot never passes through a solid, whatever it is told. (Setting
``body.velocity`` directly before each step, the obvious approach, lets a body tunnel through
thin walls: the solver's contact correction is overwritten every step.) Movable boxes feel floor
friction the same way, through capped joints to the static body.

Sensors fire on integer tick counts, so every rate must divide ``physics_hz``. Each sensor draws
from its own random stream, spawned from the ``rng`` the simulator is given: same world, same
``rng`` seed and same commands give a bit-identical log.

:meth:`Simulator.carry` is the kidnapped robot: picked up and put down elsewhere between two
ticks, its wheels still, so the true pose jumps and the odometry does not; the log's metadata
records each carry under ``"kidnaps"``. Carrying draws no random numbers, so a run with a carry
is bit-identical to the same run without it up to the carry.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymunk
from numpy.typing import ArrayLike, NDArray

from labkit.angles import normalize_angle_scalar
from labkit.scan import ScanGeometry
from labkit.world.geometry import polygon_edges
from labkit.world.ips import IPSConfig, sample_ips
from labkit.world.laser import LaserConfig, lidar360_config
from labkit.world.laser_model import simulate_scan
from labkit.world.log import RunLog
from labkit.world.odometry import Odometer, OdometryConfig
from labkit.world.recorder import Streams, plain_config
from labkit.world.robot import CommandLimiter, RobotConfig
from labkit.world.solids import CircleObstacle
from labkit.world.validate import as_pose
from labkit.world.world_file import load_world, with_start_pose
from labkit.world.world_layout import OUTSIDE_AREA, robot_overlap
from labkit.world.world_model import World

__all__ = ["Observation", "Simulator"]

FloatArray = NDArray[np.float64]
GRAVITY = 9.81


@dataclass(frozen=True)
class Observation:
    """What a controller sees at a control tick.

    Attributes
    ----------
    t : float
        Simulated time, s.
    pose : ndarray (3,)
        True pose (for scripted and waypoint controllers that collect data), m and rad.
    odom_pose : ndarray (3,)
        Latest odometry pose in the odom frame.
    ranges : ndarray (n_beams,) or None
        Latest scan, or None before the first one.
    geometry : ScanGeometry or None
        Beam directions of the laser.
    """

    t: float
    pose: FloatArray
    odom_pose: FloatArray
    ranges: FloatArray | None
    geometry: ScanGeometry | None


Controller = Callable[[Observation], tuple[float, float]]


class _Default:
    """Marker for "use the default sensor" (None means "no such sensor")."""

    def __repr__(self) -> str:
        return "DEFAULT"


DEFAULT = _Default()


class Simulator:
    """A world with the robot in it, its sensors, and a recorder.

    Parameters
    ----------
    world : World or str
        A world, or the name of a shipped one (``"office"``).
    rng : numpy.random.Generator
        Source of all sensor noise; each sensor gets its own stream spawned from it.
    robot : RobotConfig
        Robot size and limits.
    laser : LaserConfig or None
        The range sensor (default: :func:`~labkit.world.laser.lidar360_config`), or None.
    odometry : OdometryConfig or None
        Wheel odometry noise and rate (default: ``OdometryConfig()``), or None for none.
    ips : IPSConfig or None
        Indoor positioning system noise and rate (default: ``IPSConfig()``), or None for none.
    physics_hz : int
        Physics ticks per second. Sensor and control rates must divide it.
    substeps : int
        pymunk steps per physics tick.
    control_hz : int
        How often :meth:`run` asks the controller for a command (the seed lab's loop: 20 Hz).
    start_pose : array_like (3,), optional
        Where the robot starts instead of the world's ``start_pose`` (checked to be clear of
        every solid).

    Examples
    --------
    >>> sim = Simulator("lab_room", rng=np.random.default_rng(0))
    >>> for _ in range(100):
    ...     sim.step(0.3, 0.0)
    >>> log = sim.log()
    >>> log.true_t.shape, log.scan_ranges.shape
    ((101,), (11, 360))
    """

    def __init__(
        self,
        world: World | str,
        rng: np.random.Generator,
        robot: RobotConfig | None = None,
        laser: LaserConfig | _Default | None = DEFAULT,
        odometry: OdometryConfig | _Default | None = DEFAULT,
        ips: IPSConfig | _Default | None = DEFAULT,
        physics_hz: int = 100,
        substeps: int = 4,
        control_hz: int = 20,
        start_pose: ArrayLike | None = None,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError(
                f"Simulator: rng must be a numpy.random.Generator (np.random.default_rng(seed)), "
                f"found {type(rng).__name__}"
            )
        self.world = load_world(world) if isinstance(world, str) else world
        if start_pose is not None:
            self.world = with_start_pose(self.world, start_pose)
        self.robot = robot or RobotConfig()
        laser = lidar360_config() if isinstance(laser, _Default) else laser
        odometry = OdometryConfig() if isinstance(odometry, _Default) else odometry
        ips = IPSConfig() if isinstance(ips, _Default) else ips
        self.laser, self.odometry, self.ips = laser, odometry, ips
        for name, value in (
            ("physics_hz", physics_hz),
            ("substeps", substeps),
            ("control_hz", control_hz),
        ):
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ValueError(f"Simulator: {name} must be a positive integer, found {value!r}")
        self.physics_hz, self.substeps, self.control_hz = (
            int(physics_hz),
            int(substeps),
            int(control_hz),
        )
        self.dt = 1.0 / self.physics_hz
        self._periods = {
            "control": self._period("control_hz", control_hz),
            "laser": self._period("laser.rate_hz", laser.rate_hz) if laser else 0,
            "odometry": self._period("odometry.rate_hz", odometry.rate_hz) if odometry else 0,
            "ips": self._period("ips.rate_hz", ips.rate_hz) if ips else 0,
        }
        laser_rng, odom_rng, ips_rng = rng.spawn(3)
        self._laser_rng, self._ips_rng = laser_rng, ips_rng
        self._odometer = Odometer(odometry, odom_rng) if odometry else None
        self._limiter = CommandLimiter(self.robot)
        self._build_space()
        self.tick = 0
        self._command = (0.0, 0.0)
        self._streams = Streams()
        self._last_odom_pose = np.zeros(3)
        self._last_odom_true = self.pose()
        self._last_ranges: FloatArray | None = None
        self._kidnaps: list[dict[str, Any]] = []
        self._record_tick()

    # ------------------------------------------------------------------ set-up
    def _period(self, name: str, rate: float) -> int:
        ticks = self.physics_hz / rate
        if rate <= 0 or abs(ticks - round(ticks)) > 1e-9:
            raise ValueError(
                f"Simulator: {name} must divide physics_hz={self.physics_hz} (a whole number of "
                f"physics ticks per reading), found {rate!r} Hz"
            )
        return round(ticks)

    def _build_space(self) -> None:
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.iterations = 30
        space.collision_slop = 0.0005  # metres: pymunk's default 0.1 is for pixel units
        static = space.static_body
        shape: pymunk.Shape
        for poly in self.world.static_polygons:
            shape = pymunk.Poly(static, [tuple(p) for p in poly])
            shape.friction = 0.5
            space.add(shape)
        for ob in self.world.obstacles:
            if isinstance(ob, CircleObstacle):
                shape = pymunk.Circle(static, ob.radius, tuple(ob.center))
                shape.friction = 0.5
                space.add(shape)
        self._boxes: list[tuple[pymunk.Body, FloatArray]] = []
        for mb in self.world.movable_boxes:
            w, h = mb.size
            body = pymunk.Body(mb.mass, pymunk.moment_for_box(mb.mass, (w, h)))
            body.position = tuple(mb.center)
            body.angle = mb.angle
            shape = pymunk.Poly.create_box(body, (w, h))
            shape.friction = 0.5
            friction_force = mb.friction * mb.mass * GRAVITY
            slide = pymunk.PivotJoint(static, body, (0, 0), (0, 0))
            slide.max_bias, slide.max_force = 0.0, friction_force
            spin = pymunk.GearJoint(static, body, 0.0, 1.0)
            spin.max_bias, spin.max_force = 0.0, friction_force * 0.25 * np.hypot(w, h)
            space.add(body, shape, slide, spin)
            half = 0.5 * np.array([w, h])
            local = np.array(
                [[-half[0], -half[1]], [half[0], -half[1]], [half[0], half[1]], [-half[0], half[1]]]
            )
            self._boxes.append((body, local))

        cfg = self.robot
        body = pymunk.Body(cfg.mass, pymunk.moment_for_circle(cfg.mass, 0, cfg.radius))
        x, y, th = self.world.start_pose
        body.position, body.angle = (float(x), float(y)), float(th)
        shape = pymunk.Circle(body, cfg.radius)
        shape.friction = cfg.friction
        control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        control.position, control.angle = body.position, body.angle
        pull = pymunk.PivotJoint(control, body, (0, 0), (0, 0))
        pull.max_bias, pull.max_force = 0.0, cfg.max_drive_force
        turn = pymunk.GearJoint(control, body, 0.0, 1.0)
        turn.max_bias, turn.max_force = 0.0, cfg.max_drive_torque
        space.add(body, shape, control, pull, turn)
        self.space, self._body, self._control = space, body, control
        self._static_segments = self.world.static_segments
        self._static_circles = self.world.static_circles

    # ------------------------------------------------------------------ state
    @property
    def t(self) -> float:
        """Simulated time, s."""
        return self.tick * self.dt

    def pose(self) -> FloatArray:
        """True robot pose ``(3,)``: x, y in m, theta in rad wrapped to ``[-pi, pi)``."""
        x, y = self._body.position
        return np.array([x, y, normalize_angle_scalar(self._body.angle)])

    def box_polygons(self) -> list[FloatArray]:
        """Current corners ``(4, 2)`` of each movable box, metres."""
        out = []
        for body, local in self._boxes:
            c, s = np.cos(body.angle), np.sin(body.angle)
            out.append(local @ np.array([[c, s], [-s, c]]) + np.array(body.position))
        return out

    def segments(self) -> FloatArray:
        """Every edge the laser can see now ``(E, 4)``: static edges and the movable boxes'."""
        if not self._boxes:
            return self._static_segments
        return np.vstack([self._static_segments, polygon_edges(self.box_polygons())])

    def scan_at(self, pose: ArrayLike | None = None) -> FloatArray:
        """One scan of the laser from ``pose``, in the world as it is now.

        Movable boxes are where they are now. Noise is drawn from the laser's stream.

        Parameters
        ----------
        pose : array_like of float, shape (3,), optional
            Where the robot would be, ``(x, y, theta)`` in metres and radians; default where it
            is.

        Returns
        -------
        ndarray (n_beams,)
            Ranges, m, with the laser's invalid-reading semantics.
        """
        if self.laser is None:
            raise ValueError("Simulator.scan_at: this simulator has no laser (laser=None)")
        at = self.pose() if pose is None else np.asarray(pose, dtype=np.float64)
        return simulate_scan(self.laser, at, self.segments(), self._static_circles, self._laser_rng)

    def observation(self) -> Observation:
        """What a controller sees now."""
        return Observation(
            t=self.t,
            pose=self.pose(),
            odom_pose=self._last_odom_pose.copy(),
            ranges=None if self._last_ranges is None else self._last_ranges.copy(),
            geometry=self.laser.geometry() if self.laser else None,
        )

    # ------------------------------------------------------------------ stepping
    def step(self, v: float, omega: float) -> None:
        """Advance one physics tick (``1 / physics_hz`` s) under the twist command ``(v, omega)``.

        ``v`` in m/s, ``omega`` in rad/s. Non-finite commands raise ``ValueError``; commands
        beyond the robot's limits are clipped (see :mod:`labkit.world.robot`). The requested
        command is recorded in the log's ``cmd`` stream whenever it changes.
        """
        v_c, w_c = self._limiter.check(v, omega)
        if (v_c, w_c) != self._command or not self._streams.cmd_t:
            self._command = (v_c, w_c)
            self._streams.cmd_t.append(self.t)
            self._streams.cmd.append((v_c, w_c))
        h = self.dt / self.substeps
        for _ in range(self.substeps):
            speed, turn = self._limiter.ramp(v_c, w_c, h)
            heading = self._body.angle
            self._control.velocity = (speed * math.cos(heading), speed * math.sin(heading))
            self._control.angular_velocity = turn
            self.space.step(h)
        self.tick += 1
        self._record_tick()

    def carry(self, pose: ArrayLike) -> None:
        """Pick the robot up and put it down at rest at ``pose``, now: the kidnapped robot.

        The carry takes no simulated time: the log's true pose at :attr:`t` is where the robot
        was picked up, every later one follows from ``pose``. The wheels do not turn while it
        is carried, so the odometry shows no motion across the jump (it goes on measuring the
        motion since its last reading, in the frame the robot was carried into). Sensors keep
        their schedules and random streams: no random number is drawn. The carry is recorded
        in the log's metadata, ``"kidnaps"``: a list of ``{"t": s, "from": [x, y, theta],
        "to": [x, y, theta]}``.

        Parameters
        ----------
        pose : array_like of float, shape (3,)
            Where to put the robot down, ``(x, y, theta)`` in metres and radians (theta is
            wrapped to ``[-pi, pi)``).

        Raises
        ------
        ValueError
            If ``pose`` is not three finite numbers, or the robot would not be inside the
            world's area and clear of every solid there (movable boxes where they are now).

        Examples
        --------
        >>> sim = Simulator("office", rng=np.random.default_rng(0))
        >>> sim.carry([16.5, 9.0, 0.0])
        >>> sim.pose().tolist(), sim.log().metadata["kidnaps"][0]["from"]
        ([16.5, 9.0, 0.0], [1.5, 6.0, 0.0])
        """
        to = as_pose(pose, "Simulator.carry: pose").copy()
        if not np.all(np.isfinite(to)):
            raise ValueError(f"Simulator.carry: pose must be finite, found {to.tolist()}")
        if not -math.pi <= to[2] < math.pi:  # an angle in range is kept bit for bit
            to[2] = normalize_angle_scalar(to[2])
        found = robot_overlap(self.world, to[:2], self.robot.radius, self.box_polygons())
        if found is not None:
            clear, seen = (
                ("inside the world's area", "outside it")
                if found == OUTSIDE_AREA
                else ("clear of every solid", f"overlapping '{found}'")
            )
            raise ValueError(
                f"Simulator.carry: pose must leave the robot (radius {self.robot.radius} m) "
                f"{clear}, found it {seen} at {to[:2].tolist()}"
            )
        start = self.pose()
        # the odometer's reference pose moves with the robot: the rigid motion start -> to
        turn = to[2] - start[2]
        c, s = math.cos(turn), math.sin(turn)
        dx, dy = self._last_odom_true[:2] - start[:2]
        self._last_odom_true = np.array(
            [
                to[0] + c * dx - s * dy,
                to[1] + s * dx + c * dy,
                normalize_angle_scalar(to[2] + (self._last_odom_true[2] - start[2])),
            ]
        )
        for body in (self._body, self._control):
            body.position, body.angle = (float(to[0]), float(to[1])), float(to[2])
            body.velocity, body.angular_velocity = (0.0, 0.0), 0.0
        self.space.reindex_shapes_for_body(self._body)
        self._limiter.stop()
        self._kidnaps.append({"t": self.t, "from": start.tolist(), "to": to.tolist()})

    def run(self, controller: Controller, duration: float) -> RunLog:
        """Drive with ``controller`` for ``duration`` seconds and return the log so far.

        The controller is called at ``control_hz`` with an :class:`Observation` and returns
        ``(v, omega)``; the command is held until the next call.
        """
        if not (np.isfinite(duration) and duration >= 0):
            raise ValueError(
                f"Simulator.run: duration must be a finite number of seconds >= 0, "
                f"found {duration!r}"
            )
        n_ticks = round(duration * self.physics_hz)
        command = self._command
        for _ in range(n_ticks):
            if self.tick % self._periods["control"] == 0:
                command = controller(self.observation())
            self.step(*command)
        return self.log()

    def _record_tick(self) -> None:
        s, t, pose = self._streams, self.t, self.pose()
        s.true_t.append(t)
        s.true_pose.append(pose)
        p = self._periods
        if self._odometer is not None and self.tick % p["odometry"] == 0:
            if self.tick == 0:
                odom_pose, twist = np.zeros(3), np.zeros(2)
            else:
                dt = p["odometry"] * self.dt
                odom_pose, twist = self._odometer.update(self._last_odom_true, pose, dt)
            self._last_odom_true = pose
            self._last_odom_pose = np.asarray(odom_pose, dtype=np.float64)
            s.odom_t.append(t)
            s.odom_pose.append(self._last_odom_pose)
            s.odom_twist.append(np.asarray(twist, dtype=np.float64))
        if self.laser is not None and self.tick % p["laser"] == 0:
            ranges = simulate_scan(
                self.laser, pose, self.segments(), self._static_circles, self._laser_rng
            )
            self._last_ranges = ranges
            s.scan_t.append(t)
            s.scan_ranges.append(ranges)
            s.scan_pose.append(pose)
            s.scan_odom_pose.append(self._last_odom_pose)
        if self.ips is not None and self.tick % p["ips"] == 0:
            s.ips_t.append(t)
            s.ips_pose.append(sample_ips(self.ips, pose, self._ips_rng))

    # ------------------------------------------------------------------ recording
    def metadata(self) -> dict[str, Any]:
        """Everything needed to reproduce the run, as JSON-serialisable data."""
        return {
            "world": self.world.name,
            "physics_hz": self.physics_hz,
            "substeps": self.substeps,
            "control_hz": self.control_hz,
            "robot": plain_config(self.robot),
            "laser": plain_config(self.laser),
            "odometry": plain_config(self.odometry),
            "ips": plain_config(self.ips),
            "clipped_commands": self._limiter.clipped,
            "final_box_polygons": [p.tolist() for p in self.box_polygons()],
        } | ({"kidnaps": [dict(k) for k in self._kidnaps]} if self._kidnaps else {})

    def log(self, name: str | None = None, metadata: dict[str, Any] | None = None) -> RunLog:
        """The recorded run so far as a :class:`~labkit.world.log.RunLog`."""
        return self._streams.to_log(
            name=name or f"{self.world.name}_run",
            source=f"sim:{self.world.name}",
            metadata=self.metadata() | (metadata or {}),
            geometry=self.laser.geometry() if self.laser else None,
        )
