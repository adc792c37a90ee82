"""The robot: a TurtleBot2-like differential drive and its command limits.

The robot is a disc (Kobuki base, radius 0.177 m) that follows a twist command ``(v, omega)``:
forward speed in m/s along its heading and turn rate in rad/s, counter-clockwise positive.
Commands are limited the way the real base limits them:

* a non-finite command is an error (``ValueError`` naming the argument);
* a command beyond ``max_speed`` / ``max_turn_rate`` is clipped to the limit (and
  :class:`CommandLimiter` reports that it clipped, once per limiter, with a warning);
* the speed actually applied follows the command at most ``max_accel`` m/s^2 and
  ``max_turn_accel`` rad/s^2, like a velocity smoother.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["CommandLimiter", "RobotConfig"]


@dataclass(frozen=True)
class RobotConfig:
    """Physical parameters of the simulated robot (SI units).

    Parameters
    ----------
    radius : float
        Body radius, m (TurtleBot2 / Kobuki: 0.177).
    mass : float
        Mass, kg (TurtleBot2 with its Kinect: about 6.3).
    max_speed, max_turn_rate : float
        Command limits, m/s and rad/s (0.7 and 3.14).
    max_accel, max_turn_accel : float
        Acceleration limits, m/s^2 and rad/s^2 (Kobuki velocity smoother: about 1.0 and 5.0).
    max_drive_force, max_drive_torque : float
        Strongest push and twist the wheels can apply against contacts, N and N m. These bound
        how hard the robot can push a box, and keep contacts in charge near walls.
    friction : float
        Coulomb friction of the bumper against other solids.
    """

    radius: float = 0.177
    mass: float = 6.3
    max_speed: float = 0.7
    max_turn_rate: float = 3.14
    max_accel: float = 1.0
    max_turn_accel: float = 5.0
    max_drive_force: float = 60.0
    max_drive_torque: float = 5.0
    friction: float = 0.3

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"RobotConfig.{name} must be a finite number > 0, found {value!r}")


def _clamp(value: float, limit: float) -> float:
    """``value`` clipped to ``[-limit, limit]`` (scalar ``np.clip``, 20x cheaper per call).

    >>> _clamp(0.9, 0.7), _clamp(-3.5, 3.14), _clamp(0.25, 1.0)
    (0.7, -3.14, 0.25)
    """
    return min(max(value, -limit), limit)


class CommandLimiter:
    """Turns requested twists into applied ones: checks, clips and ramps them.

    Parameters
    ----------
    config : RobotConfig
        Limits to apply.

    Examples
    --------
    >>> lim = CommandLimiter(RobotConfig())
    >>> [round(v, 9) for v in lim.applied(0.5, 0.0, dt=0.1)]  # ramps up at 1 m/s^2
    [0.1, 0.0]
    """

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self.speed = 0.0
        self.turn_rate = 0.0
        self.clipped = 0
        self._warned = False

    def check(self, v: float, omega: float) -> tuple[float, float]:
        """Validate and clip a requested twist; returns the clipped ``(v, omega)``."""
        requested = []
        for name, value in (("v", v), ("omega", omega)):
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                raise ValueError(f"command {name} must be a number (m/s or rad/s), found {value!r}")
            try:
                as_float = float(value)
            except OverflowError:  # an int beyond float's range
                as_float = math.inf
            if not math.isfinite(as_float):
                raise ValueError(f"command {name} must be a finite float, found {value!r}")
            requested.append(as_float)
        cfg = self.config
        v_c = _clamp(requested[0], cfg.max_speed)
        w_c = _clamp(requested[1], cfg.max_turn_rate)
        if (v_c, w_c) != tuple(requested):
            self.clipped += 1
            if not self._warned:
                self._warned = True
                warnings.warn(
                    f"command (v={v!r} m/s, omega={omega!r} rad/s) exceeds the robot's limits "
                    f"(|v| <= {cfg.max_speed} m/s, |omega| <= {cfg.max_turn_rate} rad/s); clipped "
                    f"to ({v_c}, {w_c}). Later clips are counted in the log metadata, not warned.",
                    stacklevel=3,
                )
        return v_c, w_c

    def applied(self, v: float, omega: float, dt: float) -> tuple[float, float]:
        """Advance the ramp by ``dt`` seconds toward the (checked) command; returns the twist."""
        return self.ramp(*self.check(v, omega), dt)

    def stop(self) -> None:
        """The robot is at rest (put down after being carried): the ramp starts again from 0.

        Examples
        --------
        >>> lim = CommandLimiter(RobotConfig())
        >>> _ = lim.applied(0.5, 1.0, dt=0.1)
        >>> lim.stop()
        >>> lim.speed, lim.turn_rate
        (0.0, 0.0)
        """
        self.speed = 0.0
        self.turn_rate = 0.0

    def ramp(self, v: float, omega: float, dt: float) -> tuple[float, float]:
        """:meth:`applied` for a twist already returned by :meth:`check` (not checked again)."""
        cfg = self.config
        dv = _clamp(v - self.speed, cfg.max_accel * dt)
        dw = _clamp(omega - self.turn_rate, cfg.max_turn_accel * dt)
        self.speed += dv
        self.turn_rate += dw
        return self.speed, self.turn_rate
