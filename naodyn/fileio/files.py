"""Reading naodyn's files: the arrays of an ``.npz`` (:func:`read_arrays`) and their checks (:class:`NpzFields`),
the text or lines of a text file (:func:`read_text`, :func:`read_lines`). Whatever is wrong with a file — empty,
truncated by an interrupted write, not a zip archive, a damaged member, pickled objects, a field of the wrong kind or
shape — raises the caller's error type (:class:`~naodyn.sim.result.InvalidResultFile`, ``InvalidExportFile``) on one
line that names the file and the field.

Every file is opened by :func:`open_regular`, the one way naodyn opens an input (the symbolic cache's entries
too): without waiting (``O_NONBLOCK``: a FIFO opens at once rather than waiting for a writer) and then only if the
open file is a regular file (``fstat``: a FIFO, a device such as ``/dev/zero``, a folder or a socket is refused by
name before a byte is read), at most as large as the reader's limit (checked on the file's size before reading, and
by never reading more).
"""

from __future__ import annotations

import contextlib
import errno
import lzma
import math
import os
import stat
import struct
import tokenize
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import BinaryIO

import numpy as np

from naodyn import validation
from naodyn.errors import NaodynError, OutOfRange

#: Largest array (uncompressed bytes) naodyn reads from an ``.npz``: far above any walk (a 100 s walk sampled every
#: 0.1 ms is 96 MB per joint array) and a bound on what a forged or decompression-bomb member can make it allocate.
MAX_ARRAY_BYTES = 2**30
#: Largest ``.npz`` file (bytes) naodyn opens: its members may hold up to :data:`MAX_MEMBERS` arrays, each at most
#: :data:`MAX_ARRAY_BYTES` uncompressed; a walk result is a few MB.
MAX_NPZ_BYTES = 2**34
#: Largest number of members of an ``.npz`` naodyn opens (its own files have 20 at most).
MAX_MEMBERS = 1000
#: Largest text file (bytes) naodyn reads: exports and gait files are far smaller.
MAX_TEXT_BYTES = 2**30

_ZIP_SIGNATURES = (b"PK\x03\x04", b"PK\x05\x06")  # a local file header; the end record of an empty archive
_NPY_SIGNATURE = b"\x93NUMPY"
#: What the zip and decompression layers raise on damaged data (bad CRC, truncated stream, bad header, ...).
_DAMAGED = (
    OSError,
    EOFError,
    ValueError,
    KeyError,
    RuntimeError,
    NotImplementedError,
    OverflowError,
    zipfile.BadZipFile,
    TypeError,
    SyntaxError,  # a NumPy header that is not a Python literal
    zlib.error,
    lzma.LZMAError,
    struct.error,
    tokenize.TokenError,  # NumPy reads old headers with the tokenizer
)


