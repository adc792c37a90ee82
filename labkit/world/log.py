"""Recorded runs: the :class:`RunLog` type and its ``.npz`` storage.

A run log holds every stream a robot run produces, simulated or real, as plain float64 arrays:

=========  ==========================================  =============================================
stream     arrays                                      meaning
=========  ==========================================  =============================================
true       ``true_t (K,)``, ``true_pose (K, 3)``       ground-truth (or corrected) pose of the robot
cmd        ``cmd_t (C,)``, ``cmd (C, 2)``              commanded twist ``(v, omega)``, m/s and rad/s
odom       ``odom_t (O,)``, ``odom_pose (O, 3)``,      odometry in the odom frame and the measured
           ``odom_twist (O, 2)``                       twist ``(v, omega)``
scan       ``scan_t (S,)``, ``scan_ranges (S, B)``,    laser scans (``sensor_msgs/LaserScan``
           ``scan_pose (S, 3)``,                       semantics, geometry in ``scan_geometry``),
           ``scan_odom_pose (S, 3)``                   the true and the odometry pose at each scan
ips        ``ips_t (M,)``, ``ips_pose (M, 3)``         indoor positioning system readings
=========  ==========================================  =============================================

Times are in seconds, poses are ``(x, y, theta)`` in metres and radians. Every stream may be
empty (zero rows, trailing dimensions kept). Every theta is wrapped to ``[-pi, pi)`` except the
IPS yaw, which is stored as the IPS reported it (the seed lab's IPS uses its own yaw range).

Storage is a compressed ``.npz`` holding plain arrays only (strings and metadata as JSON in 0-d
unicode arrays, never pickled objects), so a log can be read with ``allow_pickle=False``; see
:func:`save_log` and :func:`load_log`.

The type is defined here (the grader's boundary knows it by this module's name); its parts live
beside it:

==================================  ==========================================================
module                              what it holds
==================================  ==========================================================
:mod:`labkit.world.log`             :class:`RunLog` (fields, views, :meth:`RunLog.pose_at`),
                                    :func:`save_log` and :func:`load_log`
:mod:`labkit.world.log_streams`     the table of streams and the checks every log passes
:mod:`labkit.world.log_file`        the ``.npz`` layout, its reading and writing,
                                    :data:`FORMAT_VERSION` and :class:`LogFormatError`
==================================  ==========================================================

Examples
--------
>>> log = RunLog(name="demo", source="sim:empty",
...              true_t=[0.0, 1.0, 2.0],
...              true_pose=[[0.0, 0.0, 3.0], [1.0, 0.0, -3.0], [2.0, 0.0, -2.0]])
>>> log.duration
2.0
>>> log.pose_at(0.5).round(4).tolist()  # theta takes the short way across +-pi
[0.5, 0.0, -3.1416]
>>> log.n_scans
0
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.angles import normalize_angle_stable
from labkit.scan import ScanGeometry
from labkit.world.log_file import FORMAT_VERSION, LogFormatError, read_log_file, write_log_file
from labkit.world.log_streams import ARRAY_FIELDS, STREAMS, empty, validated_fields

__all__ = ["FORMAT_VERSION", "LogFormatError", "RunLog", "load_log", "save_log"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False, repr=False)
class RunLog:
    """One recorded robot run: ground truth, commands, odometry, scans and IPS readings.

    All arrays are converted to float64 copies and made read-only. Any stream may be empty.

    Parameters
    ----------
    name : str
        Short name of the run, e.g. ``"office-loop-01"``.
    source : str
        Where the run comes from, e.g. ``"sim:office"`` or ``"carmen:intel-corrected.log.gz"``.
    metadata : dict
        JSON-serialisable facts about the run (world name, seed, sensor configurations...).
        Stored as its JSON round trip (tuples become lists), so what you load is what you saved.
    true_t : ndarray, shape (K,), float64
        Times of the ground-truth poses, seconds, non-decreasing.
    true_pose : ndarray, shape (K, 3), float64
        Ground-truth poses ``(x, y, theta)``, metres and radians, theta in ``[-pi, pi)``.
    cmd_t : ndarray, shape (C,), float64
        Times of the velocity commands, seconds, non-decreasing.
    cmd : ndarray, shape (C, 2), float64
        Commanded twist ``(v, omega)``, m/s and rad/s.
    odom_t : ndarray, shape (O,), float64
        Odometry times, seconds, non-decreasing.
    odom_pose : ndarray, shape (O, 3), float64
        Odometry poses in the odom frame, metres and radians, theta in ``[-pi, pi)``.
    odom_twist : ndarray, shape (O, 2), float64
        Measured twist ``(v, omega)``, m/s and rad/s.
    scan_geometry : ScanGeometry or None
        Geometry shared by all scans; ``None`` only when there are no scans.
    scan_t : ndarray, shape (S,), float64
        Scan times, seconds, non-decreasing.
    scan_ranges : ndarray, shape (S, B), float64
        Ranges, metres, ``B == scan_geometry.n_beams`` (``B == 0`` without geometry). May hold
        inf/nan and out-of-range values: those are invalid readings, see :mod:`labkit.scan`.
    scan_pose : ndarray, shape (S, 3), float64
        True (or corrected) pose of the platform at each scan, theta in ``[-pi, pi)``.
    scan_odom_pose : ndarray, shape (S, 3), float64
        Odometry pose at each scan, theta in ``[-pi, pi)``.
    ips_t : ndarray, shape (M,), float64
        IPS reading times, seconds, non-decreasing.
    ips_pose : ndarray, shape (M, 3), float64
        IPS readings ``(x, y, yaw)`` as reported; the yaw is *not* required to be wrapped.

    Raises
    ------
    ValueError
        Naming the field, what was expected and what was found, when shapes disagree, times are
        not finite or decrease, poses are not finite, a theta is not wrapped, or the metadata is
        not JSON-serialisable.

    Notes
    -----
    An input of shape ``(0,)`` for a 2-D array is accepted as an empty stream and reshaped to
    ``(0, D)``.

    Examples
    --------
    >>> log = RunLog(name="two", source="sim:test", odom_t=[0.0, 0.1],
    ...              odom_pose=[[0, 0, 0], [0.05, 0, 0.01]], odom_twist=[[0.5, 0.1], [0.5, 0.1]])
    >>> log.odom_pose.shape, log.true_pose.shape
    ((2, 3), (0, 3))
    >>> RunLog(name="bad", source="sim:test", odom_t=[0.0, 0.1], odom_pose=[[0, 0, 0]],
    ...        odom_twist=[[0, 0], [0, 0]])
    Traceback (most recent call last):
    ...
    ValueError: RunLog.odom_pose: expected shape (2, 3), found (1, 3)
    """

    name: str
    source: str
    metadata: dict[str, Any] = field(default_factory=dict)
    true_t: FloatArray = field(default_factory=lambda: empty(0))
    true_pose: FloatArray = field(default_factory=lambda: empty(0, 3))
    cmd_t: FloatArray = field(default_factory=lambda: empty(0))
    cmd: FloatArray = field(default_factory=lambda: empty(0, 2))
    odom_t: FloatArray = field(default_factory=lambda: empty(0))
    odom_pose: FloatArray = field(default_factory=lambda: empty(0, 3))
    odom_twist: FloatArray = field(default_factory=lambda: empty(0, 2))
    scan_geometry: ScanGeometry | None = None
    scan_t: FloatArray = field(default_factory=lambda: empty(0))
    scan_ranges: FloatArray = field(default_factory=lambda: empty(0, 0))
    scan_pose: FloatArray = field(default_factory=lambda: empty(0, 3))
    scan_odom_pose: FloatArray = field(default_factory=lambda: empty(0, 3))
    ips_t: FloatArray = field(default_factory=lambda: empty(0))
    ips_pose: FloatArray = field(default_factory=lambda: empty(0, 3))

    def __post_init__(self) -> None:
        raw = {f.name: getattr(self, f.name) for f in fields(self)}
        for name, value in validated_fields(raw).items():
            object.__setattr__(self, name, value)

    def same_data(self, other: RunLog) -> bool:
        """Whether every array stream of ``other`` is bit-identical to this log's.

        NaNs at the same places count as equal; names, sources and metadata are not compared.

        Examples
        --------
        >>> a = RunLog(name="a", source="x", true_t=[0.0], true_pose=[[0.0, 0.0, 0.0]])
        >>> b = RunLog(name="b", source="y", true_t=[0.0], true_pose=[[0.0, 0.0, 0.0]])
        >>> a.same_data(b), a.same_data(RunLog(name="c", source="x"))
        (True, False)
        """
        return self.scan_geometry == other.scan_geometry and all(
            np.array_equal(getattr(self, f), getattr(other, f), equal_nan=True)
            for f in ARRAY_FIELDS
        )

    def __repr__(self) -> str:
        b = self.scan_ranges.shape[1]
        return (
            f"RunLog(name={self.name!r}, source={self.source!r}, true={len(self.true_t)}, "
            f"cmd={len(self.cmd_t)}, odom={len(self.odom_t)}, scans={self.n_scans}x{b}, "
            f"ips={len(self.ips_t)}, duration={self.duration:.3f} s)"
        )

    @property
    def n_scans(self) -> int:
        """Number of scans ``S``."""
        return int(self.scan_t.shape[0])

    @property
    def duration(self) -> float:
        """Time from the first to the last sample over all streams, seconds (0.0 if empty)."""
        starts = [t[0] for t in self._times() if t.size]
        ends = [t[-1] for t in self._times() if t.size]
        return float(max(ends) - min(starts)) if starts else 0.0

    def _times(self) -> list[FloatArray]:
        return [getattr(self, t_name) for t_name, _ in STREAMS.values()]

    def scan(self, i: int) -> tuple[FloatArray, FloatArray]:
        """Ranges and true pose of scan ``i``.

        Parameters
        ----------
        i : int
            Scan index, ``-S <= i < S`` (negative counts from the end).

        Returns
        -------
        ranges : ndarray, shape (B,), float64
            Read-only view of ``scan_ranges[i]``, metres.
        pose : ndarray, shape (3,), float64
            Read-only view of ``scan_pose[i]``, ``(x, y, theta)``.

        Raises
        ------
        IndexError
            If ``i`` is out of range.
        """
        s = self.n_scans
        if not -s <= i < s:
            raise IndexError(f"RunLog.scan: index {i} out of range for {s} scans")
        return self.scan_ranges[i], self.scan_pose[i]

    def pose_at(self, t: ArrayLike) -> FloatArray:
        """Ground-truth pose at time(s) ``t``, interpolated linearly between samples.

        ``x`` and ``y`` are interpolated linearly; theta along the shorter arc between the two
        neighbouring samples, then wrapped to ``[-pi, pi)``. At a sample time the sample itself
        is returned exactly.

        Parameters
        ----------
        t : float or array_like of float, shape (...)
            Query times, seconds, within ``[true_t[0], true_t[-1]]``.

        Returns
        -------
        ndarray, shape (..., 3), float64
            Poses ``(x, y, theta)``.

        Raises
        ------
        ValueError
            If the log has no ground truth or a query time is outside the recorded span (or nan).

        Examples
        --------
        >>> log = RunLog(name="d", source="sim:test", true_t=[0.0, 2.0],
        ...              true_pose=[[0.0, 0.0, 0.0], [2.0, 4.0, 1.0]])
        >>> log.pose_at([0.5, 2.0]).tolist()
        [[0.5, 1.0, 0.25], [2.0, 4.0, 1.0]]
        """
        tq = np.asarray(t, dtype=np.float64)
        ts, poses = self.true_t, self.true_pose
        k = ts.shape[0]
        if k == 0:
            raise ValueError("RunLog.pose_at: the log has no ground-truth poses (true_t is empty)")
        inside = (tq >= ts[0]) & (tq <= ts[-1])
        if not np.all(inside):
            bad = tq[~inside].ravel()[0]
            raise ValueError(
                f"RunLog.pose_at: expected t within the recorded span [{ts[0]!r}, {ts[-1]!r}] s, "
                f"found t = {float(bad)!r}"
            )
        if k == 1:
            return np.broadcast_to(poses[0], (*tq.shape, 3)).copy()
        i = np.clip(np.searchsorted(ts, tq, side="right") - 1, 0, k - 2)
        t0, t1 = ts[i], ts[i + 1]
        dt = t1 - t0
        with np.errstate(invalid="ignore", divide="ignore"):
            alpha = np.where(dt > 0, (tq - t0) / np.where(dt > 0, dt, 1.0), 1.0)
        p0, p1 = poses[i], poses[i + 1]
        a = alpha[..., None]
        xy = (1.0 - a) * p0[..., :2] + a * p1[..., :2]
        dtheta = normalize_angle_stable(p1[..., 2] - p0[..., 2])
        theta = np.where(
            alpha >= 1.0, p1[..., 2], normalize_angle_stable(p0[..., 2] + alpha * dtheta)
        )
        return np.concatenate([xy, theta[..., None]], axis=-1)


def save_log(log: RunLog, path: str | os.PathLike[str]) -> Path:
    """Write ``log`` to a compressed ``.npz`` file, atomically.

    The archive holds plain arrays only: every array field as float64; ``name``, ``source``,
    ``metadata`` and ``scan_geometry`` as ASCII JSON text in 0-d unicode arrays (``"null"`` for
    no geometry; JSON also keeps a trailing NUL character, which a numpy ``str_`` array would
    drop); and ``format_version`` as a 0-d int64 array (:mod:`labkit.world.log_file`). The
    data is written to a temporary file in the same folder and then moved over ``path`` with
    :func:`os.replace`, so an existing file is never left half-written.

    Parameters
    ----------
    log : RunLog
        The run to save.
    path : str or os.PathLike
        Destination, used as given (no ``.npz`` suffix is added).

    Returns
    -------
    pathlib.Path
        The path written.

    Examples
    --------
    >>> import tempfile
    >>> log = RunLog(name="d", source="sim:test", true_t=[0.0], true_pose=[[1.0, 2.0, 0.5]])
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = save_log(log, Path(d) / "d.npz")
    ...     load_log(p).true_pose.tolist()
    [[1.0, 2.0, 0.5]]
    """
    if not isinstance(log, RunLog):
        raise TypeError(f"save_log: expected a RunLog, found {type(log).__name__}")
    return write_log_file(path, {f.name: getattr(log, f.name) for f in fields(log)})


def load_log(path: str | os.PathLike[str]) -> RunLog:
    """Read a :class:`RunLog` written by :func:`save_log`.

    The file is opened with ``allow_pickle=False``; nothing in it is ever unpickled.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.npz`` file written by :func:`save_log`.

    Returns
    -------
    RunLog
        Bit-identical to the saved log (nan and inf included).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    LogFormatError
        Naming the file and the field, if the file is not a zip archive or is truncated or
        corrupt, has an unknown ``format_version``, misses a key or has unexpected ones, holds an
        object (pickled) array or an array of the wrong dtype or shape, or its content fails
        :class:`RunLog` validation.
    """
    return read_log_file(path, RunLog)
