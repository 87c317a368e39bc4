"""The closed-form inverse kinematics of the thesis' leg chain (section 3.3.2, docs/thesis.md#ik) and its branches.

**Targets.** Two homogeneous 4×4 matrices (``pin.SE3`` is accepted too), both built from frames of the Pinocchio
model of :func:`naodyn.load`:

* ``pelvis_in_support`` — the pose of the pelvis frame Σ_P (frame ``"pelvis"``: origin at the pelvis point P, the
  hip yaw-pitch axes' intersection; RotX(−45°) from the world at θ = 0 for right support) in the support-ankle frame
  (``"support_ankle"``: at the support ankle joint, world-aligned, fixed);
* ``foot_in_pelvis`` — the pose of the free-ankle frame (``"free_ankle"``: at the free ankle joint, world-aligned
  at θ = 0, i.e. sole flat and pointing forward) in Σ_P — the thesis' eq. (3.10), T_12^P = T_M^P · T_12^M.

:func:`naodyn.kinematics.solver.targets` builds both from world positions (and optional rotations relative to the
standing pose).

**Closed form** (:func:`closed_form`; the thesis' method of section 3.3.2 after ref. [43], as corrected in
docs/errata.md (E-10, E-19) and generalised from pure translation to any orientation). The support ankle's roll/pitch
axes meet at the ankle, the three hip axes of each leg meet at the hip centre, so each leg splits into a position
problem and an orientation problem:

* support leg (θ1 … θ6): the support hip centre H_s = P − r67·z_P (in the support-ankle frame) gives
  θ1 = atan2(−v_y, v_z) (v = H_s − ankle), the knee θ3 from the ankle–knee–hip triangle and θ2 from its base angle
  (the law-of-cosines triangle); then R_3ᵀ·R_P = Rz(θ4)·Ry(θ5 + 3π/4)·Rz(θ6 − π/2) gives θ4, θ5, θ6 as ZYZ
  Euler angles (the listing's Q5 = atan2(…) − 3π/4, erratum E-10);
* free leg (θ7 … θ12): the free hip centre H_f (constant in Σ_P) seen from the free ankle gives θ12, the knee θ10
  and θ11 (the hip–knee–ankle triangle, listing r812/g_w/h_w with "+r²", E-19); then
  Rx(π/2)·R_9^P·Rx(π) = Rz(θ7 − π/2)·Ry(θ8 − 3π/4)·Rz(−θ9) gives θ7, θ8, θ9 (the listing's Q8 = −atan2(…) + 3π/4,
  E-8/E-10).

For pure translation and feet parallel this reduces to the closed forms of docs/thesis.md#values-step-angles (θ5 = θ1,
θ12 = −θ8, θ6 = θ7 = 0). Left support is solved by mirroring the targets into the right-support chain (y → −y; a
mirrored posture has the same θ, :mod:`naodyn.models.dh`) — the thesis' own left-support branch is unreadable (E-14).

**Branches.** Each leg has up to 2³ solutions: ankle roll (hip above or below the ankle pitch axis), knee (bent
forward or backward) and hip (the two ZYZ solutions). The principal branch puts the hip above the ankle's pitch
axis, bends both knees forward (θ3, θ10 > 0, as NAO's KneePitch) and keeps the hip Euler angle on the side of the
standing pose; :func:`naodyn.kinematics.solver.solve` chooses among them by the joint limits.

**Errors.** A target outside a leg's span raises :class:`~naodyn.errors.UnreachablePose` with the distance by which
it is out of reach. A knee bent less than ``min_knee`` (default :data:`MIN_KNEE`, 2°) raises
:class:`~naodyn.errors.NearSingular` (the leg Jacobian is close to singular there: joint velocities grow like
1/sin θ_knee); the exception carries the solution in ``.theta``. Pass ``min_knee=0`` to accept any bend.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import pi

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.errors import InvalidShape, NearSingular, UnreachablePose
from naodyn.models import dh, params

#: Smallest knee bend (rad) accepted by the IK before it reports a near-singular (stretched-knee) solution: 2°.
MIN_KNEE = np.deg2rad(2.0)

#: The signs (ankle roll, knee, hip) of a leg's principal branch.
PRINCIPAL = (1.0, 1.0, 1.0)

#: Homogeneous sagittal mirror y → −y and the z flip that keeps mirrored frames right-handed (naodyn.models.dh).
_S = np.diag([1.0, -1.0, 1.0, 1.0])
_D = np.diag([1.0, 1.0, -1.0, 1.0])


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


def upright_pelvis(support: str = "right") -> NDArray[np.float64]:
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


def wrap_angles(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles wrapped to [−π, π): (a + π) mod 2π − π."""
    return (a + pi) % (2 * pi) - pi


def _zyz(m: np.ndarray, sign: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, c) with m = Rz(a)·Ry(b)·Rz(c) on the branch sign(sin b) = ``sign``."""
    sb = sign * np.hypot(m[..., 0, 2], m[..., 1, 2])
    b = np.arctan2(sb, m[..., 2, 2])
    a = np.arctan2(sign * m[..., 1, 2], sign * m[..., 0, 2])
    c = np.arctan2(sign * m[..., 2, 1], -sign * m[..., 2, 0])
    return a, b, c


def pose_stack(what: str, pose: ArrayLike | pin.SE3) -> NDArray[np.float64]:
    """A pose or a stack of poses (4×4, (N, 4, 4) or pin.SE3) as an (N, 4, 4) float array; a bad shape raises
    :class:`~naodyn.errors.InvalidShape` and a NaN or infinite entry :class:`~naodyn.errors.NonFiniteValue`, both
    naming ``what``."""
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


def check_knees(theta: NDArray[np.float64], min_knee: float) -> None:
    """Raise :class:`~naodyn.errors.NearSingular` for the first leg of a stack θ (N, 12) whose knee (θ3, θ10) is
    bent less than ``min_knee`` (rad), carrying that sample's θ."""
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
    pelvis_in_support: ArrayLike | pin.SE3,
    foot_in_pelvis: ArrayLike | pin.SE3,
    support: str = "right",
    *,
    branch: tuple[tuple[float, float, float], tuple[float, float, float]] = (PRINCIPAL, PRINCIPAL),
    min_knee: float = MIN_KNEE,
) -> NDArray[np.float64]:
    """θ1 … θ12 (rad) of the thesis chain in closed form (section 3.3.2, docs/thesis.md#ik; see the module docstring).

    Args:
        pelvis_in_support: pose of Σ_P in the support-ankle frame, 4×4 (m), or a stack (N, 4, 4), or ``pin.SE3``.
        foot_in_pelvis: pose of the free-ankle frame in Σ_P (eq. 3.10, T_12^P), same shapes.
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
    pa = pose_stack("pelvis_in_support", pelvis_in_support)
    pl = pose_stack("foot_in_pelvis", foot_in_pelvis)
    if len(pa) != len(pl):
        raise InvalidShape("foot_in_pelvis", pl.shape, pa.shape)
    pa, pl = _to_right(pa, pl, support)
    theta = wrap_angles(
        np.concatenate(
            [
                _support_leg(pa, branch[0]),
                _free_leg(pl, branch[1]),
            ],
            axis=-1,
        )
    )
    check_knees(theta, min_knee)
    single = np.ndim(pelvis_in_support) == 2 or isinstance(pelvis_in_support, pin.SE3)
    return theta[0] if single else theta