def kind(mode: int) -> str:
    """What a file of mode ``mode`` (``st_mode``) is, in words: "a regular file", "a FIFO", "a character device"…"""
    for test, name in (
        (stat.S_ISREG, "a regular file"),
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return name
    return "not a regular file"


@contextlib.contextmanager
def open_regular(
    path: str | Path,
    error: type[Exception],
    *,
    limit: int,
    expected: str,
    readable: str = "file",
    follow: bool = True,
) -> Iterator[BinaryIO]:
    """``path`` open for reading (binary) if it is a regular file of at most ``limit`` bytes (module docstring);
    else raise ``error`` naming the file and what is wrong: it cannot be opened ("not a readable ``readable``",
    e.g. "text file"), it is a FIFO, a device or a folder, or larger than ``limit`` ("not a ``expected``", what it
    should be); a symbolic link too unless ``follow``. Never waits, never reads a byte of anything but a regular
    file."""
    path = Path(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    if not follow:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        st = os.stat(path, follow_symlinks=follow)
    except OSError as exc:
        raise error(f"{path}: not a readable {readable} ({exc.strerror or exc})") from exc
    if not stat.S_ISREG(st.st_mode):  # a FIFO, a device, a folder (or a link, when not followed): never opened
        raise error(f"{path}: {kind(st.st_mode)}, not a regular file; not a {expected}")
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if exc.errno == errno.ELOOP and not follow:  # it became a link meanwhile
            raise error(f"{path}: a symbolic link, not a regular file; not a {expected}") from exc
        raise error(f"{path}: not a readable {readable} ({exc.strerror or exc})") from exc
    with os.fdopen(fd, "rb") as f:
        opened = os.fstat(fd)
        if not stat.S_ISREG(opened.st_mode) or (opened.st_dev, opened.st_ino) != (st.st_dev, st.st_ino):
            raise error(f"{path}: replaced while it was opened (now {kind(opened.st_mode)}); not a {expected}")
        if opened.st_size > limit:
            raise error(f"{path}: larger than {limit} bytes; not a {expected}")
        yield f


def read_arrays(path: str | Path, error: type[NaodynError]) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` file, by name (no pickles); a file that is not a readable ``.npz`` raises
    ``error`` naming it and what it is instead (empty, not a zip archive, a lone ``.npy``, truncated, a damaged
    member)."""
    path = Path(path)
    with open_regular(path, error, limit=MAX_NPZ_BYTES, expected="naodyn .npz file", readable=".npz file") as f:
        try:
            head = f.read(8)
            f.seek(0)
        except OSError as exc:
            raise error(f"{path}: not a readable .npz file ({exc.strerror or exc})") from exc
        if not head:
            raise error(f"{path}: empty file, not an .npz file (an interrupted write leaves one)")
        if head.startswith(_NPY_SIGNATURE):
            raise error(f"{path}: a single NumPy array (.npy), not an .npz archive of named arrays")
        if not head.startswith(_ZIP_SIGNATURES):
            raise error(
                f"{path}: not a zip/npz file (it starts with {head[:4]!r}, not the zip signature b'PK\\x03\\x04')"
            )
        try:
            with zipfile.ZipFile(f) as zf:
                members = [info for info in zf.infolist() if info.filename.endswith(".npy")]
                if len(members) > MAX_MEMBERS:
                    raise error(f"{path}: {len(members)} arrays; naodyn reads .npz files of at most {MAX_MEMBERS}")
                return {info.filename[:-4]: _read_member(zf, info, path, error) for info in members}
        except NaodynError:
            raise
        except _DAMAGED as exc:
            raise error(
                f"{path}: damaged zip/npz file, truncated or incomplete (an interrupted write?): {exc}"
            ) from exc


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path, error: type[NaodynError]) -> np.ndarray:
    """One ``.npy`` member of an open archive, checked against its declared size before any allocation."""
    name = info.filename[:-4]

    def damaged(problem: str) -> NaodynError:
        return error(f"{path}: field {name!r} is damaged ({problem})")

    if info.file_size > MAX_ARRAY_BYTES + 2**16:
        raise error(f"{path}: field {name!r} is {info.file_size} bytes; naodyn reads arrays of at most 1 GiB")
    try:
        with zf.open(info) as fp:
            version = np.lib.format.read_magic(fp)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(fp)
            elif version == (2, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(fp)
            else:
                raise damaged(f"NumPy array format {version[0]}.{version[1]}; naodyn reads 1.0 and 2.0")
            if dtype.hasobject:
                raise error(f"{path}: field {name!r} holds Python objects (pickled data), which naodyn never loads")
            count = math.prod(shape)
            nbytes = count * dtype.itemsize
            if nbytes > info.file_size:
                raise damaged(f"its header declares {nbytes} bytes of data, the member holds {info.file_size}")
            data = fp.read(nbytes)
            if len(data) != nbytes:
                raise damaged(f"{len(data)} of {nbytes} bytes of data")
            if fp.read(1):  # reading to the end also checks the member's CRC
                raise damaged("data after the array")
    except NaodynError:
        raise
    except _DAMAGED as exc:
        raise damaged(str(exc) or type(exc).__name__) from exc
    array = np.frombuffer(data, dtype=dtype, count=count)
    return array.reshape(shape, order="F" if fortran else "C").copy()


def _describe(array: np.ndarray) -> str:
    kinds = {"b": "booleans", "i": "integers", "u": "integers", "f": "reals", "c": "complex numbers", "U": "text"}
    what = kinds.get(array.dtype.kind, f"dtype {array.dtype}")
    return f"a scalar of {what}" if array.ndim == 0 else f"an array of {what} of shape {array.shape}"


class NpzFields:
    """The checks of the fields of one ``.npz`` (``arrays`` from :func:`read_arrays`): each getter returns the
    field as the reader needs it, or raises ``error`` naming the file, the field and what is wrong with it."""

    def __init__(self, path: str | Path, arrays: dict[str, np.ndarray], error: type[NaodynError]):
        self.path = Path(path)
        self.arrays = arrays
        self.error = error

    def fail(self, name: str, problem: str) -> NaodynError:
        """The error of field ``name``: ``<file>: field '<name>' <problem>``."""
        return self.error(f"{self.path}: field {name!r} {problem}")

    def get(self, name: str) -> np.ndarray:
        """The raw field; a missing one raises."""
        if name not in self.arrays:
            raise self.fail(name, "is missing (an incomplete file, or one of another kind)")
        return self.arrays[name]

    def text(self, name: str, choices: Sequence[str] | None = None) -> str:
        """A text scalar (one of ``choices`` if given)."""
        value = self.get(name)
        if value.shape != () or value.dtype.kind != "U":
            raise self.fail(name, f"must be a text scalar; it is {_describe(value)}")
        text = str(value)
        if choices is not None and text not in choices:
            raise self.fail(name, f"= {text!r} is not valid; valid: {', '.join(repr(c) for c in choices)}")
        return text

    def integer(self, name: str, what: str = "") -> int:
        """An integer scalar."""
        value = self.get(name)
        if value.shape != () or value.dtype.kind not in "iu":
            raise self.fail(name, f"must be an integer scalar{what}; it is {_describe(value)}")
        return int(value)

    def real(self, name: str, *, low: float | None = None, low_open: bool = False, unit: str = "") -> float:
        """A finite real scalar, above ``low`` if given."""
        value = self.get(name)
        if value.shape != () or value.dtype.kind not in "iuf":
            raise self.fail(name, f"must be a real scalar ({unit}); it is {_describe(value)}")
        try:
            return validation.real(name, value, low=low, low_open=low_open, unit=unit)
        except OutOfRange as exc:
            raise self.fail(name, f"= {exc.value!r} is out of range; valid: {exc.valid}") from exc

    def reals(self, name: str, shape: tuple[int, ...], meaning: str, *, allow_nan: bool = False) -> np.ndarray:
        """A real array of exactly ``shape`` (``meaning`` says what it is, for the error), as float64; every entry
        finite (``allow_nan``: finite or NaN)."""
        value = self.get(name)
        if value.dtype.kind not in "iuf":
            raise self.fail(name, f"must hold real numbers ({meaning}); it is {_describe(value)}")
        if value.shape != shape:
            raise self.fail(name, f"has shape {value.shape}; expected {shape} ({meaning})")
        array = value.astype(float)
        bad = ~np.isfinite(array) & ~(np.isnan(array) if allow_nan else False)
        if bad.any():
            index = tuple(int(i) for i in np.argwhere(bad)[0])
            entry = f"{name}[{', '.join(map(str, index))}] = {float(array[index])!r}"
            valid = "finite or NaN" if allow_nan else "a finite real number"
            raise self.fail(name, f"has the entry {entry}; every entry must be {valid}")
        return array

    def texts(self, name: str, shape: tuple[int, ...], choices: Sequence[str], meaning: str) -> np.ndarray:
        """A text array of exactly ``shape`` whose every entry is one of ``choices``."""
        value = self.get(name)
        if value.dtype.kind != "U":
            raise self.fail(name, f"must hold text ({meaning}); it is {_describe(value)}")
        if value.shape != shape:
            raise self.fail(name, f"has shape {value.shape}; expected {shape} ({meaning})")
        bad = ~np.isin(value, list(choices))
        if bad.any():
            i = tuple(int(k) for k in np.argwhere(bad)[0])
            listed = ", ".join(repr(c) for c in choices)
            entry = f"{name}[{', '.join(map(str, i))}] = {str(value[i])!r}"
            raise self.fail(name, f"has the entry {entry}; valid: {listed}")
        return value

    def times(self, name: str = "t") -> np.ndarray:
        """The sample times (s): a finite, strictly increasing vector of at least 2 samples."""
        t = self.get(name)
        if t.ndim != 1 or t.shape[0] < 2:
            raise self.fail(name, f"has shape {t.shape}; expected (N,) with N >= 2 samples (time, s)")
        t = self.reals(name, t.shape, "time, s")
        steps = np.diff(t)
        if (steps <= 0).any():
            i = int(np.flatnonzero(steps <= 0)[0]) + 1
            now, before = float(t[i]), float(t[i - 1])
            raise self.fail(
                name, f"is not strictly increasing: {name}[{i}] = {now!r} s <= {name}[{i - 1}] = {before!r} s"
            )
        return t


def read_text(
    path: str | Path,
    error: type[NaodynError],
    *,
    limit: int = MAX_TEXT_BYTES,
    kind: str = "naodyn text file",
    follow: bool = True,
) -> str:
    """The text of a UTF-8 regular file of at most ``limit`` bytes (:func:`open_regular`; never more is read); an
    unreadable, larger, non-regular or undecodable file raises ``error`` naming it (a larger one: the limit and
    ``kind``, what the file should be; one that is not UTF-8: the offset of the first bad byte); a symbolic link too
    unless ``follow``."""
    path = Path(path)
    with open_regular(path, error, limit=limit, expected=kind, readable="text file", follow=follow) as f:
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise error(f"{path}: not a readable text file ({exc.strerror or exc})") from exc
    if len(data) > limit:
        raise error(f"{path}: larger than {limit} bytes; not a {kind}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        bad = data[exc.start : exc.start + 1]
        raise error(f"{path}: not a UTF-8 text file (byte {bad!r} at offset {exc.start})") from exc


def read_lines(path: str | Path, error: type[NaodynError]) -> list[str]:
    """The lines of a UTF-8 text file (:func:`read_text`)."""
    return read_text(path, error).splitlines()
