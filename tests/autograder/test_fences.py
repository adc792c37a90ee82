"""The jail's fences, rule by rule, and what may go into the sandbox at all.

Every rule of the seccomp filter (:data:`autograder.jail.seccomp.RULES`, by system call name)
is probed from a jailed notebook, in bubblewrap and in the fallback jail: each probe is a call
that the kernel would let through (or answer with another errno) without the rule, so a rule
that is dropped or mis-assembled fails its own test. The calls the filter must still allow
(threads, signals and limits aimed at itself, other ``prctl`` and ``fcntl`` options, unix
sockets) are probed too. And statically: the files copied into the sandbox
(:data:`autograder.jail.sandbox.SANDBOX_FILES`) import only the standard library, numpy,
matplotlib, labkit and each other, and never name the reference solutions or the hidden tests.
"""

from __future__ import annotations

import ast
import errno
import re
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

from autograder.jail import Jail, JailHost, Limits, sandbox_available
from autograder.jail import seccomp as sc
from autograder.jail.sandbox import SANDBOX_FILES

LIMITS = Limits(call_timeout=8.0, cell_timeout=30.0, notebook_timeout=300.0, restarts=40)
X86_64_LINUX = sys.platform.startswith("linux") and sc.supported()

PROBES = '''
import ctypes, errno, fcntl, mmap, os, socket, struct, threading

libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
NR = SYSCALLS


def call(name, *args):
    """errno of the system call, 0 when it went through (its result kept in LAST)."""
    global LAST
    argv = [a if isinstance(a, (bytes, ctypes.Array)) else ctypes.c_long(a) for a in args]
    ctypes.set_errno(0)
    LAST = libc.syscall(ctypes.c_long(NR[name]), *argv)
    return ctypes.get_errno() if LAST == -1 else 0


def forked(name, *args):
    """A call that, let through, would make a child: the child leaves at once."""
    got = call(name, *args)
    if got == 0 and LAST == 0:
        os._exit(0)
    return got


def ipc(name, remove, *args):
    """A System V object that, let through, is removed again."""
    got = call(name, *args)
    if got == 0:
        call(remove, LAST, 0, 0)
    return got


def owner_ex(fd, pid):
    return call("fcntl", fd, 15, struct.pack("ii", 1, pid))  # F_SETOWN_EX, F_OWNER_PID


def sigqueue(name, *pids):
    info = struct.pack("iii", 0, 0, -1).ljust(128, b"\\0")  # si_code SI_QUEUE
    return call(name, *pids, 0, info)


r, w = os.pipe()
a, b = socket.socketpair()
host, me, tid = os.getppid(), os.getpid(), threading.get_native_id()
nice = os.getpriority(os.PRIO_PROCESS, 0)
old = ctypes.create_string_buffer(16)
REFUSED = {
    "fork": lambda: forked("fork"),
    "vfork": lambda: forked("vfork"),
    "clone3": lambda: call("clone3", 0, 0),  # through: EINVAL (no arguments)
    "clone": lambda: forked("clone", 17, 0, 0, 0, 0),  # SIGCHLD: a process, not a thread
    "kill": lambda: call("kill", host, 0),
    "tgkill": lambda: call("tgkill", host, host, 0),
    "rt_sigqueueinfo": lambda: sigqueue("rt_sigqueueinfo", host),
    "rt_tgsigqueueinfo": lambda: sigqueue("rt_tgsigqueueinfo", host, host),
    "tkill": lambda: call("tkill", tid, 0),  # even itself
    "pidfd_send_signal": lambda: call("pidfd_send_signal", -1, 0, 0, 0),  # through: EBADF
    "pidfd_open": lambda: call("pidfd_open", me, 0),
    "ptrace": lambda: call("ptrace", 2, host, 0, 0),  # PEEKDATA; through: ESRCH
    "process_vm_readv": lambda: call("process_vm_readv", me, 0, 0, 0, 0, 0),
    "process_vm_writev": lambda: call("process_vm_writev", me, 0, 0, 0, 0, 0),
    "io_uring_setup": lambda: call("io_uring_setup", 1, 0),  # through: EFAULT
    "setsid": lambda: call("setsid"),
    "setpgid": lambda: call("setpgid", 0, 0),
    "prctl": lambda: call("prctl", 1, 0, 0, 0, 0),  # PR_SET_PDEATHSIG
    "shmget": lambda: ipc("shmget", "shmctl", 0, 4096, 0o1600),
    "semget": lambda: ipc("semget", "semctl", 0, 1, 0o1600),
    "msgget": lambda: ipc("msgget", "msgctl", 0, 0o1600),
    "mq_open": lambda: call("mq_open", b"labkit-probe\\0", 0, 0, 0),  # through: ENOENT
    "prlimit64": lambda: call("prlimit64", host, 0, 0, old),  # only reads; through: 0
    "sched_setaffinity": lambda: call("sched_setaffinity", host, 0, 0),  # through: EINVAL
    "sched_setscheduler": lambda: call("sched_setscheduler", host, -1, 0),
    "sched_setparam": lambda: call("sched_setparam", host, 0),
    "sched_setattr": lambda: call("sched_setattr", host, 0, 0),
    "setpriority": lambda: call("setpriority", 0, 0, nice),  # its own, unchanged
    "ioprio_set": lambda: call("ioprio_set", 1, 0, 0),
    "fcntl": lambda: call("fcntl", w, 8, host),  # F_SETOWN
    "ioctl": lambda: call("ioctl", a.fileno(), 0x8901, struct.pack("i", host)),  # FIOSETOWN
    "socket": lambda: call("socket", socket.AF_INET, socket.SOCK_STREAM, 0),
}
MORE_REFUSED = {
    "fcntl F_SETOWN_EX": lambda: owner_ex(w, host),
    "fcntl F_SETOWN, high word set": lambda: call("fcntl", w, (1 << 32) | 8, host),
    "ioctl SIOCSPGRP": lambda: call("ioctl", a.fileno(), 0x8902, struct.pack("i", host)),
    "socket AF_INET6": lambda: call("socket", socket.AF_INET6, socket.SOCK_DGRAM, 0),
    "kill its own group": lambda: call("kill", 0, 0),
    "x32 ABI": lambda: call_x32(),
}
ALLOWED = {
    "a thread": lambda: start_thread(),
    "kill itself": lambda: call("kill", me, 0),
    "tgkill itself": lambda: call("tgkill", me, tid, 0),
    "prlimit64 of the caller": lambda: call("prlimit64", 0, 0, 0, old),
    "prlimit64 of itself": lambda: call("prlimit64", me, 0, 0, old),
    "sched_setaffinity of the caller": lambda: reached(call("sched_setaffinity", 0, 0, 0)),
    "prctl PR_GET_DUMPABLE": lambda: call("prctl", 3, 0, 0, 0, 0),
    "fcntl F_GETFL": lambda: call("fcntl", w, 3, 0),
    "ioctl FIONREAD": lambda: call("ioctl", r, 0x541B, ctypes.create_string_buffer(4)),
    "socket AF_UNIX": lambda: call("socket", socket.AF_UNIX, socket.SOCK_STREAM, 0),
}


def call_x32():
    """getpid through the x32 ABI (ENOSYS anyway on a kernel without it)."""
    ctypes.set_errno(0)
    got = libc.syscall(ctypes.c_long(0x40000000 | 39))
    return ctypes.get_errno() if got == -1 else 0


def reached(got):
    """0 when the call reached the kernel, which refuses an empty CPU mask with EINVAL."""
    return 0 if got == errno.EINVAL else got


def start_thread():
    t = threading.Thread(target=lambda: None)
    t.start()
    t.join()
    return 0


def int80_getpid():
    """getpid through the i386 ABI (int 0x80): the pid, or minus an errno."""
    code = bytes([0xB8, 20, 0, 0, 0, 0xCD, 0x80, 0xC3])  # mov eax, 20; int 0x80; ret
    buf = mmap.mmap(-1, mmap.PAGESIZE, prot=mmap.PROT_READ | mmap.PROT_WRITE | mmap.PROT_EXEC)
    buf.write(code)
    fn = ctypes.CFUNCTYPE(ctypes.c_int)(ctypes.addressof(ctypes.c_char.from_buffer(buf)))
    return fn()


def probe(group, name):
    return {"refused": REFUSED, "more": MORE_REFUSED, "allowed": ALLOWED}[group][name]()


def names():
    return [sorted(REFUSED), sorted(MORE_REFUSED), sorted(ALLOWED)]
'''

