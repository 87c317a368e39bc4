"""Modified Denavit–Hartenberg (Khalil–Kleinfinger) kinematics of the thesis' leg chain.

The thesis models both legs as one serial chain of 12 revolute joints, from the support ankle (frame 0) up to the
pelvis and down the free leg to the free ankle (frame 12) — section 3.1, Table 3.1, eq. 3.1. naodyn uses the chain
as the thesis' MATLAB listing builds it: Table 3.1's α, d, r with constant angle offsets that make
**θ = 0 the NAO standing zero pose** (legs straight, torso upright), which is also NAOqi's zero.

Right-foot support (Table 3.1 as the listing codes it; offsets in the RotZ factor):

====  =====  =====  =====  =====  ===========  =============================================
 j     α      d      r      b      offset       joint (NAOqi name, sign s_j with q_NAOqi = s_j θ_j)
====  =====  =====  =====  =====  ===========  =============================================
 1     0      0      0      0      +π/2         support ankle roll   RAnkleRoll    −1
 2    −90°    0      0      0       0           support ankle pitch  RAnklePitch   +1
 3     0      d3     0      0       0           support knee         RKneePitch    +1
 4     0      d4     0      0       0           support hip pitch    RHipPitch     +1
 5    −90°    0      0      0      +3π/4        support hip roll     RHipRoll      +1
 6    +90°    0      0      0      −π/2         support hip yaw-pitch RHipYawPitch −1
 7    −90°    0      r67    r67    −π/2         free hip yaw-pitch   LHipYawPitch  +1
 8    −90°    0      0      0      −3π/4        free hip roll        LHipRoll      +1
 9    −90°    0      0      0       0           free hip pitch       LHipPitch     +1
 10    0      d10    0      0       0           free knee            LKneePitch    +1
 11    0      d11    0      0       0           free ankle pitch     LAnklePitch   +1
 12   +90°    0      0      0       0           free ankle roll      LAnkleRoll    +1
====  =====  =====  =====  =====  ===========  =============================================

``b`` is Khalil–Kleinfinger's translation along the previous z axis (the generalised six-parameter form used for
trees): joint 7 starts at the pelvis point P, r67 above the support hip centre along z6 (the listing's
``TP6P = TransZ(d77)``). Frame 6 thus stays at the support hip centre, from which Table 3.8 measures the torso CoM
(erratum E-6). Joint 8 uses the offset −3π/4 of the listing's Jacobians and IK, not its printed ``TP78`` (E-8);
joint 12 uses α = +90° (E-9). Frame 0 sits at the support ankle with x0 = y_M, y0 = z_M, z0 = x_M (the listing's
``TMO``).

Left-foot support is the mirror image of right-foot support in the sagittal plane (E-14): with
S = diag(1, −1, 1) and D = diag(1, 1, −1), every frame of the left chain is ``S·T_j·D``. In DH terms α, r and b
change sign and the offsets stay; a mirrored posture then has the **same** θ, and in NAOqi terms (names L ↔ R
swapped) pitch and yaw-pitch angles stay equal while roll angles change sign.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from math import cos, pi, sin

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.models import params

N_JOINTS = 12

#: Mirror in the sagittal plane (y → −y) and the frame flip that keeps mirrored frames right-handed.
MIRROR_Y = np.diag([1.0, -1.0, 1.0])
FLIP_Z = np.diag([1.0, 1.0, -1.0])


def rot_x(a: float) -> NDArray[np.float64]:
    """Homogeneous rotation about x by ``a`` rad."""
    c, s = cos(a), sin(a)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def rot_z(a: float) -> NDArray[np.float64]:
    """Homogeneous rotation about z by ``a`` rad."""
    c, s = cos(a), sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1]])


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> NDArray[np.float64]:
    """Homogeneous translation (m)."""
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def transform(alpha: float, d: float, theta: float, r: float, b: float = 0.0) -> NDArray[np.float64]:
    """Elementary transform T_j^{j−1} of eq. (3.1), Khalil–Kleinfinger modified DH.

    T = TransZ(b) · RotX(α) · TransX(d) · RotZ(θ) · TransZ(r)::

        [ cθ      −sθ      0     d     ]
        [ cα sθ   cα cθ   −sα   −r sα  ]      (+ b on the z row when b ≠ 0)
        [ sα sθ   sα cθ    cα    r cα  ]
        [ 0        0       0     1     ]

    Entry (2, 4) is −r·sin α (erratum E-2: the OCR of eq. 3.1 prints +r·sin α). Angles in rad, lengths in m.
    """
    return trans(z=b) @ rot_x(alpha) @ trans(x=d) @ rot_z(theta) @ trans(z=r)


@dataclass(frozen=True)
class DHJoint:
    """One row of the modified DH table: the joint rotates about z_j by θ_j + ``offset``."""

    alpha: float
    d: float
    r: float
    offset: float
    b: float = 0.0

    def placement(self) -> NDArray[np.float64]:
        """Constant part of T_j^{j−1} (eq. 3.1): TransZ(b)·RotX(α)·TransX(d)·TransZ(r)·RotZ(offset).

        T_j^{j−1}(θ) = this · RotZ(θ).
        """
        return transform(self.alpha, self.d, self.offset, self.r, self.b)

    def mirrored(self) -> DHJoint:
        """The same joint in the sagittal mirror image of the chain (α, r, b change sign)."""
        return replace(self, alpha=-self.alpha, r=-self.r, b=-self.b)


@dataclass(frozen=True, eq=False)
class LegChain:
    """The 12-joint leg chain for one support side: the pose of frame 0 in the world frame M and the DH rows.

    ``pelvis_joint`` and ``pelvis_offset`` place the pelvis point P (the intersection of the two hip yaw-pitch axes):
    P = T_6 · TransZ(pelvis_offset).
    """

    support: str
    base: NDArray[np.float64]
    joints: tuple[DHJoint, ...]
    pelvis_joint: int
    pelvis_offset: float

    def forward_kinematics(self, theta: ArrayLike) -> NDArray[np.float64]:
        """Frames 0 … 12 in the world frame M for the joint vector θ (rad, thesis order): array (13, 4, 4).

        Eq. 3.4 without its extra pelvis factor: T_j^M = T_0^M · Π_{k=1..j} T_k^{k−1}(θ_k).
        """
        q = validation.vector("theta", theta, N_JOINTS)
        frames = np.empty((N_JOINTS + 1, 4, 4))
        frames[0] = self.base
        for j, (joint, qj) in enumerate(zip(self.joints, q), start=1):
            frames[j] = frames[j - 1] @ joint.placement() @ rot_z(qj)
        return frames

    def pelvis(self, theta: ArrayLike) -> NDArray[np.float64]:
        """Pose of the pelvis frame Σ_P in M (the listing's T6 · TP6P): origin at the point P."""
        return self.forward_kinematics(theta)[self.pelvis_joint] @ trans(z=self.pelvis_offset)

    def rest_frames(self) -> NDArray[np.float64]:
        """Frames 0 … 12 at θ = 0 (the NAO standing zero pose)."""
        return self.forward_kinematics(np.zeros(N_JOINTS))


def _right_chain(geometry: params.LegGeometry) -> LegChain:
    g = geometry
    h = pi / 2
    joints = (
        DHJoint(0.0, 0.0, 0.0, +h),
        DHJoint(-h, 0.0, 0.0, 0.0),
        DHJoint(0.0, g.d3, 0.0, 0.0),
        DHJoint(0.0, g.d4, 0.0, 0.0),
        DHJoint(-h, 0.0, 0.0, 3 * pi / 4),
        DHJoint(+h, 0.0, 0.0, -h),
        DHJoint(-h, 0.0, g.r67, -h, b=g.r67),
        DHJoint(-h, 0.0, 0.0, -3 * pi / 4),
        DHJoint(-h, 0.0, 0.0, 0.0),
        DHJoint(0.0, g.d10, 0.0, 0.0),
        DHJoint(0.0, g.d11, 0.0, 0.0),
        DHJoint(+h, 0.0, 0.0, 0.0),
    )
    # The listing's TMO: x0 = y_M, y0 = z_M, z0 = x_M; the right ankle at (0, -d7, 0).
    base = np.array([[0.0, 0, 1, 0], [1, 0, 0, -g.d7], [0, 1, 0, 0], [0, 0, 0, 1]])
    return LegChain("right", base, joints, pelvis_joint=6, pelvis_offset=g.r67)


def leg_chain(support: str = "right", geometry: params.LegGeometry = params.GEOMETRY) -> LegChain:
    """The thesis leg chain (Table 3.1) for right or left support (left by sagittal mirroring, E-14)."""
    validation.support(support)
    right = _right_chain(geometry)
    if support == "right":
        return right
    return LegChain(
        "left",
        mirror_frames(right.base),
        tuple(j.mirrored() for j in right.joints),
        right.pelvis_joint,
        -right.pelvis_offset,
    )


def mirror_frames(frames: NDArray[np.float64]) -> NDArray[np.float64]:
    """Mirror a stack of frames (…, 4, 4) in the sagittal plane: S·T·D for each (the right ↔ left support map)."""
    s, d = np.eye(4), np.eye(4)
    s[:3, :3], d[:3, :3] = MIRROR_Y, FLIP_Z
    return s @ frames @ d


def lumped_masses(support: str = "right") -> tuple[params.LumpedMass, ...]:
    """The six masses of eqs. 3.17–3.22 with Tables 3.8/3.10 mirrored (y → −y) for left support."""
    validation.support(support)
    if support == "right":
        return params.LUMPED_MASSES
    return tuple(
        replace(m, com_b=MIRROR_Y @ m.com_b, inertia_b=MIRROR_Y @ m.inertia_b @ MIRROR_Y) for m in params.LUMPED_MASSES
    )


def mass_in_frame(chain: LegChain, mass: params.LumpedMass) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """CoM ^n l_c and inertia ^n I_c of a lumped mass in the axes of its DH frame n (eqs. 3.15 and 3.43–3.44).

    ^n l_c = (R^M_n(0))ᵀ · ^b l_c and ^n I_c = (R^M_n(0))ᵀ · I_c · R^M_n(0), where R^M_n(0) is the orientation of
    frame n in the world at θ = 0 — Table 3.8/3.10 are world-oriented at the zero pose.
    """
    r0 = chain.rest_frames()[mass.frame][:3, :3]
    return r0.T @ mass.com_b, r0.T @ mass.inertia_b @ r0


#: NAOqi names of θ1 … θ12 for right-foot support (Table 3.1's joints; the thesis' chapter 7 lists them for left
#: support, i.e. with L and R swapped): support leg from the ankle up, then the free leg from the hip down.
_NAOQI_NAMES_RIGHT = (
    "RAnkleRoll",
    "RAnklePitch",
    "RKneePitch",
    "RHipPitch",
    "RHipRoll",
    "RHipYawPitch",
    "LHipYawPitch",
    "LHipRoll",
    "LHipPitch",
    "LKneePitch",
    "LAnklePitch",
    "LAnkleRoll",
)

#: Signs s_j with q_NAOqi = s_j · θ_j (right support). A support-leg joint whose DH axis points along
#: NAO's axis gets −1 (the chain runs foot → torso, against NAO's torso → foot); for left support the mirror
#: flips the axes of the roll joints (1, 5, 8, 12), so their signs change.
_SIGNS = {
    "right": (-1, +1, +1, +1, +1, -1, +1, +1, +1, +1, +1, +1),
    "left": (+1, +1, +1, +1, -1, -1, +1, -1, +1, +1, +1, -1),
}

#: The coupling of the single hip yaw-pitch motor in thesis coordinates (both supports): θ7 = −θ6 (erratum E-11),
#: i.e. LHipYawPitch = RHipYawPitch in NAOqi's.
HIP_YAW_PITCH_COUPLING = (6, 7, -1.0)


def naoqi_names(support: str = "right") -> tuple[str, ...]:
    """NAOqi joint names of θ1 … θ12 for the given support side."""
    validation.support(support)
    if support == "right":
        return _NAOQI_NAMES_RIGHT
    swap = {"L": "R", "R": "L"}
    return tuple(swap[n[0]] + n[1:] for n in _NAOQI_NAMES_RIGHT)


def naoqi_signs(support: str = "right") -> NDArray[np.float64]:
    """Signs s_j (q_NAOqi = s_j θ_j) of θ1 … θ12 for the given support side."""
    validation.support(support)
    return np.array(_SIGNS[support], dtype=float)
