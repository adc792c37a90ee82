"""The plain-data boundary between the jail and the grader: values as JSON plus raw arrays.

Everything that crosses between the trusted side and the jailed student process is a *frame*:
a JSON part (a tree of tagged nodes, fixed schema, and a table of the arrays it refers to) and
the arrays' raw bytes. Nothing else crosses: no pickle, no container format to parse (arrays
are read with ``np.frombuffer`` from a dtype string of a fixed whitelist and a shape, both
checked first), no object arrays, no classes; size caps are checked before anything is
parsed. (The first version carried the arrays as an uncompressed ``.npz`` read with
``np.load(allow_pickle=False)``: just as safe, but its zip and ``.npy`` header parsing cost
0.3 ms a frame, most of a call's cost across the boundary.)

Why one file of about 640 lines: it is the frame format's single definition, and it is copied
alone into the sandbox and imported there as a flat module by the worker (no package, no other
grader code beside it); the encoder, the decoder and both halves of the framing must stay
together so that the two sides can never disagree.

This module is self-contained on purpose (standard library, numpy and, lazily, labkit's value
types): the jail copies it next to its worker script, where neither :mod:`autograder` nor
:mod:`solutions` exist. Both ends of a pipe use it: the worker reads and writes frames blocking
(:func:`read_frame`, :func:`write_all`), the grader by a deadline (:func:`read_frame` with
``deadline``, :func:`write_before`); a call's arguments cross both ways as
:func:`encode_arguments` lays them out.

The value tree
--------------
============================  ==========================================================
Python value                  node
============================  ==========================================================
None, bool, str               ``{"t": "none"}``, ``{"t": "bool", "v": b}``, ``{"t": "str"...}``
int                           ``{"t": "int", "v": n}`` (``|n| < 2**256``)
float                         ``{"t": "float", "v": x}`` (``"nan"``, ``"inf"``, ``"-inf"``)
list, tuple                   ``{"t": "list" | "tuple", "v": [nodes]}``
dict with str keys            ``{"t": "dict", "v": [[key, node], ...]}``
numpy.ndarray (any subclass)  ``{"t": "array", "ref": "a0", "dtype": "<f8", "shape": [..]}``
numpy scalar                  ``{"t": "scalar", "ref": "a1", "dtype": "<i8"}`` (0-d array)
numpy.random.Generator        ``{"t": "rng", "state": node}`` (its ``bit_generator.state``)
GridSpec, MappingParams,      ``{"t": "value", "type": "GridSpec", "fields": [[name, node]]}``
FilterParams, ScanGeometry,   (rebuilt with the class's constructor, which validates)
RunLog, MCLParams, MCLState,
MCLMap
============================  ==========================================================

Arrays and numpy scalars must have a boolean, integer or floating dtype of at most 8 bytes
(:data:`ARRAY_KINDS`); anything else (object, strings, records, datetimes, long double) is
refused with :class:`BoundaryError`, on either side. ndarray subclasses cross as plain
``ndarray`` of their data: the class never does. Decoded arrays are fresh, writable base
``numpy.ndarray``.

Examples
--------
>>> import numpy as np
>>> header, arrays = encode({"x": np.arange(3), "y": (1.5, None)})
>>> value = decode(header, arrays)
>>> value["x"].tolist(), value["y"]
([0, 1, 2], (1.5, None))
>>> data = pack_frame({"op": "result", "value": header}, arrays)
>>> meta, got = unpack_frame(data)
>>> decode(meta["value"], got)["x"].dtype
dtype('int64')
>>> encode(np.array([object()]))
Traceback (most recent call last):
...
autograder.boundary.BoundaryError: value: an array of dtype object cannot be graded ...
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
import re
import select
import struct
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "ARRAY_KINDS",
    "VALUE_TYPES",
    "BoundaryError",
    "Caps",
    "decode",
    "encode",
    "encode_arguments",
    "pack_frame",
    "read_exact",
    "read_frame",
    "read_into",
    "rekey",
    "unpack_frame",
    "write_all",
    "write_before",
]

ARRAY_KINDS = frozenset("biuf")
"""dtype kinds that may cross: bool, signed and unsigned integers, floats (at most 8 bytes)."""

VALUE_TYPES: dict[str, tuple[str, str]] = {
    "GridSpec": ("labkit.grid", "GridSpec"),
    "MappingParams": ("labkit.mapping", "MappingParams"),
    "FilterParams": ("labkit.filtering", "FilterParams"),
    "ScanGeometry": ("labkit.scan", "ScanGeometry"),
    "RunLog": ("labkit.world.log", "RunLog"),
    "MCLParams": ("labkit.localization", "MCLParams"),
    "MCLState": ("labkit.localization", "MCLState"),
    "MCLMap": ("labkit.localization", "MCLMap"),
}
"""labkit's value types that exercises take, by tag: ``(module, class)``."""