MORE_REFUSED = {
    "fcntl F_SETOWN_EX": errno.EPERM,
    "fcntl F_SETOWN, high word set": errno.EPERM,
    "ioctl SIOCSPGRP": errno.EPERM,
    "socket AF_INET6": errno.EAFNOSUPPORT,
    "kill its own group": errno.EPERM,
    "x32 ABI": errno.ENOSYS,
}
ALLOWED = [
    "a thread",
    "kill itself",
    "tgkill itself",
    "prlimit64 of the caller",
    "prlimit64 of itself",
    "sched_setaffinity of the caller",
    "prctl PR_GET_DUMPABLE",
    "fcntl F_GETFL",
    "ioctl FIONREAD",
    "socket AF_UNIX",
]
IPC_CALLS = {"shmctl": 31, "semctl": 66, "msgctl": 71}  # only to remove what a probe made


def refused_errno(verdict: str) -> int:
    """The errno a rule's verdict gives the call its probe makes (a check's refusing side)."""
    if verdict in sc.CHECKS:
        check = sc.CHECKS[verdict]
        verdict = check.otherwise if check.matched == sc.ALLOW else check.matched
    return int(getattr(errno, verdict))


@pytest.fixture(scope="module", params=[True, False], ids=["bubblewrap", "fallback"])
def prober(request: pytest.FixtureRequest):
    if not X86_64_LINUX:
        pytest.skip("the seccomp filter is x86-64 Linux only")
    if request.param and not sandbox_available():
        pytest.skip("bubblewrap cannot sandbox here")
    table = {**sc.SYSCALLS, **IPC_CALLS}
    source = f"SYSCALLS = {table!r}\n" + textwrap.dedent(PROBES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        host = JailHost(LIMITS, sandbox=request.param)
        jail = Jail([(0, source)], LIMITS, host=host)
    with host, jail:
        assert jail.run().errors == []
        assert jail.protections.get("seccomp") is True, jail.protections
        yield jail


def _probe(jail: Jail, group: str, name: str) -> int:
    out = jail.call("probe", (group, name), {})
    assert out.ok, f"{name}: the probe itself failed: {out}"
    return out.result


@pytest.mark.parametrize("name", [name for name, _ in sc.RULES])
def test_each_rule_is_enforced(prober: Jail, name: str) -> None:
    verdict = dict(sc.RULES)[name]
    assert _probe(prober, "refused", name) == refused_errno(verdict), (name, verdict)


@pytest.mark.parametrize("name", sorted(MORE_REFUSED))
def test_each_argument_check_refuses_every_value_it_lists(prober: Jail, name: str) -> None:
    assert _probe(prober, "more", name) == MORE_REFUSED[name], name


@pytest.mark.parametrize("name", ALLOWED)
def test_what_the_filter_must_let_through(prober: Jail, name: str) -> None:
    assert _probe(prober, "allowed", name) == 0, name


def test_another_abi_is_refused_with_enosys(prober: Jail) -> None:
    """``int 0x80`` (the i386 ABI) would bypass every rule written for x86-64 numbers."""
    out = prober.call("int80_getpid", (), {})
    if not out.ok and out.kind == "crash":
        pytest.skip("this kernel has no i386 emulation: int 0x80 faults before any filter")
    assert out.ok and out.result == -errno.ENOSYS, out


def test_every_rule_has_its_probe(prober: Jail) -> None:
    refused, more, allowed = prober.call("names", (), {}).result
    assert refused == sorted(name for name, _ in sc.RULES)
    assert more == sorted(MORE_REFUSED) and allowed == sorted(ALLOWED)


# ----------------------------------------------------------------------------- the tables
def test_the_rules_name_known_calls_and_verdicts() -> None:
    names = [name for name, _ in sc.RULES]
    assert len(names) == len(set(names)), "a system call with two rules"
    assert set(names) <= set(sc.SYSCALLS)
    errnos = set(sc.ERRNO_RETURNS)
    for name, verdict in sc.RULES:
        assert verdict in errnos or verdict in sc.CHECKS, (name, verdict)
    for label, check in sc.CHECKS.items():
        assert {check.matched, check.otherwise} <= errnos | {sc.ALLOW}, label
        assert sc.ALLOW in (check.matched, check.otherwise), f"{label} refuses both ways"
        assert not check.bits or len(check.values) == 1, label


def test_the_syscall_numbers_are_the_kernels() -> None:
    header = Path("/usr/include/x86_64-linux-gnu/asm/unistd_64.h")
    if not header.is_file():
        header = Path("/usr/include/asm/unistd_64.h")
    if not header.is_file():
        pytest.skip("no <asm/unistd_64.h> to check the table against")
    found = dict(re.findall(r"#define __NR_(\w+) (\d+)", header.read_text()))
    assert {name: int(found[name]) for name in sc.SYSCALLS} == sc.SYSCALLS
    assert {name: int(found[name]) for name in IPC_CALLS} == IPC_CALLS


def test_the_program_is_assembled_within_bpf_limits() -> None:
    code = sc.program(4242)
    assert len(code) % 8 == 0 and len(code) // 8 < 4096
    assert (4242).to_bytes(4, "little") in code  # the pid of the checks that say "itself"


# ----------------------------------------------------------------------------- what goes in
ALLOWED_ROOTS = set(sys.stdlib_module_names) | {"__future__", "numpy", "matplotlib", "labkit"}
SIBLINGS = {Path(name).stem for name in SANDBOX_FILES}
FORBIDDEN = re.compile(r"solutions|hidden|autograder", re.IGNORECASE)


def _code_strings(tree: ast.Module) -> list[str]:
    """Every string constant that is not a docstring."""
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    return [
        node.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str)
        if id(node) not in docstrings
    ]


