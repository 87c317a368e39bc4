"""naodyn.dynamics.symbolic.entry_files, called directly (no derivation, so each case takes milliseconds): what each
kind of file is called, which files are read (only our own private regular files, never a FIFO waited on or a link
followed, even when the path is swapped between the check and the open), the size bound, and the atomic private
write. The oracle of each case is the file the test made with the operating system, and the reason in words the
module docstring of naodyn.dynamics.symbolic.cache promises; each message is compared whole, with the operating
system's own wording of the error (os.strerror), so a changed word or a reason swapped for another fails."""

from __future__ import annotations

import errno
import io
import os
import re
import socket
import stat
from pathlib import Path

import pytest
from deadline import deadline

from naodyn.dynamics.symbolic import entry_files
from naodyn.dynamics.symbolic.entry_files import Unusable, UnusableFolder

ROOT = os.geteuid() == 0


def private_file(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    os.chmod(path, 0o600)
    return path


def open_fds() -> set[str]:
    return set(os.listdir("/proc/self/fd"))


@pytest.fixture
def unix_socket(tmp_path):
    path = tmp_path / "socket"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(str(path))
    yield path
    s.close()


# ----------------------------------------------------------------------------------------------------------------
# kind: the words of each file type
# ----------------------------------------------------------------------------------------------------------------


def test_kind_names_each_file_the_system_made(tmp_path, unix_socket):
    regular = private_file(tmp_path / "file", b"x")
    folder = tmp_path / "folder"
    folder.mkdir()
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    link = tmp_path / "link"
    os.symlink(regular, link)
    made = {
        regular: "a regular file",
        folder: "a directory",
        fifo: "a FIFO",
        unix_socket: "a socket",
        link: "a symbolic link",
        Path("/dev/null"): "a character device",
    }
    for path, words in made.items():
        assert entry_files.kind(os.lstat(path).st_mode) == words, path


def test_kind_of_a_block_device_and_of_no_known_type():
    # No block device can be made without root; its mode is the documented S_IFBLK type bits (stat(7)).
    assert entry_files.kind(stat.S_IFBLK | 0o600) == "a block device"
    assert entry_files.kind(0o600) == "not a regular file"  # no type bits at all


# ----------------------------------------------------------------------------------------------------------------
# read_bytes: what is read, what is refused and why
# ----------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("size", [0, 1, (1 << 20) - 1, 1 << 20, (5 << 20) // 2])
def test_our_own_regular_file_is_read_whole(tmp_path, size):
    """Every byte, of any size up to the bound (around 1 MiB, and 2.5 MiB: far more than one buffer of the
    reader); an empty file is b"", not a miss."""
    data = os.urandom(size)
    path = private_file(tmp_path / "entry.json", data)
    before = open_fds()
    assert entry_files.read_bytes(path) == data
    assert open_fds() == before  # the descriptor is closed


def test_a_group_or_world_readable_file_is_read(tmp_path):
    """Only writing by others makes an entry unusable; reading by them does not."""
    path = private_file(tmp_path / "entry.json", b"{}")
    os.chmod(path, 0o644)
    assert entry_files.read_bytes(path) == b"{}"


@pytest.mark.parametrize(
    "flags", [("O_NOFOLLOW",), ("O_NONBLOCK",), ("O_CLOEXEC",), ("O_NOFOLLOW", "O_NONBLOCK", "O_CLOEXEC")]
)
def test_an_entry_is_read_where_the_system_lacks_an_open_flag(tmp_path, monkeypatch, flags):
    """O_NOFOLLOW, O_NONBLOCK and O_CLOEXEC are POSIX extras (Windows has none of them): where os lacks one, the
    entry is still opened read-only without it (lstat and fstat still refuse anything but a regular file)."""
    path = private_file(tmp_path / "entry.json", b'{"a": 1}')
    for flag in flags:
        monkeypatch.delattr(entry_files.os, flag)
    assert entry_files.read_bytes(path) == b'{"a": 1}'


def test_a_missing_entry_is_a_miss(tmp_path):
    assert entry_files.read_bytes(tmp_path / "absent.json") is None


def test_a_path_that_cannot_be_examined_is_named(tmp_path):
    blocker = private_file(tmp_path / "a-file", b"")
    with pytest.raises(Unusable) as caught:
        entry_files.read_bytes(blocker / "entry.json")
    assert str(caught.value) == f"the entry cannot be examined ({os.strerror(errno.ENOTDIR)})"
    assert not isinstance(caught.value, UnusableFolder)


@pytest.mark.parametrize("what", ["directory", "fifo", "socket", "symlink", "dangling-symlink", "device"])
def test_a_non_regular_entry_is_refused_by_its_kind(tmp_path, unix_socket, what):
    """Never opened: a FIFO is not waited on (the deadline), a link to a sound file is not followed."""
    target = private_file(tmp_path / "target.json", b"{}")
    path = tmp_path / "entry.json"
    if what == "directory":
        path.mkdir()
    elif what == "fifo":
        os.mkfifo(path)
    elif what == "socket":
        path = unix_socket
    elif what == "device":
        path = Path("/dev/null")
    else:
        os.symlink(target if what == "symlink" else tmp_path / "nothing", path)
    words = {
        "directory": "a directory",
        "fifo": "a FIFO",
        "socket": "a socket",
        "symlink": "a symbolic link",
        "dangling-symlink": "a symbolic link",
        "device": "a character device",
    }[what]
    with deadline(20), pytest.raises(Unusable) as caught:
        entry_files.read_bytes(path)
    assert str(caught.value) == f"the entry path is {words}, not a regular file"


@pytest.mark.parametrize("mode", [0o620, 0o602, 0o622, 0o666])
def test_an_entry_others_can_write_is_refused_with_its_mode(tmp_path, mode):
    path = private_file(tmp_path / "entry.json", b"{}")
    os.chmod(path, mode)
    with pytest.raises(Unusable) as caught:
        entry_files.read_bytes(path)
    assert str(caught.value) == f"the entry is writable by group or others (mode {mode:04o})"


def fake_stat(mode: int, uid: int) -> os.stat_result:
    """A stat result of (mode, ino, dev, nlink, uid, gid, size, atime, mtime, ctime), as os.stat_result takes it."""
    return os.stat_result((mode, 1, 1, 1, uid, 0, 0, 0, 0, 0))


def test_require_ours_refuses_another_owner_and_writing_by_others():
    me = os.geteuid()
    entry_files.require_ours(fake_stat(stat.S_IFREG | 0o600, me), "entry")
    entry_files.require_ours(fake_stat(stat.S_IFREG | 0o755, me), "entry")  # read and search by others: fine
    with pytest.raises(Unusable) as caught:
        entry_files.require_ours(fake_stat(stat.S_IFREG | 0o600, me + 1), "entry")
    assert str(caught.value) == f"the entry is owned by uid {me + 1}, not by the current user (uid {me})"
    for bits in (0o020, 0o002):
        with pytest.raises(Unusable) as caught:
            entry_files.require_ours(fake_stat(stat.S_IFDIR | 0o700 | bits, me), "folder")
        assert str(caught.value) == f"the folder is writable by group or others (mode {0o700 | bits:04o})"


@pytest.mark.skipif(not ROOT, reason="changing a file's owner needs root")
def test_an_entry_of_another_user_is_refused(tmp_path):
    path = private_file(tmp_path / "entry.json", b"{}")
    os.chown(path, 12345, 12345)
    with pytest.raises(Unusable, match=r"^the entry is owned by uid 12345, not by the current user"):
        entry_files.read_bytes(path)


def test_an_entry_longer_than_the_bound_is_refused_and_one_of_the_bound_read(tmp_path, monkeypatch):
    monkeypatch.setattr(entry_files, "MAX_ENTRY_BYTES", 10)
    at_bound = private_file(tmp_path / "ten.json", b"0123456789")
    assert entry_files.read_bytes(at_bound) == b"0123456789"
    longer = private_file(tmp_path / "eleven.json", b"0123456789a")
    with pytest.raises(Unusable) as caught:
        entry_files.read_bytes(longer)
    assert str(caught.value) == "the entry is 11 bytes long, more than 10"


def test_the_default_bound_is_64_mib():
    # The module's documented bound (the 12-joint thesis chain's entry is about 1 MB).
    assert entry_files.MAX_ENTRY_BYTES == 64 * 1024 * 1024


# ----------------------------------------------------------------------------------------------------------------
# read_bytes: the path changed after it was checked (what O_NOFOLLOW, O_NONBLOCK and fstat are for)
# ----------------------------------------------------------------------------------------------------------------
# read_bytes lstats the entry, then opens it through naodyn.fileio.files.open_regular, which looks at the path again
# (stat, not following a link), opens it (O_NOFOLLOW | O_NONBLOCK) and fstats the open file (a regular file, the
# inode it looked at, within the bound); read_bytes then checks the open file is ours (fstat) and reads at most the
# bound + 1 bytes. A concurrent process can change the path in two windows: after read_bytes' lstat (open_regular's
# stat sees it), or after every look at the path, right before the open (only the open's flags and the fstat can).


def hook(monkeypatch, window: str):
    """``(register, ran)``: ``register(change)`` runs ``change()`` once in ``window`` of read_bytes — "after lstat"
    (right after its lstat of the entry) or "before open" (right before os.open, after every look at the path) —
    as a concurrent process could; ``ran()`` tells whether it did."""
    changes: list = []

    def run():
        while changes:
            changes.pop()()

    if window == "after lstat":
        real_lstat = os.lstat

        def lstat(path, *args, **kwargs):
            st = real_lstat(path, *args, **kwargs)
            run()
            return st

        monkeypatch.setattr(entry_files.os, "lstat", lstat)
    else:
        real_open = os.open

        def opening(*args, **kwargs):
            run()
            return real_open(*args, **kwargs)

        monkeypatch.setattr(entry_files.os, "open", opening)
    return changes.append, lambda: not changes


@pytest.fixture(params=["after lstat", "before open"])
def swap(request, monkeypatch):
    """``(window, register)`` for each window (:func:`hook`); the test fails if the change never ran."""
    register, ran = hook(monkeypatch, request.param)
    yield request.param, register
    assert ran(), f"the change {request.param} never ran"


def test_a_link_swapped_in_is_not_followed(tmp_path, swap):
    """The file looked at is moved away and a link to it put in its place: the same inode behind the link. After
    lstat, open_regular's own stat (not following links) refuses it unopened; right before the open, only
    O_NOFOLLOW does (ELOOP). Either way it is named as a link, and no descriptor is left open."""
    window, register = swap
    path = private_file(tmp_path / "entry.json", b"{}")
    moved = tmp_path / "moved.json"

    def swap_in():
        os.rename(path, moved)
        os.symlink(moved, path)

    register(swap_in)
    before = open_fds()
    with pytest.raises(Unusable) as caught:
        entry_files.read_bytes(path)
    assert str(caught.value) == f"{path}: a symbolic link, not a regular file; not a naodyn cache entry"
    assert open_fds() == before


def test_a_fifo_swapped_in_is_not_waited_on(tmp_path, swap):
    """After lstat, open_regular's stat names the FIFO (never opened); right before the open, the open does not
    wait for a writer (O_NONBLOCK: else the deadline) and the fstat of the open FIFO refuses it; the descriptor is
    closed."""
    window, register = swap
    path = private_file(tmp_path / "entry.json", b"{}")

    def swap_in():
        path.unlink()
        os.mkfifo(path, 0o600)

    register(swap_in)
    before = open_fds()
    with deadline(20), pytest.raises(Unusable) as caught:
        entry_files.read_bytes(path)
    expected = {
        "after lstat": f"{path}: a FIFO, not a regular file; not a naodyn cache entry",
        "before open": f"{path}: replaced while it was opened (now a FIFO); not a naodyn cache entry",
    }[window]
    assert str(caught.value) == expected
    assert open_fds() == before


def test_another_file_swapped_in_is_refused_unless_every_check_is_made_on_it(tmp_path, swap):
    """Right before the open: the open file is not the inode looked at (fstat), refused, the descriptor closed.
    After lstat (before open_regular's look at the path), the other file is the one every check is made on — regular,
    not a link, within the bound (open_regular), ours and not writable by others (read_bytes' fstat) — and read, as
    it would have been had it been there first (the same checks refuse a bad one: the tests above and below)."""
    window, register = swap
    path = private_file(tmp_path / "entry.json", b"{}")
    other = private_file(tmp_path / "other.json", b"[]")
    register(lambda: os.replace(other, path))
    before = open_fds()
    if window == "after lstat":
        assert entry_files.read_bytes(path) == b"[]"
    else:
        with pytest.raises(Unusable) as caught:
            entry_files.read_bytes(path)
        assert (
            str(caught.value) == f"{path}: replaced while it was opened (now a regular file); not a naodyn cache entry"
        )
    assert open_fds() == before


def test_an_entry_made_writable_by_others_after_it_was_looked_at_is_refused(tmp_path, swap):
    """The same inode, its mode changed: only the fstat of the open file sees it."""
    window, register = swap
    path = private_file(tmp_path / "entry.json", b"{}")
    register(lambda: os.chmod(path, 0o602))
    with pytest.raises(Unusable) as caught:
        entry_files.read_bytes(path)
    assert str(caught.value) == "the entry is writable by group or others (mode 0602)"


@pytest.mark.parametrize("grown", [10, 11])
def test_an_entry_that_grows_past_the_bound_before_it_is_opened_is_refused(tmp_path, monkeypatch, swap, grown):
    """5 bytes at lstat, ``grown`` when opened: the fstat of the open file is checked against the bound (the entry's,
    passed to open_regular); to the bound exactly it is read whole."""
    window, register = swap
    monkeypatch.setattr(entry_files, "MAX_ENTRY_BYTES", 10)
    data = b"0123456789a"[:grown]
    path = private_file(tmp_path / "entry.json", data[:5])

    def grow():
        with open(path, "ab") as f:
            f.write(data[5:])

    register(grow)
    if grown <= 10:
        assert entry_files.read_bytes(path) == data
    else:
        with pytest.raises(Unusable) as caught:
            entry_files.read_bytes(path)
        assert str(caught.value) == f"{path}: larger than 10 bytes; not a naodyn cache entry"


@pytest.fixture
def after_fstat(monkeypatch):
    """``(register, offset)``: ``register(change)`` runs ``change()`` right after the first fstat of the open entry
    (open_regular's: after every check of the open file, its size included, before a byte is read); ``offset()`` is
    then how many bytes were taken from the file, read through a duplicate of that descriptor (the two share one
    file offset). The test fails if the change never ran."""
    real_fstat = os.fstat
    changes: list = []
    duplicates: list[int] = []

    def fstat(fd, *args, **kwargs):
        st = real_fstat(fd, *args, **kwargs)
        if changes:
            duplicates.append(os.dup(fd))
        while changes:
            changes.pop()()
        return st

    monkeypatch.setattr(entry_files.os, "fstat", fstat)
    yield changes.append, lambda: os.lseek(duplicates[0], 0, os.SEEK_CUR)
    for fd in duplicates:
        os.close(fd)
    assert duplicates and not changes, "the change after fstat never ran"


@pytest.mark.parametrize(
    ("bound", "size", "grown"),
    [(10, 5, 10), (10, 5, 11), (10, 5, 4 << 20), (3 << 19, 1 << 20, 2 << 20)],
    ids=["to the bound", "one byte past", "4 MiB past", "1 MiB to 2 MiB, bound 1.5 MiB"],
)
def test_an_entry_that_grows_past_the_bound_while_read_is_refused(
    tmp_path, monkeypatch, after_fstat, bound, size, grown
):
    """The file grows after its size was checked: the bound holds for what is read, not only for the size fstat saw.
    To the bound exactly it is read whole; past it, refused — and at most the bound + 1 bytes are asked for, so
    however far it grew no more than one buffer of the reader beyond that is taken from the file (4 MiB past a bound
    of 10 bytes). 1 MiB when checked, 2 MiB when read, a bound of 1.5 MiB: cut at the bound for a read of more than
    one buffer too."""
    register, offset = after_fstat
    monkeypatch.setattr(entry_files, "MAX_ENTRY_BYTES", bound)
    data = os.urandom(grown)
    path = private_file(tmp_path / "entry.json", data[:size])

    def grow():
        with open(path, "ab") as f:
            f.write(data[size:])

    register(grow)
    if grown <= bound:
        assert entry_files.read_bytes(path) == data
    else:
        with pytest.raises(Unusable) as caught:
            entry_files.read_bytes(path)
        assert str(caught.value) == f"the entry is longer than {bound} bytes"
    buffer = max(io.DEFAULT_BUFFER_SIZE, os.stat(path).st_blksize)
    assert offset() <= bound + 1 + buffer


@pytest.mark.skipif(not os.path.exists("/proc/self/mem"), reason="needs Linux's /proc/self/mem")
def test_a_read_error_is_named_and_the_descriptor_closed():
    """A real read error, no stand-in: /proc/self/mem is a regular file of our own (mode 0600, size 0), and reading
    it at offset 0 — an address never mapped — fails with EIO."""
    path = Path("/proc/self/mem")
    before = open_fds()
    with pytest.raises(Unusable) as caught:
        entry_files.read_bytes(path)
    assert str(caught.value) == f"the entry cannot be read ({os.strerror(errno.EIO)})"
    assert open_fds() == before


# ----------------------------------------------------------------------------------------------------------------
# check_folder and make_folder
# ----------------------------------------------------------------------------------------------------------------


def test_check_folder(tmp_path):
    assert entry_files.check_folder(tmp_path / "absent") is False
    folder = tmp_path / "folder"
    folder.mkdir(mode=0o755)
    os.chmod(folder, 0o755)
    assert entry_files.check_folder(folder) is True
    blocker = private_file(tmp_path / "a-file", b"")
    assert entry_files.check_folder(blocker / "below") is False  # ENOTDIR: nothing there
    with pytest.raises(UnusableFolder) as caught:
        entry_files.check_folder(blocker)
    assert str(caught.value) == "the folder path is a regular file, not a directory"
    os.chmod(folder, 0o775)
    with pytest.raises(UnusableFolder) as caught:
        entry_files.check_folder(folder)
    assert str(caught.value) == (
        f"the folder is writable by group or others (mode 0775); if nobody else could ever write it, "
        f"`chmod go-w {folder}` makes it usable"
    )


@pytest.mark.skipif(not ROOT, reason="changing a folder's owner needs root")
def test_a_folder_of_another_user_is_refused_without_the_chmod_hint(tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir(mode=0o777)
    os.chmod(folder, 0o777)
    os.chown(folder, 12345, 12345)
    with pytest.raises(UnusableFolder) as caught:
        entry_files.check_folder(folder)
    assert str(caught.value) == f"the folder is owned by uid 12345, not by the current user (uid {os.geteuid()})"


def test_a_folder_that_cannot_be_examined_is_named(tmp_path, monkeypatch):
    def failing_stat(path, *args, **kwargs):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr(entry_files.os, "stat", failing_stat)
    with pytest.raises(UnusableFolder) as caught:
        entry_files.check_folder(tmp_path)
    assert str(caught.value) == f"the folder cannot be examined ({os.strerror(errno.EACCES)})"


@pytest.mark.parametrize("umask", [0o000, 0o022, 0o077])
def test_make_folder_makes_0700_under_any_umask_and_its_parents(tmp_path, umask):
    folder = tmp_path / "a" / "b" / "cache"
    old = os.umask(umask)
    try:
        entry_files.make_folder(folder)
    finally:
        os.umask(old)
    assert folder.is_dir() and stat.S_IMODE(os.stat(folder).st_mode) == 0o700
    entry_files.make_folder(folder)  # an existing usable folder: kept
    assert stat.S_IMODE(os.stat(folder).st_mode) == 0o700


def test_make_folder_keeps_an_existing_usable_folder_as_it_is(tmp_path):
    folder = tmp_path / "cache"
    folder.mkdir()
    os.chmod(folder, 0o755)
    entry_files.make_folder(folder)
    assert stat.S_IMODE(os.stat(folder).st_mode) == 0o755


def test_make_folder_under_a_file_is_named(tmp_path):
    blocker = private_file(tmp_path / "a-file", b"")
    with pytest.raises(UnusableFolder) as caught:
        entry_files.make_folder(blocker / "cache")  # the parent is the file
    assert str(caught.value) == "the folder cannot be created (a file is in the way)"
    with pytest.raises(UnusableFolder) as caught:
        entry_files.make_folder(blocker / "below" / "cache")  # a parent to make below the file: ENOTDIR
    assert str(caught.value) == f"the folder cannot be created ({os.strerror(errno.ENOTDIR)})"


def test_make_folder_that_appears_meanwhile_as_a_file(tmp_path, monkeypatch):
    """A file made at the folder's path between the check and the mkdir (a concurrent process)."""
    folder = tmp_path / "cache"
    real_mkdir = os.mkdir

    def racing_mkdir(path, mode=0o777):
        private_file(Path(path), b"")
        return real_mkdir(path, mode)

    monkeypatch.setattr(entry_files.os, "mkdir", racing_mkdir)
    with pytest.raises(UnusableFolder) as caught:
        entry_files.make_folder(folder)
    assert str(caught.value) == "the folder cannot be created (a file is in the way)"


def test_make_folder_that_another_process_made_first_is_used(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    real_mkdir = os.mkdir

    def racing_mkdir(path, mode=0o777):
        real_mkdir(path, 0o700)
        return real_mkdir(path, mode)  # FileExistsError, as when the other process won

    monkeypatch.setattr(entry_files.os, "mkdir", racing_mkdir)
    entry_files.make_folder(folder)
    assert folder.is_dir()


# ----------------------------------------------------------------------------------------------------------------
# write_bytes
# ----------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("umask", [0o000, 0o022])
def test_write_bytes_writes_a_private_entry_and_its_folder(tmp_path, umask):
    path = tmp_path / "new" / "cache" / "entry.json"
    data = os.urandom(3 << 19)
    old = os.umask(umask)
    try:
        entry_files.write_bytes(path, data)
    finally:
        os.umask(old)
    assert path.read_bytes() == data and not path.is_symlink()
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert stat.S_IMODE(os.stat(path.parent).st_mode) == 0o700
    assert os.listdir(path.parent) == ["entry.json"]
    assert entry_files.read_bytes(path) == data  # and what it wrote, it reads


def test_write_bytes_replaces_an_entry_and_a_link_without_following_it(tmp_path):
    folder = tmp_path / "cache"
    entry_files.make_folder(folder)
    path = folder / "entry.json"
    entry_files.write_bytes(path, b"old")
    entry_files.write_bytes(path, b"new")
    assert path.read_bytes() == b"new"
    target = private_file(tmp_path / "elsewhere.json", b"theirs")
    path.unlink()
    os.symlink(target, path)
    entry_files.write_bytes(path, b"ours")
    assert not path.is_symlink() and path.read_bytes() == b"ours" and target.read_bytes() == b"theirs"


def test_the_temporary_file_is_hidden_named_after_the_entry_and_in_its_folder(tmp_path, monkeypatch):
    """While it is written the temporary file is ``.<entry name>.<random>.tmp`` beside the entry: a dot file (not
    listed as an entry), recognisable as this entry's if a crash leaves it, and on the same file system (so that
    os.replace is an atomic rename)."""
    folder = tmp_path / "cache"
    path = folder / "thesis-right-0123.json"
    seen: list[tuple[str, str, list[str]]] = []
    real_replace = os.replace

    def watched_replace(src, dst):
        seen.append((os.fspath(src), os.fspath(dst), sorted(os.listdir(folder))))
        return real_replace(src, dst)

    monkeypatch.setattr(entry_files.os, "replace", watched_replace)
    entry_files.write_bytes(path, b"{}")
    ((src, dst, listed),) = seen
    assert dst == os.fspath(path) and Path(src).parent == folder and listed == [Path(src).name]
    assert re.fullmatch(r"\.thesis-right-0123\.json\.[A-Za-z0-9_]+\.tmp", Path(src).name), src
    assert os.listdir(folder) == [path.name]


def test_a_failed_replace_is_named_by_the_system_s_reason_and_leaves_no_temporary_file(tmp_path):
    folder = tmp_path / "cache"
    entry_files.make_folder(folder)
    path = folder / "entry.json"
    path.mkdir()  # os.replace of a file onto a directory: EISDIR
    with pytest.raises(Unusable) as caught:
        entry_files.write_bytes(path, b"{}")
    assert str(caught.value) == f"the entry cannot be written ({os.strerror(errno.EISDIR)})"
    assert not isinstance(caught.value, UnusableFolder)
    assert os.listdir(folder) == ["entry.json"] and path.is_dir()


def test_a_failed_write_without_a_reason_is_named_by_the_error(tmp_path, monkeypatch):
    """An OSError without strerror (e.g. raised by a file-like layer) is named by its text."""

    def failing_replace(src, dst):
        raise OSError("the disk went away")

    monkeypatch.setattr(entry_files.os, "replace", failing_replace)
    folder = tmp_path / "cache"
    with pytest.raises(Unusable) as caught:
        entry_files.write_bytes(folder / "entry.json", b"{}")
    assert str(caught.value) == "the entry cannot be written (the disk went away)"
    assert os.listdir(folder) == []


def test_an_interrupted_write_removes_its_temporary_file_and_raises_on(tmp_path, monkeypatch):
    def interrupt(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(entry_files.os, "replace", interrupt)
    folder = tmp_path / "cache"
    with pytest.raises(KeyboardInterrupt):
        entry_files.write_bytes(folder / "entry.json", b"{}")
    assert os.listdir(folder) == []


def test_a_temporary_file_that_cannot_be_made_is_a_folder_problem(tmp_path, monkeypatch):
    def denied(*args, **kwargs):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr(entry_files.tempfile, "mkstemp", denied)
    with pytest.raises(UnusableFolder) as caught:
        entry_files.write_bytes(tmp_path / "cache" / "entry.json", b"{}")
    assert str(caught.value) == f"the folder is not writable ({os.strerror(errno.EACCES)})"


def test_write_bytes_into_a_refused_folder_writes_nothing(tmp_path):
    folder = tmp_path / "cache"
    folder.mkdir()
    os.chmod(folder, 0o777)
    with pytest.raises(UnusableFolder, match=r"^the folder is writable by group or others \(mode 0777\)"):
        entry_files.write_bytes(folder / "entry.json", b"{}")
    assert os.listdir(folder) == []


def test_the_folder_is_private_from_the_moment_it_is_made(tmp_path, monkeypatch):
    """mkdir itself gets mode 0700, so even under umask 0 nobody else can enter or write the folder in the instant
    before the chmod that guards against a stricter umask (the folder's mode is looked at when chmod is called)."""
    folder = tmp_path / "cache"
    seen = []
    real_chmod = os.chmod

    def watched_chmod(path, mode, *args, **kwargs):
        seen.append(stat.S_IMODE(os.stat(path).st_mode))
        return real_chmod(path, mode, *args, **kwargs)

    monkeypatch.setattr(entry_files.os, "chmod", watched_chmod)
    old = os.umask(0)
    try:
        entry_files.make_folder(folder)
    finally:
        os.umask(old)
    assert seen == [0o700] and stat.S_IMODE(os.stat(folder).st_mode) == 0o700


def test_a_folder_removed_right_after_it_was_made_is_named(tmp_path, monkeypatch):
    """What is there after the mkdir is examined again: a folder a concurrent process removed meanwhile is not
    written into."""
    folder = tmp_path / "cache"
    real_chmod = os.chmod

    def chmod_then_removed(path, mode, *args, **kwargs):
        real_chmod(path, mode, *args, **kwargs)
        os.rmdir(path)

    monkeypatch.setattr(entry_files.os, "chmod", chmod_then_removed)
    with pytest.raises(UnusableFolder) as caught:
        entry_files.make_folder(folder)
    assert str(caught.value) == "the folder cannot be created"
    assert not folder.exists()
