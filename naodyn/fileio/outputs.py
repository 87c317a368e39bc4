"""Writing naodyn's outputs whole or not at all: every file and folder naodyn writes goes through this module.

* A single file (:func:`atomic_file`, :func:`write_text`): written under a temporary name in its own folder, then
  moved onto its name with :func:`os.replace` — a reader sees the old file or the new one, never a part.
* A folder of files (:func:`atomic_folder`, the folder of ``naodyn walk``): filled as a temporary sibling (same
  parent, so the same file system), then swapped in: the old folder is renamed to a backup sibling, the new one
  to the target, the backup removed (and put back if the second rename fails). The folder holds the old complete
  set of files or the new complete set, never a mix of two runs or a file cut short.

A temporary file or folder is removed on any exception, ``KeyboardInterrupt`` (Ctrl-C) included; the swap itself (a
few renames) defers SIGINT until it is done, so an interrupt either comes before it (the old files stay) or after it
(the new files are in place). Only ``SIGKILL`` or a power cut can leave a temporary sibling (``.NAME.tmp-*``) behind.

:func:`check_file` and :func:`check_folder` refuse an output that cannot be written — a folder where a file is
wanted, a path under a regular file, a read-only place — and a folder that is not naodyn's (non-empty, without the
``summary.json`` of an earlier walk), with :class:`~naodyn.errors.OutputNotWritable` naming the path and why. The
command line calls them before it computes anything; the writers call them again when they start.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import stat
import tempfile
import threading
import uuid
from collections.abc import Collection, Iterator
from pathlib import Path

from naodyn.errors import OutputNotWritable

#: The file that marks a folder as the output of an earlier ``naodyn walk`` (which :func:`atomic_folder` replaces).
MARKER = "summary.json"


def _refuse(what: str, path: Path, why: str) -> OutputNotWritable:
    return OutputNotWritable(f"cannot write {what} {path}: {why}")


def _existing_ancestor(path: Path) -> Path:
    """The nearest ancestor of ``path`` that exists (a folder, or a regular file in the way)."""
    parent = path.parent
    while not parent.exists() and not parent.is_symlink() and parent != parent.parent:
        parent = parent.parent
    return parent


def _check_place(what: str, path: Path) -> None:
    """Refuse ``path`` if its nearest existing ancestor is not a folder or new entries cannot be made in it."""
    ancestor = _existing_ancestor(path)
    if not ancestor.is_dir():
        raise _refuse(what, path, f"{ancestor} is {'a file, ' if ancestor.is_file() else ''}not a folder")
    try:
        with tempfile.TemporaryFile(dir=ancestor):  # a real write: catches read-only file systems, even as root
            pass
    except OSError as exc:
        raise _refuse(what, path, f"cannot create files in {ancestor} ({exc.strerror or exc})") from exc


def check_file(path: str | Path, what: str = "output file") -> Path:
    """``path`` as a :class:`~pathlib.Path` if a file can be written there; else raise
    :class:`~naodyn.errors.OutputNotWritable` naming ``what`` (e.g. ``--out``), the path and why."""
    path = Path(path)
    if path.is_dir():
        raise _refuse(what, path, "it is a folder; give a file name")
    if path.exists() and not path.is_file():
        raise _refuse(what, path, "it exists and is not a regular file")
    _check_place(what, path)
    return path


def _holds_cwd(path: Path) -> bool:
    cwd = Path.cwd().resolve()
    return path == cwd or path in cwd.parents


def check_folder(
    path: str | Path, what: str = "output folder", marker: str = MARKER, ignore: Collection[str] = ()
) -> Path:
    """``path`` as a :class:`~pathlib.Path` if :func:`atomic_folder` may write it: new, empty (but for entries named
    in ``ignore``, e.g. a lock file), or an earlier output folder (holding ``marker``); else raise
    :class:`~naodyn.errors.OutputNotWritable` naming ``what``, the path and why. A non-empty folder without
    ``marker`` is someone else's and is never replaced."""
    path = Path(path)
    real = path.resolve()
    if path.exists():
        if not path.is_dir():
            raise _refuse(what, path, "it exists and is not a folder")
        if _holds_cwd(real):
            raise _refuse(what, path, "it is the current folder or holds it; give a folder inside it")
        try:
            occupied = any(entry.name not in ignore for entry in real.iterdir())
        except OSError as exc:
            raise _refuse(what, path, f"cannot list it ({exc.strerror or exc})") from exc
        if occupied and not (real / marker).is_file():
            raise _refuse(
                what,
                path,
                f"it is a non-empty folder without a {marker}, not the output of an earlier naodyn walk; "
                "refusing to replace it (give a new or empty folder)",
            )
    _check_place(what, path)
    return path


