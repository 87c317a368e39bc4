"""Where naodyn's shipped files live."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_SOURCE_TREE = Path(__file__).resolve().parents[2]


def _urdf_dir() -> Path:
    # A source tree (a checkout, also when imported through PYTHONPATH next to another editable install) uses its own
    # urdf/ folder; an installed naodyn uses the naodyn.urdf package.
    if (_SOURCE_TREE / "pyproject.toml").is_file() and (_SOURCE_TREE / "urdf").is_dir():
        return _SOURCE_TREE / "urdf"
    try:
        return Path(str(resources.files("naodyn.urdf")))
    except ModuleNotFoundError:  # pragma: no cover - neither a source tree nor an installed package
        return _SOURCE_TREE / "urdf"


#: The generated URDFs: the repository's ``urdf/`` folder, installed as the ``naodyn.urdf`` package.
URDF_DIR = _urdf_dir()
