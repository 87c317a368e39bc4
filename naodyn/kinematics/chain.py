"""The Pinocchio side of the leg kinematics: a leg-chain model with a ``pin.Data`` of its own, the IK's operational
frames and the forward kinematics of the two IK targets (eq. 3.10)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from pinocchio.robot_wrapper import RobotWrapper

from naodyn import validation
from naodyn.models import load

#: Columns of θ1 … θ6 (support leg: ankle → pelvis) and θ7 … θ12 (free leg: pelvis → free ankle).
SUPPORT_JOINTS = slice(0, 6)
FREE_JOINTS = slice(6, 12)


@dataclass(frozen=True)
class OperationalFrames:
    """Frame ids of the IK's operational frames: the support ankle, the pelvis Σ_P and the free ankle."""

    support: int
    pelvis: int
    foot: int


def operational_frames(model: pin.Model) -> OperationalFrames:
    """The :class:`OperationalFrames` of a leg-chain model."""
    return OperationalFrames(
        model.getFrameId("support_ankle"), model.getFrameId("pelvis"), model.getFrameId("free_ankle")
    )


@cache
def _parsed(model: str, support: str) -> pin.Model:
    """``naodyn.load(model, support).model``, parsed once per process. Never handed out: each chain copies it."""
    return load(model, support).model


class LegChain:
    """A leg-chain model of :func:`naodyn.load` (uncoupled, 12 joints) for one support side, with a ``pin.Data`` of
    its own: the state that the Pinocchio side of the IK (:func:`forward`, the Newton refinement, the velocity model)
    computes in.

    Whoever needs Pinocchio kinematics creates a chain and owns it; no two chains share a model or a data, so
    nothing one caller does to its chain's data is seen by another. (The URDF is parsed once per model and support;
    each chain gets a copy of that model, which costs microseconds.) Wherever a chain is accepted, any object with
    ``model`` and ``data`` — e.g. the ``RobotWrapper`` of :func:`naodyn.load` — is too.

    Attributes:
        name: the model's name (``thesis-legs`` or ``nao-h25-legs``: same kinematics, other masses).
        support: the support side, ``"right"`` or ``"left"``.
        model, data: the chain's ``pin.Model`` and its ``pin.Data``.
        frames: its :class:`OperationalFrames`.
    """

    __slots__ = ("name", "support", "model", "data", "frames")

    def __init__(self, model: str = "thesis-legs", support: str = "right") -> None:
        self.name = model
        self.support = support
        self.model = pin.Model(_parsed(model, support))
        self.data = pin.Data(self.model)
        self.frames = operational_frames(self.model)

    def __repr__(self) -> str:
        return f"LegChain({self.name!r}, {self.support!r})"


def forward(rob: LegChain | RobotWrapper, theta: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The two IK targets reached by θ (Pinocchio FK): (pelvis_in_support, foot_in_pelvis), each 4×4 — the pose of
    Σ_P in the support-ankle frame and T_12^P of eq. 3.10. Updates ``rob.data``."""
    m, d = rob.model, rob.data
    q = validation.vector("theta", theta, m.nq)
    f = operational_frames(m)
    pin.framesForwardKinematics(m, d, q)
    sa, p, fa = d.oMf[f.support], d.oMf[f.pelvis], d.oMf[f.foot]
    return sa.actInv(p).homogeneous, p.actInv(fa).homogeneous