BIT_GENERATORS = frozenset({"PCG64", "PCG64DXSM", "Philox", "SFC64", "MT19937"})
"""numpy bit generators a :class:`numpy.random.Generator` may be rebuilt with."""

_HEAD = struct.Struct(">4sQQ")
_MAGIC = b"LKB2"
_INT_LIMIT = 2**256


class BoundaryError(ValueError):
    """A value that may not cross the boundary, or a frame that breaks the schema or a cap."""


@dataclass(frozen=True)
class Caps:
    """Size caps of one frame.

    Attributes
    ----------
    frame_bytes : int
        Largest frame (header + JSON + array bytes), bytes; also the most bytes the arrays
        of one decoded value may add up to (a tree may use each array once).
    json_bytes : int
        Largest JSON part, bytes.
    depth : int
        Deepest nesting of the value tree.
    nodes : int
        Most nodes in one value tree.
    string_chars : int
        Longest string.
    arrays : int
        Most arrays in one frame.
    """

    frame_bytes: int = 256 * 2**20
    json_bytes: int = 8 * 2**20
    depth: int = 32
    nodes: int = 200_000
    string_chars: int = 100_000
    arrays: int = 10_000


DEFAULT_CAPS = Caps()


# ----------------------------------------------------------------------------- encode
class _Encoder:
    def __init__(self, caps: Caps) -> None:
        self.caps = caps
        self.arrays: dict[str, np.ndarray] = {}
        self.nodes = 0

    def array_ref(self, a: np.ndarray, where: str) -> str:
        if len(self.arrays) >= self.caps.arrays:
            raise BoundaryError(f"{where}: more than {self.caps.arrays} arrays")
        key = f"a{len(self.arrays)}"
        self.arrays[key] = a
        return key

    def __call__(self, value: Any, where: str, depth: int = 0) -> dict[str, Any]:
        self.nodes += 1
        if self.nodes > self.caps.nodes:
            raise BoundaryError(f"{where}: more than {self.caps.nodes} values in one message")
        if depth > self.caps.depth:
            raise BoundaryError(f"{where}: nested deeper than {self.caps.depth} levels")
        if value is None:
            return {"t": "none"}
        if isinstance(value, bool | np.bool_):
            if isinstance(value, np.bool_):
                return self.scalar(value, where)
            return {"t": "bool", "v": bool(value)}
        if isinstance(value, np.generic):
            return self.scalar(value, where)
        if isinstance(value, int):
            n = int.__index__(value)
            if not -_INT_LIMIT < n < _INT_LIMIT:
                raise BoundaryError(f"{where}: the integer is too large to be graded")
            return {"t": "int", "v": n}
        if isinstance(value, float):
            x = float.__float__(value)
            return {"t": "float", "v": x if math.isfinite(x) else repr(x)}
        if isinstance(value, str):
            s = str.__str__(value)
            if len(s) > self.caps.string_chars:
                raise BoundaryError(f"{where}: a string longer than {self.caps.string_chars}")
            return {"t": "str", "v": s}
        if isinstance(value, np.ndarray):
            a = _plain_array(value, where)
            return {
                "t": "array",
                "ref": self.array_ref(a, where),
                "dtype": a.dtype.str,
                "shape": list(a.shape),
            }
        if isinstance(value, list | tuple):
            kind = "tuple" if isinstance(value, tuple) else "list"
            items = list.__iter__(value) if isinstance(value, list) else tuple.__iter__(value)
            return {
                "t": kind,
                "v": [self(v, f"{where}[{i}]", depth + 1) for i, v in enumerate(items)],
            }
        if isinstance(value, dict):
            pairs = []
            for k, v in dict.items(value):
                if type(k) is not str:
                    raise BoundaryError(f"{where}: a dict key {type(k).__name__}, expected str")
                pairs.append([k, self(v, f"{where}[{k!r}]", depth + 1)])
            return {"t": "dict", "v": pairs}
        if isinstance(value, np.random.Generator):
            state = value.bit_generator.state
            return {"t": "rng", "state": self(state, f"{where}.state", depth + 1)}
        tag = _value_tag(value)
        if tag is not None:
            fields = [
                [f.name, self(getattr(value, f.name), f"{where}.{f.name}", depth + 1)]
                for f in dataclasses.fields(value)
            ]
            return {"t": "value", "type": tag, "fields": fields}
        raise BoundaryError(
            f"{where}: a {type(value).__name__} cannot be graded; return numbers, numpy arrays, "
            "lists, tuples or dicts of them"
        )

    def scalar(self, value: np.generic, where: str) -> dict[str, Any]:
        a = _plain_array(np.asarray(value), where)
        return {"t": "scalar", "ref": self.array_ref(a, where), "dtype": a.dtype.str}


