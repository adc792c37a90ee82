"""The worker's seccomp filter: which system calls student code may not make, by name.

:data:`RULES` lists the refused system calls (by name; :data:`SYSCALLS` has their x86-64
numbers) and what each gets: an errno, or an argument check of :data:`CHECKS` (the low 32 bits
of one argument against values, the worker's own pid among them). :func:`program` assembles
them into a classic BPF program, :func:`install` loads it into the calling process. In short:
no new processes (threads are fine), no leaving the process group, no signals, ptrace or
process memory access aimed at any process but itself, no System V or POSIX IPC that outlives
it, no changing another process's limits or scheduling, no SIGIO ownership, no sockets but
``AF_UNIX``, no io_uring, and no system call through another ABI (``int 0x80``, x32), which
would bypass every rule above.

Why a hand-written program and not libseccomp (``pyseccomp``): measured on the course machine
(Debian 12, libseccomp 2.5.4, Python 3.11), in a bubblewrap root laid out as the jail's,

- ``pyseccomp`` cannot load there: it finds the library with ``ctypes.util.find_library``,
  which reads ``/etc/ld.so.cache`` (the jail binds no ``/etc``), then spawns ``ldconfig`` and
  ``gcc`` (about 190 ms, inside the sandbox) and returns ``None``: ``RuntimeError: Unable to
  find libseccomp``. Binding ``libseccomp.so.2`` by its soname works, but nothing guarantees
  the library on a grading machine (neither Python nor bubblewrap needs it; Gradescope's image
  is not ours), and without it the worker would have no filter at all, or need this program as
  a second implementation of the same fence;
- libseccomp's ``SCMP_CMP_EQ`` compares all 64 bits of an argument while the kernel reads only
  the low 32 bits of an ``int`` one: with ``fcntl`` refused for ``cmd == F_SETOWN``,
  ``fcntl(fd, F_SETOWN | 1 << 32, ppid)`` went through (it returned 0) under a pyseccomp
  filter and was refused (``EPERM``) by this one, which loads the low word only
  (``tests/autograder/test_fences.py`` keeps that so);
- building and loading took 0.6 ms here against 0.75 to 9 ms with pyseccomp: no reason either
  way.

So the program stays, written from tables of names, checked rule by rule by
``tests/autograder/test_fences.py`` in both jails.

Standard library only, no imports of the kit: the jail copies this file next to its worker
(imported there as ``seccomp``); the grader imports it as :mod:`autograder.jail.seccomp` for
:func:`supported`.
"""

from __future__ import annotations

import ctypes
import errno
import os
import platform
import struct
import sys
from dataclasses import dataclass

__all__ = ["CHECKS", "RULES", "SELF", "SYSCALLS", "Check", "install", "program", "supported"]

SYSCALLS: dict[str, int] = {
    "ioctl": 16,
    "shmget": 29,
    "socket": 41,
    "clone": 56,
    "fork": 57,
    "vfork": 58,
    "kill": 62,
    "semget": 64,
    "msgget": 68,
    "fcntl": 72,
    "ptrace": 101,
    "setpgid": 109,
    "setsid": 112,
    "rt_sigqueueinfo": 129,
    "setpriority": 141,
    "sched_setparam": 142,
    "sched_setscheduler": 144,
    "prctl": 157,
    "tkill": 200,
    "sched_setaffinity": 203,
    "tgkill": 234,
    "mq_open": 240,
    "ioprio_set": 251,
    "rt_tgsigqueueinfo": 297,
    "prlimit64": 302,
    "process_vm_readv": 310,
    "process_vm_writev": 311,
    "sched_setattr": 314,
    "pidfd_send_signal": 424,
    "io_uring_setup": 425,
    "pidfd_open": 434,
    "clone3": 435,
}
"""x86-64 system call numbers (the kernel's ``arch/x86/entry/syscalls/syscall_64.tbl``, as in
``<asm/unistd_64.h>``) of every call the rules name."""

# Constants of the kernel's and libc's headers that the checks compare arguments with.
CLONE_THREAD = 0x00010000  # <linux/sched.h>
AF_UNIX = 1  # <sys/socket.h>
F_SETOWN, F_SETOWN_EX = 8, 15  # <asm-generic/fcntl.h>
FIOSETOWN, SIOCSPGRP = 0x8901, 0x8902  # <asm-generic/sockios.h>
PR_SET_PDEATHSIG = 1  # <linux/prctl.h>

SELF = "self"
"""Stands for the pid of the process that installs the filter, in :attr:`Check.values`."""

