"""The ``.npz`` file of a run log: plain arrays, JSON text and a version number, nothing pickled.

A saved log is a compressed ``.npz`` archive holding exactly these members:

* ``format_version``: a 0-d int64 array, :data:`FORMAT_VERSION`;
* ``name``, ``source``, ``metadata`` and ``scan_geometry``: ASCII JSON text in 0-d unicode
  arrays (``"null"`` for no geometry; JSON also keeps a trailing NUL character, which a numpy
  ``str_`` array would drop);
* every array field of :data:`~labkit.world.log_streams.ARRAY_FIELDS` as float64.

:func:`write_log_file` writes one atomically (:func:`labkit.atomic.write_atomic`);
:func:`read_log_file` opens one with ``allow_pickle=False``, checks the members, their dtypes
and shapes, decodes the JSON and hands the fields to a constructor, turning every problem into a
:class:`LogFormatError` that names the file and the field. Neither knows the log type itself:
:func:`labkit.world.log.save_log` and :func:`labkit.world.log.load_log` pass it in.
"""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from collections.abc import Callable, Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any, Final, TypeVar

import numpy as np

from labkit.atomic import write_atomic
from labkit.scan import ScanGeometry
from labkit.world.log_streams import ARRAY_FIELDS, TEXT_FIELDS

__all__ = ["FORMAT_VERSION", "LogFormatError", "read_log_file", "write_log_file"]

#: Version number written to (and required from) every saved log.
FORMAT_VERSION: Final[int] = 1

_EXPECTED_KEYS: Final = frozenset(("format_version", *TEXT_FIELDS, *ARRAY_FIELDS))

T = TypeVar("T")


class LogFormatError(ValueError):
    """A file is not a valid saved :class:`~labkit.world.log.RunLog` (raised by ``load_log``)."""


def write_log_file(path: str | os.PathLike[str], values: Mapping[str, Any]) -> Path:
    """Write a run log's fields to ``path`` as a compressed ``.npz``, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination, used as given (no ``.npz`` suffix is added).
    values : mapping
        Every field of :data:`~labkit.world.log_streams.TEXT_FIELDS` and
        :data:`~labkit.world.log_streams.ARRAY_FIELDS` by name, already validated: ``name``
        and ``source`` str, ``metadata`` a JSON-serialisable dict, ``scan_geometry`` a
        :class:`~labkit.scan.ScanGeometry` or None, the arrays float.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    arrays: dict[str, np.ndarray] = {
        "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
        "name": np.array(json.dumps(values["name"]), dtype=np.str_),
        "source": np.array(json.dumps(values["source"]), dtype=np.str_),
        "metadata": np.array(json.dumps(values["metadata"], allow_nan=False), dtype=np.str_),
        "scan_geometry": np.array(_geometry_to_json(values["scan_geometry"]), dtype=np.str_),
    }
    for name in ARRAY_FIELDS:
        arrays[name] = np.asarray(values[name], dtype=np.float64)
    return write_atomic(path, lambda f: np.savez_compressed(f, allow_pickle=False, **arrays))


def read_log_file(path: str | os.PathLike[str], build: Callable[..., T]) -> T:
    """Read the fields saved by :func:`write_log_file` and return ``build(**fields)``.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.npz`` file written by :func:`write_log_file`.
    build : callable
        Called with every field by keyword (``scan_geometry`` as a
        :class:`~labkit.scan.ScanGeometry` or None); a ``ValueError`` it raises becomes a
        :class:`LogFormatError`.

    Returns
    -------
    object
        What ``build`` returns.

    Raises
    ------
    FileNotFoundError
        When there is no file at ``path``.
    LogFormatError
        For each problem :func:`labkit.world.log.load_log` lists, or a malformed JSON member;
        the message starts with ``load_log('<path>')`` and names the member at fault.
    """
    path = Path(path)
    where = f"load_log({str(path)!r})"
    if not path.exists():
        raise FileNotFoundError(f"{where}: no such file")
    texts, values = _read_members(path, where)
    values.update(_decode_texts(texts, where))
    try:
        return build(**values)
    except ValueError as exc:
        raise LogFormatError(f"{where}: {exc}") from None


def _geometry_to_json(g: ScanGeometry | None) -> str:
    if g is None:
        return "null"
    return json.dumps(
        {
            "angle_min": float(g.angle_min),
            "angle_increment": float(g.angle_increment),
            "n_beams": int(g.n_beams),
            "range_min": float(g.range_min),
            "range_max": float(g.range_max),
        }
    )


def _read_members(path: Path, where: str) -> tuple[dict[str, str], dict[str, Any]]:
    """The archive's text members (as str) and array members (float64), each checked."""
    try:
        npz = np.load(path, allow_pickle=False)
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, zlib.error) as exc:
        raise LogFormatError(f"{where}: not a readable .npz archive ({exc})") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise LogFormatError(
            f"{where}: expected a .npz archive, found a single .npy array of shape {npz.shape}"
        )
    with npz:
        keys = set(npz.files)

        def get(key: str) -> np.ndarray:
            if key not in keys:
                raise LogFormatError(f"{where}: missing field {key!r}")
            try:
                return npz[key]
            except ValueError as exc:  # object arrays with allow_pickle=False, bad headers
                msg = str(exc)
                if "allow_pickle" in msg or "pickle" in msg:
                    raise LogFormatError(
                        f"{where}: field {key!r}: expected a plain array, found an object "
                        "(pickled) array, refused"
                    ) from None
                raise LogFormatError(f"{where}: field {key!r}: unreadable ({exc})") from None
            except (zipfile.BadZipFile, EOFError, OSError, zlib.error) as exc:
                raise LogFormatError(
                    f"{where}: field {key!r}: truncated or corrupt ({exc})"
                ) from None

        _check_version(get("format_version"), where)
        _check_keys(keys, where)
        texts: dict[str, str] = {}
        for key in TEXT_FIELDS:
            a = get(key)
            if a.shape != () or a.dtype.kind != "U":
                raise LogFormatError(
                    f"{where}: field {key!r}: expected a 0-d unicode string array, found "
                    f"dtype {a.dtype}, shape {a.shape}"
                )
            texts[key] = str(a[()])
        values: dict[str, Any] = {}
        for key in ARRAY_FIELDS:
            a = get(key)
            if a.dtype.kind != "f" or a.dtype.itemsize != 8:
                raise LogFormatError(
                    f"{where}: field {key!r}: expected dtype float64, found {a.dtype}"
                )
            values[key] = a
    return texts, values


