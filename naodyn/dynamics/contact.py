"""The contact model of a NAO sole, in one place: its rectangle, support-polygon margins, CoP/ZMP from a ground
wrench, and whether a contact wrench is admissible.

**Sole.** A rectangle around the sole frame (the ankle's projection, FootHeight = 45.19 mm below it,
docs/sources.md#S-3a), foot axes (x forward, y left): :data:`naodyn.models.nao_h25.SOLE_FRONT` ahead, ``SOLE_BACK``
behind, ``SOLE_INNER`` toward the other foot, ``SOLE_OUTER`` away from it (docs/sources.md#S-1c, S-1c) —
:func:`naodyn.models.nao_h25.sole_rectangle`, :func:`sole_corners`. Margins are signed distances, > 0 inside (to
the nearest edge), < 0 outside (minus the distance to the polygon): :func:`sole_margin` (one sole, its own axes),
:func:`polygon_margin` (any convex hull), :func:`support_polygon_margin` (per sample: the support sole, or the convex
hull of both soles in double support).

**Wrench → CoP/ZMP.** :func:`zero_moment_point`: the point of a horizontal plane about which the ground reaction has
no horizontal moment; :func:`centre_of_pressure` (in the sole plane, sole frame) and :func:`zmp_on_plane` (world
wrench about the origin) are that formula in two frames; :func:`world_wrench` moves sole wrenches to the world.

**Admissibility** of a unilateral contact with Coulomb friction μ = :data:`naodyn.models.nao_h25.SOLE_FRICTION`
(0.7, S-11), the conditions :data:`CONDITIONS` in that order (:func:`violations`): normal force f_z > 0, CoP inside
the support polygon, tangential force ‖(f_x, f_y)‖ ≤ μ·f_z (the friction cone; the yaw moment is not checked).
:func:`admissibility` applies them to a whole-body run (single support: the support sole's wrench; double support:
the total reaction, since the split between two rigid contacts is the controller's internal force) and names the
first failure (:class:`Failure`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.models import nao_h25

#: Admissibility conditions, in the order they are checked.
CONDITIONS = ("normal force", "centre of pressure", "friction")

# ----------------------------------------------------------------------------------------------------------------
# The sole and the support polygon
# ----------------------------------------------------------------------------------------------------------------


def sole_corners(side: str, placement: ArrayLike) -> NDArray[np.float64]:
    """The four corners (4, 2) of the sole rectangle of a sole frame placed at ``placement`` (4 × 4), projected on the
    ground (m)."""
    x_lo, x_hi, y_lo, y_hi = nao_h25.sole_rectangle(side)
    local = np.array([[x_hi, y_lo], [x_hi, y_hi], [x_lo, y_hi], [x_lo, y_lo]])
    pts = np.c_[local, np.zeros(4), np.ones(4)] @ np.asarray(placement).T
    return pts[:, :2]


def sole_margin(side: str, x: float | NDArray[np.float64], y: float | NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed distance (m) from points (x, y) — in the sole frame of the ``side`` foot — to the edge of its
    rectangle: > 0 inside (distance to the nearest edge), < 0 outside (minus the distance to it)."""
    x_lo, x_hi, y_lo, y_hi = nao_h25.sole_rectangle(side)
    dx = np.maximum(x_lo - x, x - x_hi)
    dy = np.maximum(y_lo - y, y - y_hi)
    inside = np.minimum(-dx, -dy)
    outside = np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0))
    return np.where((dx <= 0) & (dy <= 0), inside, -outside)


def polygon_margin(points: ArrayLike, vertices: ArrayLike) -> NDArray[np.float64]:
    """Signed distance (m) of points (N, 2) to the convex hull of ``vertices`` (M, 2): > 0 inside (distance to the
    nearest edge), < 0 outside (minus the distance to the hull); NaN for NaN points."""
    from scipy.spatial import ConvexHull

    points, vertices = np.asarray(points), np.asarray(vertices)
    hull = vertices[ConvexHull(vertices).vertices]  # counter-clockwise
    a, b = hull, np.roll(hull, -1, axis=0)
    edge = b - a
    length = np.linalg.norm(edge, axis=1)
    normal = np.c_[-edge[:, 1], edge[:, 0]] / length[:, None]  # inward for a counter-clockwise hull
    rel = points[:, None, :] - a[None]
    signed = np.einsum("nmk,mk->nm", rel, normal)
    u = np.clip(np.einsum("nmk,mk->nm", rel, edge) / length**2, 0.0, 1.0)
    dist = np.linalg.norm(rel - u[..., None] * edge[None], axis=2).min(axis=1)
    inside = np.all(signed >= 0, axis=1)
    return np.where(np.isnan(points[:, 0]), np.nan, np.where(inside, signed.min(axis=1), -dist))


