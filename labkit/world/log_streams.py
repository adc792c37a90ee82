"""What a run log holds, and the checks every :class:`~labkit.world.log.RunLog` passes.

:data:`STREAMS` is the one table of the log's streams: each stream's time array and the arrays
sampled at those times, with their trailing dimensions. The storage
(:mod:`labkit.world.log_npz`) reads its field list from it; :func:`validated_fields` checks and
converts the values a :class:`~labkit.world.log.RunLog` is built from, and raises a
``ValueError`` naming the field, what was expected and what was found:

* ``name`` and ``source`` are strings; ``metadata`` is a JSON-serialisable dict with str keys,
  kept as its JSON round trip; ``scan_geometry`` is a :class:`~labkit.scan.ScanGeometry`, or
  ``None`` when there are no scans;
* every array becomes a read-only float64 copy of the stream's shape (a flat empty input
  becomes an empty stream);
* times are finite and non-decreasing, poses and twists finite (ranges may hold inf/nan), and
  every theta but the IPS yaw is wrapped to ``[-pi, pi)``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from labkit.scan import ScanGeometry

__all__ = [
    "ARRAY_FIELDS",
    "NONFINITE_OK",
    "STREAMS",
    "TEXT_FIELDS",
    "WRAPPED_POSES",
    "empty",
    "validated_fields",
]

FloatArray = NDArray[np.float64]

#: Stream name -> (time field, ((array field, trailing dimension or None for "n_beams"), ...)).
STREAMS: Final[dict[str, tuple[str, tuple[tuple[str, int | None], ...]]]] = {
    "true": ("true_t", (("true_pose", 3),)),
    "cmd": ("cmd_t", (("cmd", 2),)),
    "odom": ("odom_t", (("odom_pose", 3), ("odom_twist", 2))),
    "scan": ("scan_t", (("scan_ranges", None), ("scan_pose", 3), ("scan_odom_pose", 3))),
    "ips": ("ips_t", (("ips_pose", 3),)),
}
#: Pose arrays whose theta column must be wrapped to ``[-pi, pi)`` (not ``ips_pose``).
WRAPPED_POSES: Final = ("true_pose", "odom_pose", "scan_pose", "scan_odom_pose")
#: Arrays that may hold inf/nan (``sensor_msgs/LaserScan`` semantics).
NONFINITE_OK: Final = ("scan_ranges",)
#: Every array field, stream by stream, the time first.
ARRAY_FIELDS: Final = tuple(
    name for t_name, arrays in STREAMS.values() for name in (t_name, *(a for a, _ in arrays))
)
#: The fields that are not arrays.
TEXT_FIELDS: Final = ("name", "source", "metadata", "scan_geometry")


def empty(*shape: int) -> FloatArray:
    """An empty float64 array of ``shape``: the default of a stream with no samples.

    Examples
    --------
    >>> empty(0, 3).shape
    (0, 3)
    """
    return np.empty(shape, dtype=np.float64)


def validated_fields(raw: Mapping[str, Any]) -> dict[str, Any]:
    """The fields of a run log, checked and converted.

    Parameters
    ----------
    raw : mapping
        Every field of :class:`~labkit.world.log.RunLog` (:data:`TEXT_FIELDS` and
        :data:`ARRAY_FIELDS`) by name, as given to its constructor.

    Returns
    -------
    dict
        The same keys: ``metadata`` as its JSON round trip, every array a read-only float64
        copy of shape ``(n,)`` or ``(n, D)``; the other values unchanged.

    Raises
    ------
    ValueError
        ``"RunLog.<field>: expected ..., found ..."`` for the first field that fails, in the
        order of the module docstring, stream by stream.

    Examples
    --------
    >>> raw = {"name": "x", "source": "y", "metadata": {}, "scan_geometry": None}
    >>> raw |= {f: [] for f in ARRAY_FIELDS}
    >>> validated_fields(raw)["true_pose"].shape
    (0, 3)
    >>> validated_fields(raw | {"cmd_t": [1.0, 0.0], "cmd": [[0, 0], [0, 0]]})
    Traceback (most recent call last):
    ...
    ValueError: RunLog.cmd_t: expected non-decreasing times, found cmd_t[1] = ... < cmd_t[0] = ...
    """
    out = dict(raw)
    for name in ("name", "source"):
        value = raw[name]
        if not isinstance(value, str):
            raise ValueError(f"RunLog.{name}: expected str, found {type(value).__name__}")
    metadata = raw["metadata"]
    if not isinstance(metadata, dict):
        raise ValueError(f"RunLog.metadata: expected dict, found {type(metadata).__name__}")
    out["metadata"] = _json_normalised(metadata, "RunLog.metadata")
    geometry = raw["scan_geometry"]
    if geometry is not None and not isinstance(geometry, ScanGeometry):
        raise ValueError(
            f"RunLog.scan_geometry: expected ScanGeometry or None, found {type(geometry).__name__}"
        )
    beams = 0 if geometry is None else int(geometry.n_beams)
    for t_name, arrays in STREAMS.values():
        t = out[t_name] = _float_array(t_name, raw[t_name], ndim=1)
        _check_times(t_name, t)
        for a_name, dim in arrays:
            width = beams if dim is None else dim  # scan ranges: one column per beam
            a = out[a_name] = _float_array(a_name, raw[a_name], ndim=2, dim=width)
            _check_samples(a_name, a, (t.shape[0], width))
    n_scans = out["scan_t"].shape[0]
    if geometry is None and n_scans > 0:
        raise ValueError(
            "RunLog.scan_geometry: expected a ScanGeometry because there are "
            f"{n_scans} scans, found None"
        )
    return out


def _float_array(name: str, raw: Any, *, ndim: int, dim: int = 0) -> FloatArray:
    """``raw`` as a read-only float64 copy of ``ndim`` dimensions; ``(0,)`` becomes ``(0, dim)``."""
    try:
        a = np.array(raw, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"RunLog.{name}: expected an array of float, found {type(raw).__name__} ({exc})"
        ) from None
    if ndim == 2 and a.shape == (0,):
        a = a.reshape(0, dim)
    if a.ndim != ndim:
        raise ValueError(f"RunLog.{name}: expected a {ndim}-D array, found shape {a.shape}")
    a.setflags(write=False)
    return a


def _check_times(name: str, t: FloatArray) -> None:
    """Times finite and non-decreasing."""
    if not np.all(np.isfinite(t)):
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise ValueError(f"RunLog.{name}: expected finite times, found {name}[{i}] = {t[i]!r}")
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise ValueError(
            f"RunLog.{name}: expected non-decreasing times, found "
            f"{name}[{i}] = {t[i]!r} < {name}[{i - 1}] = {t[i - 1]!r}"
        )


def _check_samples(name: str, a: FloatArray, shape: tuple[int, int]) -> None:
    """One row per time, finite unless :data:`NONFINITE_OK`, theta wrapped if a pose."""
    if a.shape != shape:
        raise ValueError(f"RunLog.{name}: expected shape {shape}, found {a.shape}")
    if name not in NONFINITE_OK and not np.all(np.isfinite(a)):
        i, j = (int(k) for k in np.argwhere(~np.isfinite(a))[0])
        raise ValueError(
            f"RunLog.{name}: expected finite values, found {name}[{i}, {j}] = {a[i, j]!r}"
        )
    if name in WRAPPED_POSES:
        bad = np.flatnonzero(~((a[:, 2] >= -np.pi) & (a[:, 2] < np.pi)))
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"RunLog.{name}: expected theta (column 2) in [-pi, pi), found "
                f"{name}[{i}, 2] = {a[i, 2]!r} (wrap it, e.g. with "
                "labkit.angles.normalize_angle)"
            )


def _non_str_keys(value: Any) -> list[Any]:
    """Dict keys that are not str, searching nested dicts, lists and tuples (cycle-safe)."""
    bad: list[Any] = []
    stack, seen = [value], set()
    while stack:
        v = stack.pop()
        if id(v) in seen:
            continue
        if isinstance(v, dict):
            seen.add(id(v))
            bad.extend(k for k in v if not isinstance(k, str))
            stack.extend(v.values())
        elif isinstance(v, list | tuple):
            seen.add(id(v))
            stack.extend(v)
    return bad


def _json_normalised(value: Any, what: str) -> Any:
    """``value`` after a JSON round trip (tuples become lists), or a ``ValueError``."""
    keys = _non_str_keys(value)
    if keys:
        raise ValueError(
            f"{what}: expected a JSON-serialisable value with str dict keys, "
            f"found key {keys[0]!r} of type {type(keys[0]).__name__}"
        )
    try:
        return json.loads(json.dumps(value, allow_nan=False))
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{what}: expected a JSON-serialisable value (str keys; no nan/inf; plain numbers, "
            f"strings, lists, dicts), found {type(value).__name__} that fails: {exc}"
        ) from None
