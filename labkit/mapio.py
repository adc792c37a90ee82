"""Export and import grid maps in the ROS ``map_server`` format (a PGM image and a YAML file).

``map_server`` (and ``nav2_map_server``) stores a map as an 8-bit greyscale image and a small YAML
file::

    image: office.pgm
    resolution: 0.050000
    origin: [-1.000000, -2.000000, 0.0]
    negate: 0
    occupied_thresh: 0.65
    free_thresh: 0.196
    mode: trinary

Conventions, and how they meet the kit's (:mod:`labkit.grid`):

* The image's first row is the **top** of the map (largest ``y``), whereas the kit's arrays have
  row 0 at the bottom (``[iy, ix]``, ``origin="lower"``). :func:`save_map_server` flips the rows,
  :func:`load_map_server` flips them back.
* ``origin`` is the world pose ``[x, y, yaw]`` of the lower-left pixel's lower-left corner, like
  :class:`~labkit.grid.GridSpec`'s ``origin_x, origin_y``; only ``yaw = 0`` maps are supported.
* A pixel value ``v`` reads as occupancy ``p = (255 - v) / 255`` (``p = v / 255`` with
  ``negate: 1``); in ``trinary`` mode ``p > occupied_thresh`` is occupied (100),
  ``p < free_thresh`` free (0), anything else unknown (-1), as in ``nav_msgs/OccupancyGrid``.
  The kit writes ``map_saver``'s trinary values: occupied 0, free 254, unknown 205.

No YAML library is needed: the few keys are written and parsed by hand; every parse error names
the file and the key (:class:`MapFormatError`). Files are written atomically (a temporary file in
the same folder, then ``os.replace``), so a reader never sees half a map; an existing map of the
same name is replaced.

Examples
--------
>>> import tempfile
>>> from labkit.grid import GridSpec
>>> grid = GridSpec(resolution=0.5, width=3, height=2, origin_x=-1.0, origin_y=0.0)
>>> prob = np.array([[0.1, 0.9, np.nan], [0.5, 0.1, 0.1]])  # row 0 is the bottom row
>>> with tempfile.TemporaryDirectory() as d:
...     pgm, yaml = save_map_server(Path(d) / "tiny", prob, grid)
...     occupancy, loaded = load_map_server(yaml)
...     pgm.name, yaml.name
('tiny.pgm', 'tiny.yaml')
>>> occupancy.tolist()
[[0, 100, -1], [-1, 0, 0]]
>>> loaded == grid
True
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from labkit.atomic import write_atomic
from labkit.grid import GridSpec

__all__ = [
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "MapFormatError",
    "load_map_server",
    "save_map_server",
    "to_occupancy_grid",
]

OCCUPIED: int = 100
"""``nav_msgs/OccupancyGrid`` value of an occupied cell."""
FREE: int = 0
"""``nav_msgs/OccupancyGrid`` value of a free cell."""
UNKNOWN: int = -1
"""``nav_msgs/OccupancyGrid`` value of an unknown cell."""

# map_saver's trinary pixel values (negate: 0).
_PIXEL_OCCUPIED, _PIXEL_FREE, _PIXEL_UNKNOWN = 0, 254, 205
_MODES = ("trinary", "scale", "raw")
_SAFE_NAME = re.compile(r"^[A-Za-z0-9_.\-/]+$")


class MapFormatError(ValueError):
    """A ``map_server`` YAML or PGM file cannot be read; the message names the file and field."""


def _check_thresholds(occupied_thresh: float, free_thresh: float, where: str) -> None:
    for name, value in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
            raise ValueError(f"{where}: {name} must be a number in [0, 1], found {value!r}")
        if not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise ValueError(f"{where}: {name} must be a number in [0, 1], found {value!r}")
    if not free_thresh < occupied_thresh:
        raise ValueError(
            f"{where}: needs free_thresh < occupied_thresh, found free_thresh={free_thresh!r}, "
            f"occupied_thresh={occupied_thresh!r}"
        )


def to_occupancy_grid(
    prob: ArrayLike, occupied_thresh: float = 0.65, free_thresh: float = 0.196
) -> NDArray[np.int8]:
    """Threshold occupancy probabilities into ``nav_msgs/OccupancyGrid`` values.

    Parameters
    ----------
    prob : array_like of float, any shape
        Occupancy probabilities in ``[0, 1]``; ``nan`` for unknown cells.
    occupied_thresh, free_thresh : float
        ``prob > occupied_thresh`` is occupied, ``prob < free_thresh`` free, anything else
        (including ``nan``) unknown; ``0 <= free_thresh < occupied_thresh <= 1``. Defaults:
        ``map_server``'s 0.65 and 0.196.

    Returns
    -------
    ndarray of int8, same shape as ``prob``
        100 occupied, 0 free, -1 unknown.

    Raises
    ------
    ValueError
        For thresholds out of order or outside ``[0, 1]``, or probabilities outside ``[0, 1]``.

    Examples
    --------
    >>> to_occupancy_grid([0.0, 0.19, 0.5, 0.66, 1.0, np.nan]).tolist()
    [0, 0, -1, 100, 100, -1]
    """
    _check_thresholds(occupied_thresh, free_thresh, "to_occupancy_grid")
    p = np.asarray(prob, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        bad = ~np.isnan(p) & ~((p >= 0.0) & (p <= 1.0))
        if np.any(bad):
            raise ValueError(
                "to_occupancy_grid: prob must hold probabilities in [0, 1] or nan (unknown), "
                f"found {float(p[bad].flat[0])!r}"
            )
        out = np.full(p.shape, UNKNOWN, dtype=np.int8)
        out[p > occupied_thresh] = OCCUPIED
        out[p < free_thresh] = FREE
    return out


def _stem_paths(stem_path: str | os.PathLike[str]) -> tuple[Path, Path]:
    stem = Path(stem_path)
    if stem.suffix.lower() in (".pgm", ".yaml", ".yml"):
        stem = stem.with_suffix("")
    if not stem.name:
        raise ValueError(f"save_map_server: stem_path needs a file name, found {str(stem_path)!r}")
    return stem.parent / f"{stem.name}.pgm", stem.parent / f"{stem.name}.yaml"


def _pixel_values(
    occupied_thresh: float, free_thresh: float, need_unknown: bool
) -> tuple[int, int, int]:
    """Pixels (negate 0) that read back as occupied, free and unknown under the thresholds.

    >>> _pixel_values(0.65, 0.196, True)
    (0, 254, 205)
    >>> _pixel_values(0.9, 0.5, True)
    (0, 254, 77)
    """

    def reads(v: int) -> float:
        return (255 - v) / 255

    free = _PIXEL_FREE if reads(_PIXEL_FREE) < free_thresh else 255
    unknown = _PIXEL_UNKNOWN
    if not free_thresh <= reads(unknown) <= occupied_thresh:
        unknown = round(255 * (1 - (free_thresh + occupied_thresh) / 2))
        if need_unknown and not free_thresh <= reads(unknown) <= occupied_thresh:
            raise ValueError(
                f"save_map_server: no 8-bit pixel value lies between free_thresh={free_thresh!r} "
                f"and occupied_thresh={occupied_thresh!r}, so unknown cells cannot be written"
            )
    return _PIXEL_OCCUPIED, free, unknown


def _yaml_string(text: str) -> str:
    return text if _SAFE_NAME.match(text) else json.dumps(text)


def save_map_server(
    stem_path: str | os.PathLike[str],
    prob: ArrayLike,
    grid: GridSpec,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
    negate: int = 0,
) -> tuple[Path, Path]:
    """Write a map as ``map_server`` files ``<stem>.pgm`` and ``<stem>.yaml`` (trinary mode).

    Parameters
    ----------
    stem_path : str or os.PathLike
        Path of the files without extension (a ``.pgm``/``.yaml`` suffix is dropped); the folder
        must exist. Existing files of the same names are replaced, atomically.
    prob : array_like of float, shape (height, width)
        Occupancy probabilities in ``[0, 1]``, ``nan`` for unknown, indexed ``[iy, ix]`` with row
        0 at the bottom (the kit's convention).
    grid : GridSpec
        Resolution and origin of the map; ``grid.shape`` must equal ``prob.shape``.
    occupied_thresh, free_thresh : float
        Thresholds of :func:`to_occupancy_grid`, also written into the YAML.
    negate : {0, 1}
        ``map_server``'s ``negate`` flag: 1 writes inverted pixels (occupied white).

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The PGM and the YAML paths.

    Raises
    ------
    ValueError
        For a shape mismatch, bad thresholds, probabilities outside ``[0, 1]`` or a ``negate``
        other than 0 or 1.

    Notes
    -----
    The PGM is binary (``P5``), 8 bits, rows from the top of the map to the bottom. Pixels hold
    ``map_saver``'s trinary values, 0 occupied, 254 free, 205 unknown (with ``negate: 1``: 255,
    1 and 50), whenever the thresholds read those back as 100, 0 and -1 (the defaults do). For
    unusual thresholds the free and unknown pixels move (to 255, and to a value between the
    thresholds) so that :func:`load_map_server`, like ``map_server``, always returns exactly
    ``to_occupancy_grid(prob, occupied_thresh, free_thresh)``.
    """
    if not isinstance(grid, GridSpec):
        raise ValueError(f"save_map_server: grid must be a GridSpec, found {type(grid).__name__}")
    if isinstance(negate, bool) or negate not in (0, 1):
        raise ValueError(f"save_map_server: negate must be 0 or 1, found {negate!r}")
    p = np.asarray(prob, dtype=np.float64)
    if p.shape != grid.shape:
        raise ValueError(
            f"save_map_server: prob must have the grid's shape {grid.shape} (height, width), "
            f"found {p.shape}"
        )
    occupancy = to_occupancy_grid(p, occupied_thresh, free_thresh)
    pixel_occupied, pixel_free, pixel_unknown = _pixel_values(
        occupied_thresh, free_thresh, bool(np.any(occupancy == UNKNOWN))
    )
    pixels = np.full(p.shape, pixel_unknown, dtype=np.uint8)
    pixels[occupancy == OCCUPIED] = pixel_occupied
    pixels[occupancy == FREE] = pixel_free
    if negate:
        pixels = 255 - pixels
    pgm_path, yaml_path = _stem_paths(stem_path)
    height, width = p.shape
    header = f"P5\n# labkit map, resolution {grid.resolution!r} m/cell\n{width} {height}\n255\n"
    image = header.encode("ascii") + np.flipud(pixels).tobytes()
    write_atomic(pgm_path, lambda f: f.write(image))
    text = (
        f"image: {_yaml_string(pgm_path.name)}\n"
        f"resolution: {grid.resolution!r}\n"
        f"origin: [{float(grid.origin_x)!r}, {float(grid.origin_y)!r}, 0.0]\n"
        f"negate: {int(negate)}\n"
        f"occupied_thresh: {float(occupied_thresh)!r}\n"
        f"free_thresh: {float(free_thresh)!r}\n"
        "mode: trinary\n"
    )
    write_atomic(yaml_path, lambda f: f.write(text.encode("utf-8")))
    return pgm_path, yaml_path


def _parse_yaml(path: Path) -> dict[str, str]:
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise MapFormatError(f"{path}: not UTF-8 text ({exc})") from None
    keys: dict[str, str] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        key, sep, value = stripped.partition(":")
        if not sep or not key.strip():
            raise MapFormatError(f"{path}, line {number}: expected 'key: value', found {line!r}")
        value = value.strip()
        if not value.startswith(("'", '"')) and " #" in value:
            value = value[: value.index(" #")].rstrip()
        key = key.strip()
        if key in keys:
            raise MapFormatError(f"{path}, line {number}: key {key!r} appears twice")
        keys[key] = value
    return keys


def _number(keys: dict[str, str], key: str, path: Path, default: str | None = None) -> float:
    if key not in keys:
        if default is None:
            raise MapFormatError(f"{path}: missing key {key!r}")
        return float(default)
    try:
        value = float(keys[key])
    except ValueError:
        raise MapFormatError(
            f"{path}: key {key!r}: expected a number, found {keys[key]!r}"
        ) from None
    if not math.isfinite(value):
        raise MapFormatError(f"{path}: key {key!r}: expected a finite number, found {keys[key]!r}")
    return value


def _string(value: str) -> str:
    if len(value) >= 2 and value[0] == value[-1] == '"':
        return json.loads(value)
    if len(value) >= 2 and value[0] == value[-1] == "'":
        return value[1:-1].replace("''", "'")
    return value


def _read_pgm(path: Path) -> NDArray[np.uint8]:
    """Pixels ``(rows, cols)`` of an 8-bit binary PGM, first row = top of the image."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise MapFormatError(f"{path}: no such image file") from None
    tokens: list[bytes] = []
    i = 0
    while len(tokens) < 4:
        while i < len(data) and data[i : i + 1].isspace():
            i += 1
        if i < len(data) and data[i : i + 1] == b"#":
            while i < len(data) and data[i : i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        start = i
        while i < len(data) and not data[i : i + 1].isspace() and data[i : i + 1] != b"#":
            i += 1
        if start == i:
            fields = ("magic number", "width", "height", "maxval")
            raise MapFormatError(
                f"{path}: PGM header: missing the {fields[len(tokens)]} (file truncated?)"
            )
        tokens.append(data[start:i])
    if tokens[0] != b"P5":
        raise MapFormatError(
            f"{path}: PGM header: magic number: expected b'P5' (binary greyscale), found "
            f"{tokens[0][:10]!r}"
        )
    values = {}
    for name, token in zip(("width", "height", "maxval"), tokens[1:], strict=True):
        if not token.isdigit() or int(token) < 1:
            raise MapFormatError(
                f"{path}: PGM header: {name}: expected a positive integer, found {token[:20]!r}"
            )
        values[name] = int(token)
    if values["maxval"] != 255:
        raise MapFormatError(
            f"{path}: PGM header: maxval: expected 255 (8-bit pixels), found {values['maxval']}"
        )
    if i >= len(data) or not data[i : i + 1].isspace():
        raise MapFormatError(f"{path}: PGM header: expected one whitespace byte after maxval")
    body = data[i + 1 :]
    width, height = values["width"], values["height"]
    if len(body) != width * height:
        raise MapFormatError(
            f"{path}: PGM pixels: expected width * height = {width} * {height} = "
            f"{width * height} bytes, found {len(body)}"
        )
    return np.frombuffer(body, dtype=np.uint8).reshape(height, width)


def load_map_server(
    yaml_path: str | os.PathLike[str],
) -> tuple[NDArray[np.int8], GridSpec]:
    """Read a ``map_server`` map (YAML plus image) as ``nav_msgs/OccupancyGrid`` values.

    Parameters
    ----------
    yaml_path : str or os.PathLike
        The YAML file; its ``image`` is looked up relative to the YAML's folder. The image must
        be an 8-bit binary PGM (``P5``).

    Returns
    -------
    occupancy : ndarray of int8, shape (height, width)
        Indexed ``[iy, ix]`` with row 0 at the bottom. ``trinary`` mode (the default): 100
        occupied, 0 free, -1 unknown; ``scale``: 0, 100 and ``1 + 98 * ratio`` in between;
        ``raw``: the pixel values (255 reads as -1).
    grid : GridSpec
        ``resolution`` and ``origin`` from the YAML, size from the image.

    Raises
    ------
    FileNotFoundError
        If the YAML file does not exist.
    MapFormatError
        Naming the file and the key or header field: a missing or malformed key, an unknown
        ``mode``, a non-zero origin yaw, thresholds out of order, a missing image, a PGM that is
        not 8-bit binary or whose size disagrees with its header.
    """
    path = Path(yaml_path)
    if not path.exists():
        raise FileNotFoundError(f"load_map_server: {path}: no such file")
    keys = _parse_yaml(path)
    if "image" not in keys or not _string(keys["image"]):
        raise MapFormatError(f"{path}: missing key 'image'")
    image = path.parent / _string(keys["image"])
    resolution = _number(keys, "resolution", path)
    if resolution <= 0:
        raise MapFormatError(
            f"{path}: key 'resolution': expected a positive number, found {keys['resolution']!r}"
        )
    if "origin" not in keys:
        raise MapFormatError(f"{path}: missing key 'origin'")
    raw_origin = keys["origin"]
    m = re.fullmatch(r"\[([^\],]*),([^\],]*),([^\],]*)\]", raw_origin.replace(" ", ""))
    try:
        if m is None:
            raise ValueError
        origin = [float(v) for v in m.groups()]
        if not all(math.isfinite(v) for v in origin):
            raise ValueError
    except ValueError:
        raise MapFormatError(
            f"{path}: key 'origin': expected [x, y, yaw] (three finite numbers), "
            f"found {raw_origin!r}"
        ) from None
    if origin[2] != 0.0:
        raise MapFormatError(
            f"{path}: key 'origin': only yaw = 0 is supported (GridSpec is axis-aligned), "
            f"found yaw {origin[2]!r}"
        )
    negate = _number(keys, "negate", path, default="0")
    if negate not in (0.0, 1.0):
        raise MapFormatError(f"{path}: key 'negate': expected 0 or 1, found {keys['negate']!r}")
    occupied_thresh = _number(keys, "occupied_thresh", path)
    free_thresh = _number(keys, "free_thresh", path)
    try:
        _check_thresholds(occupied_thresh, free_thresh, str(path))
    except ValueError as exc:
        raise MapFormatError(f"{exc} (keys 'occupied_thresh', 'free_thresh')") from None
    mode = _string(keys.get("mode", "trinary"))
    if mode not in _MODES:
        raise MapFormatError(f"{path}: key 'mode': expected one of {_MODES}, found {mode!r}")
    pixels = np.flipud(_read_pgm(image))  # row 0 = bottom of the map
    occupancy: NDArray[np.int8]
    if mode == "raw":
        signed = pixels.astype(np.int16)
        signed[signed > 127] -= 256
        occupancy = signed.astype(np.int8)
    else:
        v = pixels.astype(np.float64)
        p = v / 255.0 if negate else (255.0 - v) / 255.0
        occupancy = to_occupancy_grid(p, occupied_thresh, free_thresh)
        if mode == "scale":
            between = occupancy == UNKNOWN
            ratio = (p[between] - free_thresh) / (occupied_thresh - free_thresh)
            occupancy[between] = (1 + 98 * ratio).astype(np.int8)
    height, width = occupancy.shape
    grid = GridSpec(resolution, width, height, origin[0], origin[1])
    return occupancy, grid
