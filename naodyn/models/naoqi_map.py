"""The map between the thesis' joint vector θ1 … θ12 (Table 3.1) and NAOqi's leg joint angles: q_NAOqi = s_j · θ_j.

θ_j drives the NAO joint ``names[j]`` of its support side's chain (:func:`naodyn.models.dh.naoqi_names`) with the
sign s_j (:func:`naodyn.models.dh.naoqi_signs`); the same map serves ``thesis-legs`` and ``nao-h25-legs``. For one
vector, :class:`JointMap` gives a dict by name; for rows of a walk, each row in the chain of its own support side,
:func:`to_naoqi_array` and :func:`from_naoqi_array` give the columns in NAOqi order
(:data:`naodyn.models.nao_h25.LEG_JOINTS`). Since s_j = ±1 the map is its own inverse: θ_j = s_j · q_NAOqi.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.errors import InvalidChoice, InvalidShape
from naodyn.models import dh, nao_h25


@dataclass(frozen=True)
class JointMap:
    """Thesis index ↔ NAOqi name and sign of the 12 leg joints of a chain: q_NAOqi[name_j] = sign_j · θ_j."""

    support: str
    names: tuple[str, ...]
    signs: tuple[float, ...]

    def to_naoqi(self, theta: ArrayLike) -> dict[str, float]:
        """NAOqi angles (rad) by joint name from a thesis joint vector θ1 … θ12."""
        q = validation.vector("theta", theta, dh.N_JOINTS)
        return {n: s * float(x) for n, s, x in zip(self.names, self.signs, q)}

    def from_naoqi(self, angles: dict[str, float]) -> NDArray[np.float64]:
        """The thesis joint vector θ1 … θ12 from NAOqi angles by name (all 12 leg joints required)."""
        missing = [n for n in self.names if n not in angles]
        if missing:
            raise InvalidChoice("missing NAOqi joint", missing[0], self.names)
        return validation.vector("theta", [s * angles[n] for n, s in zip(self.names, self.signs)], dh.N_JOINTS)


def joint_map(support: str = "right") -> JointMap:
    """The thesis index ↔ NAOqi map for a support side (the same for ``thesis-legs`` and ``nao-h25-legs``)."""
    return JointMap(support, dh.naoqi_names(support), tuple(float(s) for s in dh.naoqi_signs(support)))


def naoqi_columns(support: str = "right") -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Columns (in :data:`~naodyn.models.nao_h25.LEG_JOINTS` order) of θ1 … θ12 of a support side, and their signs.

    ``q_naoqi[..., cols] = theta * signs`` and ``theta = q_naoqi[..., cols] * signs``.
    """
    names = dh.naoqi_names(support)
    return np.array([nao_h25.LEG_JOINTS.index(n) for n in names], dtype=np.intp), dh.naoqi_signs(support)


def _sides(supports: ArrayLike | str, n: int) -> NDArray[np.str_]:
    """``supports`` as n valid support sides: one per row, or one side for all rows."""
    sides = np.asarray(supports).astype(str)
    if sides.shape not in ((), (n,)):
        raise InvalidShape("supports", sides.shape, (n,))
    sides = np.broadcast_to(sides, (n,))
    bad = np.flatnonzero((sides != "right") & (sides != "left"))
    if bad.size:
        validation.support(str(sides[bad[0]]))
    return sides


def _rows(what: str, x: ArrayLike, supports: ArrayLike | str) -> tuple[NDArray[np.float64], NDArray[np.str_]]:
    """``x`` as an (N, 12) float array and its N support sides."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != dh.N_JOINTS:
        raise InvalidShape(what, x.shape, (x.shape[0] if x.ndim else 0, dh.N_JOINTS))
    return x, _sides(supports, x.shape[0])


def to_naoqi_array(theta: ArrayLike, supports: ArrayLike | str) -> NDArray[np.float64]:
    """NAOqi leg angles (N, 12; :data:`~naodyn.models.nao_h25.LEG_JOINTS` order) of rows of θ1 … θ12 (N, 12).

    Row i is in the chain of support side ``supports[i]`` (or ``supports`` for every row): q_NAOqi = s_j · θ_j.
    Also maps velocities, accelerations and torques (the map is linear).
    """
    theta, sides = _rows("theta", theta, supports)
    out = np.empty_like(theta)
    for side in validation.SUPPORTS:
        rows = sides == side
        cols, signs = naoqi_columns(side)
        out[np.ix_(rows, cols)] = theta[rows] * signs
    return out


def from_naoqi_array(angles: ArrayLike, supports: ArrayLike | str) -> NDArray[np.float64]:
    """Rows of θ1 … θ12 (N, 12) from NAOqi leg angles (N, 12; LEG_JOINTS order): θ_j = s_j · q_NAOqi."""
    angles, sides = _rows("angles", angles, supports)
    out = np.empty_like(angles)
    for side in validation.SUPPORTS:
        rows = sides == side
        cols, signs = naoqi_columns(side)
        out[rows] = angles[np.ix_(rows, cols)] * signs
    return out


def naoqi_names(supports: ArrayLike) -> NDArray[np.object_]:
    """NAOqi name of θ1 … θ12 of each row (N, 12), row i in the chain of support side ``supports[i]`` (N,)."""
    sides = np.asarray(supports).astype(str)
    if sides.ndim != 1:
        raise InvalidShape("supports", sides.shape, (sides.size,))
    sides = _sides(sides, sides.shape[0])
    names = np.empty((sides.shape[0], dh.N_JOINTS), dtype=object)
    for side in validation.SUPPORTS:
        names[sides == side] = dh.naoqi_names(side)
    return names


def leg_indices(model: pin.Model) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The configuration and velocity indices (``idx_q``, ``idx_v``) of the 12 leg joints of a ``nao-h25`` model, in
    NAOqi order (:data:`~naodyn.models.nao_h25.LEG_JOINTS`)."""
    joints = [model.joints[model.getJointId(name)] for name in nao_h25.LEG_JOINTS]
    return np.array([j.idx_q for j in joints]), np.array([j.idx_v for j in joints])
