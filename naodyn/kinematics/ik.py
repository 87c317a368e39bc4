"""Inverse kinematics of the thesis' leg chain and its velocity model (sections 3.3.2 and 3.4, digest §5).

**Targets.** Two homogeneous 4×4 matrices (``pin.SE3`` is accepted too), both built from frames of the Pinocchio
model of :func:`naodyn.load`:

* ``pelvis_in_support`` — the pose of the pelvis frame Σ_P (frame ``"pelvis"``: origin at the pelvis point P, the
  hip yaw-pitch axes' intersection; RotX(−45°) from the world at θ = 0 for right support) in the support-ankle frame
  (``"support_ankle"``: at the support ankle joint, world-aligned, fixed);
* ``foot_in_pelvis`` — the pose of the free-ankle frame (``"free_ankle"``: at the free ankle joint, world-aligned
  at θ = 0, i.e. sole flat and pointing forward) in Σ_P — the thesis' eq. (3.10), T_12^P = T_M^P · T_12^M.

:func:`targets` builds both from world positions (and optional rotations relative to the standing pose).

**Closed form** (:func:`closed_form`; the thesis' method of section 3.3.2 after ref. [43], as corrected in digest
§5.1 and generalised from pure translation to any orientation). The support ankle's roll/pitch axes meet at the
ankle, the three hip axes of each leg meet at the hip centre, so each leg splits into a position problem and an
orientation problem:

* support leg (θ1 … θ6): the support hip centre H_s = P − r67·z_P (in the support-ankle frame) gives
  θ1 = atan2(−v_y, v_z) (v = H_s − ankle), the knee θ3 from the ankle–knee–hip triangle and θ2 from its base angle
  (digest's "clean analytic IK"); then R_3ᵀ·R_P = Rz(θ4)·Ry(θ5 + 3π/4)·Rz(θ6 − π/2) gives θ4, θ5, θ6 as ZYZ
  Euler angles (the listing's Q5 = atan2(…) − 3π/4, erratum E-10);
* free leg (θ7 … θ12): the free hip centre H_f (constant in Σ_P) seen from the free ankle gives θ12, the knee θ10
  and θ11 (the hip–knee–ankle triangle, listing r812/g_w/h_w with "+r²", E-19); then
  Rx(π/2)·R_9^P·Rx(π) = Rz(θ7 − π/2)·Ry(θ8 − 3π/4)·Rz(−θ9) gives θ7, θ8, θ9 (the listing's Q8 = −atan2(…) + 3π/4,
  E-8/E-10).

For pure translation and feet parallel this reduces to the digest's formulas (θ5 = θ1, θ12 = −θ8, θ6 = θ7 = 0).
Left support is solved by mirroring the targets into the right-support chain (y → −y; a mirrored posture has the
same θ, :mod:`naodyn.models.dh`) — the thesis' own left-support branch is unreadable (E-14).

**Branches.** Each leg has up to 2³ solutions: ankle roll (hip above or below the ankle pitch axis), knee (bent
forward or backward) and hip (the two ZYZ solutions). The principal branch puts the hip above the ankle's pitch
axis, bends both knees forward (θ3, θ10 > 0, as NAO's KneePitch) and keeps the hip Euler angle on the side of the
standing pose. :func:`solve` returns it when it is inside the model's joint limits (NAO's limits for
``thesis-legs``), else the first other branch of that leg that is, else the principal one;
:func:`limit_excursions` reports what is outside.

**Refinement.** :func:`refine` takes Newton steps with Pinocchio frame Jacobians (LOCAL, with ``pin.Jlog6``) on the
SE(3) errors of both targets until both are ≤ ``tol`` (m and rad, default 1e-10).

**Errors.** A target outside a leg's span raises :class:`~naodyn.errors.UnreachablePose` with the distance by which
it is out of reach. A knee bent less than ``min_knee`` (default 2°) raises :class:`~naodyn.errors.NearSingular`
(the leg Jacobian is close to singular there: joint velocities grow like 1/sin θ_knee); the exception carries the
solution in ``.theta``. Pass ``min_knee=0`` to accept any bend.

**Velocity model** (eqs. 3.11–3.14): θ̇ = J⁻¹ẋ and θ̈ = J⁻¹(ẍ − J̇θ̇) for each leg, with the operational vectors
expressed in the frames the Jacobians use (digest §5.2, erratum E-17 — the listing's V06/V612 are not):

* J_pa (6×6, θ1 … θ6): the pelvis frame's Jacobian in the support-ankle (world) axes, ẋ_pel = (ṗ_P, ω_P);
* J_pl (6×6, θ7 … θ12): the free ankle relative to Σ_P, in Σ_P axes, ẋ_pie/pel = (d/dt ᴾp_F, ᴾω_F/P) — the time
  derivative of the coordinates of ``foot_in_pelvis`` and the relative angular velocity in Σ_P.

J̇θ̇ comes from Pinocchio: the classical acceleration of the frame with θ̈ = 0 (for J_pl with the support leg at
rest, so that Σ_P does not move).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache
from itertools import product
from math import pi

import numpy as np
import pinocchio as pin
from pinocchio.robot_wrapper import RobotWrapper

from naodyn import validation
from naodyn.errors import InvalidShape, NearSingular, NonFiniteValue, NotConverged, UnreachablePose
from naodyn.models import dh, load, naoqi_names, params

#: Smallest knee bend (rad) accepted by the IK before it reports a near-singular (stretched-knee) solution: 2°.
MIN_KNEE = np.deg2rad(2.0)

#: Default tolerance of the Newton refinement on both SE(3) errors (m and rad).
TOLERANCE = 1e-10

#: Homogeneous sagittal mirror y → −y and the z flip that keeps mirrored frames right-handed (naodyn.models.dh).
_S = np.diag([1.0, -1.0, 1.0, 1.0])
_D = np.diag([1.0, 1.0, -1.0, 1.0])

_SUPPORT_JOINTS = slice(0, 6)
_FREE_JOINTS = slice(6, 12)


# --------------------------------------------------------------------------------------------------------------
# Geometry of the right-support chain used by the closed form
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Geometry:
    d3: float
    d4: float
    d10: float
    d11: float
    base: np.ndarray  # rotation of frame 0 in the world (the listing's TMO)
    hip_support: np.ndarray  # support hip centre in Σ_P (m)
    hip_free: np.ndarray  # free hip centre in Σ_P (m)
    foot_frame: np.ndarray  # rotation K with R_free_ankle = R_12 · K
    upright: dict  # rotation of Σ_P in the world at θ = 0, per support side


@lru_cache(maxsize=1)
def _geometry() -> _Geometry:
    g = params.GEOMETRY
    chain = dh.leg_chain("right")
    rest = chain.rest_frames()
    pelvis = chain.pelvis(np.zeros(dh.N_JOINTS))
    to_p = pelvis[:3, :3].T
    upright = {s: dh.leg_chain(s).pelvis(np.zeros(dh.N_JOINTS))[:3, :3] for s in validation.SUPPORTS}
    return _Geometry(
        d3=g.d3,
        d4=g.d4,
        d10=g.d10,
        d11=g.d11,
        base=chain.base[:3, :3],
        hip_support=to_p @ (rest[6][:3, 3] - pelvis[:3, 3]),
        hip_free=to_p @ (rest[7][:3, 3] - pelvis[:3, 3]),
        foot_frame=rest[12][:3, :3].T,  # the free-ankle frame is world-aligned at θ = 0
        upright=upright,
    )


def upright_pelvis(support: str = "right") -> np.ndarray:
    """Rotation of Σ_P in the world in the standing pose (θ = 0): RotX(−45°) for right support, its mirror for left."""
    validation.support(support)
    return _geometry().upright[support].copy()


# --------------------------------------------------------------------------------------------------------------
# Small vectorised rotations (stacks of 3×3 matrices)
# --------------------------------------------------------------------------------------------------------------


def _rz(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    r = np.zeros(np.shape(a) + (3, 3))
    r[..., 0, 0], r[..., 0, 1], r[..., 1, 0], r[..., 1, 1], r[..., 2, 2] = c, -s, s, c, 1.0
    return r


def _rx(a: float) -> np.ndarray:
    return dh.rot_x(a)[:3, :3]


_RX_M90, _RX_P90, _RX_180 = _rx(-pi / 2), _rx(pi / 2), _rx(pi)


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [−π, π)."""
    return (a + pi) % (2 * pi) - pi


