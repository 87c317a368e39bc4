"""The velocity model of the leg chain, eqs. 3.11–3.14 (erratum E-17, docs/errata.md#E-17): leg Jacobians, operational
velocities and the joint velocities and accelerations that realise given operational ones.

θ̇ = J⁻¹ẋ and θ̈ = J⁻¹(ẍ − J̇θ̇) for each leg, with the operational vectors expressed in the frames the Jacobians use
(docs/errata.md#E-17, erratum E-17 — the listing's V06/V612 are not):

* J_pa (6×6, θ1 … θ6, eq. 3.11): the pelvis frame's Jacobian in the support-ankle (world) axes,
  ẋ_pel = (ṗ_P, ω_P);
* J_pl (6×6, θ7 … θ12, eq. 3.12): the free ankle relative to Σ_P, in Σ_P axes, ẋ_pie/pel = (d/dt ᴾp_F, ᴾω_F/P) —
  the time derivative of the coordinates of ``foot_in_pelvis`` and the relative angular velocity in Σ_P.

J̇θ̇ (eqs. 3.13–3.14) comes from Pinocchio: the classical acceleration of the frame with θ̈ = 0 (for J_pl with the
support leg at rest, so that Σ_P does not move).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from pinocchio.robot_wrapper import RobotWrapper

from naodyn import validation
from naodyn.kinematics.analytic import MIN_KNEE, check_knees
from naodyn.kinematics.chain import FREE_JOINTS, SUPPORT_JOINTS, LegChain, OperationalFrames, operational_frames


def _block_rotate(r: np.ndarray, j: np.ndarray) -> np.ndarray:
    """diag(r, r) · j for a 6-row Jacobian (or 6-vector)."""
    out = np.empty_like(j)
    out[:3], out[3:] = r @ j[:3], r @ j[3:]
    return out


def jacobians(
    m: pin.Model, d: pin.Data, f: OperationalFrames, q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """J_pa (eq. 3.11), J_pl (eq. 3.12), 6×6 each, and R_P at q; FK of data is updated (oMf of Σ_P and the free
    ankle)."""
    pin.computeJointJacobians(m, d, q)
    j_pa = pin.getFrameJacobian(m, d, f.pelvis, pin.LOCAL_WORLD_ALIGNED)[:, SUPPORT_JOINTS]
    j_fa = pin.getFrameJacobian(m, d, f.foot, pin.LOCAL_WORLD_ALIGNED)[:, FREE_JOINTS]
    r_p = d.oMf[f.pelvis].rotation
    return j_pa, _block_rotate(r_p.T, j_fa), r_p


def drifts(
    m: pin.Model,
    d: pin.Data,
    f: OperationalFrames,
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    r_p: NDArray[np.float64],
) -> NDArray[np.float64]:
    """J̇_pa·θ̇_pa and J̇_pl·θ̇_pl stacked (12,), the drift terms of eqs. 3.13–3.14: classical frame accelerations at
    θ̈ = 0 (Pinocchio)."""
    zero = np.zeros(m.nv)
    v_pa, v_pl = zero.copy(), zero.copy()
    v_pa[SUPPORT_JOINTS], v_pl[FREE_JOINTS] = v[SUPPORT_JOINTS], v[FREE_JOINTS]
    pin.forwardKinematics(m, d, q, v_pa, zero)
    a_pa = pin.getFrameClassicalAcceleration(m, d, f.pelvis, pin.LOCAL_WORLD_ALIGNED).vector
    pin.forwardKinematics(m, d, q, v_pl, zero)  # support leg at rest: Σ_P fixed in the world at this instant
    a_pl = pin.getFrameClassicalAcceleration(m, d, f.foot, pin.LOCAL_WORLD_ALIGNED).vector
    return np.concatenate([a_pa, _block_rotate(r_p.T, a_pl)])


def leg_jacobians(rob: LegChain | RobotWrapper, theta: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """J_pa (eq. 3.11, θ1 … θ6 → (ṗ_P, ω_P) in support-ankle axes) and J_pl (eq. 3.12, θ7 … θ12 → (d/dt ᴾp_F,
    ᴾω_F/P) in Σ_P axes), 6×6 each, from Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobians."""
    m, d = rob.model, rob.data
    j_pa, j_pl, _ = jacobians(m, d, operational_frames(m), validation.vector("theta", theta, m.nq))
    return j_pa, j_pl


def operational_velocities(
    rob: LegChain | RobotWrapper, theta: ArrayLike, theta_dot: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(ẋ_pel, ẋ_pie/pel) = (J_pa·θ̇_pa, J_pl·θ̇_pl), eqs. 3.11–3.12: m/s and rad/s, 6 entries each."""
    v = validation.vector("theta_dot", theta_dot, rob.model.nv)
    j_pa, j_pl = leg_jacobians(rob, theta)
    return j_pa @ v[SUPPORT_JOINTS], j_pl @ v[FREE_JOINTS]