ALLOW = "ALLOW"
"""The verdict that lets a call through (any other verdict is an errno name)."""


@dataclass(frozen=True)
class Check:
    """A test of one argument's low 32 bits (the kernel reads an ``int``, so must the filter).

    ``matched`` when the argument equals one of ``values`` (with ``bits``: has the bits of the
    one value set), ``otherwise`` else; each an errno name or :data:`ALLOW`.
    """

    arg: int
    values: tuple[int | str, ...]
    matched: str
    otherwise: str
    bits: bool = False


CHECKS: dict[str, Check] = {
    # clone: a thread (CLONE_THREAD) is fine, a new process is not
    "THREAD_ONLY": Check(0, (CLONE_THREAD,), ALLOW, "EAGAIN", bits=True),
    # signals: itself only, not even its own group (its host is in it)
    "ITSELF": Check(0, (SELF,), ALLOW, "EPERM"),
    # limits and scheduling: the caller (pid 0) or itself
    "CALLER": Check(0, (0, SELF), ALLOW, "EPERM"),
    # F_SETOWN and F_SETOWN_EX would have the kernel signal another process for an fd (SIGIO)
    "NO_FCNTL_OWNER": Check(1, (F_SETOWN, F_SETOWN_EX), "EPERM", ALLOW),
    # FIOSETOWN and SIOCSPGRP: the same by ioctl
    "NO_IOCTL_OWNER": Check(1, (FIOSETOWN, SIOCSPGRP), "EPERM", ALLOW),
    # PR_SET_PDEATHSIG: the worker dies with its host, and stays so
    "NO_PDEATHSIG": Check(0, (PR_SET_PDEATHSIG,), "EPERM", ALLOW),
    # socket: AF_UNIX only
    "UNIX_ONLY": Check(0, (AF_UNIX,), ALLOW, "EAFNOSUPPORT"),
}
"""The argument checks of :data:`RULES`, by name."""

RULES: tuple[tuple[str, str], ...] = (
    ("fork", "EAGAIN"),  # a fork bomb fails at its first fork
    ("vfork", "EAGAIN"),
    ("clone3", "ENOSYS"),  # its flags are in memory, out of the filter's sight: glibc falls
    ("clone", "THREAD_ONLY"),  # back to clone, whose flags it can read
    ("kill", "ITSELF"),  # kill(pid, sig)
    ("tgkill", "ITSELF"),  # tgkill(tgid, tid, sig)
    ("rt_sigqueueinfo", "ITSELF"),  # rt_sigqueueinfo(tgid, ...)
    ("rt_tgsigqueueinfo", "ITSELF"),  # rt_tgsigqueueinfo(tgid, ...)
    ("tkill", "EPERM"),
    ("pidfd_send_signal", "EPERM"),
    ("pidfd_open", "EPERM"),
    ("ptrace", "EPERM"),  # the grader, in the fallback jail, would otherwise be within reach
    ("process_vm_readv", "EPERM"),
    ("process_vm_writev", "EPERM"),
    ("io_uring_setup", "ENOSYS"),  # its operations bypass seccomp
    ("setsid", "EPERM"),  # stay in the process group the grader kills
    ("setpgid", "EPERM"),  # (and setpgrp)
    ("prctl", "NO_PDEATHSIG"),
    ("shmget", "EPERM"),  # System V and POSIX IPC outlive the process, outside its limits
    ("semget", "EPERM"),
    ("msgget", "EPERM"),
    ("mq_open", "EPERM"),
    ("prlimit64", "CALLER"),  # another process's limits: the grader's, another student's
    ("sched_setaffinity", "CALLER"),
    ("sched_setscheduler", "CALLER"),
    ("sched_setparam", "CALLER"),
    ("sched_setattr", "CALLER"),
    ("setpriority", "EPERM"),  # its target may be a group or the user
    ("ioprio_set", "EPERM"),  # likewise
    ("fcntl", "NO_FCNTL_OWNER"),
    ("ioctl", "NO_IOCTL_OWNER"),
    ("socket", "UNIX_ONLY"),
)
"""Every refused system call and its verdict: an errno name or a :data:`CHECKS` name. Calls
not listed are allowed."""

