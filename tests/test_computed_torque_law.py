"""The computed-torque law, τ = M(q)(θ̈_d + K_v(θ̇_d − θ̇) + K_p(θ_d − θ)) + C(q, θ̇)θ̇ + G(q), against its terms
built here from Pinocchio's mass matrix (``pin.crba``) and nonlinear effects (``pin.nonLinearEffects``), not from
the RNEA the controller calls; random states and references on both chain models."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import naodyn
from naodyn.control.joint_space import ComputedTorque


@pytest.mark.parametrize("model_name", ["thesis-legs", "nao-h25-legs"])
def test_computed_torque_is_mass_times_commanded_acceleration_plus_nonlinear_effects(model_name):
    """M a + n and RNEA(q, v, a) are the same sum of 12 link terms in another order: they agree to a few hundred
    eps of |τ| (here at most 1e-12 relative to the largest entry, ~10 N·m)."""
    model = naodyn.load(model_name).model
    rng = np.random.default_rng(18)
    kp, kv = rng.uniform(50, 150, 12), rng.uniform(10, 30, 12)
    law = ComputedTorque(model, kp=kp, kv=kv)
    data = model.createData()
    for _ in range(5):
        q, v = rng.uniform(-0.5, 0.5, 12), rng.uniform(-2, 2, 12)
        ref = (rng.uniform(-0.5, 0.5, 12), rng.uniform(-2, 2, 12), rng.uniform(-5, 5, 12))
        a = ref[2] + kv * (ref[1] - v) + kp * (ref[0] - q)
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        want = mass @ a + pin.nonLinearEffects(model, data, q, v)
        got = law.torque(0.0, q, v, ref)
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()
        # the other direction: each term of the commanded acceleration matters
        for dropped in (ref[2], kv * (ref[1] - v), kp * (ref[0] - q)):
            assert np.abs(got - (want - mass @ dropped)).max() > 1e-6
