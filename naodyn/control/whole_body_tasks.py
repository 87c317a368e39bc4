"""What the whole-body QP (:mod:`naodyn.control.whole_body`) tracks and how hard: the task-space PD gains
(:class:`Gains`), the cost weights (:class:`Weights`) and the tasks' references of a walk (:func:`task_references`:
the CoM of the reference configuration, the swing sole, the leg joints).

The CoM reference is the CoM of the *reference configuration* (the joint references with the support sole at the
pattern's support ankle), not the preview plan's LIPM CoM: it uses the whole robot's masses and is exactly the CoM of
the posture the other tasks ask for, so the tasks agree when the walk is tracked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from naodyn import models, validation
from naodyn.dynamics.floating_base import WholeBody
from naodyn.gait import References
from naodyn.models import nao_h25


@dataclass(frozen=True)
class Gains:
    """Task-space PD gains (K_p 1/s², K_d 1/s) of the CoM, swing foot, torso and posture tasks: each critically
    damped (K_d = 2√K_p), ω = 20 rad/s for the tasks, 10 rad/s for the posture."""

    com: tuple[float, float] = (400.0, 40.0)
    foot: tuple[float, float] = (400.0, 40.0)
    torso: tuple[float, float] = (400.0, 40.0)
    posture: tuple[float, float] = (100.0, 20.0)


@dataclass(frozen=True)
class Weights:
    """Cost weights (dimensionless multipliers of the squared errors in m/s², rad/s², N, N·m)."""

    com: float = 100.0
    foot: float = 100.0
    torso: float = 10.0
    posture: float = 1.0
    torque: float = 1e-6
    wrench: float = 1e-2


@dataclass(frozen=True)
class TaskReferences:
    """What the QP tracks, one row per sample: ``com`` (N, 3, 3) CoM position, velocity, acceleration (m, m/s, m/s²,
    world); ``foot`` (N, 3, 3) the free sole's position, velocity and acceleration (world, flat foot); ``free``
    (N,) the free foot's side; ``legs`` (N, 3, 12) the leg joint references (rad, rad/s, rad/s², NAOqi order)."""

    com: NDArray[np.float64]
    foot: NDArray[np.float64]
    free: NDArray[np.str_]
    legs: NDArray[np.float64]


def task_references(references: References) -> TaskReferences:
    """The tasks' references of a walk (module docstring). CoM: the CoM of the reference configuration
    (:meth:`WholeBody.configuration` of the NAOqi leg references with the support sole at the pattern's support
    ankle minus FootHeight), its velocity and acceleration by central differences (``np.gradient``, O(dt²))."""
    body = WholeBody()
    m, d = body.model, body.data
    qr, vr, ar = (
        models.to_naoqi_array(x, references.support) for x in (references.q_ref, references.v_ref, references.a_ref)
    )
    t = np.asarray(references.t, dtype=float)
    support = np.asarray(references.support).astype(str)
    ankle = np.asarray(references.support_ankle, dtype=float)
    below = np.array([0.0, 0.0, nao_h25.FOOT_HEIGHT])
    com = np.empty((len(t), 3))
    for k in range(len(t)):
        q = body.configuration(qr[k], support[k], pin.SE3(np.eye(3), ankle[k] - below))
        com[k] = pin.centerOfMass(m, d, q)
    dcom = np.gradient(com, t, axis=0)
    foot = np.asarray(references.foot, dtype=float) - below
    return TaskReferences(
        com=np.stack([com, dcom, np.gradient(dcom, t, axis=0)], axis=1),
        foot=np.stack([foot, np.asarray(references.foot_velocity), np.asarray(references.foot_acceleration)], axis=1),
        free=np.array([validation.other_side(s) for s in support]),
        legs=np.stack([qr, vr, ar], axis=1),
    )