def _plain_array(value: np.ndarray, where: str) -> np.ndarray:
    """A C-contiguous base-ndarray copy of the data, or BoundaryError for a refused dtype."""
    dtype = np.ndarray.__array__(value).dtype if isinstance(value, np.ndarray) else value.dtype
    _check_dtype(dtype, where)
    base = np.ndarray.view(value, np.ndarray) if isinstance(value, np.ndarray) else value
    # little-endian, as frames are: a big-endian array crosses as the same numbers
    return np.array(base, dtype=dtype.newbyteorder("<"), copy=True, order="C", subok=False)


def _check_dtype(dtype: np.dtype, where: str) -> None:
    if dtype.kind not in ARRAY_KINDS or dtype.itemsize > 8 or dtype.fields is not None:
        raise BoundaryError(
            f"{where}: an array of dtype {dtype} cannot be graded (bool, int or float only)"
        )


def _value_tag(value: Any) -> str | None:
    cls = type(value)
    spec = VALUE_TYPES.get(cls.__name__)
    if spec is None or cls.__module__ != spec[0] or not dataclasses.is_dataclass(value):
        return None
    return cls.__name__


def encode(value: Any, *, caps: Caps = DEFAULT_CAPS) -> tuple[dict[str, Any], dict[str, Any]]:
    """A value as ``(tree, arrays)``: a JSON-serialisable tree and the arrays it refers to.

    Raises
    ------
    BoundaryError
        The value, or something inside it, may not cross (the message says where: ``value``,
        ``value[0]``, ``value['key'].field``).
    """
    enc = _Encoder(caps)
    tree = enc(value, "value")
    return tree, dict(enc.arrays)