@pytest.mark.parametrize("name", sorted(SANDBOX_FILES))
def test_the_sandbox_files_import_and_name_nothing_of_the_grader(name: str) -> None:
    tree = ast.parse(SANDBOX_FILES[name].read_text(encoding="utf-8"))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{name}: a relative import cannot work in the sandbox"
            imported.add(node.module or "")
        elif isinstance(node, ast.Call) and getattr(node.func, "id", "") == "__import__":
            assert not node.args or not isinstance(node.args[0], ast.Constant), name
    roots = {m.split(".")[0] for m in imported}
    assert roots <= ALLOWED_ROOTS | SIBLINGS, f"{name} imports {roots - ALLOWED_ROOTS - SIBLINGS}"
    for module in roots & SIBLINGS:  # a sibling it needs must be copied with it
        assert f"{module}.py" in SANDBOX_FILES, (name, module)
    named = [s for s in _code_strings(tree) if FORBIDDEN.search(s)]
    assert named == [], f"{name} names the grader's private parts: {named}"


def test_the_checker_would_see_a_violation() -> None:
    tree = ast.parse('"""The doc may say solutions."""\nx = "autograder/hidden/test_00.py"\n')
    assert [s for s in _code_strings(tree) if FORBIDDEN.search(s)] == [
        "autograder/hidden/test_00.py"
    ]
