"""One ``naodyn sweep`` per folder at a time: an exclusive lock on ``DIR/.naodyn-sweep.lock``.

:func:`held` takes the lock (``fcntl.flock``, ``LOCK_EX | LOCK_NB``: never waited for) before the sweep reads or
writes anything in its folder, and keeps it until the sweep ends; a second sweep into the same folder meanwhile is
refused at once with :class:`~naodyn.errors.OutputNotWritable` (one line: the folder, the process that holds it).
The operating system releases the lock when its process ends, however it ends (Ctrl-C, ``SIGKILL``, a crash): a
stale lock file never blocks a later sweep.

The lock file is removed when the lock is released (and the folder too, if the sweep made it and left it empty:
a refused sweep leaves the folder as it was). A process that opened the file just before it was removed would lock
a file no longer in the folder; so a lock counts only if the file locked is still the one at the path (same device
and inode), else the lock is taken again.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from naodyn.errors import OutputNotWritable

#: The lock file in a sweep's folder.
LOCK = ".naodyn-sweep.lock"
#: Attempts to lock a file that is still the one at the path (each fails only if another sweep removed it meanwhile).
_ATTEMPTS = 100


def _refused(out: Path, why: str) -> OutputNotWritable:
    return OutputNotWritable(f"cannot write --out {out}: {why}")


def _lock(path: Path, out: Path) -> int:
    """The descriptor of ``path``, created if need be, locked exclusively and still at ``path``."""
    for _ in range(_ATTEMPTS):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise _refused(out, f"cannot create its lock file {path.name} ({exc.strerror or exc})") from exc
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            os.close(fd)
            who = f" (process {holder})" if holder.isdigit() else ""
            raise _refused(
                out, f"another naodyn sweep{who} is running into it; wait for it to end, or give another --out"
            ) from None
        except OSError as exc:
            os.close(fd)
            raise _refused(out, f"cannot lock {path.name} ({exc.strerror or exc})") from exc
        try:
            now = os.stat(path, follow_symlinks=False)
        except FileNotFoundError:
            now = None
        opened = os.fstat(fd)
        if now is not None and (now.st_dev, now.st_ino) == (opened.st_dev, opened.st_ino):
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
            return fd
        os.close(fd)  # removed by the sweep that held it: lock the new one
    raise _refused(out, f"its lock file {path.name} keeps being replaced")


@contextlib.contextmanager
def held(out: Path) -> Iterator[Path]:
    """Hold the lock of the sweep folder ``out`` (made if missing) for the block (module docstring); yield ``out``."""
    made = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _refused(out, exc.strerror or str(exc)) from exc
    path = out / LOCK
    fd = _lock(path, out)
    try:
        yield out
    finally:
        with contextlib.suppress(OSError):
            path.unlink()
        os.close(fd)
        if made:
            with contextlib.suppress(OSError):
                out.rmdir()  # only if empty