# ----------------------------------------------------------------------------- decode
class _Decoder:
    def __init__(self, arrays: dict[str, np.ndarray], caps: Caps) -> None:
        self.arrays, self.caps, self.nodes = arrays, caps, 0
        self.used: set[str] = set()  # each array once: a tree cannot multiply a frame's bytes

    def __call__(self, node: Any, where: str, depth: int = 0) -> Any:
        self.nodes += 1
        if self.nodes > self.caps.nodes or depth > self.caps.depth:
            raise BoundaryError(f"{where}: too many or too deeply nested values")
        if type(node) is not dict or type(node.get("t")) is not str:
            raise BoundaryError(f"{where}: not a value node")
        t = node["t"]
        v = node.get("v")
        if t == "none":
            return None
        if t == "bool" and type(v) is bool:
            return v
        if t == "int" and type(v) is int and -_INT_LIMIT < v < _INT_LIMIT:
            return v
        if t == "float":
            if type(v) is float or (type(v) is int and -_INT_LIMIT < v < _INT_LIMIT):
                return float(v)
            if v in ("nan", "inf", "-inf"):
                return float(v)
        if t == "str" and type(v) is str and len(v) <= self.caps.string_chars:
            return v
        if t in ("list", "tuple") and type(v) is list:
            items = [self(x, f"{where}[{i}]", depth + 1) for i, x in enumerate(v)]
            return items if t == "list" else tuple(items)
        if t == "dict" and type(v) is list:
            out: dict[str, Any] = {}
            for item in v:
                if type(item) is not list or len(item) != 2 or type(item[0]) is not str:
                    raise BoundaryError(f"{where}: malformed dict item")
                out[item[0]] = self(item[1], f"{where}[{item[0]!r}]", depth + 1)
            return out
        if t in ("array", "scalar"):
            return self.array(node, where, scalar=t == "scalar")
        if t == "rng":
            return _rebuild_rng(self(node.get("state"), f"{where}.state", depth + 1), where)
        if t == "value":
            return self.value(node, where, depth)
        raise BoundaryError(f"{where}: a {t!r} node that breaks the schema")

    def array(self, node: dict[str, Any], where: str, *, scalar: bool) -> Any:
        ref, dtype = node.get("ref"), node.get("dtype")
        if type(ref) is not str or ref not in self.arrays or type(dtype) is not str:
            raise BoundaryError(f"{where}: an array reference that is missing")
        if ref in self.used:
            raise BoundaryError(f"{where}: array {ref!r} is referred to twice")
        self.used.add(ref)
        a = self.arrays[ref]
        if a.dtype.str != dtype:
            raise BoundaryError(f"{where}: declared dtype {dtype}, found {a.dtype.str}")
        _check_dtype(a.dtype, where)
        if scalar:
            if a.shape != ():
                raise BoundaryError(f"{where}: a scalar of shape {a.shape}")
            return a[()]
        shape = node.get("shape")
        exact = type(shape) is list and all(type(n) is int for n in shape)
        if not exact or shape != list(a.shape):
            raise BoundaryError(f"{where}: declared shape {shape}, found {list(a.shape)}")
        return np.array(a, copy=True, subok=False)

    def value(self, node: dict[str, Any], where: str, depth: int) -> Any:
        tag, fields = node.get("type"), node.get("fields")
        if tag not in VALUE_TYPES or type(fields) is not list:
            raise BoundaryError(f"{where}: an unknown value type {tag!r}")
        module, name = VALUE_TYPES[tag]
        cls = getattr(importlib.import_module(module), name)
        known = {f.name for f in dataclasses.fields(cls)}
        kwargs: dict[str, Any] = {}
        for item in fields:
            if type(item) is not list or len(item) != 2 or item[0] not in known:
                raise BoundaryError(f"{where}: a {tag} with an unknown field")
            kwargs[item[0]] = self(item[1], f"{where}.{item[0]}", depth + 1)
        try:
            return cls(**kwargs)
        except (TypeError, ValueError) as exc:
            raise BoundaryError(f"{where}: not a valid {tag}: {exc}") from None


