"""Primitive shapes that draw NAO's links in naodyn's URDFs (visual and collision geometry), and their colours.

Each NAO link gets boxes, spheres, cylinders or capsules sized like the real robot (the sole box is the sole
rectangle of :mod:`naodyn.models.nao_h25`, S-1c), posed in the NAO link frame (x forward, y left, z up at the zero
pose). Support-leg links are drawn blue, free-leg links orange. Geometry only: no number of the thesis' dynamics
(Tables 3.8–3.10) or of the NAO figures depends on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import pi

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from naodyn.models import nao_h25

#: URDF materials (RGBA): the support and free legs, the body (torso, head, arms) and the joints.
COLORS = {
    "support": (0.16, 0.38, 0.85, 1.0),
    "free": (0.95, 0.52, 0.10, 1.0),
    "body": (0.92, 0.92, 0.90, 1.0),
    "joint": (0.35, 0.35, 0.38, 1.0),
}


@dataclass(frozen=True)
class Visual:
    """A primitive: ``kind`` in box/sphere/cylinder/capsule, ``size`` as URDF wants it, pose in the link frame."""

    kind: str
    size: tuple[float, ...]
    pose: pin.SE3
    role: str  # "leg", "body" or "joint": leg visuals take the support/free colour


def at(x: float, y: float, z: float, rot: NDArray[np.float64] | None = None) -> pin.SE3:
    """The pose with translation (x, y, z) (m) and rotation ``rot`` (identity by default)."""
    return pin.SE3(np.eye(3) if rot is None else rot, np.array([x, y, z], dtype=float))


def nao_visuals(body: str) -> tuple[Visual, ...]:
    """Primitive shapes of one NAO link, in its own frame (NAO-sized: sole box of docs/sources.md#S-1c)."""
    side = 1.0 if body[:1] in "Ll" else -1.0
    ry90 = pin.utils.rotate("y", pi / 2)
    if body in ("l_ankle", "r_ankle"):
        width = nao_h25.SOLE_INNER + nao_h25.SOLE_OUTER
        length = nao_h25.SOLE_FRONT + nao_h25.SOLE_BACK
        cx = (nao_h25.SOLE_FRONT - nao_h25.SOLE_BACK) / 2
        cy = side * (nao_h25.SOLE_OUTER - nao_h25.SOLE_INNER) / 2
        return (
            Visual("box", (length, width, 0.02), at(cx, cy, -nao_h25.FOOT_HEIGHT + 0.01), "leg"),
            Visual("box", (0.07, 0.05, 0.03), at(0.005, 0.0, -0.02), "leg"),
        )
    if body.endswith("AnklePitch"):
        return (Visual("cylinder", (0.02, 0.045), at(0, 0, 0, pin.utils.rotate("x", pi / 2)), "joint"),)
    if body.endswith("Tibia"):
        return (Visual("capsule", (0.025, 0.05), at(0.0, 0.0, -0.0515), "leg"),)
    if body.endswith("Thigh"):
        return (Visual("capsule", (0.028, 0.045), at(0.0, 0.0, -0.05), "leg"),)
    if body.endswith("Hip"):
        return (Visual("sphere", (0.028,), at(0, 0, 0), "joint"),)
    if body.endswith("Pelvis"):  # along the hip yaw-pitch axis, from the hip centre towards P
        return (
            Visual(
                "cylinder", (0.014, 0.05), at(0.0, -side * 0.025, 0.025, pin.utils.rotate("x", side * pi / 4)), "joint"
            ),
        )
    if body == "torso":
        return (
            Visual("box", (0.085, 0.135, 0.125), at(-0.005, 0.0, 0.05), "body"),
            Visual("box", (0.06, 0.15, 0.035), at(0.0, 0.0, -0.06), "body"),
        )
    if body == "Neck":
        return (Visual("cylinder", (0.015, 0.03), at(0, 0, -0.015), "joint"),)
    if body == "Head":
        return (Visual("sphere", (0.058,), at(0.0, 0.0, 0.055), "body"),)
    if body.endswith("Shoulder"):
        return (Visual("sphere", (0.022,), at(0, 0, 0), "joint"),)
    if body.endswith("Bicep"):
        return (Visual("capsule", (0.022, 0.06), at(0.055, 0.0, 0.0, ry90), "body"),)
    if body.endswith("Elbow"):
        return (Visual("sphere", (0.018,), at(0, 0, 0), "joint"),)
    if body.endswith("ForeArm"):
        return (Visual("capsule", (0.019, 0.03), at(0.03, 0.0, 0.0, ry90), "body"),)
    if body.endswith("wrist"):
        return (Visual("box", (0.06, 0.03, 0.035), at(0.04, 0.0, -0.005), "body"),)
    raise KeyError(body)
