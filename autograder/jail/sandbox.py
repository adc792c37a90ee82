"""The sandbox around one submission: is bubblewrap usable here, and what the sandbox is made of.

- :func:`sandbox_available` probes bubblewrap once per process; without it the fallback jail
  runs, and :func:`warn_fallback` says what it cannot stop (once per process), from what
  :func:`fallback_protections` finds on this kernel.
- :func:`make_root` lays out the sandbox's folder: a read-only ``bin`` with the worker and the
  modules it imports (:data:`SANDBOX_FILES`, the only code of the grader that goes in), and
  the working folder.
- :func:`host_command` is how the sandbox's host is started: its argv (bubblewrap's options go
  through a pipe, :func:`args_pipe`; the host's configuration over its control socket, so that
  no command line in the sandbox holds the grader's paths), its scrubbed environment, and in
  the fallback the Landlock paths it may read and write.

What is bound comes from :mod:`autograder.manifest`: the public package's folder (its data
included) and the Python installation; the instructors' packages are hidden wherever they are
installed. Imports: the standard library, :mod:`autograder.manifest` and the jail's own
:mod:`~autograder.jail.limits`, :mod:`~autograder.jail.fences` and
:mod:`~autograder.jail.seccomp`.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import warnings
from pathlib import Path
from typing import Any

from autograder import manifest
from autograder.jail import fences, seccomp
from autograder.jail.limits import JailWarning, Limits

__all__ = [
    "SANDBOX_FILES",
    "args_pipe",
    "fallback_protections",
    "host_command",
    "make_root",
    "sandbox_available",
    "warn_fallback",
]

REPO = manifest.REPO
_HERE = Path(__file__).resolve().parent
_AUTOGRADER = _HERE.parent
_ENV_KEEP = ("LANG", "LC_ALL", "TZ")

SANDBOX_FILES: dict[str, Path] = {
    "worker.py": _HERE / "worker.py",
    "boundary.py": _AUTOGRADER / "boundary.py",
    "cells.py": _AUTOGRADER / "cells.py",
    "fences.py": _HERE / "fences.py",
    "seccomp.py": _HERE / "seccomp.py",
}
"""Every file of the grader that goes into the sandbox (its ``bin`` folder), by its name there:
the worker and each module it imports, all self-contained (standard library, numpy, labkit)."""


# ----------------------------------------------------------------------------- the probe
@functools.cache
def sandbox_available() -> bool:
    """Whether ``bwrap`` exists and can create the namespaces the jail needs, here and now."""
    exe = shutil.which("bwrap")
    if exe is None or not sys.platform.startswith("linux"):
        return False
    try:
        probe = subprocess.run(
            [
                exe,
                "--ro-bind",
                "/",
                "/",
                "--unshare-all",
                "--die-with-parent",
                "--cap-drop",
                "ALL",
                "--",
                "/bin/true",
            ],
            capture_output=True,
            timeout=20,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return probe.returncode == 0


def fallback_protections() -> dict[str, Any]:
    """What the fallback jail adds to limits here: ``{"landlock": ABI or 0, "seccomp": bool}``.

    Landlock (Linux >= 5.13) fences files (read only what the sandbox would bind, write only the
    working folder), and from ABI 4 TCP, from ABI 6 signals to other processes; the seccomp
    filter (x86-64 Linux) refuses new processes, signals and ptrace aimed at other processes,
    and non-unix sockets. The worker reports what it actually applied
    (:attr:`Jail.protections`).
    """
    return {"landlock": int(fences.landlock_abi()), "seccomp": bool(seccomp.supported())}


@functools.cache
def warn_fallback() -> None:
    """The :class:`JailWarning` of the fallback jail: what it cannot stop here (once)."""
    found = fallback_protections()
    abi = found["landlock"]
    if abi >= 6:
        also = (
            f"Landlock (ABI {abi}) keeps it to its folder and the kit's files, without TCP or "
            "signals to other processes; a watchdog kills it when its folder holds more than "
            "tmp_mb (checked 5 times a second, so a burst between two looks is not bounded), "
            "but it can see other processes in /proc."
        )
    elif abi >= 1:
        also = (
            f"Landlock (ABI {abi}) keeps its files to its folder and the kit's, but this kernel's "
            "Landlock cannot fence the network or signals"
            + (" (the seccomp filter does)." if found["seccomp"] else ".")
        )
    else:
        also = "Without Landlock it can read and write every file the grader can" + (
            " (the seccomp filter still stops new processes, signals and the network)."
            if found["seccomp"]
            else " and use the network."
        )
    warnings.warn(
        "bubblewrap (bwrap) is not available or cannot create namespaces here: student code runs "
        "in the fallback jail (separate process group, resource limits, scrubbed environment, "
        f"temporary folder, solutions off sys.path). {also} Install bubblewrap to grade "
        "untrusted submissions.",
        JailWarning,
        stacklevel=3,
    )


# ----------------------------------------------------------------------------- what is bound
def _system_dirs() -> list[str]:
    """``/usr`` and the top-level library and binary folders that exist (not symlinks)."""
    out = ["/usr"]
    for top in ("/bin", "/lib", "/lib64", "/lib32", "/sbin"):
        if os.path.isdir(top) and not os.path.islink(top):
            out.append(top)
    return out


def _python_paths() -> list[str]:
    """The interpreter's standard library and site-packages folders, without the repository."""
    paths = [p for p in sys.path if p and os.path.isdir(p)]
    names = {"stdlib", "platstdlib", "purelib", "platlib"}
    keep = [sysconfig.get_paths()[n] for n in sorted(names)]
    dynload = [p for p in paths if p.endswith("lib-dynload")]
    zipped = [p for p in sys.path if p.endswith(".zip")]
    out: list[str] = []
    for p in [*zipped, *keep, *dynload]:
        if p not in out and Path(p).resolve() != REPO:
            out.append(p)
    return out


