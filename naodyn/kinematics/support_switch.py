"""The support switch of a step: the state of one support chain mapped to the other chain when the free foot lands
(the thesis does not say how it switches, reading R-4, docs/errata.md#R-4; this is the rigid, impact-free switch)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.kinematics.analytic import upright_pelvis
from naodyn.kinematics.chain import LegChain
from naodyn.kinematics.solver import solve
from naodyn.kinematics.velocity import joint_velocities


@dataclass(frozen=True, eq=False)
class SupportChange:
    """The state of the other support chain after a step switch.

    ``support`` is the new support side, ``theta`` (rad) and ``theta_dot`` (rad/s) its joint state, ``world`` the
    4×4 pose of the new chain's world frame in the old chain's world frame (the new chain has its support ankle at
    its own (0, ±d7, 0)), and ``landing_velocity`` the twist (m/s, rad/s; world axes, at the ankle) the landing foot
    had before the switch: the new chain's base cannot move, so world velocities are continuous exactly when this
    is zero (the references land with zero velocity); otherwise velocities relative to the landing foot are kept.
    """

    support: str
    theta: NDArray[np.float64]
    theta_dot: NDArray[np.float64]
    world: NDArray[np.float64]
    landing_velocity: NDArray[np.float64]


def _relative_velocity(
    a: pin.SE3, v_a: NDArray[np.float64], b: pin.SE3, v_b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(d/dt ᵃp_b, ᵃω_b/a): b's motion relative to frame a, in a's axes, from LOCAL_WORLD_ALIGNED twists
    (velocity of each frame's origin and angular velocity, world axes)."""
    rt = a.rotation.T
    lever = b.translation - a.translation
    linear = rt @ (v_b[:3] - v_a[:3] - np.cross(v_a[3:], lever))
    return np.concatenate([linear, rt @ (v_b[3:] - v_a[3:])])


def change_support(
    theta: ArrayLike, theta_dot: ArrayLike, support: str, *, model: str = "thesis-legs"
) -> SupportChange:
    """Map the state (θ, θ̇) of the ``support`` chain to the other chain at a step switch (the free foot lands).

    Positions: the landing free ankle becomes the new support ankle and the old support ankle the new free ankle; the
    new chain's IK targets are the poses FK gives for the old one (Σ_P re-expressed in the new chain's pelvis frame, a
    constant rotation of the same torso), solved by :func:`~naodyn.kinematics.solver.solve` (to
    :data:`~naodyn.kinematics.solver.TOLERANCE`). Velocities: the old chain's Pinocchio frame velocities give ẋ_pel and
    ẋ_pie/pel of the new chain, then θ̇ = J⁻¹ẋ (eqs. 3.11–3.12). The thesis does not say how it switches (reading R-4,
    docs/errata.md#R-4); this is the rigid, impact-free switch. Both chains are
    :class:`~naodyn.kinematics.chain.LegChain` objects of this call.
    """
    validation.support(support)
    new_side = validation.other_side(support)
    old, new = LegChain(model, support), LegChain(model, new_side)
    m, d = old.model, old.data
    q = validation.vector("theta", theta, m.nq)
    v = validation.vector("theta_dot", theta_dot, m.nv)
    f = old.frames
    pin.forwardKinematics(m, d, q, v)
    pin.updateFramePlacements(m, d)
    sa, p, fa = d.oMf[f.support].copy(), d.oMf[f.pelvis].copy(), d.oMf[f.foot].copy()
    v_sa = pin.getFrameVelocity(m, d, f.support, pin.LOCAL_WORLD_ALIGNED).vector
    v_p = pin.getFrameVelocity(m, d, f.pelvis, pin.LOCAL_WORLD_ALIGNED).vector
    v_fa = pin.getFrameVelocity(m, d, f.foot, pin.LOCAL_WORLD_ALIGNED).vector
    p_new = p * pin.SE3(upright_pelvis(support).T @ upright_pelvis(new_side), np.zeros(3))
    theta_new = solve(fa.actInv(p_new).homogeneous, p_new.actInv(sa).homogeneous, new_side, model=model, chain=new)
    pelvis_velocity = _relative_velocity(fa, v_fa, p_new, v_p)
    foot_velocity = _relative_velocity(p_new, v_p, sa, v_sa)
    theta_dot_new = joint_velocities(new, theta_new, pelvis_velocity, foot_velocity)
    base_new = pin.updateFramePlacement(new.model, new.data, new.frames.support)  # fixed base: the same at every θ
    return SupportChange(new_side, theta_new, theta_dot_new, (fa * base_new.inverse()).homogeneous, v_fa.copy())
