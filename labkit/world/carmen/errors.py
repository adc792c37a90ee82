"""The error and warning types of the CARMEN reader.

Their ``__module__`` is the package, :mod:`labkit.world.carmen`, where they are imported from:
tracebacks, ``repr`` and pickles name ``labkit.world.carmen.CarmenFormatError`` and so on.
"""

from __future__ import annotations

__all__ = ["CarmenFormatError", "CarmenLogNotFoundError", "CarmenWarning"]

# The package's warnings are raised by a helper that read_carmen calls directly, and must name
# the line of read_carmen's caller: helper <- read_carmen <- caller.
_STACKLEVEL = 3


class CarmenFormatError(ValueError):
    """A CARMEN log line (or the whole file) cannot be read; names the file and line."""

    __module__ = "labkit.world.carmen"


class CarmenLogNotFoundError(FileNotFoundError):
    """The CARMEN log to read does not exist; ``filename`` is its path."""

    __module__ = "labkit.world.carmen"


class CarmenWarning(UserWarning):
    """A CARMEN log loaded, but part of it had to be guessed or carries no information."""

    __module__ = "labkit.world.carmen"
