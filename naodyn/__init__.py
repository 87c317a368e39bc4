"""naodyn — rigid-body dynamics of the NAO humanoid's legs, on Pinocchio.

The 2015 thesis "Control de marcha del robot humanoide NAO" (G. M. Ruiz López) made checkable: its leg chain
(:mod:`naodyn.models.dh`), its masses (:mod:`naodyn.models.params`), URDF models of it and of the real NAO H25
(:mod:`naodyn.models.urdfgen`, :func:`naodyn.load`), and their dynamics, eq. 3.54 (:mod:`naodyn.dynamics`).

One call per job, in memory (the ``naodyn`` command writes their files on top of them):

* :func:`walk` — the closed-loop walk of ``naodyn walk`` (:func:`naodyn.studies.walk.walk`), its
  :class:`~naodyn.sim.result.Result`;
* :func:`sweep` — the walks of a sweep spec (:func:`naodyn.sweeps.run.rows`), one dict per walk: the rows of
  ``sweep.csv``, run in this process by default;
* :func:`verify` — the MuJoCo check of ``naodyn verify`` (:func:`naodyn.verification.check`), a
  :class:`~naodyn.verification.Report` of what ``verify.json`` holds.

>>> import naodyn
>>> robot = naodyn.load("thesis-legs", support="right")
>>> robot.model.nq
12
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from naodyn.models import CHAIN_MODELS, MODELS, joint_map, load
    from naodyn.studies.walk import walk
    from naodyn.sweeps.run import rows as sweep
    from naodyn.verification import check as verify

    __version__: str

__all__ = ["CHAIN_MODELS", "MODELS", "joint_map", "load", "sweep", "verify", "walk", "__version__"]

#: The lazy names: where each one lives (module, name there).
_LAZY = {
    "CHAIN_MODELS": ("naodyn.models", "CHAIN_MODELS"),
    "MODELS": ("naodyn.models", "MODELS"),
    "joint_map": ("naodyn.models", "joint_map"),
    "load": ("naodyn.models", "load"),
    "walk": ("naodyn.studies.walk", "walk"),
    "sweep": ("naodyn.sweeps.run", "rows"),
    "verify": ("naodyn.verification", "check"),
    "__version__": ("naodyn.version", "__version__"),
}


def __getattr__(name: str) -> Any:
    """The names of :data:`_LAZY` (``__version__`` among them), made when first used: ``import naodyn`` stays light, so
    the ``naodyn`` command is ready for a Ctrl-C (one line, exit 130) within milliseconds of its start, before its slow
    (Pinocchio) imports."""
    if name in _LAZY:
        from importlib import import_module

        module, attribute = _LAZY[name]
        return getattr(import_module(module), attribute)
    raise AttributeError(f"module 'naodyn' has no attribute {name!r}")
