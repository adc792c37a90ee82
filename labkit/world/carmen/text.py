"""From a CARMEN log file to numbers: decoding, lines, FLASER/ODOM/PARAM rows, bulk parsing.

:func:`_read_lines` reads the file (plain or gzip, any line end, a byte-order mark dropped),
:func:`_scan_lines` sorts its lines into ``FLASER`` and ``ODOM`` rows of tokens with their line
numbers, the ``PARAM`` values and counts of skipped messages (a :class:`_Rows`), and
:func:`_parse_numbers` converts the rows to float arrays in bulk. Each error names the file, the
1-based line, the message type and the field.
"""

from __future__ import annotations

import errno
import gzip
import zlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from labkit.world.carmen.errors import CarmenFormatError, CarmenLogNotFoundError
from labkit.world.carmen.laser import _Params

_GZIP_MAGIC = b"\x1f\x8b"
_BOM = "\ufeff"
_ODOM_FIELDS = 10  # ODOM x y theta tv rv accel ipc_timestamp hostname logger_timestamp
_FLASER_EXTRA = 11  # FLASER n <n ranges> x y theta ox oy otheta ipc_timestamp hostname logger_ts
_FLASER_NAMES = ("x", "y", "theta", "odom_x", "odom_y", "odom_theta", "ipc_timestamp")
_ODOM_NAMES = ("x", "y", "theta", "tv", "rv", "accel", "ipc_timestamp")


# ---------------------------------------------------------------------------- text


def _read_text(path: Path) -> tuple[str, bool]:
    """Decoded text of the file and whether it started with a UTF-8 byte-order mark."""
    try:
        with open(path, "rb") as f:
            head = f.read(2)
    except FileNotFoundError:
        raise CarmenLogNotFoundError(
            errno.ENOENT, "CARMEN log not found (no such file)", str(path)
        ) from None
    try:
        if head == _GZIP_MAGIC:
            with gzip.open(path, "rb") as f:
                data = f.read()
        else:
            data = path.read_bytes()
    except (OSError, EOFError, zlib.error) as exc:
        raise CarmenFormatError(f"{path}: not a readable gzip file ({exc})") from None
    bom = data.startswith(b"\xef\xbb\xbf")
    return data.decode("utf-8-sig", errors="replace"), bom


def _split_lines(text: str) -> tuple[list[str], str]:
    """Lines of the text for any of LF, CRLF and CR line ends, and which were used."""
    crlf = text.count("\r\n")
    cr = text.count("\r") - crlf
    lf = text.count("\n") - crlf
    kinds = [k for k, c in (("LF", lf), ("CRLF", crlf), ("CR", cr)) if c]
    ends = kinds[0] if len(kinds) == 1 else ("mixed" if kinds else "none")
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    return [line.lstrip(_BOM) for line in lines], ends


def _read_lines(path: Path) -> tuple[list[str], dict[str, bool | str]]:
    """The file's lines and ``metadata["text"]`` (``bom``, ``line_ends``); empty is an error."""
    text, bom = _read_text(path)
    if not text.strip():
        raise CarmenFormatError(f"{path}: empty file, expected CARMEN log lines")
    lines, line_ends = _split_lines(text)
    return lines, {"bom": bom, "line_ends": line_ends}


# ---------------------------------------------------------------------------- rows


@dataclass
class _Rows:
    """The messages read from a log's lines, as tokens with their 1-based line numbers."""

    path: Path
    #: Per ``FLASER`` line: the ranges, 6 pose values and ipc_timestamp (hostname and logger
    #: timestamp dropped), and its line number.
    scan_rows: list[list[str]] = field(default_factory=list)
    scan_lines: list[int] = field(default_factory=list)
    #: The beam count n of every ``FLASER`` line, and the line that first gave it.
    n_beams: int = 0
    n_beams_line: int = 0
    #: Per ``ODOM`` line: x y theta tv rv accel ipc_timestamp, and its line number.
    odom_rows: list[list[str]] = field(default_factory=list)
    odom_lines: list[int] = field(default_factory=list)
    #: Per ``ODOM`` line: the index of the scan it is the first ODOM after, or -1.
    odom_after_scan: list[int] = field(default_factory=list)
    #: Skipped lines by message type (``#`` for comments), ``PARAM`` included.
    skipped: Counter[str] = field(default_factory=Counter)
    params: _Params = field(init=False)

    def __post_init__(self) -> None:
        self.params = _Params(self.path)


