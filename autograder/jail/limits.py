"""The jail's types: its limits, what a run and a call come back as, and why a call failed.

Plain data only, standard library only: every other part of :mod:`autograder.jail` and the
grader (:mod:`autograder.plugin`, :mod:`autograder.grade`) import it; it imports nothing of the
kit.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "POISON_AFTER",
    "STARTUP_TIMEOUT",
    "CallOutcome",
    "JailWarning",
    "Kind",
    "Limits",
    "RunOutcome",
]

POISON_AFTER = 2
"""Crashes or timeouts after which a function is not called again (its later calls fail)."""
STARTUP_TIMEOUT = 60.0
"""Seconds a sandbox may take to start and import the kit, on top of the first cell's limit."""


class Kind(enum.StrEnum):
    """Why a call of a student's function, or a hidden test, did not pass: one vocabulary.

    A :class:`CallOutcome` has one of ``OK`` (it returned), ``ERROR``, ``NOT_IMPLEMENTED``,
    ``MISSING``, ``BOUNDARY``, ``TIMEOUT`` and ``CRASH``; a hidden test's outcome
    (:class:`autograder.plugin.TestOutcome`) also ``FAILED``. Members are strings (``"crash"``),
    so records, CSV and JSON carry them as such.
    """

    OK = ""
    """It passed (or the call returned)."""
    FAILED = "failed"
    """A wrong answer: the hidden test's assertion failed."""
    ERROR = "error"
    """The student's code raised."""
    NOT_IMPLEMENTED = "not_implemented"
    """The student's code raised ``NotImplementedError``: the exercise is not done yet."""
    MISSING = "missing"
    """The notebook defines no function by that name (or the name is not a function)."""
    BOUNDARY = "boundary"
    """What the function returned may not cross from the jail."""
    TIMEOUT = "timeout"
    """A deadline passed: the sandbox was killed from outside."""
    CRASH = "crash"
    """The worker's process ended (or broke the protocol) during the call."""


class JailWarning(UserWarning):
    """Only the fallback jail is available: student code is limited but not hidden from files."""


@dataclass(frozen=True)
class Limits:
    """Limits of one jailed notebook (times in seconds, sizes in MiB).

    Attributes
    ----------
    call_timeout : float
        Wall time of one call of a graded function.
    cell_timeout : float
        Wall time of one code cell while the notebook runs.
    notebook_timeout : float
        Wall time of one notebook: its cells plus every call, restarts included.
    memory_mb : int
        Address space of the process (``RLIMIT_AS``).
    processes : int
        ``RLIMIT_NPROC`` (enforced for a non-root grader; the seccomp filter refuses new
        processes anyway).
    file_mb : int
        Largest file the process may write (``RLIMIT_FSIZE``).
    open_files : int
        ``RLIMIT_NOFILE``.
    tmp_mb : int
        Size of the working folder: a tmpfs under bubblewrap (as is ``/dev/shm`` there); in the
        fallback a watchdog (:mod:`autograder.folder_watch`) kills the sandbox past it.
    output_kb : int
        stdout + stderr kept, KiB; the rest is drained and dropped.
    message_mb : int
        Largest frame that may cross the boundary.
    restarts : int
        Fresh workers allowed after crashes and timeouts, per notebook. Besides, a function that
        crashed or timed out twice is not called again (:data:`POISON_AFTER`), so that one
        broken function cannot use up the restarts of the others.
    """

    call_timeout: float = 30.0
    cell_timeout: float = 120.0
    notebook_timeout: float = 600.0
    memory_mb: int = 3072
    processes: int = 64
    file_mb: int = 64
    open_files: int = 256
    tmp_mb: int = 256
    output_kb: int = 64
    message_mb: int = 256
    restarts: int = 20

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ValueError(f"Limits.{f.name} must be a number > 0, found {value!r}")


@dataclass(frozen=True)
class RunOutcome:
    """What running the cells left: cell errors ``(index, exc_type, message, line)`` and names.

    ``names`` maps each public top-level name to ``(type name, callable)``.
    """

    errors: list[tuple[int, str, str, int | None]]
    names: dict[str, tuple[str, bool]]
    seconds: float


@dataclass(frozen=True)
class CallOutcome:
    """One call: its result and argument copies, or why it failed.

    Attributes
    ----------
    ok : bool
        The function returned and its result crossed the boundary.
    result, args, kwargs
        The decoded result, and (when asked) the arguments as the function left them.
    exc_type, message, where : str
        When not ok: the exception's class name (``"TimeoutError"``, ``"Crash"`` for the jail),
        a short message, and ``"cell 5, line 3"`` when known.
    kind : Kind
        :attr:`Kind.OK` when ok; else why not (a :class:`Kind`, itself a string).
    """

    ok: bool
    result: Any = None
    args: tuple[Any, ...] = ()
    kwargs: dict[str, Any] = field(default_factory=dict)
    exc_type: str = ""
    message: str = ""
    where: str = ""
    kind: Kind = Kind.OK
