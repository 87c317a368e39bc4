"""Bad inputs at the boundary of the simulator, the QP and the symbolic model: one naodyn error naming the value and
its valid range (README "Errors"), with the lowest accepted value accepted."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from naodyn.control import whole_body
from naodyn.dynamics import floating_base
from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import serial_chain
from naodyn.errors import InvalidShape, NonFiniteValue, OutOfRange
from naodyn.models import dh


def test_a_negative_task_gain_is_refused_and_a_zero_one_accepted():
    with pytest.raises(OutOfRange, match=r"^com gain K_p = -1.0 is out of range; valid: >= 0"):
        whole_body.WholeBodyQP(gains=whole_body.Gains(com=(-1.0, 40.0)))
    with pytest.raises(OutOfRange, match=r"^posture gain K_d = -1e-09 is out of range; valid: >= 0"):
        whole_body.WholeBodyQP(gains=whole_body.Gains(posture=(100.0, -1e-9)))
    whole_body.WholeBodyQP(gains=whole_body.Gains(torso=(0.0, 0.0)))  # the bound itself: no torso task


def test_the_whole_body_leg_velocities_are_named():
    body = floating_base.WholeBody()
    q = pin.neutral(body.model)
    with pytest.raises(InvalidShape, match=r"^leg velocities has shape \(11,\); expected shape \(12,\)"):
        body.velocity(q, np.zeros(11), "right")
    with pytest.raises(NonFiniteValue, match=r"^leg velocities\[11\] = nan is not finite"):
        body.velocity(q, np.r_[np.zeros(11), np.nan], "right")


def _one_joint_model() -> lagrange_cache.LagrangianModel:
    """The symbolic model of one revolute joint carrying one body (not cached)."""
    rows = [dh.DHJoint(0.0, 0.0, 0.0, 0.0)]
    chain = serial_chain.dh_chain(
        "names-test", rows, [serial_chain.Body(1, 1.0, np.array([0.1, 0, 0]), np.eye(3) * 0.01)]
    )
    return lagrange_cache.load(chain, cache=False)


def test_the_symbolic_gravity_names_its_configuration():
    model = _one_joint_model()
    with pytest.raises(InvalidShape, match=r"^q has shape \(2,\); expected shape \(1,\)"):
        model.gravity([0.0, 0.0])
    with pytest.raises(NonFiniteValue, match=r"^q\[0\] = inf is not finite"):
        model.gravity([np.inf])


def test_the_symbolic_tau_and_mass_matrix_check_float_arrays_too():
    """τ's fast path takes float64 arrays of the right length as they are; one of another length is named."""
    model = _one_joint_model()
    with pytest.raises(InvalidShape, match=r"^q has shape \(2,\); expected shape \(1,\)"):
        model.tau(np.zeros(2), np.zeros(1), np.zeros(1))
    with pytest.raises(InvalidShape, match=r"^q has shape \(2,\); expected shape \(1,\)"):
        model.mass_matrix(np.zeros(2))
