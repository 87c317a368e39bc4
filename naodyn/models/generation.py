"""What the URDF and MJCF generators (:mod:`naodyn.models.urdfgen`, :mod:`naodyn.models.mjcfgen`) share: the rest
pose of every NAO H25 link and the text of a number in their XML."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from naodyn.models import nao_h25
from naodyn.models.visuals import at


def nao_rest_poses() -> dict[str, pin.SE3]:
    """World pose of every NAO link at the leg zero pose with head and arms at ARM_HEAD_POSTURE.

    World = the chains' M frame: ankles at z = 0, y = ±d7; the torso frame 0.085 + 0.1 + 0.1029 m above the ankles.
    """
    leg = nao_h25.JOINT_BY_NAME
    torso_height = -(leg["LHipYawPitch"].origin[2] + leg["LKneePitch"].origin[2] + leg["LAnklePitch"].origin[2])
    poses = {"torso": at(0.0, 0.0, torso_height)}
    for j in nao_h25.JOINTS:
        angle = nao_h25.ARM_HEAD_POSTURE.get(j.name, 0.0)
        local = pin.SE3(pin.AngleAxis(angle, np.array(j.axis, dtype=float)).matrix(), np.array(j.origin, dtype=float))
        poses[j.child] = poses[j.parent] * local
    return poses


def _num(x: float) -> str:
    """A float as URDF text: 15 significant digits, tiny round-off snapped to 0 (stable across machines)."""
    x = float(x)
    if abs(x) < 1e-14:
        x = 0.0
    return f"{x:.15g}"


def _nums(xs: ArrayLike) -> str:
    return " ".join(_num(x) for x in np.ravel(xs))
