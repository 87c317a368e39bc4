"""naodyn.models.coupling on mimic joints other than NAO's revolute ones: prismatic, aligned and unaligned.

The oracle is the point-mass Lagrangian, written by hand. A prismatic joint ``a`` along x carries a point mass m1; a
child joint ``b`` mimics it, q_b = s·q_a + o, translating along the unit axis u ⟂ x, and carries a point mass m2. The
mass m2 sits at (q, 0, 0) + (s·q + o)·u, so

    M(q) = m1 + m2·(1 + s²),        G(q) = m2·g·s·u_z            (eq. 3.54 of this 1-dof chain, g = 9.81 m/s² along −z)

and both hold for every q. A twin with the wrong joint type (a revolute joint for the translation) is refused by the
twin's own kinematic check, so these models fail loudly on that error instead of giving numbers.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from naodyn import dynamics
from naodyn.models import coupling

M1, M2, SCALE, OFFSET = 0.7, 0.3, 2.0, 0.1


def _point_mass(mass: float) -> pin.Inertia:
    return pin.Inertia(mass, np.zeros(3), np.zeros((3, 3)))


def _prismatic_mimic(joint: pin.JointModel) -> pin.Model:
    model = pin.Model()
    a = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "a")
    model.appendBodyToJoint(a, _point_mass(M1), pin.SE3.Identity())
    b = model.addJoint(a, joint, pin.SE3.Identity(), "b")
    model.appendBodyToJoint(b, _point_mass(M2), pin.SE3.Identity())
    return pin.transformJointIntoMimic(model, a, b, SCALE, OFFSET)


@pytest.mark.parametrize(
    "joint, axis",
    [
        (pin.JointModelPZ(), np.array([0.0, 0.0, 1.0])),
        (pin.JointModelPrismaticUnaligned(np.array([0.0, 0.6, 0.8])), np.array([0.0, 0.6, 0.8])),
    ],
    ids=["aligned", "unaligned"],
)
def test_a_prismatic_mimic_joint_has_the_point_mass_model(joint, axis):
    model = _prismatic_mimic(joint)
    data = model.createData()
    twin = coupling.of(model)
    assert twin is not None and twin.full.nv == 2 and model.nv == 1
    np.testing.assert_array_equal(twin.selection, [[1.0], [SCALE]])  # v_full = G·v, eq. (1)
    g = np.linalg.norm(model.gravity.linear)
    for q in (-0.4, 0.0, 0.25):
        # Inertias of point masses and a constant Jacobian: M and G are sums of a few products, so the error is a few
        # ulp of M ≈ 1.9 kg and of G ≈ 4.7 N; 1e-12 is a thousand times that.
        mass = dynamics.mass_matrix(model, data, np.array([q]))
        assert mass[0, 0] == pytest.approx(M1 + M2 * (1 + SCALE**2), abs=1e-12)
        gravity = dynamics.gravity(model, data, np.array([q]))
        assert gravity[0] == pytest.approx(M2 * g * SCALE * axis[2], abs=1e-12)
