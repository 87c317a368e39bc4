"""naodyn — rigid-body dynamics of the NAO humanoid's legs, on Pinocchio.

The 2015 thesis "Control de marcha del robot humanoide NAO" (G. M. Ruiz López) made checkable: its leg chain
(:mod:`naodyn.models.dh`), its masses (:mod:`naodyn.models.params`), URDF models of it and of the real NAO H25
(:mod:`naodyn.models.urdfgen`, :func:`naodyn.load`), and their dynamics, eq. 3.54 (:mod:`naodyn.dynamics`).

>>> import naodyn
>>> robot = naodyn.load("thesis-legs", support="right")
>>> robot.model.nq
12
"""

from importlib.metadata import PackageNotFoundError, version

from naodyn.models import CHAIN_MODELS, MODELS, joint_map, load

try:
    __version__ = version("naodyn")
except PackageNotFoundError:  # a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["CHAIN_MODELS", "MODELS", "joint_map", "load", "__version__"]
