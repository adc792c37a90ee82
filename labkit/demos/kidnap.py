"""The kidnapped robot on a recorded run: the run as a filter is fed it, with the robot carried.

A recorded run cannot be re-driven, but it can be re-played with a jump: a :class:`PlayedRun`
is the list of the log's scans a filter gets, in order, with the odometry and the true pose at
each. Unkidnapped it is the log itself. :meth:`PlayedRun.carried` carries the robot after a
played scan ``at`` to where it was just before the log's scan ``to`` (at least
:data:`MIN_JUMP` away, when :meth:`PlayedRun.destination` picks it): the played run keeps its
scans ``0 .. at`` and goes on with the log's scans ``to, to + 1, ...``, their odometry continued
from the odometry at ``at`` (that part's motion since the log's scan ``to - 1``): no jump, as
the wheels did not turn while the robot was carried (:meth:`labkit.world.Simulator.carry`
records runs the same way). Nothing tells the filter; the true pose jumps, so its error does.

Examples
--------
>>> from labkit.scan import ScanGeometry
>>> from labkit.world.log import RunLog
>>> poses = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]
>>> log = RunLog(name="line", source="test", scan_geometry=ScanGeometry(0.0, 0.1, 1, 0.1, 5.0),
...              scan_t=[0.0, 0.1, 0.2, 0.3], scan_ranges=np.ones((4, 1)), scan_pose=poses,
...              scan_odom_pose=poses)
>>> run = PlayedRun.of(log).carried(at=0, to=3)  # after scan 0, carried to scan 2's place
>>> run.schedule.tolist(), run.truth[:, 0].tolist(), run.odometry[:, 0].tolist()
([0, 3], [0.0, 3.0], [0.0, 1.0])
>>> run.kidnaps[0].distance
2.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.angles import normalize_angle
from labkit.world.log import RunLog

__all__ = ["MIN_JUMP", "Kidnap", "PlayedRun", "compose", "follow_odometry", "relative"]

FloatArray = NDArray[np.float64]

MIN_JUMP = 2.0
"""A kidnap carries the robot at least this far, metres (when the run has such a place)."""

RECOVERY_S = 15.0
"""A kidnap's destination leaves this much run after it, seconds, when the run is long enough."""


def relative(base: ArrayLike, poses: ArrayLike) -> FloatArray:
    """``poses`` expressed in the frame of ``base``: shape (3,) and (M, 3) give (M, 3)."""
    b, p = np.asarray(base, dtype=np.float64), np.atleast_2d(np.asarray(poses, dtype=np.float64))
    c, s = math.cos(b[2]), math.sin(b[2])
    dx, dy = p[:, 0] - b[0], p[:, 1] - b[1]
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, normalize_angle(p[:, 2] - b[2])])


def compose(base: ArrayLike, rel: ArrayLike) -> FloatArray:
    """Poses given in ``base``'s frame, shape (M, 3), in the frame ``base`` is given in."""
    b, r = np.asarray(base, dtype=np.float64), np.atleast_2d(np.asarray(rel, dtype=np.float64))
    c, s = math.cos(b[2]), math.sin(b[2])
    x = b[0] + c * r[:, 0] - s * r[:, 1]
    y = b[1] + s * r[:, 0] + c * r[:, 1]
    return np.column_stack([x, y, normalize_angle(b[2] + r[:, 2])])


def follow_odometry(pose: ArrayLike, odom_then: ArrayLike, odom_now: ArrayLike) -> FloatArray:
    """``pose`` moved as the odometry moved from ``odom_then`` to ``odom_now``.

    The displacement is taken in ``odom_then``'s frame and applied in ``pose``'s: between two
    filter updates the estimate follows the odometry, as AMCL's ``map -> odom`` transform.

    Parameters
    ----------
    pose, odom_then, odom_now : array_like of float, shape (3,)
        The estimate at the last update (world frame), the odometry then and now (odom frame).

    Returns
    -------
    ndarray of float64, shape (3,)

    Examples
    --------
    >>> follow_odometry([1.0, 0.0, np.pi / 2], [0, 0, 0], [0.5, 0, 0]).round(6).tolist()
    [1.0, 0.5, 1.570796]
    """
    return compose(pose, relative(odom_then, odom_now))[0]


@dataclass(frozen=True)
class Kidnap:
    """One carry of the robot (:meth:`PlayedRun.carried`).

    Attributes
    ----------
    at : int
        The played scan after which the robot was carried.
    t : float
        Its time in the played run, s.
    scan_from, scan_to : int
        The log's scan at ``at``, and the log's scan the played run goes on with.
    distance : float
        How far the robot was carried, m.
    """

    at: int
    t: float
    scan_from: int
    scan_to: int
    distance: float

    def describe(self, log: RunLog) -> str:
        """What the kidnap did, in one line for a status line."""
        t_to = float(log.scan_t[self.scan_to - 1])
        return (
            f"kidnapped after t = {self.t:.1f} s: the robot is carried {self.distance:.1f} m, to "
            f"where it was at t = {t_to:.1f} s of the run; its odometry shows no motion and the "
            "filter is not told"
        )


def _index(value: object, name: str, lo: int, hi: int) -> int:
    ok = isinstance(value, int | np.integer) and not isinstance(value, bool)
    if not (ok and lo <= value < hi):  # type: ignore[operator]
        raise ValueError(f"kidnap: {name} must be an integer in {lo}..{hi - 1}, found {value!r}")
    return int(value)  # type: ignore[call-overload]