def _rebuild_rng(state: Any, where: str) -> np.random.Generator:
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in BIT_GENERATORS:
        raise BoundaryError(f"{where}: an unknown bit generator {name!r}")
    bitgen = getattr(np.random, name)()
    try:
        bitgen.state = state
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise BoundaryError(f"{where}: a malformed {name} state ({exc})") from None
    return np.random.Generator(bitgen)


def decode(tree: Any, arrays: dict[str, np.ndarray], *, caps: Caps = DEFAULT_CAPS) -> Any:
    """The value of an :func:`encode` tree (base types, base ndarrays, labkit value types).

    Raises
    ------
    BoundaryError
        The tree breaks the schema, or refers to arrays that are missing or mis-declared.
        Nothing else: the tree may come from the jail, so any other failure of the decoding
        (a constructor, numpy) is reported as a BoundaryError too.
    """
    try:
        return _Decoder(arrays, caps)(tree, "value")
    except BoundaryError:
        raise
    except RecursionError:
        raise BoundaryError("value: too deeply nested") from None
    except Exception as exc:  # never the grader's crash: the frame's fault
        raise BoundaryError(f"value: cannot be decoded ({type(exc).__name__}: {exc})") from None


# ----------------------------------------------------------------------------- frames
_DTYPE_STR = re.compile(r"\|b1|\|[iu]1|<[iu][248]|<f[248]")
"""The dtypes an array may have in a frame's table: little-endian bool, integers and floats."""

_MAX_NDIM = 32
"""Most dimensions of an array in a frame (numpy allows 64)."""


def _little_endian(a: np.ndarray) -> np.ndarray:
    """``a`` C-ordered with a little-endian dtype (the frame's byte order on every host)."""
    return np.asarray(a, dtype=a.dtype.newbyteorder("<"), order="C")


def pack_frame(
    meta: dict[str, Any], arrays: dict[str, np.ndarray], *, caps: Caps = DEFAULT_CAPS
) -> bytes:
    """One frame: a fixed header, a JSON part and the arrays' raw bytes.

    The JSON part is ``[meta, table]``, where ``table`` lists ``[key, dtype, shape]`` for each
    array (dtype as ``"<f8"``, ``"|b1"``, ...), in the order their C-ordered bytes follow.

    Raises
    ------
    BoundaryError
        An array of a dtype that may not cross, or a frame that would break a cap.
    """
    table, blobs = [], []
    for key, value in arrays.items():
        a = np.asarray(value)
        _check_dtype(a.dtype, f"array {key!r}")
        a = _little_endian(a)  # (ascontiguousarray would make 0-d arrays 1-d)
        table.append([str(key), a.dtype.str, list(a.shape)])
        blobs.append(a.tobytes())
    text = json.dumps([meta, table], allow_nan=False, separators=(",", ":")).encode("utf-8")
    n_data = sum(len(b) for b in blobs)
    if len(text) > caps.json_bytes or _HEAD.size + len(text) + n_data > caps.frame_bytes:
        raise BoundaryError(
            f"the message is too large ({len(text) + n_data} bytes; at most "
            f"{caps.frame_bytes} bytes may cross)"
        )
    return b"".join([_HEAD.pack(_MAGIC, len(text), n_data), text, *blobs])


def frame_lengths(head: bytes | bytearray, *, caps: Caps = DEFAULT_CAPS) -> tuple[int, int]:
    """``(json_bytes, data_bytes)`` announced by a frame's fixed header, checked against caps."""
    if len(head) != _HEAD.size:
        raise BoundaryError("a truncated frame header")
    magic, n_json, n_data = _HEAD.unpack(head)
    if magic != _MAGIC:
        raise BoundaryError("not a frame (bad magic)")
    if n_json > caps.json_bytes or _HEAD.size + n_json + n_data > caps.frame_bytes:
        raise BoundaryError(
            f"the message is too large ({n_json + n_data} bytes; at most {caps.frame_bytes} "
            "bytes may cross)"
        )
    return n_json, n_data


