"""The dynamics wrappers refuse a free-flyer configuration whose quaternion is not a rotation (issue 19 §5: a zero
quaternion on ``nao-h25`` once gave finite, wrong dynamics: Pinocchio does not normalize it)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import naodyn
from naodyn import dynamics
from naodyn.dynamics import rigid_body
from naodyn.errors import NonFiniteValue, OutOfRange

WRAPPERS = {
    "mass_matrix": lambda m, d, q, v: dynamics.mass_matrix(m, d, q),
    "gravity": lambda m, d, q, v: dynamics.gravity(m, d, q),
    "inverse_dynamics": lambda m, d, q, v: dynamics.inverse_dynamics(m, d, q, v, v),
    "forward_dynamics": lambda m, d, q, v: dynamics.forward_dynamics(m, d, q, v, v),
    "coriolis_matrix": lambda m, d, q, v: dynamics.coriolis_matrix(m, d, q, v),
}


@pytest.fixture(scope="module", params=[True, False], ids=["coupled", "uncoupled"])
def robot(request):
    return naodyn.load("nao-h25", coupled=request.param)


@pytest.mark.parametrize("name", WRAPPERS)
@pytest.mark.parametrize("quaternion", [(0, 0, 0, 0), (0, 0, 0, 2), (0, 0, 0, 1 + 1e-8)])
def test_a_non_unit_quaternion_is_refused(robot, name, quaternion):
    m, d = robot.model, robot.data
    q = pin.neutral(m)
    q[3:7] = quaternion  # 1 + 1e-8: ten times the tolerance
    with pytest.raises(OutOfRange, match=r"^norm of the free-flyer quaternion q\[3:7\] = .* valid: \[0\.999999999, "):
        WRAPPERS[name](m, d, q, np.zeros(m.nv))


@pytest.mark.parametrize("name", WRAPPERS)
def test_a_unit_quaternion_within_the_tolerance_is_used(robot, name):
    m, d = robot.model, robot.data
    q = pin.neutral(m)
    q[3:7] = (0.0, 0.0, np.sin(0.3), np.cos(0.3)) / np.float64(1 + 0.5 * rigid_body.QUATERNION_TOL)
    assert np.isfinite(WRAPPERS[name](m, d, q, np.zeros(m.nv))).all()
    q[3] = np.nan  # a NaN is still named as the non-finite entry
    with pytest.raises(NonFiniteValue):
        WRAPPERS[name](m, d, q, np.zeros(m.nv))
