"""Joint limits along a motion of the leg chain, and the hip yaw-pitch defect of the single hip motor.

:func:`limit_excursions` lists every interval where joint positions (or velocities) leave the model's limits — NAO's
limits mapped to thesis coordinates for ``thesis-legs`` (docs/sources.md#S-10). :func:`hip_yaw_pitch_defect` measures
how far θ6, θ7 are from what NAO's one LHipYawPitch/RHipYawPitch motor can realise (θ7 = −θ6, erratum E-11).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.errors import InvalidShape, NonFiniteValue
from naodyn.kinematics.chain import LegChain
from naodyn.models import dh, naoqi_names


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
    t: ArrayLike, q: ArrayLike, support: str | ArrayLike, v: ArrayLike | None = None, *, model: str = "thesis-legs"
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
        m = LegChain(model, side).model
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


def hip_yaw_pitch_defect(q: ArrayLike) -> NDArray[np.float64]:
    """θ7 − c·θ6 per sample (rad), c = −1 from :data:`naodyn.models.dh.HIP_YAW_PITCH_COUPLING`: zero when the single
    hip yaw-pitch motor can realise θ6, θ7 (θ7 = −θ6 in the chain's axes, erratum E-11; the thesis prints θ6 = θ7).
    ``q``: (N, 12) or (12,) rad; returns (N,)."""
    j6, j7, c = dh.HIP_YAW_PITCH_COUPLING
    q = np.atleast_2d(np.asarray(q, dtype=float))
    return q[:, j7 - 1] - c * q[:, j6 - 1]