def _beam_count(tok: list[str], lineno: int, path: Path) -> int:
    """The beam count n of a ``FLASER`` line's tokens, checked against its number of fields."""
    if len(tok) < 2:
        raise CarmenFormatError(
            f"{path}:{lineno}: FLASER: expected a beam count after FLASER, found nothing"
        )
    try:
        n = int(tok[1])
    except ValueError:
        raise CarmenFormatError(
            f"{path}:{lineno}: FLASER: expected an integer beam count n, found {tok[1]!r}"
        ) from None
    if n < 1:
        raise CarmenFormatError(f"{path}:{lineno}: FLASER: expected a beam count n >= 1, found {n}")
    if len(tok) != n + _FLASER_EXTRA:
        raise CarmenFormatError(
            f"{path}:{lineno}: FLASER: expected {n + _FLASER_EXTRA} fields for n = {n} "
            f"(FLASER n, {n} ranges, x y theta odom_x odom_y odom_theta ipc_timestamp "
            f"hostname logger_timestamp), found {len(tok)} "
            f"(that is {len(tok) - _FLASER_EXTRA} ranges)"
        )
    return n


def _scan_lines(lines: list[str], path: Path) -> _Rows:
    """Sort the lines into FLASER, ODOM and PARAM rows; a log without FLASER is an error."""
    rows = _Rows(path)
    last_laser = -1  # scan index awaiting its first following ODOM
    for lineno, line in enumerate(lines, start=1):
        tok = line.split()
        if not tok:
            continue
        kind = tok[0]
        if kind == "FLASER":
            n = _beam_count(tok, lineno, path)
            if not rows.scan_rows:
                rows.n_beams, rows.n_beams_line = n, lineno
            elif n != rows.n_beams:
                raise CarmenFormatError(
                    f"{path}:{lineno}: FLASER: expected n = {rows.n_beams} beams as on line "
                    f"{rows.n_beams_line}, found n = {n}"
                )
            rows.scan_rows.append(tok[2 : n + 9])
            rows.scan_lines.append(lineno)
            last_laser = len(rows.scan_rows) - 1
        elif kind == "ODOM":
            if len(tok) != _ODOM_FIELDS:
                raise CarmenFormatError(
                    f"{path}:{lineno}: ODOM: expected {_ODOM_FIELDS} fields (ODOM x y theta tv "
                    f"rv accel ipc_timestamp hostname logger_timestamp), found {len(tok)}"
                )
            rows.odom_rows.append(tok[1:8])
            rows.odom_lines.append(lineno)
            rows.odom_after_scan.append(last_laser)
            last_laser = -1
        else:
            rows.skipped["#" if kind.startswith("#") else kind] += 1
            if kind == "PARAM" and len(tok) >= 3:
                rows.params.add(tok[1], tok[2], lineno)
    if not rows.scan_rows:
        raise CarmenFormatError(
            f"{path}: expected FLASER lines (laser scans), found none "
            f"({len(rows.odom_rows)} ODOM lines, other messages: {dict(rows.skipped)})"
        )
    return rows


# ---------------------------------------------------------------------------- numbers


def _floats(tokens: list[str]) -> NDArray[np.float64] | None:
    try:
        return np.array(tokens, dtype=np.float64)
    except ValueError:
        return None


def _parse_rows(
    rows: list[list[str]],
    lines: list[int],
    what: str,
    fields: list[str],
    expected: str,
    path: Path,
) -> NDArray[np.float64]:
    """Convert rows of numeric tokens in bulk; on failure name the first bad line and field."""
    if not rows:
        return np.empty((0, len(fields)), dtype=np.float64)
    out = _floats(rows)  # type: ignore[arg-type]
    if out is not None:
        return out
    for row, lineno in zip(rows, lines, strict=True):
        if _floats(row) is None:
            col = next(i for i, tok in enumerate(row) if _floats([tok]) is None)
            raise CarmenFormatError(
                f"{path}:{lineno}: {what}: field {fields[col]}: expected {expected}, "
                f"found non-numeric {row[col]!r}"
            )
    raise AssertionError("unreachable")  # pragma: no cover


def _check_finite(
    values: NDArray[np.float64], lines: list[int], what: str, fields: list[str], path: Path
) -> None:
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        r, c = (int(k) for k in bad[0])
        raise CarmenFormatError(
            f"{path}:{lines[r]}: {what}: field {fields[c]}: expected a finite number "
            f"(poses and timestamps must be finite), found {values[r, c]!r}"
        )


def _parse_numbers(rows: _Rows) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The FLASER rows as an (S, n + 7) and the ODOM rows as an (O, 7) float array.

    Ranges may be non-finite (``inf``, ``-inf``, ``nan``); poses and timestamps must not.
    """
    n, path = rows.n_beams, rows.path
    las_fields = [f"r{i + 1} (range {i + 1} of {n})" for i in range(n)] + list(_FLASER_NAMES)
    las = _parse_rows(
        rows.scan_rows,
        rows.scan_lines,
        "FLASER",
        las_fields,
        "a number (metres, radians, seconds)",
        path,
    )
    _check_finite(las[:, n:], rows.scan_lines, "FLASER", list(_FLASER_NAMES), path)
    odo = _parse_rows(
        rows.odom_rows,
        rows.odom_lines,
        "ODOM",
        list(_ODOM_NAMES),
        "a number (m, rad, m/s, s)",
        path,
    )
    _check_finite(odo, rows.odom_lines, "ODOM", list(_ODOM_NAMES), path)
    return las, odo
