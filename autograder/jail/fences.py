"""The fences a jailed process puts up around itself: rlimits, process flags and Landlock.

Each is applied by the process it fences (none can be lifted again): the sandbox's host takes
its file limits, no core dumps and non-dumpable (:func:`not_dumpable`: no worker reads its
memory through ``/proc``); each worker then its own rlimits (:func:`limit`), death with its
host (:func:`die_with_parent`), in the fallback jail Landlock (:func:`landlock`: files
readable only beneath what the sandbox would bind, writable only in its working folder; from
ABI 4 no TCP, from ABI 6 no signals out), and the seccomp filter of
:mod:`autograder.jail.seccomp`. Landlock is made with raw system calls (libc has no wrappers),
named here after ``<linux/landlock.h>``.

Standard library only, no imports of the kit: the jail copies this file next to its worker
(imported there as ``fences``); the grader imports it as :mod:`autograder.jail.fences` for
:func:`landlock_abi`.
"""

from __future__ import annotations

import ctypes
import os
import resource
import signal
import struct
import sys

__all__ = ["die_with_parent", "landlock", "landlock_abi", "limit", "not_dumpable"]

# <linux/prctl.h>
PR_SET_PDEATHSIG = 1
PR_SET_DUMPABLE = 4
PR_SET_NO_NEW_PRIVS = 38

# <asm/unistd_64.h> (the same numbers on every architecture but alpha: Landlock came after the
# system call tables were unified)
SYS_LANDLOCK_CREATE_RULESET = 444
SYS_LANDLOCK_ADD_RULE = 445
SYS_LANDLOCK_RESTRICT_SELF = 446

# <linux/landlock.h>
LANDLOCK_CREATE_RULESET_VERSION = 1 << 0
LANDLOCK_RULE_PATH_BENEATH = 1
ACCESS_FS_EXECUTE = 1 << 0
ACCESS_FS_WRITE_FILE = 1 << 1
ACCESS_FS_READ_FILE = 1 << 2
ACCESS_FS_READ_DIR = 1 << 3
ACCESS_FS_ABI1 = (1 << 13) - 1
"""The 13 file-system rights of ABI 1 (execute, write, read, read dir, remove, make ...)."""
ACCESS_FS_REFER = 1 << 13  # ABI 2
ACCESS_FS_TRUNCATE = 1 << 14  # ABI 3
ACCESS_FS_IOCTL_DEV = 1 << 15  # ABI 5
ACCESS_NET_BIND_TCP = 1 << 0  # ABI 4
ACCESS_NET_CONNECT_TCP = 1 << 1  # ABI 4
SCOPE_ABSTRACT_UNIX_SOCKET = 1 << 0  # ABI 6
SCOPE_SIGNAL = 1 << 1  # ABI 6
FILE_RIGHTS = (
    ACCESS_FS_EXECUTE
    | ACCESS_FS_WRITE_FILE
    | ACCESS_FS_READ_FILE
    | ACCESS_FS_TRUNCATE
    | ACCESS_FS_IOCTL_DEV
)
"""The rights that apply to a file (the others are a folder's): a rule on a file may hold only
these."""
READ_RIGHTS = ACCESS_FS_EXECUTE | ACCESS_FS_READ_FILE | ACCESS_FS_READ_DIR
"""What a readable path allows: read and execute files, list folders."""


def limit(name: str, value: int) -> None:
    """Lower rlimit ``name`` (``"RLIMIT_AS"``, ...) to ``value``, soft and hard.

    Never above the current hard limit; 0 (or a limit this system lacks) leaves it unchanged.
    """
    which = getattr(resource, name, None)
    if which is None or value <= 0:
        return
    _soft, hard = resource.getrlimit(which)
    value = value if hard == resource.RLIM_INFINITY else min(value, hard)
    try:
        resource.setrlimit(which, (value, value))
    except (ValueError, OSError):
        pass


