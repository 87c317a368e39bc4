"""Where naodyn's shipped files live."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def _urdf_dir() -> Path:
    try:
        return Path(str(resources.files("naodyn.urdf")))
    except ModuleNotFoundError:  # running from a source tree that is not installed
        return Path(__file__).resolve().parents[2] / "urdf"


#: The generated URDFs: the repository's ``urdf/`` folder, installed as the ``naodyn.urdf`` package.
URDF_DIR = _urdf_dir()
