"""World documents for the world-file tests: a small valid world and ways to break it.

:func:`mini_world` is a valid ``labkit-world/1`` document; the mutations (:func:`set_at`,
:func:`rename_at`, :func:`append_to`) change one field of a copy, and :func:`load_error` writes
the result to a file and returns the error :func:`labkit.world.worlds.load_world` raises
(:func:`mutated_error` does both); :func:`cases` turns a table of such cases into parameters.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from labkit.world.worlds import WorldFormatError, load_world


def mini_world() -> dict:
    """A valid 6 m x 4 m world: a closed room, a box, a polygon, a circle and a movable box."""
    return {
        "format": "labkit-world/1",
        "name": "mini",
        "description": "a small test world",
        "origin": [0.0, 0.0],
        "size": [6.0, 4.0],
        "walls": [
            {
                "points": [[0.5, 0.5], [5.5, 0.5], [5.5, 3.5], [0.5, 3.5]],
                "thickness": 0.1,
                "closed": True,
            }
        ],
        "obstacles": [
            {"type": "box", "center": [2.0, 2.0], "size": [0.5, 0.5], "angle": 0.3},
            {"type": "polygon", "points": [[3.0, 1.0], [3.6, 1.0], [3.3, 1.5]]},
            {"type": "circle", "center": [4.0, 2.5], "radius": 0.3},
        ],
        "movable_boxes": [
            {"center": [4.5, 1.2], "size": [0.4, 0.4], "angle": 0.0, "mass": 2.0, "friction": 0.4}
        ],
        "start_pose": [1.2, 1.2, 0.0],
    }


def write(tmp_path: Path, content: dict | str | bytes, name: str = "world.json") -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        text = content if isinstance(content, str) else json.dumps(content, indent=1)
        path.write_text(text, encoding="utf-8")
    return path


def load_error(tmp_path: Path, content: dict | str | bytes) -> tuple[Path, str]:
    path = write(tmp_path, content)
    with pytest.raises(WorldFormatError) as info:
        load_world(path)
    return path, str(info.value)


def mutated_error(tmp_path: Path, mutate) -> tuple[Path, str]:
    """The error of loading :func:`mini_world` after ``mutate`` changed a copy of it."""
    d = copy.deepcopy(mini_world())
    mutate(d)
    return load_error(tmp_path, d)  # written with json.dumps: NaN/Infinity become literals


def cases(table: list[tuple]) -> list:
    """``pytest.param`` rows of a table ``[(id, *values), ...]``, for ``parametrize``."""
    return [pytest.param(*values, id=name) for name, *values in table]


def set_at(path: str, value):
    """A mutation that sets d[path] (dotted, with [i] indices), or deletes it for DELETE."""

    def mutate(d: dict) -> None:
        keys: list = []
        for part in path.split("."):
            name, *idx = part.replace("]", "").split("[")
            keys.append(name)
            keys += [int(i) for i in idx]
        target = d
        for k in keys[:-1]:
            target = target[k]
        if value is DELETE:
            del target[keys[-1]]
        else:
            target[keys[-1]] = value

    return mutate


def rename_at(path: str, new_key: str):
    """A mutation that renames the key at the dotted ``path`` to ``new_key``."""

    def mutate(d: dict) -> None:
        *parent, key = path.split(".")
        target = d
        for part in parent:
            name, *idx = part.replace("]", "").split("[")
            target = target[name]
            for i in idx:
                target = target[int(i)]
        target[new_key] = target.pop(key)

    return mutate


def append_to(key: str, item):
    """A mutation that appends ``item`` to the top-level list ``key``."""

    def mutate(d: dict) -> None:
        d.setdefault(key, []).append(item)

    return mutate


#: Sentinel for set_at: delete the field instead of setting it.
DELETE = object()
