"""The torso's motion between the samples of a saved whole-body result, checked against its saved velocity
(:func:`check`, used by :func:`naodyn.sim.result.check_fields`): a torso that jumps between samples is an altered
file."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from naodyn.fileio.files import NpzFields
from naodyn.formatting import number

#: Slack (m, rad) of the torso's motion between samples beyond what its velocity allows (:func:`check`):
#: rounding of positions and angles of order 1 (a few 1e-16) with a wide margin; the runs meet the bound to 1e-17.
MOTION_ATOL = 1e-12


def check(f: NpzFields, dt: float, rtol: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> None:
    """The torso moves from one sample to the next as its saved velocity takes it. The whole-body runs step
    q_{k+1} = q_k ⊕ dt·v_{k+1} (semi-implicit Euler, ``pin.integrate``: :mod:`naodyn.sim.integrators`): the torso turns
    by exp(dt ω_{k+1}), through the angle dt |ω_{k+1}|, and moves by R_k V(dt ω_{k+1}) dt v_{k+1}, whose length is at
    most dt |v_{k+1}| (the SE(3) left Jacobian V is normal with eigenvalues 1 and sinc(θ/2) e^{±iθ/2}: norm 1). So
    |p_{k+1} − p_k| and the angle between q_k and q_{k+1} stay within dt (1 + ``rtol``: the file's accuracy of dt,
    :data:`naodyn.sim.result.DT_RTOL`) times the speeds of row k+1 (v in the torso frame: its norm is the world one),
    plus :data:`MOTION_ATOL`. ``q`` (N, 19), ``v`` (N, 18): the saved ``body_q`` and ``body_v``; a break raises
    ``f.fail`` naming ``body_q`` and the rows."""
    p, quat = q[:, :3], q[:, 3:7]
    step = dt * (1 + rtol)
    moved = np.linalg.norm(np.diff(p, axis=0), axis=1)
    allowed = step * np.linalg.norm(v[1:, :3], axis=1) + MOTION_ATOL
    # the rotation from row k to k+1: conj(q_k) ⊗ q_{k+1} (x, y, z, w), its angle 2 atan2(|vector|, |scalar|)
    a, b = quat[:-1], quat[1:]
    scalar = a[:, 3] * b[:, 3] + np.einsum("ij,ij->i", a[:, :3], b[:, :3])
    vector = a[:, 3:4] * b[:, :3] - b[:, 3:4] * a[:, :3] - np.cross(a[:, :3], b[:, :3])
    turned = 2 * np.arctan2(np.linalg.norm(vector, axis=1), np.abs(scalar))
    turn_allowed = step * np.linalg.norm(v[1:, 3:6], axis=1) + MOTION_ATOL
    for what, gone, bound, unit, speed in (
        ("moves", moved, allowed, "m", "|v_linear|"),
        ("turns", turned, turn_allowed, "rad", "|omega|"),
    ):
        if (gone > bound).any():
            k = int(np.flatnonzero(gone > bound)[0])  # the first pair that breaks it
            raise f.fail(
                "body_q",
                f"rows {k} to {k + 1}: the torso {what} by {number(float(gone[k]))} {unit} in dt = {number(dt)} s; "
                f"its velocity body_v allows at most dt x {speed} = {number(float(bound[k] - MOTION_ATOL))} {unit} (an "
                "altered file?)",
            )
