"""The jail: one separate, limited process per submission, which the grader talks to in plain data.

:class:`JailHost` starts one sandbox per submission: ``python -I -S worker.py``
(:mod:`autograder.jail.worker`, copied with the modules it imports into a read-only ``bin``
folder) in its own process group and session, which imports numpy, matplotlib and labkit once
and then forks a fresh worker for each notebook (and each restart), in milliseconds instead of
a second. :class:`Jail` asks the host for a worker, sends it the notebook's code cells (magics
already neutralised by :func:`autograder.notebook.code_of`), then calls the graded functions by
name. Only frames of :mod:`autograder.boundary` cross; stdout and stderr go to a pipe that is
drained, capped and never parsed; the exit code means nothing but "it died". Sharing the host
changes nothing a notebook can see: the host runs no student code, ends the previous worker
and empties the working folder before each fork, and every worker starts from the host's
pristine imports (``tests/autograder/test_jail_host.py``).

Two modes, chosen by :func:`sandbox_available`:

- **bubblewrap** (``bwrap``, Linux): new user, pid, network, IPC, UTS and cgroup namespaces, all
  capabilities dropped, an empty root with read-only binds of ``/usr``, the Python installation,
  the virtual environment and ``labkit`` (its public data included: ``labkit/data``, as in the
  student release; :mod:`autograder.manifest`), a size-limited ``tmpfs`` as working folder.
  ``solutions/``, ``autograder/``, the hidden tests, other students' files, the output folder and
  the network do not exist in there. The sandbox dies with the grader (``--die-with-parent``).
- **fallback** (no working ``bwrap``): the same worker, process group, limits and scrubbed
  environment, in a temporary working folder, with :mod:`solutions` and :mod:`autograder` off
  ``sys.path``, and, where the kernel has it, Landlock: files readable only beneath what the
  sandbox would bind, writable only in the working folder; from Landlock ABI 4 no TCP, from
  ABI 6 no signals to other processes (:func:`fallback_protections`). Without Landlock it can
  read and write any file the grader can. Either way it shares the host's disk (only the size
  of each file is limited) and sees its processes in ``/proc``: a :class:`JailWarning` says
  what it cannot stop, once per process. Install bubblewrap (``apt-get install bubblewrap``) to
  grade untrusted work.

In both modes the worker lowers its own rlimits before any student code runs (CPU time, address
space, processes, file size, open files) and, on x86-64 Linux, installs a seccomp filter that
refuses to create processes (threads are fine), so a fork bomb fails at its first fork, to
leave its process group, and to signal, trace or open non-unix sockets to anything but itself
(so that, in the fallback, the grader and the other students' workers are out of reach). The
grader enforces the deadlines from outside: per cell, per call and per notebook, with
``SIGKILL`` to the sandbox's process group (and, under bubblewrap, the whole pid namespace
with it); the next worker then gets a new sandbox. A notebook whose code is too large to send
(``Caps.json_bytes``) fails as a whole at once, with that reason, instead of crashing every
restart.

A call that crashes the worker (``os._exit``, a segfault, a deadline) fails alone: the next call
starts a fresh worker, which runs the cells again, skipping any cell that killed the previous
one (at most :attr:`Limits.restarts` times).

The parts, each a module of this package (what each may import is in its docstring):

========================  ==============================================================
:mod:`.limits`            the types: :class:`Limits`, :class:`RunOutcome`,
                          :class:`CallOutcome`, the outcome :class:`Kind`, the warning
:mod:`.sandbox`           the bubblewrap probe and the fallback's warning, the sandbox's
                          folder, the host's command line, binds and Landlock paths
:mod:`.host`              :class:`JailHost`: the sandbox's process, spawn, reap, kill
:mod:`.client`            :class:`Jail`: one notebook's cells and calls, restart policy
:mod:`.namespace`         :func:`jail_namespace`: what the hidden tests call
:mod:`.worker`            the program inside the sandbox: its host and the workers
:mod:`.fences`            rlimits, process flags and Landlock, applied inside
:mod:`.seccomp`           the seccomp filter, by system call name, applied inside
========================  ==============================================================

The last three run inside the sandbox (with :mod:`autograder.boundary` and
:mod:`autograder.cells`: :data:`~autograder.jail.sandbox.SANDBOX_FILES`) and import nothing of
the grader.

Examples
--------
>>> with Jail([(0, "def double(x):\\n    return 2 * x")]) as jail:  # doctest: +SKIP
...     jail.run().errors, jail.call("double", (21,), {}).result
([], 42)
"""

from __future__ import annotations

from autograder.jail.client import MAX_FAILED_STARTS, Jail
from autograder.jail.host import HOST_REPLY_TIMEOUT, PRELOAD, JailHost
from autograder.jail.limits import (
    POISON_AFTER,
    STARTUP_TIMEOUT,
    CallOutcome,
    JailWarning,
    Kind,
    Limits,
    RunOutcome,
)
from autograder.jail.namespace import NotCallable, RemoteFunction, jail_namespace
from autograder.jail.sandbox import REPO, fallback_protections, sandbox_available
from autograder.jail.sandbox import warn_fallback as _warn_fallback  # noqa: F401 (tests)

__all__ = [
    "HOST_REPLY_TIMEOUT",
    "MAX_FAILED_STARTS",
    "POISON_AFTER",
    "PRELOAD",
    "REPO",
    "STARTUP_TIMEOUT",
    "CallOutcome",
    "Jail",
    "JailHost",
    "JailWarning",
    "Kind",
    "Limits",
    "NotCallable",
    "RemoteFunction",
    "RunOutcome",
    "fallback_protections",
    "jail_namespace",
    "sandbox_available",
]