def support_polygon(soles: Iterable[tuple[str, ArrayLike]]) -> NDArray[np.float64]:
    """The corners (4k, 2) of the soles (side, placement 4 × 4) in contact: the support polygon is their convex
    hull (:func:`polygon_margin`)."""
    return np.vstack([sole_corners(side, placement) for side, placement in soles])


def support_polygon_margin(
    points: ArrayLike,
    support: ArrayLike,
    support_ankle: ArrayLike,
    free_ankle: ArrayLike | None = None,
    double: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Margin (m, > 0 inside) of world points (N, ≥ 2) to the level support polygon of each sample: the sole of the
    support foot ``support[k]`` around ``support_ankle[k]`` (N, ≥ 2), or, where ``double[k]``, the convex hull of
    both soles (the other foot's sole around ``free_ankle[k]``)."""
    points, support, support_ankle = np.asarray(points), np.asarray(support), np.asarray(support_ankle)
    double = np.zeros(len(points), dtype=bool) if double is None else np.asarray(double)
    rel = points[:, :2] - support_ankle[:, :2]
    out = np.empty(len(points))
    for side in validation.SUPPORTS:
        rows = (support == side) & ~double
        out[rows] = sole_margin(side, rel[rows, 0], rel[rows, 1])
    for k in np.flatnonzero(double):
        side = str(support[k])
        soles = []
        for foot, point in ((side, support_ankle[k]), (validation.other_side(side), np.asarray(free_ankle)[k])):
            placement = np.eye(4)
            placement[:2, 3] = np.asarray(point)[:2]
            soles.append((foot, placement))
        out[k] = polygon_margin(points[k : k + 1, :2], support_polygon(soles))[0]
    return out


# ----------------------------------------------------------------------------------------------------------------
# Ground wrench → CoP / ZMP
# ----------------------------------------------------------------------------------------------------------------


def zero_moment_point(
    force: ArrayLike, moment: ArrayLike, point: ArrayLike, height: float | ArrayLike
) -> NDArray[np.float64]:
    """The ZMP (..., 3) on the horizontal plane ``height`` below ``point``, from a ground reaction (force, moment
    about ``point``, (..., 3) each): the point p of that plane about which the horizontal moment vanishes,
    p = point − r with r_x = (M_y + h F_x)/F_z, r_y = (h F_y − M_x)/F_z (NaN where F_z ≤ 0: no contact force to
    place)."""
    force, moment, point = np.asarray(force), np.asarray(moment), np.asarray(point)
    fx, fy, fz = force[..., 0], force[..., 1], force[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        rx = np.where(fz > 0, (moment[..., 1] + height * fx) / fz, np.nan)
        ry = np.where(fz > 0, (height * fy - moment[..., 0]) / fz, np.nan)
    return np.stack([point[..., 0] - rx, point[..., 1] - ry, point[..., 2] - height + 0 * rx], axis=-1)


def centre_of_pressure(wrench: ArrayLike) -> NDArray[np.float64]:
    """CoP (x, y) in the sole frame (m) of sole wrenches (..., 6) (force, then moment about the sole origin): the
    ZMP in the sole plane, (−n_y/f_z, n_x/f_z); NaN where f_z ≤ 0."""
    wrench = np.asarray(wrench)
    return zero_moment_point(wrench[..., :3], wrench[..., 3:], np.zeros(3), 0.0)[..., :2]


def zmp_on_plane(wrench: ArrayLike, height: float | ArrayLike) -> NDArray[np.float64]:
    """ZMP (x, y, z) on the horizontal plane z = ``height`` of world wrenches (..., 6) about the origin:
    p_x = (h f_x − n_y)/f_z, p_y = (n_x + h f_y)/f_z (NaN where f_z ≤ 0)."""
    wrench = np.asarray(wrench)
    h = np.broadcast_to(height, wrench.shape[:-1])
    return zero_moment_point(wrench[..., :3], wrench[..., 3:], np.zeros(3), -h)


def world_wrench(wrench: ArrayLike, placement: ArrayLike) -> NDArray[np.float64]:
    """Sole wrenches (..., 6) in the sole frame → world axes, moment about the world origin (placement (..., 4, 4))."""
    wrench, placement = np.asarray(wrench), np.asarray(placement)
    r, p = placement[..., :3, :3], placement[..., :3, 3]
    f = np.einsum("...ij,...j->...i", r, wrench[..., :3])
    n = np.einsum("...ij,...j->...i", r, wrench[..., 3:]) + np.cross(p, f)
    return np.concatenate([f, n], axis=-1)


def tangential_force(wrench: ArrayLike) -> NDArray[np.float64]:
    """‖(f_x, f_y)‖ (N) of wrenches or forces (..., ≥ 3)."""
    wrench = np.asarray(wrench)
    return np.hypot(wrench[..., 0], wrench[..., 1])


# ----------------------------------------------------------------------------------------------------------------
# Admissibility
# ----------------------------------------------------------------------------------------------------------------


def violations(
    fz: ArrayLike, tangential: ArrayLike, margin: ArrayLike, mu: float = nao_h25.SOLE_FRICTION
) -> dict[str, NDArray[np.bool_]]:
    """Where each of :data:`CONDITIONS` fails, by condition name: f_z ≤ 0 (or NaN); a loaded contact with its
    CoP/ZMP outside the support polygon (``margin`` < 0 or NaN); a loaded contact outside the friction cone,
    ‖f_t‖ > μ·f_z. A sample is admissible where none fails."""
    fz, tangential, margin = np.asarray(fz), np.asarray(tangential), np.asarray(margin)
    loaded = fz > 0
    return {
        "normal force": ~loaded,
        "centre of pressure": loaded & ~(margin >= 0),
        "friction": loaded & ~(tangential <= mu * fz),
    }


@dataclass(frozen=True)
class Failure:
    """The first inadmissible contact of a run: time (s), sample, step, foot, condition (one of
    :data:`CONDITIONS`) and by how much — ``excess`` in N for the normal force (−f_z), in m for the centre of
    pressure (distance outside the sole), in N for friction (‖f_t‖ − μ f_z); ``value`` is f_z (N), the CoP margin
    (m) or ‖f_t‖/f_z."""

    time: float
    sample: int
    step: int
    foot: str
    condition: str
    value: float
    excess: float

    def __str__(self) -> str:
        unit = {"normal force": "N", "centre of pressure": "m", "friction": "N"}[self.condition]
        return (
            f"t = {self.time:.3f} s (step {self.step}), {'both feet' if self.foot == 'both' else self.foot + ' foot'}: "
            f"{self.condition} inadmissible "
            f"by {self.excess:.4g} {unit} (value {self.value:.4g})"
        )


def admissibility(
    t: ArrayLike,
    step: ArrayLike,
    contact: NDArray[np.bool_],
    wrench: NDArray[np.float64],
    margin: NDArray[np.float64],
    total: NDArray[np.float64],
    zmp_margin: NDArray[np.float64],
) -> tuple[NDArray[np.bool_], Failure | None]:
    """Per-sample admissibility of a whole-body run and its first failure (conditions checked in
    :data:`CONDITIONS` order). ``contact`` (N, 2) soles in contact (right, left), ``wrench`` (N, 2, 6) their wrenches
    (sole frame), ``margin`` (N, 2) their CoP margins, ``total`` (N, 6) the total reaction (world), ``zmp_margin``
    (N,) its ZMP's margin to the support polygon.

    Single support: the support sole's wrench. Double support: with two rigid contacts the split of the load
    between the feet is set by the joint torques' internal force, not by the ground, so the conditions apply to the
    total reaction (world): Σf_z > 0, ZMP inside the convex hull of both soles, ‖Σf_t‖ ≤ μ Σf_z; the "foot" of a
    double-support failure is "both"."""
    mu = nao_h25.SOLE_FRICTION
    # (N,) for the (N, 2) contact array: NumPy's stubs also allow the 0-d result of a 1-D input
    double = cast("NDArray[np.bool_]", contact.all(axis=1))
    fz = np.where(double[:, None], total[:, None, 2], wrench[..., 2])
    tangential = np.where(double[:, None], tangential_force(total)[:, None], tangential_force(wrench))
    margin = np.where(double[:, None], zmp_margin[:, None], margin)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = tangential / fz
    bad = {condition: contact & failed for condition, failed in violations(fz, tangential, margin, mu).items()}
    any_bad = np.zeros(contact.shape, dtype=bool)
    for b in bad.values():
        any_bad |= b
    admissible = cast("NDArray[np.bool_]", ~any_bad.any(axis=1))
    if admissible.all():
        return admissible, None
    k = int(np.argmin(admissible))
    condition, i = next((c, int(np.flatnonzero(b[k])[0])) for c, b in bad.items() if b[k].any())
    value, excess = {
        "normal force": (fz[k, i], -fz[k, i]),
        "centre of pressure": (margin[k, i], -margin[k, i]),
        "friction": (ratio[k, i], tangential[k, i] - mu * fz[k, i]),
    }[condition]
    foot = "both" if double[k] else validation.SUPPORTS[i]
    failure = Failure(
        float(np.asarray(t)[k]), k, int(np.asarray(step)[k]), foot, condition, float(value), float(excess)
    )
    return admissible, failure