def _mode(existing: Path, default: int) -> int:
    """The permission bits for a new file or folder: those of the one it replaces, else ``default`` less the umask
    (:func:`tempfile.mkstemp` and :func:`tempfile.mkdtemp` make them private)."""
    try:
        return stat.S_IMODE(existing.stat().st_mode)
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return default & ~mask


@contextlib.contextmanager
def _uninterrupted() -> Iterator[list[int]]:
    """Defer SIGINT (Ctrl-C) while the block runs; yields the list of signals received so far (the block may check
    it); re-delivers a deferred SIGINT to the previous handler (``KeyboardInterrupt``) when the block ends.
    Outside the main thread, signals are not delivered to this thread anyway: the block simply runs."""
    if threading.current_thread() is not threading.main_thread():
        yield []
        return
    received: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    try:
        yield received
    finally:
        signal.signal(signal.SIGINT, previous)
        if received:
            if callable(previous):
                previous(signal.SIGINT, None)
            elif previous == signal.SIG_DFL:
                raise KeyboardInterrupt


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; return those created, deepest first (to remove on failure)."""
    missing = []
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    for p in reversed(missing):
        p.mkdir(exist_ok=True)
    return missing


def _remove_empty(folders: list[Path]) -> None:
    for p in folders:
        with contextlib.suppress(OSError):
            p.rmdir()


@contextlib.contextmanager
def atomic_file(path: str | Path, what: str = "output file") -> Iterator[Path]:
    """Yield a temporary path next to ``path`` (same folder, same suffix) to write; when the block ends without an
    exception, move it onto ``path`` (:func:`os.replace`), else remove it. Missing parent folders are made (and
    removed again on failure); a symbolic link at ``path`` is written through. Raises
    :class:`~naodyn.errors.OutputNotWritable` if ``path`` cannot be written."""
    target = check_file(path, what).resolve()
    created = _make_parents(target.parent)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{target.stem}.tmp-", suffix=target.suffix, dir=target.parent)
    except OSError as exc:
        _remove_empty(created)
        raise _refuse(what, Path(path), exc.strerror or str(exc)) from exc
    os.close(fd)
    tmp = Path(name)
    try:
        os.chmod(tmp, _mode(target, 0o666))
        yield tmp
        with _uninterrupted() as received:  # a Ctrl-C that came just now is raised when the block ends
            if not received:
                try:
                    os.replace(tmp, target)
                except OSError as exc:
                    raise _refuse(what, Path(path), exc.strerror or str(exc)) from exc
    except BaseException:
        with _uninterrupted():
            tmp.unlink(missing_ok=True)
            _remove_empty(created)
        raise


def write_text(path: str | Path, text: str, what: str = "output file", encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (:func:`atomic_file`); return ``path``."""
    with atomic_file(path, what) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(path)


@contextlib.contextmanager
def atomic_folder(path: str | Path, what: str = "output folder", marker: str = MARKER) -> Iterator[Path]:
    """Yield a new, empty temporary sibling folder of ``path`` to fill; when the block ends without an exception,
    swap it in for ``path`` (see the module), else remove it. ``path`` must pass :func:`check_folder` (checked when
    the block starts and again before the swap: a folder that became someone else's meanwhile is not replaced)."""
    check_folder(path, what, marker)
    target = Path(path).resolve()
    created = _make_parents(target.parent)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
    except OSError as exc:
        _remove_empty(created)
        raise _refuse(what, Path(path), exc.strerror or str(exc)) from exc
    try:
        os.chmod(tmp, _mode(target, 0o777))
        yield tmp
        with _uninterrupted() as received:  # a Ctrl-C that came just now is raised when the block ends
            check_folder(path, what, marker)
            if not received:
                _swap(tmp, target, what, Path(path))
    except BaseException:
        with _uninterrupted():
            shutil.rmtree(tmp, ignore_errors=True)
            _remove_empty(created)
        raise


def _swap(new: Path, target: Path, what: str, shown: Path) -> None:
    """Rename ``new`` to ``target``, moving an existing ``target`` out of the way first and back on failure."""
    backup = None
    if target.exists():
        backup = target.with_name(f".{target.name}.old-{uuid.uuid4().hex[:8]}")
        try:
            os.rename(target, backup)
        except OSError as exc:
            raise _refuse(what, shown, f"cannot move the earlier output aside ({exc.strerror or exc})") from exc
    try:
        os.rename(new, target)
    except OSError as exc:
        if backup is not None:
            os.rename(backup, target)
        raise _refuse(what, shown, exc.strerror or str(exc)) from exc
    if backup is not None:
        shutil.rmtree(backup, ignore_errors=True)


__all__ = ["MARKER", "atomic_file", "atomic_folder", "check_file", "check_folder", "write_text"]
