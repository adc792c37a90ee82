"""The simulator's recorder: one list per log stream while it runs, a :class:`RunLog` at the end.

:class:`Streams` is what :class:`~labkit.world.sim.Simulator` appends to at every tick (the
stream table is in :mod:`labkit.world.log`); :meth:`Streams.to_log` turns the lists into the
log's float64 arrays. :func:`plain_config` makes a sensor or robot configuration JSON-plain for
the log's metadata.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.scan import ScanGeometry
from labkit.world.log import RunLog

__all__ = ["Streams", "plain_config"]

FloatArray = NDArray[np.float64]


@dataclass
class Streams:
    """The samples recorded so far, one list per array field of :class:`RunLog`.

    Examples
    --------
    >>> s = Streams()
    >>> s.true_t.append(0.0)
    >>> s.true_pose.append(np.zeros(3))
    >>> s.to_log("demo", "sim:none", {}, None).true_pose.shape
    (1, 3)
    """

    true_t: list[float] = field(default_factory=list)
    true_pose: list[FloatArray] = field(default_factory=list)
    cmd_t: list[float] = field(default_factory=list)
    cmd: list[tuple[float, float]] = field(default_factory=list)
    odom_t: list[float] = field(default_factory=list)
    odom_pose: list[FloatArray] = field(default_factory=list)
    odom_twist: list[FloatArray] = field(default_factory=list)
    scan_t: list[float] = field(default_factory=list)
    scan_ranges: list[FloatArray] = field(default_factory=list)
    scan_pose: list[FloatArray] = field(default_factory=list)
    scan_odom_pose: list[FloatArray] = field(default_factory=list)
    ips_t: list[float] = field(default_factory=list)
    ips_pose: list[FloatArray] = field(default_factory=list)

    def to_log(
        self,
        name: str,
        source: str,
        metadata: dict[str, Any],
        geometry: ScanGeometry | None,
    ) -> RunLog:
        """The recorded samples as a :class:`RunLog` (float64 arrays, copies).

        Parameters
        ----------
        name, source : str
            The log's name and source (``"sim:<world>"``).
        metadata : dict
            JSON-serialisable facts about the run.
        geometry : ScanGeometry or None
            The laser's beam geometry (None without a laser); scans have ``geometry.n_beams``
            ranges each.

        Returns
        -------
        RunLog
        """
        n_beams = geometry.n_beams if geometry else 0

        def rows(values: list[Any], width: int) -> FloatArray:
            return np.array(values, dtype=np.float64).reshape(len(values), width)

        return RunLog(
            name=name,
            source=source,
            metadata=metadata,
            true_t=np.array(self.true_t),
            true_pose=rows(self.true_pose, 3),
            cmd_t=np.array(self.cmd_t),
            cmd=rows(self.cmd, 2),
            odom_t=np.array(self.odom_t),
            odom_pose=rows(self.odom_pose, 3),
            odom_twist=rows(self.odom_twist, 2),
            scan_geometry=geometry,
            scan_t=np.array(self.scan_t),
            scan_ranges=rows(self.scan_ranges, n_beams),
            scan_pose=rows(self.scan_pose, 3),
            scan_odom_pose=rows(self.scan_odom_pose, 3),
            ips_t=np.array(self.ips_t),
            ips_pose=rows(self.ips_pose, 3),
        )


def plain_config(config: Any) -> Any:
    """A dataclass configuration as a JSON-plain dict (None stays None).

    numpy scalars become Python numbers and non-finite floats their names (``"inf"``), so the
    dict survives ``json.dumps(..., allow_nan=False)``.

    Parameters
    ----------
    config : dataclass instance or None
        A :class:`~labkit.world.laser.LaserConfig`, :class:`~labkit.world.robot.RobotConfig`...

    Returns
    -------
    dict or None

    Examples
    --------
    >>> from labkit.world.laser import lidar360_config
    >>> plain_config(lidar360_config())["no_return_value"], plain_config(None)
    ('inf', None)
    """
    return None if config is None else {k: _plain(v) for k, v in asdict(config).items()}


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return str(value)
    return value