def _libc() -> ctypes.CDLL:
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    return libc


def not_dumpable() -> None:
    """``PR_SET_DUMPABLE`` 0 (inherited by forks): nobody else reads this memory via ``/proc``."""
    if sys.platform.startswith("linux"):
        _libc().prctl(PR_SET_DUMPABLE, 0, 0, 0, 0)


def die_with_parent() -> None:
    """``SIGKILL`` this process when its parent dies (the seccomp filter keeps it so)."""
    if sys.platform.startswith("linux"):
        _libc().prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)


def landlock_abi() -> int:
    """The kernel's Landlock ABI version, 0 when Landlock is unavailable."""
    if not sys.platform.startswith("linux"):
        return 0
    try:
        abi = _libc().syscall(
            SYS_LANDLOCK_CREATE_RULESET,
            None,
            ctypes.c_size_t(0),
            ctypes.c_uint32(LANDLOCK_CREATE_RULESET_VERSION),
        )
    except (OSError, AttributeError):
        return 0
    return max(int(abi), 0)


def _ruleset_attr(abi: int) -> tuple[int, bytes]:
    """``struct landlock_ruleset_attr`` for ``abi``: the file rights it handles, and its bytes.

    The struct is 8 bytes up to ABI 3, 16 with the network, 24 with scopes.
    """
    fs = ACCESS_FS_ABI1
    if abi >= 2:
        fs |= ACCESS_FS_REFER
    if abi >= 3:
        fs |= ACCESS_FS_TRUNCATE
    if abi >= 5:
        fs |= ACCESS_FS_IOCTL_DEV
    net = ACCESS_NET_BIND_TCP | ACCESS_NET_CONNECT_TCP if abi >= 4 else 0
    scoped = SCOPE_ABSTRACT_UNIX_SOCKET | SCOPE_SIGNAL if abi >= 6 else 0
    size = 8 if abi < 4 else 16 if abi < 6 else 24
    return fs, struct.pack("QQQ", fs, net, scoped)[:size]


def landlock(read: list[str], write: list[str]) -> int:
    """Restrict this process with Landlock; the ABI applied, 0 if it could not be.

    Files: read (and execute) beneath ``read``, everything beneath ``write``, nothing else
    (ABI >= 1). TCP bind and connect refused (ABI >= 4). Signals to processes outside this
    one and abstract unix sockets refused (ABI >= 6). A path that does not exist is skipped.
    """
    abi = landlock_abi()
    if abi < 1:
        return 0
    libc = _libc()
    fs, attr_bytes = _ruleset_attr(abi)
    attr = ctypes.create_string_buffer(attr_bytes, len(attr_bytes))
    ruleset = libc.syscall(
        SYS_LANDLOCK_CREATE_RULESET, attr, ctypes.c_size_t(len(attr_bytes)), ctypes.c_uint32(0)
    )
    if ruleset < 0:
        return 0
    try:
        rules = [(p, READ_RIGHTS) for p in read] + [(p, fs) for p in write]
        for path, rights in rules:
            try:
                fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
            except OSError:
                continue
            try:
                if not os.path.isdir(path):
                    rights &= FILE_RIGHTS & fs
                # struct landlock_path_beneath_attr (packed): allowed_access, parent_fd
                rule = ctypes.create_string_buffer(struct.pack("=Qi", rights, fd), 12)
                libc.syscall(
                    SYS_LANDLOCK_ADD_RULE,
                    ctypes.c_int(ruleset),
                    ctypes.c_int(LANDLOCK_RULE_PATH_BENEATH),
                    rule,
                    ctypes.c_uint32(0),
                )
            finally:
                os.close(fd)
        if libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
            return 0
        if libc.syscall(SYS_LANDLOCK_RESTRICT_SELF, ctypes.c_int(ruleset), ctypes.c_uint32(0)):
            return 0
    finally:
        os.close(ruleset)
    return abi
