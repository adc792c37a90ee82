"""Session-wide guard: the kit's tests never read the team folder beside the checkout.

Everything the kit needs at run time ships inside it (``labkit.data``). An audit hook
(:func:`sys.addaudithook`) refuses, in every test process, any ``open`` or directory listing of a
path in the folder of that name next to the repository, so a test, a notebook helper or a
benchmark module that still looks there fails loudly here instead of passing on our machines
and skipping on everyone else's. (Notebooks run in their own kernels: ``test_self_contained``
checks their source instead.)
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

TEAM_FOLDER = str(Path(__file__).resolve().parents[2] / ("sha" + "red"))
_EVENTS = frozenset({"open", "os.listdir", "os.scandir", "glob.glob", "shutil.copytree"})


class OutsideTheKitError(RuntimeError):
    """A test read a file outside the kit, in the team folder next to the checkout."""


def _inside_team_folder(path: object) -> bool:
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    if not isinstance(path, str | os.PathLike):
        return False  # a file descriptor
    full = os.path.abspath(os.fspath(path))
    return full == TEAM_FOLDER or full.startswith(TEAM_FOLDER + os.sep)


def _refuse_team_folder(event: str, args: tuple[object, ...]) -> None:
    if event in _EVENTS and args and _inside_team_folder(args[0]):
        raise OutsideTheKitError(
            f"{event}({args[0]!r}): the kit read the team folder next to the checkout at run "
            "time; ship the file in labkit/data and read it through labkit.data instead"
        )


sys.addaudithook(_refuse_team_folder)
