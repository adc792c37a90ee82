"""The CARMEN reader itself: :func:`read_carmen`, a sequence of named steps.

Validate the arguments, read the text and sort its lines into rows
(:mod:`~labkit.world.carmen.text`), parse the numbers, set the scan geometry and the no-return
readings (:mod:`~labkit.world.carmen.laser`), check the timestamps and drop the pose echoes
(:func:`_timestamps_and_echoes`), make the streams non-decreasing in time (:func:`_order`),
then assemble the metadata and the :class:`~labkit.world.log.RunLog`.
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from labkit.angles import normalize_angle_stable
from labkit.scan import ScanGeometry
from labkit.world.carmen.errors import _STACKLEVEL, CarmenWarning
from labkit.world.carmen.laser import (
    _geometry,
    _keyword_range_max,
    _no_return,
    _nonfinite_counts,
    _range_max,
)
from labkit.world.carmen.text import _parse_numbers, _read_lines, _Rows, _scan_lines
from labkit.world.log import RunLog

__all__ = ["read_carmen"]


def read_carmen(
    path: str | os.PathLike[str],
    *,
    range_max: float | None = None,
    max_range: float | None = None,
    range_min: float = 0.0,
    fov: float | None = None,
    angle_increment: float | None = None,
    name: str | None = None,
    order: Literal["time", "file"] = "file",
    drop_pose_echoes: bool = True,
) -> RunLog:
    """Read a classic 2D laser CARMEN log into a :class:`~labkit.world.log.RunLog`.

    Parameters
    ----------
    path : str or os.PathLike
        The log, plain text or gzip-compressed (detected from the magic bytes, not the suffix).
    range_max : float, optional
        Maximum range of the laser, metres (``max_range`` is a synonym; giving both with
        different values is an error). Default: from the data, see Notes. A reading at or above
        it is "no return" and becomes ``+inf``.
    max_range : float, optional
        Synonym of ``range_max``.
    range_min : float
        Minimum valid range, metres (default 0). Readings below it are kept and are invalid.
    fov : float, optional
        Field of view, radians: the beams lie in ``[-fov/2, +fov/2]``. Overrides ``PARAM``
        lines and the beam-count rule, see Notes.
    angle_increment : float, optional
        Angle between beams, radians, > 0. Overrides ``PARAM`` lines and the beam-count rule.
    name : str, optional
        Name of the run; default the file name without ``.gz`` and ``.log``.
    order : {"time", "file"}
        How to make each stream's timestamps non-decreasing when the file's are not (the real
        Intel log has backward jumps of up to 0.9 s, e.g. ODOM at 4.8909 then 4.88503 s).
        ``"file"`` (default) keeps the file order and replaces each timestamp by the running
        maximum of the stream's timestamps so far. ``"time"`` sorts each stream stably by its
        timestamps. In the Intel log the file order is the physically consistent one: sorting
        by time makes the odometry path about 30 % longer through back-and-forth steps.
    drop_pose_echoes : bool
        Drop an ``ODOM`` line that is the first ``ODOM`` after a ``FLASER`` line, repeats that
        scan's ``x y theta`` exactly and carries a timestamp earlier than the scan's (default
        True; the timestamp test is left out when timestamps carry no information, see Notes).
        The corrected Intel log has one after each of its 910 scans, with timestamps that are
        0, denormal numbers or values such as 81.83: uninitialised memory, not times. Kept, they
        would sort to the start of the odometry stream.

    Returns
    -------
    RunLog
        ``source = "carmen:<file name>"``. Scans from ``FLASER`` lines: ``scan_t (S,)`` the IPC
        timestamps, ``scan_ranges (S, n)`` the ranges in metres (no-return codes replaced by
        ``+inf``, see Notes), ``scan_pose (S, 3)`` the ``x y theta`` and ``scan_odom_pose (S, 3)``
        the ``odom_x odom_y odom_theta`` fields. The ground-truth stream is the scan poses at
        the scan times (the best pose the log has). Odometry from ``ODOM`` lines:
        ``odom_pose (O, 3) = (x, y, theta)``, ``odom_twist (O, 2) = (tv, rv)``; ``accel`` is
        dropped. Commands and IPS are empty. Every theta is wrapped to ``[-pi, pi)`` (values
        already in range are kept bit-for-bit). ``scan_geometry`` as in Notes.

        ``metadata`` keys: ``format``, ``file``, ``range_min``, ``range_max`` (m), ``fov``
        (nominal field of view, rad), ``fov_rule`` and ``range_max_rule`` (which rule set
        them), ``no_return`` (``count`` of readings made ``+inf``, distinct raw ``codes`` with
        their ``counts``, at most 50, and the ``rule``), ``nonfinite_ranges`` (counts of ``inf``,
        ``-inf`` and ``nan`` written in the file), ``text`` (``bom``, ``line_ends``),
        ``timestamps`` (distinct values and ``informative`` per stream), ``carmen_params``
        (``PARAM`` values as strings), ``skipped_messages`` (counts by type),
        ``pose_echo_rule``, ``odom_pose_echoes_dropped``, ``order`` and
        ``backward_timestamps`` (per stream).

    Raises
    ------
    CarmenLogNotFoundError
        A :class:`FileNotFoundError` naming the path, when the file does not exist.
    CarmenFormatError
        Naming the file, the 1-based line number, the message type and field, what was
        expected and what was found, for a ``FLASER``/``ODOM`` line with the wrong number of
        fields, a non-numeric field, a non-finite pose or timestamp, or a beam count differing
        from earlier scans; for a ``PARAM`` line of the laser with an unusable value (e.g. a
        field of view in radians) or a field of view and resolution that disagree with the beam
        count; also for an empty file, a file without ``FLASER`` lines or a corrupt gzip stream.
    ValueError
        For bad keyword arguments (``order``; ``fov``, ``angle_increment``, ``range_max`` not
        finite and positive; ``range_max`` and ``max_range`` different; ``fov`` and
        ``angle_increment`` disagreeing with the beam count).

    Warns
    -----
    CarmenWarning
        Naming the file, when the field of view had to be assumed (no keyword, no ``PARAM``,
        a beam count other than 180, 181, 360, 361), when a stream's timestamps carry no
        information, and when the default 80 m maximum turned readings into ``+inf``.

    Notes
    -----
    Rules, in the order they are applied; ``metadata`` says which one was used.

    **Text.** The file is decoded as UTF-8 (bytes that are not UTF-8 are replaced). A
    byte-order mark is dropped, LF, CRLF and CR line ends are all accepted (line numbers count
    lines, whatever their end), and fields may be separated by any whitespace, tabs included.

    **Field of view** (``fov_rule``). Beam ``i`` points at ``angle_min + i * angle_increment``
    (``LaserScan``); the first rule that applies sets them:

    1. ``fov`` and/or ``angle_increment`` keywords (radians).
    2. ``PARAM`` lines of the front laser, in degrees as CARMEN writes them:
       ``laser_front_laser_fov`` and ``laser_front_laser_resolution`` (CARMEN's laser module;
       also ``laser_frontlaser_*``, ``robot_front_laser_*``, ``robot_frontlaser_*``, and
       ``laser_laserN_*`` when ``robot_frontlaser_id`` is ``N``). The first present name wins.
    3. The beam count of a SICK LMS scanning 180 degrees: 181 or 361 beams cover -90..+90
       degrees with both ends (``pi / (n - 1)`` apart); 180 or 360 beams are ``pi / n`` apart
       from -90 degrees, the last end omitted (the Intel log: -90, -89, ..., +89 degrees).
    4. Any other count: 180 degrees, ``pi / n`` apart from -90 degrees, with a
       :class:`CarmenWarning`.

    With a field of view ``F`` and a resolution ``R`` both given, the beams are ``R`` apart from
    ``-F/2``, and ``F`` must be ``(n - 1) R`` (both ends) or ``n R`` (last end omitted, as in
    CARMEN's own 180- and 360-beam configurations). ``F`` alone: last end omitted when ``F/n``
    is a SICK resolution (1, 0.5 or 0.25 degrees), otherwise both ends, ``F / (n - 1)`` apart.
    ``R`` alone: last end omitted when ``n R`` is 180 or 100 degrees (and ``(n - 1) R`` is not),
    otherwise centred on straight ahead. ``metadata["fov"]`` is ``F`` (``pi`` for the Intel log).

    **No return** (``range_max_rule``, ``no_return``). Logs write a missed return as the
    scanner's maximum, which differs by robot. ``range_max`` is, first that applies: the
    ``range_max``/``max_range`` keyword; a ``PARAM`` line ``robot_front_laser_max`` (also
    ``robot_frontlaser_max``, ``laser_front_laser_max_range``, ``laser_front_laser_maxrange``,
    ``laser_frontlaser_maxrange``, ``simulator_frontlaser_maxrange``), metres; 80 m when the
    largest readings are SICK LMS error codes 81.83-81.91 m (80 m mode, cm; the Intel log's
    81.83), 32 m for SICK codes 32.759-32.767 m (32 m mode, mm); 50 m when the largest reading
    is exactly 50.0 m; 80 m when it lies in 80-81.91 m; else 80 m (a warning if that turns
    readings into ``+inf``). Then every finite reading at or above ``range_max``, and every
    reading in the SICK code band when no reading lies above that band, is replaced by
    ``+inf`` (REP 117: nothing detected within ``range_max``). So ``geometry.valid`` is False for
    them, and ``r > range_max`` still finds them.

    **Non-finite ranges** (``nonfinite_ranges``). ``inf`` (and numbers too large for a float,
    such as ``1e400``) is kept as ``+inf`` (no return), ``-inf`` as ``-inf`` (closer than
    ``range_min``) and ``nan`` as ``nan`` (failed measurement), following REP 117; they are
    counted. A non-finite pose or timestamp is an error.

    **Timestamps** (``timestamps``). A stream's timestamps carry no information when they have
    fewer than 2 or fewer than ``n / 20`` distinct values for ``n`` messages (all zero, say).
    Then a :class:`CarmenWarning` says so, and pose echoes are decided from the file order and
    the pose alone (``pose_echo_rule``); otherwise the echo must also have a timestamp earlier
    than the scan's. The timestamps are loaded as they are (then made non-decreasing by
    ``order``).

    ``RLASER`` (rear laser) and ``TRUEPOS`` (simulator ground truth) messages are skipped.

    Examples
    --------
    >>> import tempfile
    >>> text = (
    ...     "# a tiny log\\n"
    ...     "PARAM laser_front_laser_fov 180 nohost 0\\n"
    ...     "ODOM 0 0 0 0.1 0 0 1.0 host 1.0\\n"
    ...     "FLASER 3 1.5 81.83 2.0 0.1 0.2 0.3 0 0 0 1.1 host 1.1\\n"
    ... )
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = Path(d) / "tiny.log"
    ...     _ = p.write_text(text)
    ...     log = read_carmen(p)
    >>> log.n_scans, log.scan_ranges.tolist(), log.scan_pose.tolist()
    (1, [[1.5, inf, 2.0]], [[0.1, 0.2, 0.3]])
    >>> np.degrees(log.scan_geometry.angles()).round(6).tolist()
    [-90.0, 0.0, 90.0]
    >>> log.metadata["fov_rule"]
    'PARAM laser_front_laser_fov: both ends, fov/(n-1) apart'
    >>> log.scan_geometry.range_max, log.metadata["no_return"]["codes"]
    (80.0, [81.83])
    >>> log.scan_geometry.valid(log.scan_ranges[0]).tolist()
    [True, False, True]
    >>> log.odom_twist.tolist()
    [[0.1, 0.0]]
    """
    range_min, kw_max = _check_arguments(
        order, range_min, range_max, max_range, fov, angle_increment
    )
    path = Path(path)
    lines, text_meta = _read_lines(path)
    rows = _scan_lines(lines, path)
    las, odo = _parse_numbers(rows)
    n = rows.n_beams
    ranges, scan_t = las[:, :n], las[:, n + 6]
    scan_pose, scan_odom = las[:, n : n + 3], las[:, n + 3 : n + 6]
    angle_min, inc, fov_used, fov_rule = _geometry(
        n, rows.params, fov, angle_increment, path, rows.n_beams_line
    )
    r_max, r_max_rule, band = _range_max(ranges, kw_max, rows.params, range_min)
    nonfinite = _nonfinite_counts(ranges)
    ranges, no_return = _no_return(ranges, r_max, r_max_rule, band, path)
    odo, echoes = _timestamps_and_echoes(
        odo, rows.odom_after_scan, scan_pose, scan_t, drop_pose_echoes, path
    )
    s_idx, scan_t_out = _order(scan_t, order)
    o_idx, odom_t_out = _order(odo[:, 6], order)
    laser_meta = {
        "range_min": range_min,
        "range_max": float(r_max),
        "fov": float(fov_used),
        "fov_rule": fov_rule,
        "range_max_rule": r_max_rule,
        "no_return": no_return,
        "nonfinite_ranges": nonfinite,
    }
    meta = _metadata(path, rows, laser_meta, text_meta, echoes, order, scan_t, odo[:, 6])
    geometry = ScanGeometry(
        angle_min=angle_min,
        angle_increment=inc,
        n_beams=n,
        range_min=range_min,
        range_max=float(r_max),
    )
    scan_pose_out = _pose(scan_pose[s_idx])
    return RunLog(
        name=_default_name(path) if name is None else name,
        source=f"carmen:{path.name}",
        metadata=meta,
        true_t=scan_t_out,
        true_pose=scan_pose_out,
        odom_t=odom_t_out,
        odom_pose=_pose(odo[o_idx, :3]),
        odom_twist=odo[o_idx, 3:5],
        scan_geometry=geometry,
        scan_t=scan_t_out,
        scan_ranges=ranges[s_idx],
        scan_pose=scan_pose_out,
        scan_odom_pose=_pose(scan_odom[s_idx]),
    )


def _check_arguments(
    order: str,
    range_min: float,
    range_max: float | None,
    max_range: float | None,
    fov: float | None,
    angle_increment: float | None,
) -> tuple[float, tuple[str, float] | None]:
    """``range_min`` as a float and the maximum-range keyword; ValueError for a bad keyword."""
    if order not in ("time", "file"):
        raise ValueError(f"read_carmen: order must be 'time' or 'file', found {order!r}")
    range_min = float(range_min)
    if not (math.isfinite(range_min) and range_min >= 0):
        raise ValueError(f"read_carmen: range_min: expected a finite value >= 0, found {range_min}")
    kw_max = _keyword_range_max(range_max, max_range, range_min)
    for key, value in (("fov", fov), ("angle_increment", angle_increment)):
        if value is not None and not (math.isfinite(value) and 0 < value <= 2 * math.pi):
            raise ValueError(f"read_carmen: {key}: expected radians in (0, 2 pi], found {value!r}")
    return range_min, kw_max


# ---------------------------------------------------------------------------- timestamps


def _informative(t: NDArray[np.float64]) -> tuple[bool, int]:
    """Whether timestamps say anything: at least 2 and at least n/20 distinct values."""
    distinct = int(np.unique(t).size)
    return (t.size < 2 or distinct >= max(2.0, t.size / 20.0)), distinct


def _timestamps_and_echoes(
    odo: NDArray[np.float64],
    odom_after_scan: list[int],
    scan_pose: NDArray[np.float64],
    scan_t: NDArray[np.float64],
    drop_pose_echoes: bool,
    path: Path,
) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """The ODOM rows without pose echoes, and the metadata on timestamps and echoes.

    The metadata piece has the keys ``timestamps``, ``pose_echo_rule`` and
    ``odom_pose_echoes_dropped``. Warns (for read_carmen's caller, ``stacklevel`` 3) for each
    stream whose timestamps carry no information.
    """
    after = np.asarray(odom_after_scan, dtype=np.intp).reshape(-1)
    cand = np.flatnonzero(after >= 0)
    scan_ok, scan_distinct = _informative(scan_t)
    odom_ok, odom_distinct = _informative(odo[after < 0, 6])
    for stream, ok, distinct, count in (
        ("scan (FLASER)", scan_ok, scan_distinct, scan_t.size),
        ("odometry (ODOM)", odom_ok, odom_distinct, int(np.count_nonzero(after < 0))),
    ):
        if not ok:
            warnings.warn(
                f"{path}: the {stream} timestamps carry no information ({distinct} distinct "
                f"values for {count} lines): they are loaded as they are, pose echoes are "
                f"decided from file order and pose alone, and times in this log mean nothing",
                CarmenWarning,
                stacklevel=_STACKLEVEL,
            )
    use_time = scan_ok and odom_ok
    echo_rule = "first ODOM after a FLASER repeating its x y theta exactly" + (
        ", with a timestamp earlier than the scan's"
        if use_time
        else " (timestamps carry no information: not used)"
    )
    keep = np.ones(odo.shape[0], dtype=bool)
    if drop_pose_echoes and odo.shape[0]:
        k = after[cand]
        echo = np.all(odo[cand, :3] == scan_pose[k], axis=1)
        if use_time:
            echo &= odo[cand, 6] < scan_t[k]
        keep[cand[echo]] = False
    meta = {
        "timestamps": {
            "scan": {"distinct": scan_distinct, "informative": scan_ok},
            "odom": {"distinct": odom_distinct, "informative": odom_ok},
        },
        "pose_echo_rule": echo_rule if drop_pose_echoes else "not dropped",
        "odom_pose_echoes_dropped": int(np.count_nonzero(~keep)),
    }
    return odo[keep], meta


def _order(t: NDArray[np.float64], order: str) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Index of the stream in output order and its non-decreasing timestamps (see ``order``)."""
    if order == "time":
        idx = np.argsort(t, kind="stable")
        return idx, t[idx]
    return np.arange(t.shape[0]), np.maximum.accumulate(t) if t.size else t


# ---------------------------------------------------------------------------- output


def _pose(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(x, y, theta)`` rows with theta wrapped to ``[-pi, pi)``."""
    return np.column_stack([p[:, 0], p[:, 1], normalize_angle_stable(p[:, 2])])


def _default_name(path: Path) -> str:
    """The file name without ``.gz`` and ``.log``."""
    name = path.name
    for suffix in (".gz", ".log"):
        name = name.removesuffix(suffix)
    return name


def _metadata(
    path: Path,
    rows: _Rows,
    laser: dict[str, Any],
    text: dict[str, bool | str],
    echoes: dict[str, Any],
    order: str,
    scan_t: NDArray[np.float64],
    odom_t: NDArray[np.float64],
) -> dict[str, Any]:
    """``RunLog.metadata``, keys in the documented order; times as in the file, not ordered."""
    return {
        "format": "carmen",
        "file": path.name,
        **laser,
        "text": text,
        "timestamps": echoes["timestamps"],
        "carmen_params": dict(rows.params.values),
        "skipped_messages": dict(sorted(rows.skipped.items())),
        "pose_echo_rule": echoes["pose_echo_rule"],
        "odom_pose_echoes_dropped": echoes["odom_pose_echoes_dropped"],
        "order": order,
        "backward_timestamps": {
            "scan": int(np.count_nonzero(np.diff(scan_t) < 0)),
            "odom": int(np.count_nonzero(np.diff(odom_t) < 0)),
        },
    }
