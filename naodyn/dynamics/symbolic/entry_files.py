"""The cache's files: only our own private regular files are read, and every entry is written whole or not at all
(module docstring of :mod:`naodyn.dynamics.symbolic.cache`). Every refusal is an :class:`Unusable` whose message is
the reason."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from naodyn.fileio.files import kind, open_regular

#: Largest entry read (the 12-joint thesis chain's is about 1 MB).
MAX_ENTRY_BYTES = 64 * 2**20


class Unusable(Exception):
    """An entry not used; the message is the reason."""


class UnusableFolder(Unusable):
    """A cache folder not used (nothing is read from or written to it)."""


def require_ours(st: os.stat_result, what: str) -> None:
    """Refuse a file or folder not owned by the current user, or writable by group or others."""
    if st.st_uid != os.geteuid():
        raise Unusable(f"the {what} is owned by uid {st.st_uid}, not by the current user (uid {os.geteuid()})")
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise Unusable(f"the {what} is writable by group or others (mode {stat.S_IMODE(st.st_mode):04o})")


def check_folder(folder: Path) -> bool:
    """True if ``folder`` is a usable cache folder, False if it does not exist; raises :class:`Unusable`."""
    try:
        st = os.stat(folder)
    except (FileNotFoundError, NotADirectoryError):
        return False
    except OSError as e:
        raise UnusableFolder(f"the folder cannot be examined ({e.strerror or e})") from None
    if not stat.S_ISDIR(st.st_mode):
        raise UnusableFolder(f"the folder path is {kind(st.st_mode)}, not a directory")
    try:
        require_ours(st, "folder")
    except Unusable as e:
        hint = ""
        if st.st_uid == os.geteuid():  # e.g. made by an older naodyn under umask 002: how to make it usable again
            hint = f"; if nobody else could ever write it, `chmod go-w {folder}` makes it usable"
        raise UnusableFolder(f"{e}{hint}") from None
    return True


def read_bytes(path: Path) -> bytes | None:
    """The entry's bytes, None if there is none; raises :class:`Unusable` for anything but our own regular file."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as e:
        raise Unusable(f"the entry cannot be examined ({e.strerror or e})") from None
    if not stat.S_ISREG(st.st_mode):
        raise Unusable(f"the entry path is {kind(st.st_mode)}, not a regular file")
    require_ours(st, "entry")
    if st.st_size > MAX_ENTRY_BYTES:
        raise Unusable(f"the entry is {st.st_size} bytes long, more than {MAX_ENTRY_BYTES}")
    with open_regular(path, Unusable, limit=MAX_ENTRY_BYTES, expected="naodyn cache entry", follow=False) as f:
        require_ours(os.fstat(f.fileno()), "entry")
        try:
            data = f.read(MAX_ENTRY_BYTES + 1)
        except OSError as e:
            raise Unusable(f"the entry cannot be read ({e.strerror or e})") from None
    if len(data) > MAX_ENTRY_BYTES:
        raise Unusable(f"the entry is longer than {MAX_ENTRY_BYTES} bytes")
    return data


def make_folder(folder: Path) -> None:
    """Create the cache folder (mode 0700; missing parents with the default mode) unless it exists and is usable."""
    if check_folder(folder):
        return
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        os.mkdir(folder, 0o700)
        os.chmod(folder, 0o700)  # the umask may have taken bits away; never more than 0700
    except FileExistsError:
        if not folder.is_dir():
            raise UnusableFolder("the folder cannot be created (a file is in the way)") from None
    except OSError as e:
        raise UnusableFolder(f"the folder cannot be created ({e.strerror or e})") from None
    if not check_folder(folder):  # examine what is there now, e.g. made by a concurrent process meanwhile
        raise UnusableFolder("the folder cannot be created")


def write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (a private temporary file in the same folder, moved into place with
    :func:`os.replace`), creating the folder (:func:`make_folder`); raises :class:`Unusable` (and leaves no temporary
    file) if it cannot."""
    make_folder(path.parent)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")  # mode 0600
    except OSError as e:
        raise UnusableFolder(f"the folder is not writable ({e.strerror or e})") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            raise Unusable(f"the entry cannot be written ({e.strerror or e})") from None
        raise
