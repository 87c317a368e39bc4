"""Whether the legs reach a cycloidal walk: the hip–ankle distance of each leg along the whole pattern against the
span its knee allows, and the valid ranges of z_ci, h_p and s when they do not (found by bisection).

:class:`~naodyn.gait.gait_parameters.GaitParameters` runs :func:`validate_reach` on construction, so that a walk
the IK cannot follow (:class:`~naodyn.errors.UnreachablePose`, :class:`~naodyn.errors.NearSingular`) is refused
with the parameter to change and its range, before any reference is computed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from math import sqrt
from typing import TYPE_CHECKING

import numpy as np

from naodyn import kinematics, validation
from naodyn.errors import OutOfRange
from naodyn.formatting import number
from naodyn.gait.walking_pattern import evaluate, sample_grid, start_kind
from naodyn.models import dh, nao_h25, params

if TYPE_CHECKING:
    from naodyn.gait.gait_parameters import RawParameters


def _leg_span(a: float, b: float) -> tuple[float, float]:
    """Hip–ankle distances (m) the walk may ask of a leg with links a, b: from the knee folded to NAO's largest
    KneePitch (2.1125 rad, docs/sources.md#S-10) to the knee bent by :data:`naodyn.kinematics.MIN_KNEE` (2°, the IK's
    near-singular bound): √(a² + b² + 2ab·cos θ_knee), the law of cosines of the hip–knee–ankle triangle."""
    fold = min(nao_h25.JOINT_BY_NAME[n].upper for n in ("LKneePitch", "RKneePitch"))
    return sqrt(a * a + b * b + 2 * a * b * np.cos(fold)), sqrt(a * a + b * b + 2 * a * b * np.cos(kinematics.MIN_KNEE))


def reach_excess(p: RawParameters) -> float:
    """Largest distance (m) by which a leg's hip–ankle distance leaves its span anywhere in the walk (≤ 0: fine)."""
    pat = evaluate(p, *sample_grid(p, 81))
    excess = -np.inf
    g = params.GEOMETRY
    for side in validation.SUPPORTS:
        rows = pat.support == side
        if not rows.any():
            continue
        rest = dh.leg_chain(side).rest_frames()
        pelvis0 = dh.leg_chain(side).pelvis(np.zeros(dh.N_JOINTS))[:3, 3]
        hip_s, hip_f = rest[6][:3, 3] - pelvis0, rest[7][:3, 3] - pelvis0
        for hip, ankle, span in (
            (hip_s, pat.support_ankle[rows], _leg_span(g.d3, g.d4)),
            (hip_f, pat.foot[rows], _leg_span(g.d11, g.d10)),
        ):
            dist = np.linalg.norm(pat.pelvis[rows] + hip - ankle, axis=1)
            excess = max(excess, float(np.max(dist - span[1])), float(np.max(span[0] - dist)))
    return excess


def _bisect(ok: Callable[[float], bool], good: float, bad: float, iterations: int = 40) -> float:
    """The boundary between a value where ``ok`` holds and one where it does not (monotone ``ok``)."""
    for _ in range(iterations):
        mid = (good + bad) / 2
        good, bad = (mid, bad) if ok(mid) else (good, mid)
    return good


def _z_range(p: RawParameters) -> tuple[float, float] | None:
    """The pelvis heights z_ci (m) at which the legs reach the pattern p (None: none does)."""

    def ok(z: float) -> bool:
        return reach_excess(replace(p, z_ci=z)) <= 0

    top = params.GEOMETRY.pelvis_height
    z_ok = next((z for z in np.linspace(0.0, top, 254) if ok(z)), None)
    return None if z_ok is None else (_bisect(ok, z_ok, 0.0), _bisect(ok, z_ok, top))


def validate_reach(p: RawParameters) -> None:
    """The legs must reach the pattern (hip–ankle distances within :func:`_leg_span`). Checked in three stages that
    each add one parameter — the pelvis height standing (z_ci, with f_c and h_c), the foot lift (h_p), the step
    (s) — and the first stage that fails names its parameter with the valid range (found by bisection)."""
    standing = replace(p, s=0.0, x_ci=0.0, h_p=0.0)
    legs = "the legs' reach, knees bent between 2 deg and NAO's 2.11 rad"
    if reach_excess(standing) > 0:
        z = _z_range(standing)
        if z is None:
            raise OutOfRange("f_c", p.f_c, f"smaller: no pelvis height z_ci reaches this shift ({legs})")
        raise OutOfRange(
            "z_ci",
            p.z_ci,
            f"[{number(z[0])}, {number(z[1])}] m for f_c = {number(p.f_c)} m, h_c = {number(p.h_c)} m ({legs})",
        )
    lifted = replace(standing, h_p=p.h_p)
    if reach_excess(lifted) > 0:
        h_hi = _bisect(lambda h: reach_excess(replace(lifted, h_p=h)) <= 0, 0.0, p.h_p)
        raise OutOfRange("h_p", p.h_p, f"[0, {number(h_hi)}] m at z_ci = {number(p.z_ci)} m ({legs})")
    if reach_excess(p) > 0:
        x_of = (lambda s: -s / 4) if start_kind(p) == "behind" else (lambda s: 0.0)
        s_hi = _bisect(lambda s: reach_excess(replace(p, s=s, x_ci=x_of(s))) <= 0, 0.0, p.s)
        z = _z_range(p)
        other = "" if z is None else f"; or keep s and take z_ci in [{number(z[0])}, {number(z[1])}] m"
        raise OutOfRange("s", p.s, f"[0, {number(s_hi)}] m at z_ci = {number(p.z_ci)} m{other} ({legs})")
