"""The indoor positioning system (IPS): a noisy absolute pose at a low rate.

:class:`IPSConfig` holds the noise, the rate and the yaw convention (the seed lab's IPS reported
yaw in its own range, reproduced by ``yaw_convention="seed"``); :func:`sample_ips` draws one
reading per true pose from an explicit ``rng``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.angles import normalize_angle
from labkit.world.validate import check_field, is_finite_real

__all__ = ["IPSConfig", "sample_ips"]


@dataclass(frozen=True)
class IPSConfig:
    """The indoor positioning system: a noisy absolute pose at a low rate.

    Parameters
    ----------
    position_std : float, default 0.03
        Standard deviation of the x and y errors (independent), metres, ``>= 0``.
    yaw_std : float, default 0.03
        Standard deviation of the yaw error, radians, ``>= 0`` (default about 1.7 degrees).
    rate_hz : float, default 5
        Update rate, Hz, ``> 0``; lower than the scan rate.
    yaw_convention : {"wrapped", "seed"}, default "wrapped"
        ``"wrapped"`` reports yaw in ``[-pi, pi)`` like the rest of the kit. ``"seed"``
        reproduces the seed lab's IPS, which reported yaw in an unconventional range of
        negative angles reaching beyond -180 degrees: ``[-2 pi, 0)``, that is the wrapped
        value minus ``2 pi`` whenever it is ``>= 0``. Both describe the same heading (they are
        equal modulo ``2 pi``), but code that subtracts such a yaw from a wrapped one without
        wrapping the difference sees errors of about ``2 pi``: the teaching gotcha behind the
        seed report's angle "correction".

    Examples
    --------
    >>> IPSConfig(yaw_convention="degrees")
    Traceback (most recent call last):
    ...
    ValueError: IPSConfig.yaw_convention must be 'wrapped' or 'seed', found 'degrees'
    """

    position_std: float = 0.03
    yaw_std: float = 0.03
    rate_hz: float = 5.0
    yaw_convention: Literal["wrapped", "seed"] = "wrapped"

    def __post_init__(self) -> None:
        c = "IPSConfig"
        for name in ("position_std", "yaw_std"):
            value = getattr(self, name)
            check_field(is_finite_real(value) and value >= 0.0, c, name, "finite and >= 0", value)
        check_field(
            is_finite_real(self.rate_hz) and self.rate_hz > 0.0,
            c,
            "rate_hz",
            "finite and > 0 Hz",
            self.rate_hz,
        )
        check_field(
            self.yaw_convention in ("wrapped", "seed"),
            c,
            "yaw_convention",
            "'wrapped' or 'seed'",
            self.yaw_convention,
        )


def sample_ips(
    config: IPSConfig, true_pose: ArrayLike, rng: np.random.Generator
) -> NDArray[np.float64]:
    """One IPS reading per true pose: Gaussian position and yaw errors.

    Parameters
    ----------
    config : IPSConfig
        Noise and yaw convention.
    true_pose : array_like of float, shape (3,) or (N, 3)
        True world poses ``(x, y, theta)``, metres and radians.
    rng : numpy.random.Generator
        Source of noise; draws ``3 * N`` standard normals (``N = 1`` for a single pose).

    Returns
    -------
    ndarray of float64, same shape as ``true_pose``
        Measured poses; yaw in ``[-pi, pi)`` ("wrapped") or ``[-2 pi, 0)`` ("seed").

    Examples
    --------
    >>> exact = IPSConfig(position_std=0.0, yaw_std=0.0, yaw_convention="seed")
    >>> sample_ips(exact, [1.0, 2.0, np.pi / 2], np.random.default_rng(0)).round(4).tolist()
    [1.0, 2.0, -4.7124]
    """
    p = np.asarray(true_pose, dtype=np.float64)
    if p.shape[-1:] != (3,) or p.ndim not in (1, 2):
        raise ValueError(f"sample_ips: true_pose must have shape (3,) or (N, 3), found {p.shape}")
    rows = p.reshape(-1, 3)
    z = rng.standard_normal(rows.shape)
    out = np.empty_like(rows)
    out[:, :2] = rows[:, :2] + config.position_std * z[:, :2]
    yaw = normalize_angle(rows[:, 2] + config.yaw_std * z[:, 2])
    if config.yaw_convention == "seed":
        yaw = np.where(yaw >= 0.0, yaw - math.tau, yaw)
    out[:, 2] = yaw
    return out.reshape(p.shape)