def _package_dir(name: str) -> Path | None:
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations))).resolve()


@functools.cache
def _mpl_template() -> str | None:
    """A folder with matplotlib's font cache, copied into each jail (saves seconds per start)."""
    try:
        import matplotlib

        cache = Path(matplotlib.get_cachedir())
        found = sorted(cache.glob("fontlist-*.json"))
    except Exception:
        return None
    if not found:
        return None
    folder = Path(tempfile.mkdtemp(prefix="labkit-mpl-"))
    for f in found:
        shutil.copy2(f, folder / f.name)
    folder.chmod(0o755)
    return str(folder)


def make_root() -> Path:
    """A new sandbox folder: ``bin`` (read-only copies of :data:`SANDBOX_FILES`) and ``work``."""
    root = Path(tempfile.mkdtemp(prefix="labkit-jail-"))
    bindir = root / "bin"
    bindir.mkdir()
    for name, source in SANDBOX_FILES.items():
        shutil.copy2(source, bindir / name)
    for p in (root, bindir, *bindir.iterdir()):
        p.chmod(0o755 if p.is_dir() else 0o644)
    (root / "work").mkdir()
    return root


# ----------------------------------------------------------------------------- the command
def host_command(
    root: Path, limits: Limits, *, sandbox: bool, ctrl_fd: int, preload: tuple[str, ...]
) -> tuple[list[str], dict[str, str], dict[str, Any], int | None]:
    """argv, environment and configuration of the sandbox's host, and bwrap's args fd.

    Nothing of the grader's paths is on a command line inside the sandbox (every process
    there can read ``/proc/<pid>/cmdline``): the host's configuration goes over its control
    socket, and bubblewrap reads its options from a pipe (``--args FD``), so the sandbox's
    pid 1 and its host both show only ``[bwrap --args N] python -I -S worker.py N`` (the
    interpreter's path, which the sandbox sees anyway).
    """
    public_dir = _package_dir(manifest.PUBLIC_PACKAGE)
    if public_dir is None:
        raise RuntimeError(f"{manifest.PUBLIC_PACKAGE} is not importable: the jail needs it")
    python = os.path.abspath(sys.executable)
    paths = _python_paths()
    if sandbox:
        bindir, workdir = "/jail/bin", "/jail/work"
        public_parent = str(public_dir.parent)
    else:
        bindir, workdir = str(root / "bin"), str(root / "work")
        # the public package's parent may hold the private ones: give it its own folder
        lib = root / "lib"
        lib.mkdir(exist_ok=True)
        if not (lib / manifest.PUBLIC_PACKAGE).exists():
            (lib / manifest.PUBLIC_PACKAGE).symlink_to(public_dir, target_is_directory=True)
        public_parent = str(lib)
    config: dict[str, Any] = {
        "host": {
            "ctrl_fd": ctrl_fd,
            "preload": list(preload),
            "scratch": ["/tmp", "/dev/shm"] if sandbox else [],
        },
        "workdir": workdir,
        "path": [public_parent, *(p for p in paths if Path(p).resolve() != public_dir.parent)],
        "mpl_template": "/jail/mpl" if sandbox else _mpl_template(),
        "limits": {
            "RLIMIT_FSIZE": int(limits.file_mb * 2**20),
            "RLIMIT_NOFILE": int(limits.open_files),
        },
    }
    env = _environment(workdir)
    worker = [python, "-I", "-S", f"{bindir}/worker.py", str(ctrl_fd)]
    if not sandbox:
        config["landlock"] = _landlock_paths(root, public_dir, paths)
        return worker, env, config, None
    bwrap, *options = _bwrap(root, limits, public_dir, paths, env)
    args_fd = args_pipe(options)  # bwrap takes only options from it: the command follows
    return [bwrap, "--args", str(args_fd), *worker], env, config, args_fd