def _zyz(m: np.ndarray, sign: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, c) with m = Rz(a)·Ry(b)·Rz(c) on the branch sign(sin b) = ``sign``."""
    sb = sign * np.hypot(m[..., 0, 2], m[..., 1, 2])
    b = np.arctan2(sb, m[..., 2, 2])
    a = np.arctan2(sign * m[..., 1, 2], sign * m[..., 0, 2])
    c = np.arctan2(sign * m[..., 2, 1], -sign * m[..., 2, 0])
    return a, b, c


def _as_stack(what: str, pose: object) -> np.ndarray:
    """A pose or a stack of poses (4×4, (N, 4, 4) or pin.SE3) as an (N, 4, 4) float array."""
    if isinstance(pose, pin.SE3):
        pose = pose.homogeneous
    arr = np.asarray(pose, dtype=float)
    if arr.shape[-2:] != (4, 4) or arr.ndim not in (2, 3):
        raise InvalidShape(what, arr.shape, (4, 4))
    if not np.isfinite(arr).all():
        validation.vector(what, arr.ravel(), arr.size)  # raises NonFiniteValue naming the entry
    return arr.reshape(-1, 4, 4)


# --------------------------------------------------------------------------------------------------------------
# Closed form
# --------------------------------------------------------------------------------------------------------------


def _triangle(
    leg: str, lengths: tuple[float, float], distance_sq: np.ndarray, knee_sign: float
) -> tuple[np.ndarray, np.ndarray]:
    """Knee angle and base angle of the two-link triangle: links (a, b), base side √distance_sq (law of cosines)."""
    a, b = lengths
    dist = np.sqrt(distance_sq)
    span = (abs(a - b), a + b)
    slack = 1e-12  # a target on the boundary (a stretched leg from FK) is reachable
    bad = np.flatnonzero((dist > span[1] + slack) | (dist < span[0] - slack))
    if bad.size:
        i = int(bad[np.argmax(np.abs(dist[bad] - np.mean(span)))])
        raise UnreachablePose(leg, float(dist[i]), span, sample=i if dist.size > 1 else None)
    knee = knee_sign * np.arccos(np.clip((distance_sq - a * a - b * b) / (2 * a * b), -1.0, 1.0))
    base = np.arctan2(b * np.sin(knee), a + b * np.cos(knee))
    return knee, base


def _support_leg(target: np.ndarray, branch: tuple[float, float, float]) -> np.ndarray:
    """θ1 … θ6 (N, 6) from the pose of Σ_P in the support-ankle frame (right-support chain); ``branch`` = signs of
    (ankle roll, knee, hip)."""
    roll_sign, knee_sign, hip_sign = branch
    g = _geometry()
    rot, pos = target[:, :3, :3], target[:, :3, 3]
    v = pos + rot @ g.hip_support  # support hip centre relative to the ankle, world axes
    t1 = np.arctan2(-roll_sign * v[:, 1], roll_sign * v[:, 2])
    ux = v[:, 2] * np.cos(t1) - v[:, 1] * np.sin(t1)
    uy = -v[:, 0]
    t3, base = _triangle("support", (g.d3, g.d4), ux * ux + uy * uy, knee_sign)
    t2 = np.arctan2(uy, ux) - base
    r3 = g.base @ _rz(t1 + pi / 2) @ _RX_M90 @ _rz(t2 + t3)
    t4, t5, t6 = _zyz(np.swapaxes(r3, -1, -2) @ rot, hip_sign)
    return np.stack([t1, t2, t3, t4, t5 - 3 * pi / 4, t6 + pi / 2], axis=-1)


def _free_leg(target: np.ndarray, branch: tuple[float, float, float]) -> np.ndarray:
    """θ7 … θ12 (N, 6) from the pose of the free-ankle frame in Σ_P (right-support chain); ``branch`` = signs of
    (ankle roll, knee, hip)."""
    roll_sign, knee_sign, hip_sign = branch
    g = _geometry()
    r12 = target[:, :3, :3] @ g.foot_frame.T
    w = np.einsum("nji,nj->ni", r12, g.hip_free - target[:, :3, 3])  # free hip seen from the ankle, frame 12
    t12 = np.arctan2(roll_sign * w[:, 1], -roll_sign * w[:, 0])
    x = -w[:, 0] * np.cos(t12) + w[:, 1] * np.sin(t12)
    y = -w[:, 2]
    t10, base = _triangle("free", (g.d11, g.d10), x * x + y * y, knee_sign)
    t11 = np.arctan2(y, x) - base
    r12_in_9 = _rz(t10 + t11) @ _RX_P90 @ _rz(t12)
    n = _RX_P90 @ r12 @ np.swapaxes(r12_in_9, -1, -2) @ _RX_180
    t7, t8, c = _zyz(n, -hip_sign)
    return np.stack([t7 + pi / 2, t8 + 3 * pi / 4, -c, t10, t11, t12], axis=-1)


def _check_knees(theta: np.ndarray, min_knee: float) -> None:
    for leg, k in (("support", 2), ("free", 9)):
        knee = np.abs(theta[:, k])
        bad = np.flatnonzero(knee < min_knee)
        if bad.size:
            i = int(bad[np.argmin(knee[bad])])
            sample = i if len(theta) > 1 else None
            raise NearSingular(leg, float(theta[i, k]), min_knee, theta=theta[i].copy(), sample=sample)


def _to_right(pelvis_in_support: np.ndarray, foot_in_pelvis: np.ndarray, support: str) -> tuple[np.ndarray, np.ndarray]:
    """Targets of a left-support problem mirrored into the right-support chain (same θ, see naodyn.models.dh)."""
    if support == "right":
        return pelvis_in_support, foot_in_pelvis
    # Left frames are S·F·K with K = S for the world-aligned ankle frames and K = D for Σ_P.
    return _S @ pelvis_in_support @ _D, _D @ foot_in_pelvis @ _S


def closed_form(
    pelvis_in_support: object,
    foot_in_pelvis: object,
    support: str = "right",
    *,
    branch: tuple[tuple[float, float, float], tuple[float, float, float]] = ((1.0, 1.0, 1.0), (1.0, 1.0, 1.0)),
    min_knee: float = MIN_KNEE,
) -> np.ndarray:
    """θ1 … θ12 (rad) of the thesis chain in closed form (section 3.3.2, digest §5.1; see the module docstring).

    Args:
        pelvis_in_support: pose of Σ_P in the support-ankle frame, 4×4 (m), or a stack (N, 4, 4), or ``pin.SE3``.
        foot_in_pelvis: pose of the free-ankle frame in Σ_P, same shapes.
        support: ``"right"`` or ``"left"``.
        branch: for the (support, free) leg, the signs (ankle roll, knee, hip) of the branch: +1 is the principal
            one (hip above the ankle's pitch axis, knee bent forward, hip Euler angle on the standing side), −1
            the other solution of that sub-problem; 2³ solutions per leg.
        min_knee: smallest accepted knee bend (rad), see :class:`~naodyn.errors.NearSingular`.

    Returns:
        θ (12,) for one target pair, (N, 12) for stacks, wrapped to [−π, π).

    Raises:
        UnreachablePose: a hip–ankle distance outside [|a − b|, a + b] of the leg's links.
        NearSingular: a knee bent less than ``min_knee``.
    """
    validation.support(support)
    pa = _as_stack("pelvis_in_support", pelvis_in_support)
    pl = _as_stack("foot_in_pelvis", foot_in_pelvis)
    if len(pa) != len(pl):
        raise InvalidShape("foot_in_pelvis", pl.shape, pa.shape)
    pa, pl = _to_right(pa, pl, support)
    theta = _wrap(
        np.concatenate(
            [
                _support_leg(pa, branch[0]),
                _free_leg(pl, branch[1]),
            ],
            axis=-1,
        )
    )
    _check_knees(theta, min_knee)
    single = np.ndim(pelvis_in_support) == 2 or isinstance(pelvis_in_support, pin.SE3)
    return theta[0] if single else theta


# --------------------------------------------------------------------------------------------------------------
# Pinocchio side: frames, residuals, Newton refinement
# --------------------------------------------------------------------------------------------------------------


@cache
def robot(model: str = "thesis-legs", support: str = "right") -> RobotWrapper:
    """A cached ``naodyn.load(model, support)`` (uncoupled, 12 joints) used by the IK and the references."""
    return load(model, support)


@dataclass(frozen=True)
class OperationalFrames:
    """Frame ids of the IK's operational frames: the support ankle, the pelvis Σ_P and the free ankle."""

    support: int
    pelvis: int
    foot: int


def operational_frames(model: pin.Model) -> OperationalFrames:
    """The :class:`OperationalFrames` of a leg-chain model."""
    return OperationalFrames(
        model.getFrameId("support_ankle"), model.getFrameId("pelvis"), model.getFrameId("free_ankle")
    )


def forward(rob: RobotWrapper, theta: object) -> tuple[np.ndarray, np.ndarray]:
    """The two IK targets reached by θ (Pinocchio FK): (pelvis_in_support, foot_in_pelvis), each 4×4."""
    m, d = rob.model, rob.data
    q = validation.vector("theta", theta, m.nq)
    f = operational_frames(m)
    pin.framesForwardKinematics(m, d, q)
    sa, p, fa = d.oMf[f.support], d.oMf[f.pelvis], d.oMf[f.foot]
    return sa.actInv(p).homogeneous, p.actInv(fa).homogeneous


def _errors(rob: RobotWrapper, f: OperationalFrames, pa: pin.SE3, pl: pin.SE3) -> tuple[pin.SE3, pin.SE3]:
    """Target⁻¹ · current for both targets (FK must be up to date)."""
    d = rob.data
    sa, p, fa = d.oMf[f.support], d.oMf[f.pelvis], d.oMf[f.foot]
    return pa.actInv(sa.actInv(p)), pl.actInv(p.actInv(fa))


def residual(rob: RobotWrapper, theta: object, pelvis_in_support: object, foot_in_pelvis: object) -> float:
    """max |log6(target⁻¹ · FK(θ))| over both targets (m and rad): how well θ reaches them."""
    pa = pin.SE3(_as_stack("pelvis_in_support", pelvis_in_support)[0])
    pl = pin.SE3(_as_stack("foot_in_pelvis", foot_in_pelvis)[0])
    m, d = rob.model, rob.data
    pin.framesForwardKinematics(m, d, validation.vector("theta", theta, m.nq))
    e_pa, e_pl = _errors(rob, operational_frames(m), pa, pl)
    return float(max(np.abs(pin.log6(e_pa).vector).max(), np.abs(pin.log6(e_pl).vector).max()))


def refine(
    rob: RobotWrapper,
    theta: object,
    pelvis_in_support: object,
    foot_in_pelvis: object,
    *,
    tol: float = TOLERANCE,
    max_iter: int = 30,
) -> np.ndarray:
    """Newton iterations on both SE(3) errors from the initial guess θ (rad) until both are ≤ ``tol`` (m, rad).

    Each leg: r = log6(target⁻¹·current), Δθ = −(Jlog6(·)·J_local)⁻¹·r with the frame's LOCAL Jacobian from
    Pinocchio (pelvis: columns θ1 … θ6; free ankle: columns θ7 … θ12, which move it relative to Σ_P only).

    Raises:
        NotConverged: if ``max_iter`` iterations do not reach ``tol``.
    """
    m, d = rob.model, rob.data
    q = validation.vector("theta", theta, m.nq).copy()
    pa = pin.SE3(_as_stack("pelvis_in_support", pelvis_in_support)[0])
    pl = pin.SE3(_as_stack("foot_in_pelvis", foot_in_pelvis)[0])
    f = operational_frames(m)
    worst = np.inf
    for iteration in range(max_iter + 1):
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        e_pa, e_pl = _errors(rob, f, pa, pl)
        r_pa, r_pl = pin.log6(e_pa).vector, pin.log6(e_pl).vector
        worst = max(np.abs(r_pa).max(), np.abs(r_pl).max())
        if worst <= tol:
            return _wrap(q)
        if iteration == max_iter:
            break
        j_pa = pin.getFrameJacobian(m, d, f.pelvis, pin.LOCAL)[:, _SUPPORT_JOINTS]
        j_fa = pin.getFrameJacobian(m, d, f.foot, pin.LOCAL)[:, _FREE_JOINTS]
        try:
            q[_SUPPORT_JOINTS] -= np.linalg.solve(pin.Jlog6(e_pa) @ j_pa, r_pa)
            q[_FREE_JOINTS] -= np.linalg.solve(pin.Jlog6(e_pl) @ j_fa, r_pl)
        except np.linalg.LinAlgError:  # a singular leg Jacobian: Newton cannot proceed from here
            break
    raise NotConverged("leg IK Newton refinement", float(worst), tol, max_iter)


def _within_limits(m: pin.Model, q: np.ndarray, joints: slice) -> bool:
    return bool(np.all(q[joints] >= m.lowerPositionLimit[joints]) and np.all(q[joints] <= m.upperPositionLimit[joints]))


def solve(
    pelvis_in_support: object,
    foot_in_pelvis: object,
    support: str = "right",
    *,
    model: str = "thesis-legs",
    refine_solution: bool = True,
    tol: float = TOLERANCE,
    min_knee: float = MIN_KNEE,
) -> np.ndarray:
    """θ1 … θ12 (rad) reaching both targets: the closed form, inside the model's joint limits when a branch is,
    then Newton-refined with Pinocchio to ≤ ``tol`` (m, rad) unless ``refine_solution`` is False.

    ``model`` names the Pinocchio model (``thesis-legs`` or ``nao-h25-legs``: same kinematics) whose frames define
    the targets and whose position limits choose the branch. One target pair (4×4 or ``pin.SE3`` each).

    Raises:
        UnreachablePose, NearSingular: see :func:`closed_form`; NotConverged: see :func:`refine`.
    """
    rob = robot(model, support)
    m = rob.model
    principal = closed_form(pelvis_in_support, foot_in_pelvis, support, min_knee=min_knee)
    theta = principal.copy()
    for leg, joints in ((0, _SUPPORT_JOINTS), (1, _FREE_JOINTS)):
        if _within_limits(m, principal, joints):
            continue
        for signs in list(product((1.0, -1.0), repeat=3))[1:]:
            branch = [(1.0, 1.0, 1.0), (1.0, 1.0, 1.0)]
            branch[leg] = signs
            try:
                other = closed_form(pelvis_in_support, foot_in_pelvis, support, branch=tuple(branch), min_knee=min_knee)
            except NearSingular:
                continue
            if _within_limits(m, other, joints):
                theta[joints] = other[joints]
                break
    if refine_solution:
        theta = refine(rob, theta, pelvis_in_support, foot_in_pelvis, tol=tol)
    return theta


def targets(
    support: str,
    pelvis: object,
    foot: object,
    *,
    support_ankle: object | None = None,
    pelvis_rotation: object | None = None,
    foot_rotation: object | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The IK targets (pelvis_in_support, foot_in_pelvis), stacks (N, 4, 4), from world data.

    Args:
        support: support side.
        pelvis: world position(s) of the pelvis point P, (3,) or (N, 3), m.
        foot: world position(s) of the free ankle, (3,) or (N, 3), m.
        support_ankle: world position of the support ankle; default the model's, (0, ∓d7, 0).
        pelvis_rotation: world rotation(s) of the torso relative to standing upright (3×3 or (N, 3, 3));
            default upright (the thesis' pure translation).
        foot_rotation: world rotation(s) of the free foot (identity = flat, pointing forward); default identity.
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
    r_p = r_t @ _geometry().upright[support]
    pa = np.zeros((n, 4, 4))
    pl = np.zeros((n, 4, 4))
    pa[:, 3, 3] = pl[:, 3, 3] = 1.0
    pa[:, :3, :3], pa[:, :3, 3] = r_p, p - a
    r_pt = np.swapaxes(r_p, -1, -2)
    pl[:, :3, :3] = r_pt @ r_f
    pl[:, :3, 3] = np.einsum("nij,nj->ni", r_pt, f - p)
    return pa, pl


# --------------------------------------------------------------------------------------------------------------
# Velocity model, eqs. 3.11–3.14
# --------------------------------------------------------------------------------------------------------------


def _block_rotate(r: np.ndarray, j: np.ndarray) -> np.ndarray:
    """diag(r, r) · j for a 6-row Jacobian (or 6-vector)."""
    out = np.empty_like(j)
    out[:3], out[3:] = r @ j[:3], r @ j[3:]
    return out


def jacobians(
    m: pin.Model, d: pin.Data, f: OperationalFrames, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J_pa, J_pl (6×6 each) and R_P at q; FK of data is updated (oMf of Σ_P and the free ankle)."""
    pin.computeJointJacobians(m, d, q)
    j_pa = pin.getFrameJacobian(m, d, f.pelvis, pin.LOCAL_WORLD_ALIGNED)[:, _SUPPORT_JOINTS]
    j_fa = pin.getFrameJacobian(m, d, f.foot, pin.LOCAL_WORLD_ALIGNED)[:, _FREE_JOINTS]
    r_p = d.oMf[f.pelvis].rotation
    return j_pa, _block_rotate(r_p.T, j_fa), r_p


def drifts(
    m: pin.Model, d: pin.Data, f: OperationalFrames, q: np.ndarray, v: np.ndarray, r_p: np.ndarray
) -> np.ndarray:
    """J̇_pa·θ̇_pa and J̇_pl·θ̇_pl stacked (12,): classical frame accelerations at θ̈ = 0 (Pinocchio)."""
    zero = np.zeros(m.nv)
    v_pa, v_pl = zero.copy(), zero.copy()
    v_pa[_SUPPORT_JOINTS], v_pl[_FREE_JOINTS] = v[_SUPPORT_JOINTS], v[_FREE_JOINTS]
    pin.forwardKinematics(m, d, q, v_pa, zero)
    a_pa = pin.getFrameClassicalAcceleration(m, d, f.pelvis, pin.LOCAL_WORLD_ALIGNED).vector
    pin.forwardKinematics(m, d, q, v_pl, zero)  # support leg at rest: Σ_P fixed in the world at this instant
    a_pl = pin.getFrameClassicalAcceleration(m, d, f.foot, pin.LOCAL_WORLD_ALIGNED).vector
    return np.concatenate([a_pa, _block_rotate(r_p.T, a_pl)])


def leg_jacobians(rob: RobotWrapper, theta: object) -> tuple[np.ndarray, np.ndarray]:
    """J_pa (eq. 3.11, θ1 … θ6 → (ṗ_P, ω_P) in support-ankle axes) and J_pl (eq. 3.12, θ7 … θ12 → (d/dt ᴾp_F,
    ᴾω_F/P) in Σ_P axes), 6×6 each, from Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobians."""
    m, d = rob.model, rob.data
    j_pa, j_pl, _ = jacobians(m, d, operational_frames(m), validation.vector("theta", theta, m.nq))
    return j_pa, j_pl


def operational_velocities(rob: RobotWrapper, theta: object, theta_dot: object) -> tuple[np.ndarray, np.ndarray]:
    """(ẋ_pel, ẋ_pie/pel) = (J_pa·θ̇_pa, J_pl·θ̇_pl), eqs. 3.11–3.12: m/s and rad/s, 6 entries each."""
    v = validation.vector("theta_dot", theta_dot, rob.model.nv)
    j_pa, j_pl = leg_jacobians(rob, theta)
    return j_pa @ v[_SUPPORT_JOINTS], j_pl @ v[_FREE_JOINTS]


def joint_velocities(rob: RobotWrapper, theta: object, pelvis_velocity: object, foot_velocity: object) -> np.ndarray:
    """θ̇ = J⁻¹·ẋ for each leg (eqs. 3.11–3.12 inverted), rad/s. A knee straighter than :data:`MIN_KNEE` (the legs'
    Jacobians singular) raises :class:`~naodyn.errors.NearSingular` instead of returning huge velocities.

    Args:
        pelvis_velocity: ẋ_pel = (ṗ_P, ω_P) of Σ_P in the support-ankle axes (m/s, rad/s).
        foot_velocity: ẋ_pie/pel = (d/dt ᴾp_F, ᴾω_F/P): the free ankle relative to Σ_P, in Σ_P axes (E-17).
    """
    x_pa = validation.vector("pelvis_velocity", pelvis_velocity, 6)
    x_pl = validation.vector("foot_velocity", foot_velocity, 6)
    _check_knees(validation.vector("theta", theta, rob.model.nq)[None], MIN_KNEE)  # stretched knee: J singular
    j_pa, j_pl = leg_jacobians(rob, theta)
    return np.concatenate([np.linalg.solve(j_pa, x_pa), np.linalg.solve(j_pl, x_pl)])


def joint_accelerations(
    rob: RobotWrapper, theta: object, theta_dot: object, pelvis_acceleration: object, foot_acceleration: object
) -> np.ndarray:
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
    _check_knees(q[None], MIN_KNEE)  # stretched knee: J singular
    f = operational_frames(m)
    j_pa, j_pl, r_p = jacobians(m, d, f, q)
    rhs = x - drifts(m, d, f, q, v, r_p)
    return np.concatenate([np.linalg.solve(j_pa, rhs[:6]), np.linalg.solve(j_pl, rhs[6:])])


# --------------------------------------------------------------------------------------------------------------
# Joint limits and the hip yaw-pitch coupling
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LimitExcursion:
    """One interval during which a joint leaves its limit: thesis index j (1 … 12), NAOqi name, the kind
    (``"position"``, rad; ``"velocity"``, rad/s), start and end time (s), the time of the worst sample and the
    amount (how far beyond the limit, > 0)."""

    joint: int
    name: str
    kind: str
    t_start: float
    t_end: float
    t_worst: float
    value: float
    limit: float
    amount: float


def limit_excursions(
    t: object, q: object, support: object, v: object | None = None, *, model: str = "thesis-legs"
) -> list[LimitExcursion]:
    """Every interval where q (N, 12, rad) — and v (rad/s) if given — leaves the model's joint limits (an interval
    also ends where the support changes, since θ_j then drives another NAO joint).

    ``support`` is the support side per sample (N,) or one side for all; the limits of each sample's chain are used
    (NAO's limits, mapped to thesis coordinates, for ``thesis-legs``). Empty list: inside the limits throughout.
    """
    t = np.asarray(t, dtype=float)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if t.ndim != 1 or q.shape[0] != t.shape[0]:
        raise InvalidShape("q", q.shape, (t.shape[0] if t.ndim == 1 else 0, dh.N_JOINTS))
    sides = np.broadcast_to(np.asarray(support), t.shape)
    for side in set(sides.tolist()):
        validation.support(side)
    arrays = [("q", q)] + ([] if v is None else [("v", np.atleast_2d(np.asarray(v, dtype=float)))])
    for what, x in arrays:
        if x.shape != q.shape:
            raise InvalidShape(what, x.shape, q.shape)
        bad = np.argwhere(~np.isfinite(x))
        if bad.size:
            i, j = bad[0]
            raise NonFiniteValue(f"{what}[{i}]", int(j), float(x[i, j]))
    lower, upper, names = np.empty_like(q), np.empty_like(q), naoqi_names(sides)
    vmax = np.empty_like(q)
    for side in validation.SUPPORTS:
        rows = sides == side
        m = robot(model, side).model
        lower[rows], upper[rows], vmax[rows] = m.lowerPositionLimit, m.upperPositionLimit, m.upperVelocityLimit
    checks = [("position", q, lower, upper)]
    if v is not None:
        checks.append(("velocity", np.atleast_2d(np.asarray(v, dtype=float)), -vmax, vmax))
    found = []
    for kind, x, lo, hi in checks:
        over = np.maximum(x - hi, lo - x)
        for j in range(x.shape[1]):
            outside = over[:, j] > 0
            renamed = np.concatenate([[False], names[1:, j] != names[:-1, j]])  # a support change: another joint
            begins = np.flatnonzero(outside & (~np.concatenate([[False], outside[:-1]]) | renamed))
            for start in begins:
                stop = start + 1
                while stop < len(t) and outside[stop] and not renamed[stop]:
                    stop += 1
                k = start + int(np.argmax(over[start:stop, j]))
                limit = hi[k, j] if x[k, j] > hi[k, j] else lo[k, j]
                found.append(
                    LimitExcursion(
                        j + 1,
                        str(names[k, j]),
                        kind,
                        float(t[start]),
                        float(t[stop - 1]),
                        float(t[k]),
                        float(x[k, j]),
                        float(limit),
                        float(over[k, j]),
                    )
                )
    return found


def hip_yaw_pitch_defect(q: object) -> np.ndarray:
    """θ7 − c·θ6 per sample (rad), c = −1 from :data:`naodyn.models.dh.HIP_YAW_PITCH_COUPLING`: zero when the single hip
    yaw-pitch motor can realise θ6, θ7 (θ7 = −θ6 in the chain's axes, erratum E-11; the thesis prints θ6 = θ7)."""
    j6, j7, c = dh.HIP_YAW_PITCH_COUPLING
    q = np.atleast_2d(np.asarray(q, dtype=float))
    return q[:, j7 - 1] - c * q[:, j6 - 1]


# --------------------------------------------------------------------------------------------------------------
# Support switch
# --------------------------------------------------------------------------------------------------------------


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
    theta: np.ndarray
    theta_dot: np.ndarray
    world: np.ndarray
    landing_velocity: np.ndarray


def _relative_velocity(a: pin.SE3, v_a: np.ndarray, b: pin.SE3, v_b: np.ndarray) -> np.ndarray:
    """(d/dt ᵃp_b, ᵃω_b/a): b's motion relative to frame a, in a's axes, from LOCAL_WORLD_ALIGNED twists
    (velocity of each frame's origin and angular velocity, world axes)."""
    rt = a.rotation.T
    lever = b.translation - a.translation
    linear = rt @ (v_b[:3] - v_a[:3] - np.cross(v_a[3:], lever))
    return np.concatenate([linear, rt @ (v_b[3:] - v_a[3:])])


def change_support(theta: object, theta_dot: object, support: str, *, model: str = "thesis-legs") -> SupportChange:
    """Map the state (θ, θ̇) of the ``support`` chain to the other chain at a step switch (the free foot lands).

    Positions: the landing free ankle becomes the new support ankle and the old support ankle the new free ankle;
    the new chain's IK targets are the poses FK gives for the old one (Σ_P re-expressed in the new chain's pelvis
    frame, a constant rotation of the same torso), solved by :func:`solve` (to ik.TOLERANCE). Velocities: the
    old chain's Pinocchio frame velocities give ẋ_pel and ẋ_pie/pel of the new chain, then θ̇ = J⁻¹ẋ (eqs.
    3.11–3.12). The thesis does not say how it switches (digest §6.2); this is the rigid, impact-free switch.
    """
    validation.support(support)
    new_side = "left" if support == "right" else "right"
    old, new = robot(model, support), robot(model, new_side)
    m, d = old.model, old.data
    q = validation.vector("theta", theta, m.nq)
    v = validation.vector("theta_dot", theta_dot, m.nv)
    f = operational_frames(m)
    pin.forwardKinematics(m, d, q, v)
    pin.updateFramePlacements(m, d)
    sa, p, fa = d.oMf[f.support].copy(), d.oMf[f.pelvis].copy(), d.oMf[f.foot].copy()
    v_sa = pin.getFrameVelocity(m, d, f.support, pin.LOCAL_WORLD_ALIGNED).vector
    v_p = pin.getFrameVelocity(m, d, f.pelvis, pin.LOCAL_WORLD_ALIGNED).vector
    v_fa = pin.getFrameVelocity(m, d, f.foot, pin.LOCAL_WORLD_ALIGNED).vector
    g = _geometry()
    p_new = p * pin.SE3(g.upright[support].T @ g.upright[new_side], np.zeros(3))
    theta_new = solve(fa.actInv(p_new).homogeneous, p_new.actInv(sa).homogeneous, new_side, model=model)
    pelvis_velocity = _relative_velocity(fa, v_fa, p_new, v_p)
    foot_velocity = _relative_velocity(p_new, v_p, sa, v_sa)
    theta_dot_new = joint_velocities(new, theta_new, pelvis_velocity, foot_velocity)
    base_new = new.data.oMf[operational_frames(new.model).support]  # fixed base: the same at every θ
    return SupportChange(new_side, theta_new, theta_dot_new, (fa * base_new.inverse()).homogeneous, v_fa.copy())
