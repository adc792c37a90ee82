"""The worlds shipped with the kit, found by name in ``labkit/data/worlds/``.

A shipped world is a ``<name>.json`` file in the package data (:data:`labkit.data.WORLDS_DIR`,
documented in its README); :func:`available_worlds` lists them and :func:`world_path` turns a
name into its file. Reading and checking the file is :mod:`labkit.world.world_file`.
"""

from __future__ import annotations

from pathlib import Path

from labkit.data import WORLDS_DIR

__all__ = ["available_worlds", "world_path"]


def available_worlds() -> list[str]:
    """Names of the worlds shipped in ``labkit/data/worlds/``, sorted.

    Returns
    -------
    list of str
        The file names without ``.json``.

    Examples
    --------
    >>> {"lab_room", "office", "warehouse"} <= set(available_worlds())
    True
    """
    return sorted(p.stem for p in WORLDS_DIR.glob("*.json"))


def world_path(name: str) -> Path:
    """Path of a shipped world file by name (``"lab_room"``), or the name itself if it is a path.

    Parameters
    ----------
    name : str
        A shipped world's name, or a path: anything ending in ``.json`` or naming an existing
        file is taken as a path and returned unchanged.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FileNotFoundError
        Listing the shipped worlds, if ``name`` is neither.

    Examples
    --------
    >>> world_path("office").name
    'office.json'
    >>> world_path("my/own.json").as_posix()
    'my/own.json'
    """
    candidate = Path(name)
    if candidate.suffix == ".json" or candidate.exists():
        return candidate
    path = WORLDS_DIR / f"{name}.json"
    if not path.exists():
        raise FileNotFoundError(
            f"no world named {name!r}: expected {path}; shipped worlds are {available_worlds()}"
        )
    return path
