"""Wheel odometry: its error model and the odometer that integrates it.

:class:`OdometryConfig` is the error model (a random walk whose variance grows with distance and
angle travelled, plus systematic scale and heading errors); :func:`noisy_odometry_increment` is
that model applied to true motion increments; :class:`Odometer` turns consecutive true poses
into a noisy pose in the ``odom`` frame and a measured twist, as a robot's wheel encoders do.
Every stochastic function takes ``rng: np.random.Generator`` and draws a fixed number of
variates per call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.angles import normalize_angle
from labkit.world.validate import as_pose, check_field, is_finite_real

__all__ = ["Odometer", "OdometryConfig", "noisy_odometry_increment"]


@dataclass(frozen=True)
class OdometryConfig:
    """Error model of wheel odometry: random walk plus systematic errors.

    Per step, with signed travelled distance ``d`` (negative when reversing) and heading
    change ``a`` measured by the wheels, the odometry reports

    * ``d' = d (1 + scale_error) + N(0, trans_var_per_m |d|)``
    * ``a' = a + yaw_bias_per_m d + N(0, rot_var_per_rad |a| + rot_var_per_m |d|)``

    Variances add over independent steps, so the random part of the error grows linearly in
    variance (as the square root in standard deviation) with the distance travelled and the
    angle turned, independent of how the motion is cut into steps; the systematic part grows
    linearly in the error itself.

    Parameters
    ----------
    trans_var_per_m : float, default 1e-4
        Translation error variance per metre travelled, m^2/m (default: 1 cm std after 1 m).
    rot_var_per_rad : float, default 2.5e-3
        Heading error variance per radian turned, rad^2/rad (default: 0.05 rad, about 2.9
        degrees, std after turning 1 rad).
    rot_var_per_m : float, default 1e-4
        Heading error variance per metre travelled (wheel slip), rad^2/m (default: 0.01 rad
        std after 1 m).
    scale_error : float, default 0.005
        Fractional systematic distance error, ``> -1``: 0.01 means the odometry reads 1 % long
        (a wheel radius set 1 % too large). It scales the signed distance, so reversing reads
        long too.
    yaw_bias_per_m : float, default 0.002
        Systematic heading drift per metre of signed travel, rad/m (counter-clockwise
        positive), as from unequal wheel radii: driving forward drifts one way, reversing
        drifts back.
    rate_hz : float, default 20
        Odometry publishing rate, Hz, ``> 0`` (used by the recorder).

    See Also
    --------
    OdometryConfig.noiseless : the same rate with every error term zero.

    Examples
    --------
    >>> OdometryConfig.noiseless().trans_var_per_m
    0.0
    >>> OdometryConfig(trans_var_per_m=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: OdometryConfig.trans_var_per_m must be finite and >= 0, found -1.0
    """

    trans_var_per_m: float = 1e-4
    rot_var_per_rad: float = 2.5e-3
    rot_var_per_m: float = 1e-4
    scale_error: float = 0.005
    yaw_bias_per_m: float = 0.002
    rate_hz: float = 20.0

    def __post_init__(self) -> None:
        c = "OdometryConfig"
        for name in ("trans_var_per_m", "rot_var_per_rad", "rot_var_per_m"):
            value = getattr(self, name)
            check_field(is_finite_real(value) and value >= 0.0, c, name, "finite and >= 0", value)
        check_field(
            is_finite_real(self.scale_error) and self.scale_error > -1.0,
            c,
            "scale_error",
            "finite and > -1",
            self.scale_error,
        )
        check_field(
            is_finite_real(self.yaw_bias_per_m),
            c,
            "yaw_bias_per_m",
            "finite rad/m",
            self.yaw_bias_per_m,
        )
        check_field(
            is_finite_real(self.rate_hz) and self.rate_hz > 0.0,
            c,
            "rate_hz",
            "finite and > 0 Hz",
            self.rate_hz,
        )

    @classmethod
    def noiseless(cls, rate_hz: float = 20.0) -> OdometryConfig:
        """Perfect odometry: every error term zero.

        Parameters
        ----------
        rate_hz : float, default 20
            Publishing rate, Hz.
        """
        return cls(
            trans_var_per_m=0.0,
            rot_var_per_rad=0.0,
            rot_var_per_m=0.0,
            scale_error=0.0,
            yaw_bias_per_m=0.0,
            rate_hz=rate_hz,
        )


def noisy_odometry_increment(
    d_trans: ArrayLike,
    d_rot: ArrayLike,
    config: OdometryConfig,
    rng: np.random.Generator,
) -> tuple[Any, Any]:
    """Perturb true motion increments as wheel odometry would measure them.

    See :class:`OdometryConfig` for the model. ``d_trans`` is signed (negative when reversing)
    and stays signed: the noise variance uses ``|d_trans|`` but the noise never flips the
    direction on average.

    Parameters
    ----------
    d_trans : array_like of float
        True signed distance travelled per step, metres, any shape.
    d_rot : array_like of float
        True heading change per step, radians, broadcastable with ``d_trans``.
    config : OdometryConfig
        Error model.
    rng : numpy.random.Generator
        Source of noise; draws ``2 * size`` standard normals (the translation noise for all
        elements, then the rotation noise), even when the configuration is noiseless.

    Returns
    -------
    d_trans_noisy, d_rot_noisy : numpy.float64 or ndarray of float64
        Measured increments, metres and radians (not wrapped: an increment is a difference),
        with the broadcast shape of the inputs (a numpy scalar for scalar inputs).

    Examples
    --------
    >>> cfg = OdometryConfig.noiseless()
    >>> d, a = noisy_odometry_increment(-0.5, 0.1, cfg, np.random.default_rng(0))
    >>> float(d), float(a)
    (-0.5, 0.1)
    >>> d, a = noisy_odometry_increment(np.full(4, 0.1), 0.0, OdometryConfig(),
    ...                                 np.random.default_rng(0))
    >>> d.shape, a.shape
    ((4,), (4,))
    """
    d, a = np.broadcast_arrays(
        np.asarray(d_trans, dtype=np.float64), np.asarray(d_rot, dtype=np.float64)
    )
    z = rng.standard_normal((2, *d.shape))
    abs_d = np.abs(d)
    trans_std = np.sqrt(config.trans_var_per_m * abs_d)
    rot_std = np.sqrt(config.rot_var_per_rad * np.abs(a) + config.rot_var_per_m * abs_d)
    d_noisy = d * (1.0 + config.scale_error) + trans_std * z[0]
    a_noisy = a + config.yaw_bias_per_m * d + rot_std * z[1]
    return d_noisy[()], a_noisy[()]


def _sinc_half(angle: float) -> float:
    """``sin(angle / 2) / (angle / 2)``, 1 at 0; positive for ``|angle| < 2 pi``."""
    return float(np.sinc(angle / math.tau))


class Odometer:
    """Wheel odometry: integrates noisy motion increments into a pose in the ``odom`` frame.

    The ``odom`` frame is where the robot started (ROS convention): the odometry pose starts at
    ``(0, 0, 0)`` and, with :meth:`OdometryConfig.noiseless`, equals the true pose expressed
    in the frame of the true pose at the first :meth:`update` (to rounding).

    Each :meth:`update` takes two consecutive true poses and

    1. rotates the world displacement into the previous body frame, ``(bx, by)``, and takes the
       heading change ``a = wrap(theta_now - theta_prev)``;
    2. decomposes the displacement into the signed chord length ``d`` (negative when
       ``bx < 0``: reversing) and the chord's angle relative to the midpoint heading,
       ``delta = atan2(by, bx) - a / 2`` (for reversing, of ``(-bx, -by)``). A differential
       drive moves on arcs, for which ``delta = 0``; any remainder, such as a sideways shove
       from a collision, is passed through unchanged (wheel encoders cannot measure it, but
       keeping it makes the noiseless odometry exact);
    3. takes the signed arc length ``s = d / sinc(a / 2)`` (``sinc(x) = sin(x) / x``), the
       distance the wheels roll along the circular arc through both poses, and perturbs
       ``(s, a)`` with :func:`noisy_odometry_increment` into ``(s', a')``;
    4. integrates the measured arc exactly, which is the midpoint-heading update with the arc's
       chord: ``x += s' sinc(a'/2) cos(th + a'/2 + delta)``, likewise ``y`` with ``sin``,
       ``th = wrap(th + a')``;
    5. returns the twist ``[s' / dt, a' / dt]``, which for a robot driving at constant
       ``(v, omega)`` is exactly ``(v, omega)`` when noiseless.

    Parameters
    ----------
    config : OdometryConfig
        Error model.
    rng : numpy.random.Generator
        Source of noise (two standard normals per update).

    Examples
    --------
    >>> odo = Odometer(OdometryConfig.noiseless(), np.random.default_rng(0))
    >>> pose, twist = odo.update([1.0, 2.0, np.pi / 2], [1.0, 2.5, np.pi / 2], dt=0.5)
    >>> pose.round(6).tolist(), twist.round(6).tolist()
    ([0.5, 0.0, 0.0], [1.0, 0.0])
    >>> pose, twist = odo.update([1.0, 2.5, np.pi / 2], [1.0, 2.3, np.pi / 2], dt=0.5)
    >>> pose.round(6).tolist(), twist.round(6).tolist()
    ([0.3, 0.0, 0.0], [-0.4, 0.0])
    """

    def __init__(self, config: OdometryConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self._pose = np.zeros(3, dtype=np.float64)

    @property
    def pose(self) -> NDArray[np.float64]:
        """Current odometry pose ``(x, y, theta)`` in the ``odom`` frame, shape (3,), a copy."""
        return self._pose.copy()

    def reset(self) -> None:
        """Restart the ``odom`` frame at the robot's current pose: odometry pose ``(0, 0, 0)``."""
        self._pose = np.zeros(3, dtype=np.float64)

    def update(
        self, true_pose_prev: ArrayLike, true_pose_now: ArrayLike, dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Advance the odometry by the true motion between two poses.

        Parameters
        ----------
        true_pose_prev, true_pose_now : array_like of float, shape (3,)
            Consecutive true world poses ``(x, y, theta)``, metres and radians. The heading
            change between them must be less than pi in magnitude (it is wrapped).
        dt : float
            Time between them, seconds, ``> 0``.

        Returns
        -------
        odom_pose : ndarray of float64, shape (3,)
            New odometry pose in the ``odom`` frame, metres and radians, theta in
            ``[-pi, pi)``.
        twist : ndarray of float64, shape (2,)
            ``[v, omega]``: the measured arc length and heading change divided by ``dt``, m/s
            (signed: negative when reversing) and rad/s.
        """
        p0 = as_pose(true_pose_prev, "Odometer.update: true_pose_prev")
        p1 = as_pose(true_pose_now, "Odometer.update: true_pose_now")
        if not (is_finite_real(dt) and dt > 0.0):
            raise ValueError(f"Odometer.update: dt must be finite and > 0 seconds, found {dt!r}")
        c, s = math.cos(p0[2]), math.sin(p0[2])
        wx, wy = p1[0] - p0[0], p1[1] - p0[1]
        bx = c * wx + s * wy
        by = -s * wx + c * wy
        a = float(normalize_angle(p1[2] - p0[2]))
        length = math.hypot(bx, by)
        if bx < 0.0:
            d = -length
            chord = math.atan2(-by, -bx)
        else:
            d = length
            chord = math.atan2(by, bx) if length > 0.0 else 0.5 * a
        delta = chord - 0.5 * a
        s = d / _sinc_half(a)  # arc length: what the wheels measure

        s_n, a_n = noisy_odometry_increment(s, a, self.config, self.rng)
        s_n, a_n = float(s_n), float(a_n)
        chord_n = s_n * _sinc_half(a_n)
        x, y, th = self._pose
        heading = th + 0.5 * a_n + delta
        self._pose = np.array(
            [
                x + chord_n * math.cos(heading),
                y + chord_n * math.sin(heading),
                float(normalize_angle(th + a_n)),
            ],
            dtype=np.float64,
        )
        return self._pose.copy(), np.array([s_n / dt, a_n / dt], dtype=np.float64)
