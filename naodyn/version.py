"""naodyn's version: the installed package's, or ``0.0.0+unknown`` in a source tree that is not installed. A module
of its own at the base of the layers, so that the symbolic cache's keys and the exports can name it without
importing the package root (whose lazy names reach every layer)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("naodyn")
except PackageNotFoundError:  # a source tree that is not installed
    __version__ = "0.0.0+unknown"