@dataclass(frozen=True, eq=False)
class PlayedRun:
    """The scans a filter is fed, in order, with the odometry and true pose at each.

    Parameters
    ----------
    log : RunLog
        The recorded run, with scans.
    schedule : ndarray of int64, shape (L,)
        The log's scan played at each step.
    odometry : ndarray of float64, shape (L, 3)
        The odometry pose the filter gets at each step.
    t : ndarray of float64, shape (L,)
        The played time of each step, s.
    kidnaps : tuple of Kidnap
        The carries made, in played order.
    recorded : ndarray of float64, shape (S, 3), optional
        The odometry at each of the log's scans (default ``log.scan_odom_pose``): what a
        carry continues.

    Attributes
    ----------
    truth : ndarray of float64, shape (L, 3)
        The true pose at each step (the log's ``scan_pose``).
    """

    log: RunLog
    schedule: NDArray[np.int64]
    odometry: FloatArray
    t: FloatArray
    kidnaps: tuple[Kidnap, ...] = ()
    recorded: FloatArray | None = field(default=None, repr=False)
    truth: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.recorded is None:
            object.__setattr__(self, "recorded", self.log.scan_odom_pose)
        fields = (("schedule", np.int64), ("odometry", np.float64), ("t", np.float64),
                  ("recorded", np.float64))  # fmt: skip
        for name, dtype in fields:
            a = np.array(getattr(self, name), dtype=dtype)
            a.flags.writeable = False
            object.__setattr__(self, name, a)
        object.__setattr__(self, "truth", self.log.scan_pose[self.schedule])

    @classmethod
    def of(cls, log: RunLog, odometry: ArrayLike | None = None) -> PlayedRun:
        """The log as recorded: every scan, its odometry and times.

        Parameters
        ----------
        log : RunLog
            A run with at least 2 scans.
        odometry : array_like of float, shape (S, 3), optional
            The odometry at each scan; default ``log.scan_odom_pose`` (a CARMEN log's is the
            corrected pose: give ``odometry_at(log, log.scan_t)`` of its ODOM stream).

        Raises
        ------
        ValueError
            When ``log`` is not a RunLog with at least 2 scans, or ``odometry`` has another
            shape than ``(S, 3)`` or is not finite.
        """
        if not isinstance(log, RunLog) or log.n_scans < 2 or log.scan_geometry is None:
            raise ValueError(
                f"PlayedRun: log must be a RunLog with at least 2 scans, found {log!r}"
            )
        o = log.scan_odom_pose if odometry is None else np.asarray(odometry, dtype=np.float64)
        if o.shape != (log.n_scans, 3) or not np.isfinite(o).all():
            raise ValueError(
                f"PlayedRun: odometry must be finite poses of shape ({log.n_scans}, 3), one per "
                f"scan, found shape {o.shape}"
            )
        return cls(log, np.arange(log.n_scans), o, log.scan_t, recorded=o)

    @property
    def length(self) -> int:
        """Played scans ``L``."""
        return len(self.schedule)

    def destination(self, at: int, rng: np.random.Generator) -> int:
        """A log scan to carry the robot to after played scan ``at``, drawn with ``rng``.

        Uniform among the scans ``to`` whose preceding pose is at least :data:`MIN_JUMP` from
        the true pose at ``at`` and that leave :data:`RECOVERY_S` of run (at most a third of
        it) after them; the farthest of those that leave the run when none is that far.
        """
        at = _index(at, "at", 0, self.length)
        scans = self.log.scan_t
        period = float(np.median(np.diff(scans)))
        left = min(round(RECOVERY_S / period) if period > 0 else 0, len(scans) // 3)
        options = np.arange(1, max(len(scans) - left, 2))
        far = np.hypot(*(self.log.scan_pose[options - 1, :2] - self.truth[at, :2]).T)
        enough = far >= MIN_JUMP
        return int(rng.choice(options[enough] if enough.any() else options[[np.argmax(far)]]))

    def carried(self, at: int, to: int) -> PlayedRun:
        """The run with the robot carried after played scan ``at`` to the log's scan ``to``.

        Kidnaps after ``at`` are dropped with the scans they led to.

        Parameters
        ----------
        at : int
            A played scan, ``0 <= at < length``.
        to : int
            A log scan, ``1 <= to < log.n_scans``: the first one played after the carry, which
            puts the robot down where it was at the log's scan ``to - 1``.

        Returns
        -------
        PlayedRun
        """
        at, to = _index(at, "at", 0, self.length), _index(to, "to", 1, self.log.n_scans)
        o, s = self.recorded, self.log.scan_t
        assert o is not None  # set in __post_init__
        odometry = compose(self.odometry[at], relative(o[to - 1], o[to:]))
        t = s[to:] - s[to - 1] + self.t[at]
        jump = float(np.hypot(*(self.log.scan_pose[to - 1, :2] - self.truth[at, :2])))
        kidnap = Kidnap(at, float(self.t[at]), int(self.schedule[at]), to, jump)
        return PlayedRun(
            self.log,
            np.r_[self.schedule[: at + 1], np.arange(to, self.log.n_scans)],
            np.r_[self.odometry[: at + 1], odometry],
            np.r_[self.t[: at + 1], t],
            (*(k for k in self.kidnaps if k.at < at), kidnap),
            self.recorded,
        )

    def kidnap_times(self) -> list[float]:
        """Played times of every carry: the kidnaps made, and those recorded in the log."""
        times = [k.t for k in self.kidnaps]
        for recorded in self.log.metadata.get("kidnaps", []):
            first = int(np.searchsorted(self.log.scan_t, float(recorded["t"]), side="right"))
            at = np.flatnonzero((self.schedule[1:] == first) & (self.schedule[:-1] == first - 1))
            times += [float(self.t[a]) for a in at]
        return sorted(times)