HEADER_BYTES = _HEAD.size
"""Size of a frame's fixed header, bytes."""


def unpack_frame(
    data: bytes | bytearray, *, caps: Caps = DEFAULT_CAPS
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The ``(meta, arrays)`` of a frame made by :func:`pack_frame`.

    Every table entry is checked before any byte is read as an array: a unique string key, a
    little-endian dtype string of :data:`ARRAY_KINDS` (:data:`_DTYPE_STR`; nothing else is
    even given to ``np.dtype``), a shape of at most 32 integers from 0 to
    ``caps.frame_bytes``, and sizes that add up to exactly the data announced. Arrays are
    then read-only views of ``data`` made by ``np.frombuffer`` (no container format, no
    unpickler: nothing in a frame can run code); :func:`decode` copies them into fresh base
    arrays.

    Raises
    ------
    BoundaryError
        The frame is malformed or breaks a cap.
    """
    n_json, n_data = frame_lengths(data[: _HEAD.size], caps=caps)
    if len(data) != _HEAD.size + n_json + n_data:
        raise BoundaryError("a frame whose length does not match its header")
    try:
        parts = json.loads(data[_HEAD.size : _HEAD.size + n_json].decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:  # ValueError: JSON, digits
        raise BoundaryError(f"a frame whose JSON is malformed ({exc})") from None
    if type(parts) is not list or len(parts) != 2 or type(parts[0]) is not dict:
        raise BoundaryError("a frame whose JSON is not [meta, table] with meta an object")
    meta, table = parts
    if type(table) is not list or len(table) > caps.arrays:
        raise BoundaryError(f"a frame whose array table is not a list of at most {caps.arrays}")
    try:
        return meta, _arrays(memoryview(data)[_HEAD.size + n_json :], table, caps)
    except BoundaryError:
        raise
    except Exception as exc:  # the table passed its checks, numpy still refused: the frame's fault
        raise BoundaryError(f"a malformed array ({type(exc).__name__}: {exc})") from None


def _arrays(data: memoryview, table: list[Any], caps: Caps) -> dict[str, np.ndarray]:
    """The arrays a frame's table declares, as read-only views of its data part."""
    out: dict[str, np.ndarray] = {}
    offset = 0
    for entry in table:
        if type(entry) is not list or len(entry) != 3:
            raise BoundaryError(f"an array table entry that is not [key, dtype, shape]: {entry!r}")
        key, dtype_str, shape = entry
        if type(key) is not str or key in out or len(key) > 64:
            raise BoundaryError(f"an array key that is not a new short string: {key!r}")
        if type(dtype_str) is not str or not _DTYPE_STR.fullmatch(dtype_str):
            raise BoundaryError(
                f"array {key!r}: dtype {dtype_str!r} may not cross (bool, int or float only)"
            )
        if (
            type(shape) is not list
            or len(shape) > _MAX_NDIM
            or any(type(n) is not int or not 0 <= n <= caps.frame_bytes for n in shape)
        ):
            raise BoundaryError(f"array {key!r}: a shape that is not a list of sizes: {shape!r}")
        dtype = np.dtype(dtype_str)
        count = math.prod(shape)
        size = count * dtype.itemsize
        if offset + size > len(data):
            raise BoundaryError(f"array {key!r}: the arrays are larger than the frame's data")
        view = np.frombuffer(data, dtype=dtype, count=count, offset=offset)
        out[key] = view.reshape(tuple(shape))
        offset += size
    if offset != len(data):
        raise BoundaryError(f"{len(data) - offset} bytes of the frame's data belong to no array")
    return out


# ----------------------------------------------------------------------------- pipes
# A frame's two ends: the worker reads and writes blocking (it has nothing else to do; the
# grader's deadlines stop it from outside), the grader by a deadline, never blocking past it.


def read_exact(fd: int, n: int) -> bytes:
    """``n`` bytes from ``fd``, blocking (the worker's end). ``EOFError`` when it ends first."""
    parts, got = [], 0
    while got < n:
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            raise EOFError
        parts.append(chunk)
        got += len(chunk)
    return b"".join(parts)


def write_all(fd: int, data: bytes) -> None:
    """Write all of ``data`` to ``fd``, blocking (the worker's end)."""
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def read_into(fd: int, view: memoryview, deadline: float) -> None:
    """Fill ``view`` from ``fd`` by ``deadline`` (``time.monotonic()``; the grader's end).

    No copies: a frame may be 256 MiB. ``TimeoutError`` when the deadline passes first,
    ``EOFError`` when the pipe ends first.
    """
    got, n = 0, len(view)
    while got < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError
        ready, _, _ = select.select([fd], [], [], left)
        if not ready:
            raise TimeoutError
        k = os.readv(fd, [view[got : got + min(n - got, 1 << 20)]])
        if not k:
            raise EOFError
        got += k


def write_before(fd: int, data: bytes, deadline: float) -> None:
    """Write all of ``data`` to the non-blocking ``fd`` by ``deadline`` (the grader's end).

    A reader that stopped reading makes this a ``TimeoutError``, never a hang.
    """
    view = memoryview(data)
    while view:
        try:
            n = os.write(fd, view)
        except BlockingIOError:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([], [fd], [], left)[1]:
                raise TimeoutError from None
            continue
        view = view[n:]


def read_frame(
    fd: int, *, caps: Caps = DEFAULT_CAPS, deadline: float | None = None
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The next frame on ``fd``: blocking without ``deadline`` (the worker), else by it.

    Raises
    ------
    BoundaryError
        The frame is malformed or breaks a cap (its header is checked before the rest is read).
    EOFError, TimeoutError
        The pipe ended, or the deadline passed, before the whole frame came.
    """
    if deadline is None:
        head = read_exact(fd, HEADER_BYTES)
        n_json, n_data = frame_lengths(head, caps=caps)
        return unpack_frame(head + read_exact(fd, n_json + n_data), caps=caps)
    first = bytearray(HEADER_BYTES)
    read_into(fd, memoryview(first), deadline)
    n_json, n_data = frame_lengths(bytes(first), caps=caps)
    frame = bytearray(HEADER_BYTES + n_json + n_data)
    frame[:HEADER_BYTES] = first
    read_into(fd, memoryview(frame)[HEADER_BYTES:], deadline)
    return unpack_frame(frame, caps=caps)


# ----------------------------------------------------------------------------- calls
def rekey(tree: Any, prefix: str) -> Any:
    """The tree with every array reference ``aN`` renamed ``<prefix>aN``."""
    if isinstance(tree, dict):
        out = {k: rekey(v, prefix) for k, v in tree.items()}
        if out.get("t") in ("array", "scalar") and isinstance(out.get("ref"), str):
            out["ref"] = prefix + out["ref"]
        return out
    if isinstance(tree, list):
        return [rekey(v, prefix) for v in tree]
    return tree


def encode_arguments(
    args: Any, kwargs: Any, *, caps: Caps = DEFAULT_CAPS
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """``(args tree, kwargs tree, arrays)`` of a call, in one frame's array table.

    The grader sends a call's arguments this way, and the worker sends them back (as the
    function left them) the same way: the arrays of ``args`` are keyed ``xaN``, those of
    ``kwargs`` ``kaN``.

    Raises
    ------
    BoundaryError
        An argument may not cross.
    """
    a_tree, a_arrays = encode(args, caps=caps)
    k_tree, k_arrays = encode(kwargs, caps=caps)
    arrays = {
        **{f"x{k}": v for k, v in a_arrays.items()},
        **{f"k{k}": v for k, v in k_arrays.items()},
    }
    return rekey(a_tree, "x"), rekey(k_tree, "k"), arrays
