"""The leg IK solver: targets from world data, the closed form inside the joint limits, Newton refinement with
Pinocchio (section 3.3.2, docs/thesis.md#ik).

**Targets** (:func:`targets`): the pose of Σ_P in the support-ankle frame and the pose of the free ankle in Σ_P
(eq. 3.10, T_12^P = T_M^P · T_12^M), from world positions and optional rotations relative to the standing pose; see
:mod:`naodyn.kinematics.analytic` for the frames.

**Branch choice** (:func:`solve`): the principal closed-form branch when it is inside the model's joint limits
(NAO's limits for ``thesis-legs``), else the first other branch of that leg that is, else the principal one;
:func:`naodyn.kinematics.limits.limit_excursions` reports what is outside.

**Refinement** (:func:`refine`): Newton steps with Pinocchio frame Jacobians (LOCAL, with ``pin.Jlog6``) on the
SE(3) errors of both targets until both are ≤ ``tol`` (m and rad, default :data:`TOLERANCE`).
"""

from __future__ import annotations

from itertools import product

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from pinocchio.robot_wrapper import RobotWrapper

from naodyn import validation
from naodyn.errors import NearSingular, NotConverged
from naodyn.kinematics.analytic import MIN_KNEE, PRINCIPAL, closed_form, pose_stack, upright_pelvis, wrap_angles
from naodyn.kinematics.chain import FREE_JOINTS, SUPPORT_JOINTS, LegChain, OperationalFrames, operational_frames
from naodyn.models import params

#: Default tolerance of the Newton refinement on both SE(3) errors (m and rad).
TOLERANCE = 1e-10


def _errors(rob: LegChain | RobotWrapper, f: OperationalFrames, pa: pin.SE3, pl: pin.SE3) -> tuple[pin.SE3, pin.SE3]:
    """Target⁻¹ · current for both targets (FK must be up to date)."""
    d = rob.data
    sa, p, fa = d.oMf[f.support], d.oMf[f.pelvis], d.oMf[f.foot]
    return pa.actInv(sa.actInv(p)), pl.actInv(p.actInv(fa))


def residual(
    rob: LegChain | RobotWrapper,
    theta: ArrayLike,
    pelvis_in_support: ArrayLike | pin.SE3,
    foot_in_pelvis: ArrayLike | pin.SE3,
) -> float:
    """max |log6(target⁻¹ · FK(θ))| over both targets (m and rad): how well θ reaches them. Updates ``rob.data``."""
    pa = pin.SE3(pose_stack("pelvis_in_support", pelvis_in_support)[0])
    pl = pin.SE3(pose_stack("foot_in_pelvis", foot_in_pelvis)[0])
    m, d = rob.model, rob.data
    pin.framesForwardKinematics(m, d, validation.vector("theta", theta, m.nq))
    e_pa, e_pl = _errors(rob, operational_frames(m), pa, pl)
    return float(max(np.abs(pin.log6(e_pa).vector).max(), np.abs(pin.log6(e_pl).vector).max()))


def refine(
    rob: LegChain | RobotWrapper,
    theta: ArrayLike,
    pelvis_in_support: ArrayLike | pin.SE3,
    foot_in_pelvis: ArrayLike | pin.SE3,
    *,
    tol: float = TOLERANCE,
    max_iter: int = 30,
) -> NDArray[np.float64]:
    """Newton iterations on both SE(3) errors from the initial guess θ (rad) until both are ≤ ``tol`` (m, rad).

    Each leg: r = log6(target⁻¹·current), Δθ = −(Jlog6(·)·J_local)⁻¹·r with the frame's LOCAL Jacobian from
    Pinocchio (pelvis: columns θ1 … θ6; free ankle: columns θ7 … θ12, which move it relative to Σ_P only). The
    iterations run in ``rob.data`` (a :class:`~naodyn.kinematics.chain.LegChain` or a ``naodyn.load`` robot).

    Raises:
        NotConverged: if ``max_iter`` iterations do not reach ``tol``.
    """
    m, d = rob.model, rob.data
    q = validation.vector("theta", theta, m.nq).copy()
    pa = pin.SE3(pose_stack("pelvis_in_support", pelvis_in_support)[0])
    pl = pin.SE3(pose_stack("foot_in_pelvis", foot_in_pelvis)[0])
    f = operational_frames(m)
    worst = np.inf
    for iteration in range(max_iter + 1):
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        e_pa, e_pl = _errors(rob, f, pa, pl)
        r_pa, r_pl = pin.log6(e_pa).vector, pin.log6(e_pl).vector
        worst = max(np.abs(r_pa).max(), np.abs(r_pl).max())
        if worst <= tol:
            return wrap_angles(q)
        if iteration == max_iter:
            break
        j_pa = pin.getFrameJacobian(m, d, f.pelvis, pin.LOCAL)[:, SUPPORT_JOINTS]
        j_fa = pin.getFrameJacobian(m, d, f.foot, pin.LOCAL)[:, FREE_JOINTS]
        try:
            q[SUPPORT_JOINTS] -= np.linalg.solve(pin.Jlog6(e_pa) @ j_pa, r_pa)
            q[FREE_JOINTS] -= np.linalg.solve(pin.Jlog6(e_pl) @ j_fa, r_pl)
        except np.linalg.LinAlgError:  # a singular leg Jacobian: Newton cannot proceed from here
            break
    raise NotConverged("leg IK Newton refinement", float(worst), tol, max_iter)


