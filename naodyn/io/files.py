"""Reading naodyn's files: the arrays of an ``.npz``, the text of a file; a file that cannot be read raises the
caller's error type naming it (:class:`~naodyn.io.result.InvalidResultFile`, ``InvalidExportFile``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from naodyn.errors import NaodynError


def read_arrays(path: Path, error: type[NaodynError]) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` file (no pickles); an unreadable file raises ``error`` naming it."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError) as exc:
        raise error(f"{path}: not a readable .npz file ({exc})") from exc


def read_lines(path: Path, error: type[NaodynError]) -> list[str]:
    """The lines of a text file; an unreadable or undecodable file raises ``error`` naming it."""
    try:
        return path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: not a readable text file ({exc})") from exc