def _environment(workdir: str) -> dict[str, str]:
    """The host's whole environment: a few locale variables of the grader's, and fixed ones."""
    env = {k: os.environ[k] for k in _ENV_KEEP if k in os.environ}
    env.update(
        PATH="/usr/bin:/bin",
        HOME=workdir,
        TMPDIR=workdir,
        MPLBACKEND="Agg",
        MPLCONFIGDIR=f"{workdir}/.matplotlib",
        PYTHONHASHSEED="0",
        PYTHONDONTWRITEBYTECODE="1",
        OPENBLAS_NUM_THREADS="1",
        OMP_NUM_THREADS="1",
        MKL_NUM_THREADS="1",
        NUMEXPR_NUM_THREADS="1",
        JUPYTER_PLATFORM_DIRS="1",
    )
    return env


def _landlock_paths(root: Path, public_dir: Path, paths: list[str]) -> dict[str, list[str]]:
    """What the fallback worker may read (the sandbox's binds) and write (its folder)."""
    read = [str(p) for p in _system_dirs()]
    read += [str(Path(sys.base_prefix).resolve()), str(Path(sys.prefix).resolve()), *paths]
    read += [str(public_dir), str(Path(sys.executable).parent)]
    read += [str(root / "bin"), str(root / "lib")]
    template = _mpl_template()
    if template:
        read.append(template)
    read += ["/proc/self", "/dev/urandom", "/dev/random", "/etc/ld.so.cache", "/etc/localtime"]
    write = [str(root / "work"), "/dev/null", "/dev/zero"]
    return {"read": list(dict.fromkeys(read)), "write": write}


def _bwrap(
    root: Path, limits: Limits, public_dir: Path, paths: list[str], env: dict[str, str]
) -> list[str]:
    """The bubblewrap command line; ``env`` is set inside (``--clearenv`` first)."""
    args = ["bwrap", "--unshare-all", "--die-with-parent", "--new-session"]
    args += ["--cap-drop", "ALL", "--hostname", "jail", "--clearenv"]
    # /tmp first: the binds below may live under /tmp (a clone in /tmp, a temporary venv),
    # and a later tmpfs on /tmp would hide them.
    args += ["--size", str(16 * 2**20), "--tmpfs", "/tmp"]
    binds: list[str] = ["/usr"]
    for top in ("/bin", "/lib", "/lib64", "/lib32", "/sbin"):
        if os.path.islink(top):
            args += ["--symlink", os.readlink(top), top]
        elif os.path.isdir(top):
            binds.append(top)
    prefix = Path(sys.base_prefix).resolve()
    venv = Path(sys.prefix).resolve()
    binds += [str(prefix), str(venv), *paths, str(public_dir)]
    binds.append(str(Path(sys.executable).parent))
    seen: set[str] = set()
    for b in binds:
        if b in seen or not os.path.exists(b):
            continue
        seen.add(b)
        args += ["--ro-bind", b, b]
    # Hide the instructors' packages wherever they are installed (a site-packages copy).
    for name in manifest.PRIVATE_PACKAGES:
        where = _package_dir(name)
        if where is not None and any(
            where == Path(b).resolve() or Path(b).resolve() in where.parents for b in seen
        ):
            args += ["--tmpfs", str(where)]
    args += ["--proc", "/proc", "--dev", "/dev"]
    # /dev/shm of the same size as the working folder (not half the RAM, as the /dev tmpfs
    # would give it), emptied with it between workers; /dev itself read-only
    tmp_bytes = str(int(limits.tmp_mb * 2**20))
    args += ["--size", tmp_bytes, "--tmpfs", "/dev/shm", "--remount-ro", "/dev"]
    args += ["--size", tmp_bytes, "--tmpfs", "/jail/work"]
    args += ["--ro-bind", str(root / "bin"), "/jail/bin"]
    template = _mpl_template()
    if template:
        args += ["--ro-bind", template, "/jail/mpl"]
    args += ["--chdir", "/jail/work"]
    for k, v in env.items():
        args += ["--setenv", k, v]
    return [*args, "--"]


def args_pipe(args: list[str]) -> int:
    """A pipe's read end holding ``args`` NUL-separated, for ``bwrap --args FD``."""
    data = b"".join(os.fsencode(a) + b"\0" for a in args)
    r, w = os.pipe()
    try:
        if len(data) > 60_000:  # a pipe holds 64 KiB: never block the grader on it
            raise RuntimeError(f"bubblewrap's arguments are too long ({len(data)} bytes)")
        os.write(w, data)
    except BaseException:
        os.close(r)
        raise
    finally:
        os.close(w)
    return r