def joint_velocities(
    rob: LegChain | RobotWrapper, theta: ArrayLike, pelvis_velocity: ArrayLike, foot_velocity: ArrayLike
) -> NDArray[np.float64]:
    """θ̇ = J⁻¹·ẋ for each leg (eqs. 3.11–3.12 inverted), rad/s. A knee straighter than :data:`MIN_KNEE` (the legs'
    Jacobians singular) raises :class:`~naodyn.errors.NearSingular` instead of returning huge velocities.

    Args:
        pelvis_velocity: ẋ_pel = (ṗ_P, ω_P) of Σ_P in the support-ankle axes (m/s, rad/s).
        foot_velocity: ẋ_pie/pel = (d/dt ᴾp_F, ᴾω_F/P): the free ankle relative to Σ_P, in Σ_P axes (E-17).
    """
    x_pa = validation.vector("pelvis_velocity", pelvis_velocity, 6)
    x_pl = validation.vector("foot_velocity", foot_velocity, 6)
    check_knees(validation.vector("theta", theta, rob.model.nq)[None], MIN_KNEE)  # stretched knee: J singular
    j_pa, j_pl = leg_jacobians(rob, theta)
    return np.concatenate([np.linalg.solve(j_pa, x_pa), np.linalg.solve(j_pl, x_pl)])


def joint_accelerations(
    rob: LegChain | RobotWrapper,
    theta: ArrayLike,
    theta_dot: ArrayLike,
    pelvis_acceleration: ArrayLike,
    foot_acceleration: ArrayLike,
) -> NDArray[np.float64]:
    """θ̈ = J⁻¹·(ẍ − J̇θ̇) for each leg (eqs. 3.13–3.14 inverted), rad/s², J̇θ̇ from Pinocchio.

    Args:
        pelvis_acceleration: ẍ_pel = (p̈_P, ω̇_P) in the support-ankle axes (m/s², rad/s²).
        foot_acceleration: ẍ_pie/pel = (d²/dt² ᴾp_F, d/dt ᴾω_F/P) in Σ_P axes.
    """
    m, d = rob.model, rob.data
    q = validation.vector("theta", theta, m.nq)
    v = validation.vector("theta_dot", theta_dot, m.nv)
    x = np.concatenate(
        [
            validation.vector("pelvis_acceleration", pelvis_acceleration, 6),
            validation.vector("foot_acceleration", foot_acceleration, 6),
        ]
    )
    check_knees(q[None], MIN_KNEE)  # stretched knee: J singular
    f = operational_frames(m)
    j_pa, j_pl, r_p = jacobians(m, d, f, q)
    rhs = x - drifts(m, d, f, q, v, r_p)
    return np.concatenate([np.linalg.solve(j_pa, rhs[:6]), np.linalg.solve(j_pl, rhs[6:])])