def _check_version(version: np.ndarray, where: str) -> None:
    if version.shape != () or version.dtype.kind not in "iu":
        raise LogFormatError(
            f"{where}: field 'format_version': expected a 0-d integer array, found "
            f"dtype {version.dtype}, shape {version.shape}"
        )
    if int(version) != FORMAT_VERSION:
        raise LogFormatError(
            f"{where}: field 'format_version': expected {FORMAT_VERSION}, "
            f"found {int(version)} (unknown format version)"
        )


def _check_keys(keys: set[str], where: str) -> None:
    missing = sorted(_EXPECTED_KEYS - keys)
    if missing:
        raise LogFormatError(f"{where}: missing field(s) {', '.join(map(repr, missing))}")
    extra = sorted(keys - _EXPECTED_KEYS)
    if extra:
        raise LogFormatError(
            f"{where}: unexpected field(s) {', '.join(map(repr, extra))} "
            f"for format version {FORMAT_VERSION}"
        )


def _decode_texts(texts: dict[str, str], where: str) -> dict[str, Any]:
    """The JSON text members decoded: name and source str, metadata a dict, the geometry."""
    values: dict[str, Any] = {}
    for key in TEXT_FIELDS:
        try:
            values[key] = json.loads(texts[key])
        except json.JSONDecodeError as exc:
            raise LogFormatError(f"{where}: field {key!r}: expected JSON text ({exc})") from None
    for key in ("name", "source"):
        if not isinstance(values[key], str):
            raise LogFormatError(
                f"{where}: field {key!r}: expected a JSON string, "
                f"found {type(values[key]).__name__}"
            )
    if not isinstance(values["metadata"], dict):
        raise LogFormatError(
            f"{where}: field 'metadata': expected a JSON object, "
            f"found {type(values['metadata']).__name__}"
        )
    g = values["scan_geometry"]
    if g is not None:
        names = [f.name for f in fields(ScanGeometry)]
        if not isinstance(g, dict) or sorted(g) != sorted(names):
            raise LogFormatError(
                f"{where}: field 'scan_geometry': expected null or an object with keys "
                f"{names}, found {texts['scan_geometry'][:200]!r}"
            )
        try:
            values["scan_geometry"] = ScanGeometry(**g)
        except (TypeError, ValueError) as exc:
            raise LogFormatError(f"{where}: field 'scan_geometry': {exc}") from None
    return values