# Classic BPF (<linux/filter.h>, <linux/bpf_common.h>) and seccomp (<linux/seccomp.h>).
BPF_LD_W_ABS = 0x00 | 0x00 | 0x20  # BPF_LD | BPF_W | BPF_ABS: A = 32-bit word at k
BPF_JEQ_K = 0x05 | 0x10 | 0x00  # BPF_JMP | BPF_JEQ | BPF_K: A == k
BPF_JGE_K = 0x05 | 0x30 | 0x00  # BPF_JMP | BPF_JGE | BPF_K: A >= k
BPF_JSET_K = 0x05 | 0x40 | 0x00  # BPF_JMP | BPF_JSET | BPF_K: A & k
BPF_RET_K = 0x06 | 0x00  # BPF_RET | BPF_K: return k
SECCOMP_RET_ALLOW = 0x7FFF0000
SECCOMP_RET_ERRNO = 0x00050000
AUDIT_ARCH_X86_64 = 0xC000003E  # EM_X86_64 | __AUDIT_ARCH_64BIT | __AUDIT_ARCH_LE
X32_SYSCALL_BIT = 0x40000000
# struct seccomp_data: int nr; __u32 arch; __u64 instruction_pointer; __u64 args[6]
DATA_NR, DATA_ARCH, DATA_ARGS = 0, 4, 16  # args[i] at 16 + 8 i, its low word first
PR_SET_NO_NEW_PRIVS, PR_SET_SECCOMP = 38, 22  # <linux/prctl.h>
SECCOMP_MODE_FILTER = 2  # <linux/seccomp.h>

ERRNO_RETURNS = ("EAGAIN", "ENOSYS", "EPERM", "EAFNOSUPPORT")
"""The errnos a verdict may name, in the order their return instructions are laid out."""

_Instruction = tuple[int, int, str | None, str | None]  # (code, k, jump if true, if false)


def supported() -> bool:
    """Whether this filter applies here: x86-64 Linux (its numbers and ABI checks are)."""
    return sys.platform.startswith("linux") and platform.machine() == "x86_64"


def _listing(me: int) -> list[_Instruction | str]:
    """The program as instructions and labels (a label names the next instruction)."""
    out: list[_Instruction | str] = [
        (BPF_LD_W_ABS, DATA_ARCH, None, None),
        (BPF_JEQ_K, AUDIT_ARCH_X86_64, None, "ENOSYS"),  # another ABI (int 0x80 is i386)
        (BPF_LD_W_ABS, DATA_NR, None, None),
        (BPF_JGE_K, X32_SYSCALL_BIT, "ENOSYS", None),  # the x32 ABI
    ]
    out += [(BPF_JEQ_K, SYSCALLS[name], verdict, None) for name, verdict in RULES]
    out.append((BPF_RET_K, SECCOMP_RET_ALLOW, None, None))
    for label, check in CHECKS.items():
        out += [label, (BPF_LD_W_ABS, DATA_ARGS + 8 * check.arg, None, None)]
        values = [me if v == SELF else int(v) for v in check.values]
        op = BPF_JSET_K if check.bits else BPF_JEQ_K
        for i, value in enumerate(values):
            last = i == len(values) - 1
            out.append((op, value, check.matched, check.otherwise if last else None))
    out += [ALLOW, (BPF_RET_K, SECCOMP_RET_ALLOW, None, None)]
    for name in ERRNO_RETURNS:
        out += [name, (BPF_RET_K, SECCOMP_RET_ERRNO | getattr(errno, name), None, None)]
    return out


def program(me: int) -> bytes:
    """The filter of :data:`RULES` for the process ``me``, as ``struct sock_filter`` bytes."""
    labels: dict[str, int] = {}
    instructions: list[_Instruction] = []
    for item in _listing(me):
        if isinstance(item, str):
            labels[item] = len(instructions)
        else:
            instructions.append(item)
    code = []
    for i, (op, k, jt, jf) in enumerate(instructions):

        def offset(label: str | None, i: int = i) -> int:
            jump = 0 if label is None else labels[label] - (i + 1)
            if not 0 <= jump <= 255:  # a BPF jump is one byte, forwards only
                raise ValueError(f"a jump to {label} of {jump} instructions")
            return jump

        code.append(struct.pack("HBBI", op, offset(jt), offset(jf), k))
    return b"".join(code)


def install() -> bool:
    """Load the filter into this process (for good, and its children's); whether it was.

    Sets ``no_new_privs`` first, as an unprivileged process must.
    """
    if not supported():
        return False
    code = program(os.getpid())

    class SockFprog(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]

    buf = ctypes.create_string_buffer(code)
    fprog = SockFprog(len(code) // 8, ctypes.cast(buf, ctypes.c_void_p))
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        return False
    return libc.prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, ctypes.byref(fprog), 0, 0) == 0
