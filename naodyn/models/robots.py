"""naodyn's robot models, loaded into Pinocchio, and the map from thesis joint indices to NAOqi joint names.

Three models, each from a URDF written by :mod:`naodyn.models.urdfgen`:

=================  ===========================================================================================
``thesis-legs``    the thesis chain: fixed base at the support ankle, θ1 … θ12, the six lumped masses (3.33 kg)
``nao-h25-legs``   the same chain and joint frames with the real NAO H25 V5 masses (5.31 kg with the base foot)
``nao-h25``        the whole NAO H25 V5 on a free-flyer root joint at the torso, joint values = NAOqi angles
=================  ===========================================================================================

**The hip yaw-pitch motor.** NAO drives LHipYawPitch and RHipYawPitch with one motor (nao-facts §3.4). The thesis
keeps θ6 and θ7 as two joints of its chain and checks the constraint on its references (θ7 = −θ6 in the chain's
axis directions, erratum E-11); naodyn's chain models do the same by default (``coupled=False``, 12 joints).
``coupled=True`` turns θ7 into a Pinocchio mimic joint of θ6 (``pin.transformJointIntoMimic``, scaling −1): the
chain then has 11 joints. ``nao-h25`` is coupled by default: its URDF declares RHipYawPitch ``<mimic>`` of
LHipYawPitch and is parsed with ``mimic=True`` (nq = 18, nv = 17). Pinocchio 4.1 refuses ``aba`` on mimic models
and silently returns a wrong ``computeCoriolisMatrix``; :mod:`naodyn.dynamics` handles both (see there) using the
:class:`Coupling` that :func:`load` records for each coupled model.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from pinocchio.robot_wrapper import RobotWrapper

from naodyn import validation
from naodyn.errors import InvalidChoice
from naodyn.models import dh
from naodyn.models.files import URDF_DIR

#: The models :func:`load` knows.
MODELS = ("thesis-legs", "nao-h25-legs", "nao-h25")

_FILES = {
    "thesis-legs": "nao_legs_thesis_{support}_support.urdf",
    "nao-h25-legs": "nao_h25_legs_{support}_support.urdf",
    "nao-h25": "nao_h25.urdf",
}


def urdf_path(name: str, support: str = "right") -> Path:
    """Path of the URDF of model ``name`` for a support side (``nao-h25`` has one file for both)."""
    validation.choice("model", name, MODELS)
    validation.support(support)
    return URDF_DIR / _FILES[name].format(support=support)


@dataclass(frozen=True, eq=False)
class Coupling:
    """How a coupled (mimic) model relates to the same model with every joint independent.

    ``full`` is the uncoupled twin (with its own ``full_data``); ``selection`` G (full nv × nv) maps velocities,
    v_full = G·v; configurations map entry by entry, q_full = q[q_index]·q_scale + q_offset (a mimicking joint
    takes scaling · q_mimicked + offset).
    """

    full: pin.Model
    full_data: pin.Data
    selection: np.ndarray
    q_index: np.ndarray
    q_scale: np.ndarray
    q_offset: np.ndarray

    def full_configuration(self, q: np.ndarray) -> np.ndarray:
        """q of the uncoupled twin from q of the coupled model."""
        return q[self.q_index] * self.q_scale + self.q_offset


_COUPLINGS: weakref.WeakKeyDictionary[pin.Model, Coupling] = weakref.WeakKeyDictionary()


def coupling(model: pin.Model) -> Coupling | None:
    """The :class:`Coupling` of a model made by :func:`load` with ``coupled=True``, or None for an uncoupled model."""
    if model.nv == model.nvExtended:
        return None
    return _COUPLINGS.get(model)


def _couple(full: pin.Model, mimic: tuple[tuple[int, int, float, float], ...]) -> tuple[pin.Model, Coupling]:
    """Turn joints of ``full`` into mimic joints: (mimicking id, mimicked id, scaling, offset) each."""
    model = full
    for mimicking, mimicked, scaling, offset in mimic:
        model = pin.transformJointIntoMimic(model, mimicked, mimicking, scaling, offset)
    g = np.zeros((full.nv, model.nv))
    q_index = np.zeros(full.nq, dtype=int)
    q_scale, q_offset = np.ones(full.nq), np.zeros(full.nq)
    for jid in range(1, model.njoints):
        jm, jf = model.joints[jid], full.joints[jid]
        for k in range(jm.nv):
            g[jf.idx_v + k, jm.idx_v + k] = 1.0
        for k in range(jm.nq):
            q_index[jf.idx_q + k] = jm.idx_q + k
    for mimicking, mimicked, scaling, offset in mimic:
        g[full.joints[mimicking].idx_v, model.joints[mimicked].idx_v] = scaling
        i = full.joints[mimicking].idx_q
        q_index[i], q_scale[i], q_offset[i] = model.joints[mimicked].idx_q, scaling, offset
    return model, Coupling(full, full.createData(), g, q_index, q_scale, q_offset)


def _fix_velocity_limits(model: pin.Model) -> None:
    # Pinocchio 4.1 sets lowerVelocityLimit = +max_velocity in addJoint (pinocchio-notes P3); make it symmetric.
    model.lowerVelocityLimit = -model.upperVelocityLimit


def load(name: str, support: str = "right", coupled: bool | None = None) -> RobotWrapper:
    """Load a naodyn model into Pinocchio, the way ``example_robot_data.load`` does.

    Args:
        name: one of :data:`MODELS`.
        support: ``"right"`` or ``"left"``: the foot that carries the fixed base of the leg chains. ``nao-h25`` has
            a free-flyer base, so it is the same model for both values.
        coupled: honour the single hip yaw-pitch motor with a mimic joint (see the module docstring). Default:
            False for the chains (the thesis' 12 joints), True for ``nao-h25``.

    Returns:
        A ``pinocchio.RobotWrapper`` with model, data, visual and collision models (primitive geometry).
    """
    path = urdf_path(name, support)
    if coupled is None:
        coupled = name == "nao-h25"
    validation.choice("coupled", coupled, (True, False))
    if name == "nao-h25":
        robot = RobotWrapper.BuildFromURDF(str(path), root_joint=pin.JointModelFreeFlyer(), mimic=bool(coupled))
        _fix_velocity_limits(robot.model)
        if coupled:
            full = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
            _fix_velocity_limits(full)
            mimicking = robot.model.getJointId("RHipYawPitch")
            mimicked = robot.model.getJointId("LHipYawPitch")
            _, record = _couple(full, ((mimicking, mimicked, 1.0, 0.0),))
            _COUPLINGS[robot.model] = record
        return robot
    robot = RobotWrapper.BuildFromURDF(str(path))
    _fix_velocity_limits(robot.model)
    if not coupled:
        return robot
    j6, j7, scaling = dh.HIP_YAW_PITCH_COUPLING
    model, record = _couple(robot.model, ((j7, j6, scaling, 0.0),))
    _fix_velocity_limits(model)
    coupled_robot = RobotWrapper(model, robot.collision_model, robot.visual_model)
    _COUPLINGS[coupled_robot.model] = record
    return coupled_robot


@dataclass(frozen=True)
class JointMap:
    """Thesis index ↔ NAOqi name and sign of the 12 leg joints of a chain: q_NAOqi[name_j] = sign_j · θ_j."""

    support: str
    names: tuple[str, ...]
    signs: tuple[float, ...]

    def to_naoqi(self, theta: object) -> dict[str, float]:
        """NAOqi angles (rad) by joint name from a thesis joint vector θ1 … θ12."""
        q = validation.vector("theta", theta, dh.N_JOINTS)
        return {n: s * float(x) for n, s, x in zip(self.names, self.signs, q)}

    def from_naoqi(self, angles: dict[str, float]) -> np.ndarray:
        """The thesis joint vector θ1 … θ12 from NAOqi angles by name (all 12 leg joints required)."""
        missing = [n for n in self.names if n not in angles]
        if missing:
            raise InvalidChoice("missing NAOqi joint", missing[0], self.names)
        return validation.vector("theta", [s * angles[n] for n, s in zip(self.names, self.signs)], dh.N_JOINTS)


def joint_map(support: str = "right") -> JointMap:
    """The thesis index ↔ NAOqi map for a support side (the same for ``thesis-legs`` and ``nao-h25-legs``)."""
    return JointMap(support, dh.naoqi_names(support), tuple(float(s) for s in dh.naoqi_signs(support)))