def _within_limits(m: pin.Model, q: np.ndarray, joints: slice) -> bool:
    return bool(np.all(q[joints] >= m.lowerPositionLimit[joints]) and np.all(q[joints] <= m.upperPositionLimit[joints]))


def solve(
    pelvis_in_support: ArrayLike | pin.SE3,
    foot_in_pelvis: ArrayLike | pin.SE3,
    support: str = "right",
    *,
    model: str = "thesis-legs",
    refine_solution: bool = True,
    tol: float = TOLERANCE,
    min_knee: float = MIN_KNEE,
    chain: LegChain | None = None,
) -> NDArray[np.float64]:
    """θ1 … θ12 (rad) reaching both targets: the closed form, inside the model's joint limits when a branch is,
    then Newton-refined with Pinocchio to ≤ ``tol`` (m, rad) unless ``refine_solution`` is False.

    ``model`` names the Pinocchio model (``thesis-legs`` or ``nao-h25-legs``: same kinematics) whose frames define
    the targets and whose position limits choose the branch. One target pair (4×4 or ``pin.SE3`` each). ``chain``:
    a :class:`~naodyn.kinematics.chain.LegChain` of that model and ``support`` to compute in (its data is
    updated); default a new one.

    Raises:
        UnreachablePose, NearSingular: see :func:`~naodyn.kinematics.analytic.closed_form`; NotConverged: see
        :func:`refine`; InvalidChoice: a ``chain`` of another model or support side.
    """
    if chain is None:
        chain = LegChain(model, support)
    else:
        validation.choice("chain (model, support)", (chain.name, chain.support), [(model, support)])
    m = chain.model
    principal = closed_form(pelvis_in_support, foot_in_pelvis, support, min_knee=min_knee)
    theta = principal.copy()
    for leg, joints in ((0, SUPPORT_JOINTS), (1, FREE_JOINTS)):
        if _within_limits(m, principal, joints):
            continue
        for x, y, z in list(product((1.0, -1.0), repeat=3))[1:]:
            branch = ((x, y, z), PRINCIPAL) if leg == 0 else (PRINCIPAL, (x, y, z))
            try:
                other = closed_form(pelvis_in_support, foot_in_pelvis, support, branch=branch, min_knee=min_knee)
            except NearSingular:
                continue
            if _within_limits(m, other, joints):
                theta[joints] = other[joints]
                break
    if refine_solution:
        theta = refine(chain, theta, pelvis_in_support, foot_in_pelvis, tol=tol)
    return theta


def targets(
    support: str,
    pelvis: ArrayLike,
    foot: ArrayLike,
    *,
    support_ankle: ArrayLike | None = None,
    pelvis_rotation: ArrayLike | None = None,
    foot_rotation: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The IK targets (pelvis_in_support, foot_in_pelvis), stacks (N, 4, 4), from world data:
    pelvis_in_support = (R_P, P − A) and foot_in_pelvis = (R_Pᵀ R_F, R_Pᵀ (F − P)) (eq. 3.10), R_P = R_torso ·
    :func:`~naodyn.kinematics.analytic.upright_pelvis`.

    Args:
        support: support side.
        pelvis: world position(s) P of the pelvis point, (3,) or (N, 3), m.
        foot: world position(s) F of the free ankle, (3,) or (N, 3), m.
        support_ankle: world position A of the support ankle; default the model's, (0, ∓d7, 0).
        pelvis_rotation: world rotation(s) R_torso of the torso relative to standing upright (3×3 or (N, 3, 3));
            default upright (the thesis' pure translation).
        foot_rotation: world rotation(s) R_F of the free foot (identity = flat, pointing forward); default identity.
    """
    validation.support(support)
    p = np.atleast_2d(np.asarray(pelvis, dtype=float))
    f = np.atleast_2d(np.asarray(foot, dtype=float))
    n = len(p)
    if support_ankle is None:
        support_ankle = (0.0, -params.GEOMETRY.d7 if support == "right" else params.GEOMETRY.d7, 0.0)
    a = np.broadcast_to(np.asarray(support_ankle, dtype=float), (n, 3))
    r_t = np.broadcast_to(np.eye(3) if pelvis_rotation is None else np.asarray(pelvis_rotation, float), (n, 3, 3))
    r_f = np.broadcast_to(np.eye(3) if foot_rotation is None else np.asarray(foot_rotation, float), (n, 3, 3))
    r_p = r_t @ upright_pelvis(support)
    pa = np.zeros((n, 4, 4))
    pl = np.zeros((n, 4, 4))
    pa[:, 3, 3] = pl[:, 3, 3] = 1.0
    pa[:, :3, :3], pa[:, :3, 3] = r_p, p - a
    r_pt = np.swapaxes(r_p, -1, -2)
    pl[:, :3, :3] = r_pt @ r_f
    pl[:, :3, 3] = np.einsum("nij,nj->ni", r_pt, f - p)
    return pa, pl
