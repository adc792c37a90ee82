"""Occupancy-mapping parameters and map thresholds shared by notebooks, demos and grading.

The seed lab's values are the defaults: ``p_occ = 0.9`` (a hit), ``p_free = 0.4`` (a cell the beam
passes through), prior ``0.5``. Log-odds are clamped to ``[l_min, l_max]`` after each scan so
that the map can still change (the seed clamped at +-50, which no amount of evidence undoes).
A *usable range* (GMapping's ``maxUrange``, Cartographer's ``missing_data_ray_length``) limits
how far a beam is trusted; by default it is infinite, and every reading is used up to
``range_max``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["MappingParams"]


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


@dataclass(frozen=True)
class MappingParams:
    """Inverse sensor model and clamping of a log-odds occupancy grid.

    Parameters
    ----------
    p_occ : float
        P(occupied | the beam ended in this cell), in (0, 1); seed lab: 0.9.
    p_free : float
        P(occupied | the beam passed through this cell), in (0, 1); seed lab: 0.4.
    p_prior : float
        Prior P(occupied) of every cell, in (0, 1); seed lab: 0.5.
    l_min, l_max : float
        Clamp of the log-odds after each scan, ``l_min < 0 < l_max`` (defaults +-5: a cell at
        the clamp is undone by about 5 / 0.41 = 12 contrary free observations).
    usable_range : float
        How far a beam is trusted, metres, ``> 0`` (``math.inf`` allowed, the default: no limit).
        A valid reading up to it (``r <= usable_range``, the bound included) is a hit as usual;
        a valid reading beyond it frees the cells up to ``usable_range`` along the beam and
        marks nothing occupied; a no-return reading frees the cells up to
        ``min(range_max, usable_range)``. GMapping calls it ``maxUrange``, Cartographer
        ``missing_data_ray_length`` (for no-returns). It keeps the "nothing within 80 m" of a
        laser looking out of a window or at glass from painting free space far outside a
        building.

    Examples
    --------
    >>> p = MappingParams()
    >>> round(p.l_occ, 4), round(p.l_free, 4), p.l_prior
    (2.1972, -0.4055, 0.0)
    >>> MappingParams(p_occ=1.0)
    Traceback (most recent call last):
    ...
    ValueError: MappingParams.p_occ must be a probability strictly between 0 and 1, found 1.0
    >>> p.usable_range, MappingParams(usable_range=15.0).usable_range
    (inf, 15.0)
    >>> MappingParams(usable_range=0.0)
    Traceback (most recent call last):
    ...
    ValueError: MappingParams.usable_range must be > 0 metres (inf: no limit), found 0.0
    """

    p_occ: float = 0.9
    p_free: float = 0.4
    p_prior: float = 0.5
    l_min: float = -5.0
    l_max: float = 5.0
    usable_range: float = math.inf

    def __post_init__(self) -> None:
        for name in ("p_occ", "p_free", "p_prior"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not (0.0 < value < 1.0)
            ):
                raise ValueError(
                    f"MappingParams.{name} must be a probability strictly between 0 and 1, "
                    f"found {value!r}"
                )
        if not (math.isfinite(self.l_min) and math.isfinite(self.l_max)):
            raise ValueError(
                f"MappingParams.l_min and l_max must be finite, found {self.l_min!r}, "
                f"{self.l_max!r}"
            )
        if not self.l_min < self.l_prior < self.l_max:
            raise ValueError(
                f"MappingParams needs l_min < logit(p_prior) < l_max, found l_min={self.l_min!r}, "
                f"logit(p_prior)={self.l_prior!r}, l_max={self.l_max!r}"
            )
        u = self.usable_range
        if isinstance(u, bool) or not isinstance(u, int | float) or not u > 0.0:
            raise ValueError(
                f"MappingParams.usable_range must be > 0 metres (inf: no limit), found {u!r}"
            )

    @property
    def l_occ(self) -> float:
        """Log-odds increment of a hit: ``logit(p_occ) - logit(p_prior)``."""
        return _logit(self.p_occ) - self.l_prior

    @property
    def l_free(self) -> float:
        """Log-odds increment of a pass-through: ``logit(p_free) - logit(p_prior)``."""
        return _logit(self.p_free) - self.l_prior

    @property
    def l_prior(self) -> float:
        """Log-odds of the prior, ``logit(p_prior)``: every cell's start value."""
        return _logit(self.p_prior)

    @classmethod
    def seed_lab(cls) -> MappingParams:
        """The seed lab's parameters, its +-50 clamp included."""
        return cls(p_occ=0.9, p_free=0.4, p_prior=0.5, l_min=-50.0, l_max=50.0)
