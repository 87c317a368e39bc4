"""The joint trajectory every export writes (:class:`Motion`: time, support side, the 12 leg angles by NAOqi name),
and the checks of NAO's joint ranges that come before any playback.

1. *Hip yaw-pitch.* LHipYawPitch and RHipYawPitch are one motor; "in case of conflicting orders, LHipYawPitch
   always takes the priority" (docs/sources.md#S-3f). naodyn sends LHipYawPitch only: RHipYawPitch cannot be
   commanded on its own, so a key for it would at best repeat LHipYawPitch and at worst be silently overridden.
   References where the two differ by more than ``hyp_tolerance`` (default :data:`HYP_TOLERANCE`) are refused
   (:class:`~naodyn.errors.HipYawPitchConflict`, :func:`check_hip_yaw_pitch`), since the robot would not follow
   the right leg's reference. Webots' NAO has a motor per side, so the ``.motion`` file drives RHipYawPitch with
   the LHipYawPitch value (:func:`commanded`).
2. *Position limits.* Every sample of every joint must lie in the Aldebaran V4/V5 range of
   :data:`naodyn.models.nao_h25.JOINTS` (docs/sources.md#S-10), else :class:`~naodyn.errors.JointLimitViolation`
   (:func:`check_positions`).

The velocity limits (:data:`VELOCITY`) are checked on the played motion (:mod:`naodyn.io.playback`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.errors import HipYawPitchConflict, InvalidShape, JointLimitViolation, OutOfRange
from naodyn.formatting import number
from naodyn.models import nao_h25, to_naoqi_array
from naodyn.models.nao_h25 import LEG_JOINTS
from naodyn.sim.result import Result

if TYPE_CHECKING:
    from naodyn.gait import References

#: Position limits (rad) and velocity limits (rad/s) of the columns of every joint array of :mod:`naodyn.io`, the
#: leg joints in NAOqi order (:data:`naodyn.models.nao_h25.LEG_JOINTS`; nao_h25.JOINTS: S-10 ranges, S-1 velocities).
LOWER = np.array([nao_h25.JOINT_BY_NAME[n].lower for n in LEG_JOINTS])
UPPER = np.array([nao_h25.JOINT_BY_NAME[n].upper for n in LEG_JOINTS])
VELOCITY = np.array([nao_h25.JOINT_BY_NAME[n].velocity for n in LEG_JOINTS])
#: Largest accepted |LHipYawPitch − RHipYawPitch| of a motion (rad).
HYP_TOLERANCE = 1e-3

_HYP = LEG_JOINTS.index("LHipYawPitch"), LEG_JOINTS.index("RHipYawPitch")


@dataclass(frozen=True, eq=False)
class Motion:
    """A joint trajectory of NAO's legs: ``t`` (N,) s, strictly increasing; ``support`` (N,) "right"/"left";
    ``angles`` (N, 12) rad, columns :data:`LEG_JOINTS` (NAOqi names and signs); ``source`` says where it came from."""

    t: NDArray[np.float64]
    support: NDArray[np.str_]
    angles: NDArray[np.float64]
    source: str

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or len(t) < 2:
            raise InvalidShape("t", t.shape, (max(len(np.atleast_1d(t)), 2),))
        validation.vector("t", t, len(t))
        if np.any(np.diff(t) <= 0):
            i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
            before = float(t[i - 1])
            raise OutOfRange(f"t[{i}]", float(t[i]), f"> t[{i - 1}] = {number(before)} s (strictly increasing times)")
        angles = np.asarray(self.angles, dtype=float)
        if angles.shape != (len(t), len(LEG_JOINTS)):
            raise InvalidShape("angles", angles.shape, (len(t), len(LEG_JOINTS)))
        validation.vector("angles", angles.ravel(), angles.size)  # a bad entry is named by its flat index
        support = np.broadcast_to(np.asarray(self.support, dtype=str), t.shape)
        for side in np.unique(support):
            validation.support(str(side))
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "support", support)

    @classmethod
    def from_theta(cls, t: ArrayLike, theta: ArrayLike, support: ArrayLike, source: str) -> Motion:
        """A motion from thesis joint vectors θ1 … θ12 (N, 12, rad), each row in the chain of its support side, mapped
        to NAOqi angles by :func:`naodyn.joint_map` of that side (q_NAOqi = s_j · θ_j, docs/conventions.md#naoqi)."""
        theta = np.asarray(theta, dtype=float)
        t = np.asarray(t, dtype=float)
        if theta.shape != (len(t), len(LEG_JOINTS)):
            raise InvalidShape("theta", theta.shape, (len(t), len(LEG_JOINTS)))
        sides = np.broadcast_to(np.asarray(support, dtype=str), t.shape)
        return cls(t, sides, to_naoqi_array(theta, sides), source)

    @classmethod
    def from_references(cls, refs: References, source: str = "gait references") -> Motion:
        """The joint references of a walk (:func:`naodyn.gait.references`)."""
        return cls.from_theta(refs.t, refs.q_ref, refs.support, source)

    @classmethod
    def from_result(cls, result: Result, signal: str = "q", source: str = "walk result") -> Motion:
        """A simulated walk: its simulated positions (``signal="q"``) or the references it tracked (``"q_ref"``)."""
        validation.choice("result signal", signal, ("q", "q_ref"))
        return cls.from_theta(result.t, getattr(result, signal), result.support, f"{source}, {signal}")

    def joint(self, name: str) -> NDArray[np.float64]:
        """The angle of one NAOqi leg joint over time (rad)."""
        validation.choice("NAOqi leg joint", name, LEG_JOINTS)
        return self.angles[:, LEG_JOINTS.index(name)]


def commanded(angles: ArrayLike) -> NDArray[np.float64]:
    """The angles the motors receive (a copy of ``angles``, (N, 12), columns :data:`LEG_JOINTS`): RHipYawPitch replaced
    by LHipYawPitch (one motor, docs/sources.md#S-3f)."""
    out = np.array(angles, dtype=float)
    out[:, _HYP[1]] = out[:, _HYP[0]]
    return out


def check_hip_yaw_pitch(motion: Motion, tolerance: float = HYP_TOLERANCE) -> None:
    """Raise :class:`~naodyn.errors.HipYawPitchConflict` at the first sample where |LHipYawPitch − RHipYawPitch|
    exceeds ``tolerance`` (rad): one motor drives both (docs/sources.md#S-3f)."""
    left, right = motion.angles[:, _HYP[0]], motion.angles[:, _HYP[1]]
    bad = np.flatnonzero(np.abs(left - right) > tolerance)
    if bad.size:
        i = int(bad[0])
        raise HipYawPitchConflict(float(motion.t[i]), float(left[i]), float(right[i]), tolerance)


def check_positions(motion: Motion) -> None:
    """Raise :class:`~naodyn.errors.JointLimitViolation` at the first sample with a joint outside its range
    (docs/sources.md#S-10), naming the joint that is furthest out there."""
    over = np.maximum(motion.angles - UPPER, LOWER - motion.angles)
    rows = np.flatnonzero((over > 0).any(axis=1))
    if rows.size:
        i = int(rows[0])
        j = int(np.argmax(over[i]))
        raise JointLimitViolation(LEG_JOINTS[j], float(motion.t[i]), float(motion.angles[i, j]), (LOWER[j], UPPER[j]))


__all__ = [
    "HYP_TOLERANCE",
    "LOWER",
    "UPPER",
    "VELOCITY",
    "Motion",
    "check_hip_yaw_pitch",
    "check_positions",
    "commanded",
]
