"""Controllers that drive the robot to collect data.

A controller is any callable ``controller(obs) -> (v, omega)`` taking an
:class:`~labkit.world.sim.Observation`. Four kinds ship with the kit:

* :class:`Scripted`: a fixed list of ``(duration, v, omega)`` legs, open loop;
* :class:`WaypointFollower`: drives through a list of ``(x, y)`` waypoints using the true pose
  (a data-collection tool, not a navigation exercise);
* :class:`Explorer`: drives ahead and turns toward a random open direction when blocked;
* :class:`WallFollower`: explores by keeping a wall at a set distance on one side, using the
  laser only (works best with a 360-degree lidar).

:class:`Switch` hands over from one controller to another at a set time (a kidnapped robot
follows a new route from where it was put down).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from labkit.angles import normalize_angle
from labkit.world.sim import Observation

__all__ = ["Explorer", "Scripted", "Switch", "WallFollower", "WaypointFollower"]


class Scripted:
    """Open-loop legs: drive ``(v, omega)`` for ``duration`` seconds each, then stop.

    Parameters
    ----------
    legs : sequence of (duration, v, omega)
        Seconds, m/s, rad/s.

    Examples
    --------
    >>> c = Scripted([(1.0, 0.2, 0.0), (2.0, 0.0, 0.5)])
    >>> c.command_at(0.5), c.command_at(1.5), c.command_at(9.0)
    ((0.2, 0.0), (0.0, 0.5), (0.0, 0.0))
    """

    def __init__(self, legs: Sequence[tuple[float, float, float]]) -> None:
        arr = np.asarray(legs, dtype=np.float64).reshape(-1, 3)
        if not np.all(np.isfinite(arr)) or np.any(arr[:, 0] < 0):
            raise ValueError("Scripted: legs must be finite (duration >= 0 s, v m/s, omega rad/s)")
        self.ends = np.cumsum(arr[:, 0])
        self.commands = arr[:, 1:]

    def command_at(self, t: float) -> tuple[float, float]:
        """The command for time ``t`` seconds."""
        i = int(np.searchsorted(self.ends, t, side="right"))
        if i >= len(self.commands):
            return (0.0, 0.0)
        v, w = self.commands[i]
        return (float(v), float(w))

    def __call__(self, obs: Observation) -> tuple[float, float]:
        """The command for the observation's time: :meth:`command_at` of ``obs.t``.

        Parameters
        ----------
        obs : Observation
            What the robot sees now; only ``obs.t`` (seconds) is used.

        Returns
        -------
        tuple of float
            ``(v, omega)``, m/s and rad/s.
        """
        return self.command_at(obs.t)


class WaypointFollower:
    """Drive through waypoints with a turn-then-go proportional law on the true pose.

    Parameters
    ----------
    waypoints : array_like, shape (n, 2)
        Positions to visit in order, m.
    speed : float
        Cruise speed, m/s.
    turn_gain : float
        Turn rate per radian of heading error, 1/s.
    tolerance : float
        A waypoint counts as reached within this distance, m.
    loop : bool
        Start again from the first waypoint after the last.
    max_turn_rate : float
        Turn-rate commands are kept within this, rad/s (the TurtleBot's limit by default).
    """

    def __init__(
        self,
        waypoints: ArrayLike,
        speed: float = 0.4,
        turn_gain: float = 2.5,
        tolerance: float = 0.15,
        loop: bool = False,
        max_turn_rate: float = 3.14,
    ) -> None:
        self.waypoints = np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)
        if len(self.waypoints) == 0 or not np.all(np.isfinite(self.waypoints)):
            raise ValueError("WaypointFollower: waypoints must be a non-empty (n, 2) finite array")
        self.speed, self.turn_gain, self.tolerance, self.loop = speed, turn_gain, tolerance, loop
        self.max_turn_rate = max_turn_rate
        self.index = 0

    @property
    def done(self) -> bool:
        """Whether every waypoint has been reached (never, when looping)."""
        return self.index >= len(self.waypoints)

    def __call__(self, obs: Observation) -> tuple[float, float]:
        """Steer toward the next waypoint not yet reached, from the true pose.

        Parameters
        ----------
        obs : Observation
            What the robot sees now; ``obs.pose`` (true, metres and radians) is used.

        Returns
        -------
        tuple of float
            ``(v, omega)``, m/s and rad/s: ``(0, 0)`` once every waypoint is reached.
        """
        x, y, th = obs.pose
        while not self.done:
            dx, dy = self.waypoints[self.index] - (x, y)
            if np.hypot(dx, dy) > self.tolerance:
                break
            self.index += 1
            if self.done and self.loop:
                self.index = 0
        if self.done:
            return (0.0, 0.0)
        dx, dy = self.waypoints[self.index] - (x, y)
        error = float(normalize_angle(np.arctan2(dy, dx) - th))
        omega = float(np.clip(self.turn_gain * error, -self.max_turn_rate, self.max_turn_rate))
        # slow down while the heading is wrong: full speed only when facing the waypoint
        v = self.speed * max(0.0, np.cos(error)) ** 3
        return (float(v), float(omega))


class WallFollower:
    """Explore by following a wall on one side, from the laser scan alone.

    It steers to keep the nearest reading on its ``side`` at ``distance`` metres, turns away
    when something is close ahead, and drives straight ahead when no wall is in sight.

    Parameters
    ----------
    side : {"left", "right"}
        Which side the wall is kept on.
    distance : float
        Desired distance to the wall, m.
    speed : float
        Cruise speed, m/s.
    """

    def __init__(self, side: str = "left", distance: float = 0.6, speed: float = 0.35) -> None:
        if side not in ("left", "right"):
            raise ValueError(f"WallFollower: side must be 'left' or 'right', found {side!r}")
        self.sign = 1.0 if side == "left" else -1.0
        self.distance, self.speed = distance, speed

    def _sector_min(
        self, ranges: np.ndarray, angles: np.ndarray, lo: float, hi: float, default: float
    ) -> float:
        sel = (angles >= lo) & (angles <= hi) & np.isfinite(ranges) & (ranges > 0)
        return float(ranges[sel].min()) if np.any(sel) else default

    def __call__(self, obs: Observation) -> tuple[float, float]:
        """Steer from the latest scan: keep the wall at ``distance``, turn away when blocked.

        Parameters
        ----------
        obs : Observation
            What the robot sees now; ``obs.ranges`` and ``obs.geometry`` are used.

        Returns
        -------
        tuple of float
            ``(v, omega)``, m/s and rad/s: ``(0, 0)`` before the first scan.
        """
        if obs.ranges is None or obs.geometry is None:
            return (0.0, 0.0)
        angles = normalize_angle(obs.geometry.angles())
        ranges = np.where(obs.geometry.valid(obs.ranges), obs.ranges, np.inf)
        far = 2.0 * obs.geometry.range_max
        front = self._sector_min(ranges, angles, -0.45, 0.45, far)
        s = self.sign
        lo, hi = sorted((s * 0.35, s * 2.0))
        side = self._sector_min(ranges, angles, lo, hi, far)
        if front < self.distance + 0.25:
            # blocked ahead: turn away from the wall on the spot
            return (0.0, -s * 1.2)
        if side > 2.5 * self.distance:
            # no wall on that side: go straight until something is ahead, then turn away
            return (self.speed, 0.0)
        error = side - self.distance
        omega = float(np.clip(s * 2.0 * error, -1.5, 1.5))
        v = self.speed * float(np.clip((front - self.distance) / 1.0, 0.3, 1.0))
        return (v, omega)


class Explorer:
    """Explore open floor: drive straight, and when blocked turn toward a random open direction.

    A simple frontier-like explorer that needs only the scan and the odometry heading. It drives
    ahead while the cone in front is clear; when something comes within ``stop_distance``, it
    picks a new heading among the beams that see far (weighted by how far they see, drawn from
    ``rng``), turns on the spot until it faces it, and drives on.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the random heading choices.
    speed : float
        Cruise speed, m/s.
    turn_rate : float
        Turn rate while re-orienting, rad/s.
    stop_distance : float
        Clearance ahead that triggers a turn, m (measured from the sensor).
    """

    def __init__(
        self,
        rng: np.random.Generator,
        speed: float = 0.4,
        turn_rate: float = 1.5,
        stop_distance: float = 0.6,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError(
                f"Explorer: rng must be a numpy.random.Generator, found {type(rng).__name__}"
            )
        self.rng, self.speed, self.turn_rate = rng, speed, turn_rate
        self.stop_distance = stop_distance
        self.target: float | None = None  # odometry heading to turn to, rad

    def __call__(self, obs: Observation) -> tuple[float, float]:
        """Drive on while the way ahead is clear, else pick an open heading and turn to it.

        Parameters
        ----------
        obs : Observation
            What the robot sees now; ``obs.ranges``, ``obs.geometry`` and the odometry heading
            ``obs.odom_pose[2]`` are used.

        Returns
        -------
        tuple of float
            ``(v, omega)``, m/s and rad/s: ``(0, 0)`` before the first scan and at the moment
            a new heading is chosen (one draw from ``rng``).
        """
        if obs.ranges is None or obs.geometry is None:
            return (0.0, 0.0)
        heading = float(obs.odom_pose[2])
        if self.target is not None:
            error = float(normalize_angle(self.target - heading))
            if abs(error) > 0.1:
                return (0.0, float(np.sign(error)) * self.turn_rate)
            self.target = None
        angles = normalize_angle(obs.geometry.angles())
        g = obs.geometry
        # no return within range_max means open space: count it as range_max
        seen = np.where(
            g.valid(obs.ranges), obs.ranges, np.where(np.isposinf(obs.ranges), g.range_max, np.nan)
        )
        ahead = np.abs(angles) < 0.5
        front = np.nanmin(seen[ahead]) if np.any(np.isfinite(seen[ahead])) else g.range_max
        if front > self.stop_distance:
            return (self.speed * float(np.clip(front / (2 * self.stop_distance), 0.4, 1.0)), 0.0)
        open_beams = np.isfinite(seen) & (seen > 2.5 * self.stop_distance)
        if not np.any(open_beams):
            self.target = float(normalize_angle(heading + np.pi))
        else:
            weights = np.where(open_beams, seen, 0.0)
            i = int(self.rng.choice(len(seen), p=weights / weights.sum()))
            self.target = float(normalize_angle(heading + angles[i]))
        return (0.0, 0.0)


class Switch:
    """Drive with ``first`` until ``at`` seconds, then with ``then``.

    Only the controller in charge is called, so each keeps its own state (a
    :class:`WaypointFollower` picks up where it is). Simulated times are whole ticks of
    ``1 / physics_hz``, which can miss a decimal time by a rounding error: ``then`` takes over
    from ``t >= at - 1e-9``.

    Parameters
    ----------
    first, then : callable
        Controllers ``(Observation) -> (v, omega)``.
    at : float
        Time of the handover, seconds, finite.

    Examples
    --------
    >>> c = Switch(Scripted([(9.0, 0.2, 0.0)]), Scripted([(9.0, 0.0, 0.5)]), at=2.0)
    >>> from labkit.world.sim import Observation
    >>> [c(Observation(t, np.zeros(3), np.zeros(3), None, None)) for t in (1.99, 2.0)]
    [(0.2, 0.0), (0.0, 0.5)]
    """

    def __init__(
        self,
        first: Callable[[Observation], tuple[float, float]],
        then: Callable[[Observation], tuple[float, float]],
        at: float,
    ) -> None:
        if not (callable(first) and callable(then)):
            raise TypeError(
                f"Switch: first and then must be controllers (callables), found "
                f"{type(first).__name__} and {type(then).__name__}"
            )
        if isinstance(at, bool) or not isinstance(at, int | float) or not np.isfinite(at):
            raise ValueError(f"Switch: at must be a finite time in seconds, found {at!r}")
        self.first, self.then, self.at = first, then, float(at)

    def __call__(self, obs: Observation) -> tuple[float, float]:
        """The command of the controller in charge at ``obs.t``.

        Parameters
        ----------
        obs : Observation
            What the robot sees now, passed on unchanged.

        Returns
        -------
        tuple of float
            ``(v, omega)``, m/s and rad/s.
        """
        return (self.then if obs.t >= self.at - 1e-9 else self.first)(obs)
