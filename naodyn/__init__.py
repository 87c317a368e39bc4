"""naodyn — rigid-body dynamics of the NAO humanoid's legs, on Pinocchio.

The 2015 thesis "Control de marcha del robot humanoide NAO" (G. M. Ruiz López) made checkable: its leg chain
(:mod:`naodyn.models.dh`), its masses (:mod:`naodyn.models.params`), URDF models of it and of the real NAO H25
(:mod:`naodyn.models.urdfgen`, :func:`naodyn.load`), and their dynamics, eq. 3.54 (:mod:`naodyn.dynamics`).

>>> import naodyn
>>> robot = naodyn.load("thesis-legs", support="right")
>>> robot.model.nq
12
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from naodyn.models import CHAIN_MODELS, MODELS, joint_map, load

    __version__: str

__all__ = ["CHAIN_MODELS", "MODELS", "joint_map", "load", "__version__"]


def __getattr__(name: str) -> Any:
    """``__version__``, and ``CHAIN_MODELS``, ``MODELS``, ``joint_map`` and ``load`` of :mod:`naodyn.models`, made
    when first used: ``import naodyn`` stays light, so the ``naodyn`` command is ready for a Ctrl-C (one line, exit
    130) within milliseconds of its start, before its slow (Pinocchio) imports."""
    if name == "__version__":
        from naodyn.version import __version__

        return __version__
    if name in ("CHAIN_MODELS", "MODELS", "joint_map", "load"):
        from naodyn import models

        return getattr(models, name)
    raise AttributeError(f"module 'naodyn' has no attribute {name!r}")
