"""The hip yaw-pitch coupling: a Pinocchio mimic model and its uncoupled twin, derived from the mimic model itself.

NAO drives LHipYawPitch and RHipYawPitch with one motor. The thesis keeps θ6 and θ7 as two joints of its chain
(Table 3.1) and states the constraint on its references, θ7 = −θ6 in the chain's axis directions (erratum E-11);
``naodyn.load(..., coupled=True)`` makes the constrained joint a Pinocchio mimic joint instead. For a mimic model
with nv independent velocities and nvExtended joint velocities, the uncoupled twin (every joint independent) has

    v_full = G·v,        q_full[i] = s_i · q[k_i] + o_i,                                           (1)

with G (nvExtended × nv) the constant selection matrix: one 1 per independent joint velocity and the scaling s of
each mimicking joint in the column of the joint it mimics; o is the mimic offset. The joint-space terms of eq. 3.54
of the coupled model are the projections of the twin's:

    M = Gᵀ·M_full(q_full)·G,   C = Gᵀ·C_full(q_full, G·v)·G,   G(q) = Gᵀ·G_full(q_full).              (2)

Pinocchio 4.1 needs (2) for M and C: ``computeCoriolisMatrix`` is silently wrong on mimic models, ``crba`` on a mimic
model drifts on repeated calls with the same ``Data``, and ``aba`` refuses them (see :mod:`naodyn.dynamics`).

:func:`of` derives the twin and G from any mimic ``pin.Model`` (its ``mimicking_joints``, ``mimicked_joints`` and the
``JointModelMimic`` scaling and offset) and keeps the result on that model object, so it travels with the model:
no registry, and a copy of the model (``model.copy()``, pickling) derives its own on first use. A mimicking joint
must be a 1-dof revolute or prismatic joint; anything else raises :class:`~naodyn.errors.UnsupportedMimicJoint`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn.errors import UnsupportedMimicJoint

#: The attribute of a ``pin.Model`` that holds its :class:`Coupling` once :func:`of` has derived it.
_ATTRIBUTE = "_naodyn_coupling"

_REVOLUTE = (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)
_PRISMATIC = (pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ)


@dataclass(frozen=True, eq=False)
class Coupling:
    """How a coupled (mimic) model relates to the same model with every joint independent, eq. (1).

    ``full`` is the uncoupled twin (with its own ``full_data``, used only by naodyn's dynamics of the coupled model);
    ``selection`` is G (full nv × nv), v_full = G·v; configurations map entry by entry,
    q_full = q[q_index]·q_scale + q_offset; ``v_index`` holds the twin's velocity index of each of the model's nv
    velocities (the joint that owns it).
    """

    full: pin.Model
    full_data: pin.Data
    selection: NDArray[np.float64]
    q_index: NDArray[np.intp]
    q_scale: NDArray[np.float64]
    q_offset: NDArray[np.float64]
    v_index: NDArray[np.intp]

    def full_configuration(self, q: ArrayLike) -> NDArray[np.float64]:
        """q_full of the uncoupled twin from q of the coupled model, eq. (1)."""
        return np.asarray(q)[self.q_index] * self.q_scale + self.q_offset

    def full_armature(self, armature: ArrayLike) -> NDArray[np.float64]:
        """The twin's armature (nvExtended) from the coupled model's (nv): on the joints that own each velocity.

        With it Gᵀ·(M_full + diag(armature_full))·G = Gᵀ·M_full·G + diag(armature), as ``pin.rnea`` adds it.
        """
        full = np.zeros(self.full.nv)
        full[self.v_index] = armature
        return full


def of(model: pin.Model) -> Coupling | None:
    """The :class:`Coupling` of a mimic model (derived on first use and kept on ``model``), None without mimic joints.

    The twin is derived once per model object: a model whose joints or inertias are edited after its first coupled
    dynamics call keeps the old twin; :func:`derive` makes a fresh one.
    """
    if model.nv == model.nvExtended:
        return None
    record = model.__dict__.get(_ATTRIBUTE)
    if record is None:
        record = derive(model)
        setattr(model, _ATTRIBUTE, record)
    return record


def derive(model: pin.Model) -> Coupling:
    """Build the uncoupled twin and the maps of eq. (1) of a mimic model.

    The twin has the model's joints (each mimicking joint replaced by the revolute or prismatic joint it moves, read
    off its motion subspace S = s·S_joint), joint placements, inertias and gravity; enough for eq. 3.54, not a
    model for kinematics (no frames but the joints', no limits).
    """
    mimicking = {int(j): int(p) for j, p in zip(model.mimicking_joints, model.mimicked_joints)}  # joint: mimicked
    full = pin.Model()
    full.name = model.name
    full.gravity = model.gravity
    full.inertias[0] = model.inertias[0]  # a fixed base's own body (e.g. the support foot of nao-h25-legs)
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        if jid in mimicking:
            joint = _mimicked_motion(model, jid, mimicking[jid])
        new = full.addJoint(model.parents[jid], joint, model.jointPlacements[jid], model.names[jid])
        full.inertias[new] = model.inertias[jid]
        full.addJointFrame(new)
    selection = np.zeros((full.nv, model.nv))
    q_index = np.zeros(full.nq, dtype=np.intp)
    q_scale, q_offset = np.ones(full.nq), np.zeros(full.nq)
    v_index = np.zeros(model.nv, dtype=np.intp)
    for jid in range(1, model.njoints):
        jm, jf = model.joints[jid], full.joints[jid]
        if jid in mimicking:
            mimic = jm.extract()
            primary = model.joints[mimicking[jid]]
            selection[jf.idx_v, primary.idx_v] = mimic.scaling
            q_index[jf.idx_q], q_scale[jf.idx_q], q_offset[jf.idx_q] = primary.idx_q, mimic.scaling, mimic.offset
            continue
        for k in range(jm.nv):
            selection[jf.idx_v + k, jm.idx_v + k] = 1.0
            v_index[jm.idx_v + k] = jf.idx_v + k
        for k in range(jm.nq):
            q_index[jf.idx_q + k] = jm.idx_q + k
    record = Coupling(full, full.createData(), selection, q_index, q_scale, q_offset, v_index)
    _check_kinematics(model, record)
    return record


def _check_kinematics(model: pin.Model, record: Coupling) -> None:
    """Every joint frame of the twin at q_full equals the mimic model's at q (two fixed configurations), else raise."""
    data, full_data = model.createData(), record.full.createData()
    steps = np.random.default_rng(0).uniform(-1.0, 1.0, (2, model.nv))
    for step in steps:
        q = pin.integrate(model, pin.neutral(model), step)
        pin.forwardKinematics(model, data, q)
        pin.forwardKinematics(record.full, full_data, record.full_configuration(q))
        for jid in range(1, model.njoints):
            if not np.allclose(data.oMi[jid].homogeneous, full_data.oMi[jid].homogeneous, rtol=0.0, atol=1e-9):
                raise UnsupportedMimicJoint(model.names[jid], "the uncoupled twin derived from it moves differently")


def _mimicked_motion(model: pin.Model, jid: int, primary: int) -> pin.JointModel:
    """The 1-dof joint a mimicking joint moves, from its motion subspace S = scaling · S_joint."""
    mimic = model.joints[jid].extract()
    name = model.names[jid]
    if model.joints[primary].nq != 1 or model.joints[primary].nv != 1 or mimic.scaling == 0.0:
        raise UnsupportedMimicJoint(name, "its mimicked joint has more than one configuration entry or scaling 0")
    data = model.joints[jid].createData()
    model.joints[jid].calc(data, pin.neutral(model))
    s = np.ravel(data.S) / mimic.scaling
    linear, angular = s[:3], s[3:]
    for axis, kinds in ((angular, _REVOLUTE), (linear, _PRISMATIC)):
        other = linear if axis is angular else angular
        if np.any(other != 0.0) or not np.any(axis != 0.0):
            continue
        for i, kind in enumerate(kinds):
            if axis[i] == 1.0 and np.count_nonzero(axis) == 1:
                return kind()
        unaligned = pin.JointModelRevoluteUnaligned if kinds is _REVOLUTE else pin.JointModelPrismaticUnaligned
        return unaligned(axis)
    raise UnsupportedMimicJoint(name, f"its motion subspace {s.tolist()} is neither a rotation nor a translation")
