"""One bounded reader for every input (issue 19 §3): a FIFO or a device given as the sweep's spec or as a verify input
is refused at once, by name, without a byte read (:func:`naodyn.fileio.files.open_regular`).

Each FIFO has a writer that opens it after :data:`UNBLOCK` s, so that a reader that waits for one (as the old readers
did, for ever) is let go, and the test fails (the writer found a reader; the message is not the FIFO's) instead of
hanging.
"""

from __future__ import annotations

import errno
import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from naodyn import cli
from naodyn.errors import InvalidExportFile
from naodyn.fileio import files

#: Seconds after which the FIFO's writer opens it (and closes it at once: the reader sees an empty file).
UNBLOCK = 3.0


@pytest.fixture
def fifo(tmp_path: Path) -> Iterator[Callable[[str], Path]]:
    """Make a FIFO ``input<SUFFIX>``, let go after :data:`UNBLOCK` s if a reader waits on it; at the end, check that
    none did."""
    done = threading.Event()
    threads = []
    let_go: list[Path] = []

    def make(suffix: str) -> Path:
        path = tmp_path / f"input{suffix}"
        os.mkfifo(path)

        def writer() -> None:
            if done.wait(UNBLOCK):
                return
            while not done.is_set():
                try:
                    os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))  # ENXIO while nobody reads
                    let_go.append(path)
                    return
                except OSError as exc:
                    if exc.errno != errno.ENXIO:
                        return
                time.sleep(0.01)

        threads.append(threading.Thread(target=writer, daemon=True))
        threads[-1].start()
        return path

    yield make
    done.set()
    for thread in threads:
        thread.join()
    assert let_go == [], "a reader waited on the FIFO"


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "{}.toml", "--out", "{}-out", "--scheduler", "inline"],
        ["verify", "{}.motion"],
        ["verify", "{}.json"],
        ["verify", "{}.npz"],
    ],
    ids=["sweep spec", "verify .motion", "verify .json", "verify .npz"],
)
def test_a_fifo_as_an_input_is_refused_at_once_in_one_line(fifo, argv, capsys):
    path = fifo(Path(argv[1]).suffix)
    assert cli.main([a.format(path.with_suffix("")) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"naodyn: error: {path}: a FIFO, not a regular file; not a ") and err.count("\n") == 1


@pytest.mark.parametrize("reader", [files.read_text, files.read_arrays], ids=["text", "npz"])
def test_a_link_to_a_device_is_refused_unread(tmp_path, reader):
    """A link to /dev/zero is a character device: refused by name (it read ``limit`` bytes of zeros, a GiB by
    default, before it was refused)."""
    link = tmp_path / "zero"
    link.symlink_to("/dev/zero")
    with pytest.raises(InvalidExportFile, match=r"zero: a character device, not a regular file; not a "):
        reader(link, InvalidExportFile) if reader is files.read_arrays else reader(link, InvalidExportFile, limit=64)


def test_a_link_is_refused_where_links_are_not_followed(tmp_path):
    (tmp_path / "real.txt").write_text("text")
    (tmp_path / "link.txt").symlink_to(tmp_path / "real.txt")
    assert files.read_text(tmp_path / "link.txt", InvalidExportFile) == "text"
    with pytest.raises(InvalidExportFile, match=r"link.txt: a symbolic link, not a regular file"):
        files.read_text(tmp_path / "link.txt", InvalidExportFile, follow=False)


def test_a_file_larger_than_the_limit_is_refused_by_its_size(tmp_path):
    path = tmp_path / "big.txt"
    path.write_bytes(b"x" * 100)
    with pytest.raises(InvalidExportFile, match=r"big.txt: larger than 99 bytes; not a naodyn text file"):
        files.read_text(path, InvalidExportFile, limit=99)
