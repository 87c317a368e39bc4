"""The robot a view shows: ``nao-h25`` configurations in the world of a walk (Pinocchio only, no meshcat).

One ``nao-h25`` model (free-flyer at the torso, the 12 leg joints independent) with the URDF's primitive geometry.
Its joint values are the NAOqi angles of each row, ``joint_map(support).to_naoqi(q)``; its torso is placed so that
the support ankle sits at the row's ``support_ankle``, world-aligned (the chain's fixed base, foot flat); a whole-body
run is shown in its own simulated configurations (``Result.body.q``). The
support foot therefore stays where it landed and the robot walks forward across every support switch, with no jump
(:func:`configurations`). The sole plates are made translucent (:data:`SOLE_OPACITY`) so that the overlays on the
floor show through them.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.errors import InvalidChoice, InvalidShape, NonFiniteValue
from naodyn.models import joint_map, load, nao_h25
from naodyn.sim.result import Result

#: Opacity of the sole plates, so that the support polygon and the ZMP underneath stay visible.
SOLE_OPACITY = 0.45

_SUPPORT_ANKLE_FRAME = {"right": "r_ankle", "left": "l_ankle"}


def check_result(result: Result) -> None:
    """Refuse what the viewer cannot draw: not a Result, no sample, an unknown support side, bad or non-finite
    arrays."""
    if not isinstance(result, Result):
        raise InvalidChoice("result type", type(result).__name__, ("naodyn.sim.result.Result",))
    n = validation.integer("number of samples", len(result), low=1)
    for side in np.unique(np.asarray(result.support, dtype=str)):
        validation.support(str(side))
    for name, width in (("q", 12), ("support_ankle", 3), ("pelvis_ref", 3), ("foot_ref", 3), ("zmp", 3)):
        array = np.asarray(getattr(result, name), dtype=float)
        if array.shape != (n, width):
            raise InvalidShape(f"result.{name}", array.shape, (n, width))
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            row, col = (int(x) for x in bad[0])
            raise NonFiniteValue(f"result.{name}[{row}]", col, float(array[row, col]))


class DisplayModel:
    """The displayed ``nao-h25`` (hip yaw-pitch joints independent, sole plates translucent) and its index maps.

    Each view builds its own and is its only user: the Pinocchio ``Data`` in which it computes forward kinematics
    belongs to it alone (a viewer drawing :attr:`model` brings its own ``Data``), and nothing is cached between views.
    """

    def __init__(self) -> None:
        robot = load("nao-h25", coupled=False)
        m = robot.model
        self.model: pin.Model = m
        self.visual_model: pin.GeometryModel = robot.visual_model
        self._data = robot.data
        self._q_index: dict[str, NDArray[np.int_]] = {}  # support side -> configuration index of θ1 … θ12's joints
        self._signs: dict[str, NDArray[np.float64]] = {}  # support side -> NAOqi sign of θ1 … θ12
        self._ankle: dict[str, int] = {}  # support side -> frame id of the support ankle
        for side in validation.SUPPORTS:
            jm = joint_map(side)
            self._q_index[side] = np.array([m.joints[m.getJointId(name)].idx_q for name in jm.names])
            self._signs[side] = np.array(jm.signs)
            self._ankle[side] = m.getFrameId(_SUPPORT_ANKLE_FRAME[side])
        for obj in self.visual_model.geometryObjects:
            if _is_sole_plate(m, obj):
                obj.meshColor = np.array([*obj.meshColor[:3], SOLE_OPACITY])

    def configurations(self, result: Result, rows: ArrayLike) -> NDArray[np.float64]:
        """Configurations (nq = 19) of the given rows of a checked result, see :func:`configurations`."""
        m, d = self.model, self._data
        rows = np.asarray(rows, dtype=int)
        if result.body is not None:  # a whole-body run: the simulated configuration of this very model
            return np.array(result.body.q[rows], dtype=float)
        out = np.empty((len(rows), m.nq))
        for k, i in enumerate(rows):
            side = str(result.support[i])
            q = pin.neutral(m)
            q[self._q_index[side]] = self._signs[side] * np.asarray(result.q[i], dtype=float)
            pin.framesForwardKinematics(m, d, q)
            ankle = pin.SE3(np.eye(3), np.asarray(result.support_ankle[i], dtype=float))
            torso = ankle * d.oMf[self._ankle[side]].inverse()
            q[:7] = pin.SE3ToXYZQUAT(torso)
            out[k] = q
        return out

    def frame_origins(self, qs: ArrayLike) -> NDArray[np.float64]:
        """World positions (m) of every frame origin of the model at each configuration of ``qs``, stacked."""
        m, d = self.model, self._data
        points: list[NDArray[np.float64]] = []
        for q in np.asarray(qs, dtype=float):
            pin.framesForwardKinematics(m, d, q)
            points.extend(d.oMf[f].translation.copy() for f in range(m.nframes))  # a copy: oMf is overwritten
        return np.array(points)


def _is_sole_plate(model: pin.Model, obj: pin.GeometryObject) -> bool:
    """The flat box under an ankle whose footprint is the sole rectangle."""
    shape = obj.geometry
    on_foot = model.frames[obj.parentFrame].name in _SUPPORT_ANKLE_FRAME.values()
    return (
        on_foot
        and hasattr(shape, "halfSide")
        and abs(2 * shape.halfSide[0] - (nao_h25.SOLE_FRONT + nao_h25.SOLE_BACK)) < 1e-9
    )


def configurations(result: Result, rows: ArrayLike | None = None) -> NDArray[np.float64]:
    """``nao-h25`` configurations (uncoupled, nq = 19) of the rows of a walk, in the walk's world frame M.

    Entries 7 … 18 are the NAOqi leg angles (rad) of each row, ``joint_map(support).to_naoqi(q)``; entries 0 … 6
    the torso's free-flyer pose (position in m, unit quaternion x, y, z, w), chosen so that the support ankle of
    the row is at ``support_ankle`` and world-aligned — the placement of the chain's fixed base:
    T_torso = T(support_ankle) · (T_ankle^torso(q))⁻¹. A whole-body run (``result.body``) shows its simulated
    configurations as they are (the support sole may tilt or slide there).
    """
    check_result(result)
    rows = np.arange(len(result)) if rows is None else np.asarray(rows, dtype=int)
    return DisplayModel().configurations(result, rows)
