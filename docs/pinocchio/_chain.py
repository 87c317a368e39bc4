"""A tiny serial chain built in code, shared by the reproduction scripts of docs/pinocchio.md (no download).

``chain(n)`` gives n revolute joints alternating about x and y, 0.1 m apart, each carrying one body with an offset
CoM and a diagonal inertia, and a joint frame per joint. ``coupled(n)`` makes joint 2 a mimic of joint 1
(scaling −1, offset 0, as naodyn couples θ7 = −θ6) and returns it with the velocity map G (v_full = G·v).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def chain(n: int = 3) -> pin.Model:
    """n revolute joints (RX, RY, RX, …) with one body each."""
    model = pin.Model()
    parent = 0
    for i in range(n):
        joint = pin.JointModelRY() if i % 2 else pin.JointModelRX()
        placement = pin.SE3(np.eye(3), np.array([0.0, 0.1 if i else 0.0, 0.1]))
        jid = model.addJoint(parent, joint, placement, f"j{i + 1}")
        inertia = pin.Inertia(0.5 + 0.1 * i, np.array([0.01, 0.02, 0.05]), np.diag([1e-3, 2e-3, 1.5e-3]))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        model.addJointFrame(jid)
        parent = jid
    return model


def coupled(n: int = 3) -> tuple[pin.Model, pin.Model, np.ndarray]:
    """(full, mimic, G): joint 2 of ``full`` turned into a mimic of joint 1 with scaling −1."""
    full = chain(n)
    mimic = pin.transformJointIntoMimic(full, 1, 2, -1.0, 0.0)
    g = np.zeros((full.nv, mimic.nv))
    g[0, 0], g[1, 0] = 1.0, -1.0
    g[2:, 1:] = np.eye(full.nv - 2)
    return full, mimic, g


def full_configuration(q: np.ndarray) -> np.ndarray:
    """q of the full chain from q of the coupled one (q2 = −q1)."""
    return np.concatenate(([q[0], -q[0]], q[1:]))
