"""Motion exports for the real NAO and for Webots, checked against NAO's limits (issue 7, thesis chapter 7).

Four formats, one joint trajectory (:class:`Motion`: time, support side, the 12 leg angles by NAOqi name):

===========  ==================================================================================================
``naoqi``    JSON with the arguments of ``ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute)``
             — thinned keys, one strictly increasing time list per joint (s after the call), ``isAbsolute =
             true`` — and how they were made (:func:`export_naoqi`; played by ``examples/play_on_nao.py``)
``webots``   a ``.motion`` file for Webots' ``Motion`` controller class and its NAO model (:func:`export_webots`)
``csv``      the dense trajectory as a table: ``t [s]``, ``support``, one ``NAME [rad]`` column per leg joint
``npz``      the same arrays in a NumPy ``.npz`` file (``t`` s, ``angles`` rad, ``names``, ``support``)
===========  ==================================================================================================

**How a walk becomes a motion the robot can play** (:func:`play`, used by the ``naoqi`` and ``webots`` exports):

1. *Hip yaw-pitch.* LHipYawPitch and RHipYawPitch are one motor; "in case of conflicting orders, LHipYawPitch
   always takes the priority" (nao-facts §3.4, S3f). naodyn sends LHipYawPitch only: RHipYawPitch cannot be
   commanded on its own, so a key for it would at best repeat LHipYawPitch and at worst be silently overridden.
   References where the two differ by more than ``hyp_tolerance`` (default :data:`HYP_TOLERANCE`) are refused
   (:class:`~naodyn.errors.HipYawPitchConflict`), since the robot would not follow the right leg's reference.
   Webots' NAO has a motor per side, so the ``.motion`` file drives RHipYawPitch with the LHipYawPitch value.
2. *Position limits.* Every sample of every joint must lie in the Aldebaran V4/V5 range of
   :data:`naodyn.models.nao_h25.JOINTS` (nao-facts §3.2), else :class:`~naodyn.errors.JointLimitViolation`.
3. *Lead-in.* The motion starts from NAO's standing zero (all leg angles 0, ALRobotPosture ``StandZero``) and
   reaches the walk's initial posture at the lead-in time :func:`lead_in_time`: the straight-line move at
   1/:data:`LEAD_IN_SAFETY` of the velocity limit of its most demanding joint, at least the thesis' 0.25 s
   (digest §7: first keys at 0.25 s), rounded up to 10 ms. The walk follows, its time multiplied by the time scale.
4. *Velocity limits.* The played motion is sampled on a 1 ms grid (:data:`GRID`; Webots' time resolution) and
   every finite-difference speed must stay within the joint's velocity limit (4.16174 rad/s for the ratio-A joints
   HipYawPitch, HipRoll, AnkleRoll; 6.40239 rad/s for the pitch joints; nao-facts §4.2, S1), else
   :class:`~naodyn.errors.VelocityLimitViolation`. Each key chord's slope is an average of these speeds, so the
   check bounds the piecewise-linear playback of the keys as well as a smooth one that follows the dense curve.
   ``time_scale="auto"`` slows the walk uniformly by the smallest factor (rounded up to 0.001, never below 1)
   that fits; the factor is stored in the file.

**Key thinning and the interpolation model.** NAOqi documents that ``angleInterpolation`` "interpolates one or
multiple joints to a target angle or along timed trajectories" and that its joint API adds "interpolation to
have more smooth behavior" (Aldebaran, http://doc.aldebaran.com/1-14/naoqi/motion/control-joint-api.html,
http://doc.aldebaran.com/2-1/naoqi/motion/control-joint.html), without stating the interpolant. naodyn therefore
assumes the conservative **piecewise-linear** model between keys — the one Webots documents and implements for
``.motion`` files ("Webots computes intermediate joint positions by linear interpolation",
https://cyberbotics.com/doc/reference/motion) — and keeps few keys (:func:`thin`, greedy longest chords) such
that the linear interpolation of the keys reproduces the motion within ``tolerance`` (default
:data:`DEFAULT_TOLERANCE` = 0.5 mrad) at every sample of the 1 ms playback *and* at every sample of the motion
itself (the grid budget is the tolerance less the resampling error, :meth:`Playback.key_tolerance`). The achieved
error is measured and stored in the file. A smooth interpolant through the same keys is not verified here; it
passes through the same points, and its speeds follow the dense curve that step 4 checks.

Arms and head are not commanded: they stay where ``StandZero`` puts them.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from naodyn import __version__, validation
from naodyn.errors import (
    HipYawPitchConflict,
    InvalidExportFile,
    InvalidShape,
    JointLimitViolation,
    NonFiniteValue,
    OutOfRange,
    VelocityLimitViolation,
)
from naodyn.gait import cycloid as gait
from naodyn.io.result import Result, read_arrays
from naodyn.models import nao_h25, to_naoqi_array

#: The 12 leg joints by NAOqi name, the column order of every joint array here.
NAMES = nao_h25.LEG_JOINTS
#: The joints a NAOqi export sends: every leg joint but RHipYawPitch (it follows LHipYawPitch, nao-facts §3.4).
NAOQI_JOINTS = tuple(n for n in NAMES if n != "RHipYawPitch")
#: Position limits (rad) and velocity limits (rad/s) by column (nao_h25.JOINTS: S10 ranges, S1 velocities).
LOWER = np.array([nao_h25.JOINT_BY_NAME[n].lower for n in NAMES])
UPPER = np.array([nao_h25.JOINT_BY_NAME[n].upper for n in NAMES])
VELOCITY = np.array([nao_h25.JOINT_BY_NAME[n].velocity for n in NAMES])

FORMATS = ("naoqi", "webots", "csv", "npz")
#: Default thinning tolerance (rad): largest deviation of the interpolated keys from the dense motion.
DEFAULT_TOLERANCE = 5e-4
#: Largest accepted |LHipYawPitch − RHipYawPitch| of a motion (rad).
HYP_TOLERANCE = 1e-3
#: The lead-in moves at most 1/LEAD_IN_SAFETY of each joint's velocity limit.
LEAD_IN_SAFETY = 10.0
#: Shortest lead-in (s): the thesis' first keys are at 0.25 s (digest §7).
MIN_LEAD_IN = 0.25
#: Sampling period of the played motion (s): 1 ms, the time resolution of Webots .motion files.
GRID = 1e-3
#: The NAOqi posture the motion starts from: all leg angles 0 (ALRobotPosture predefined postures,
#: http://doc.aldebaran.com/2-1/naoqi/motion/alrobotposture.html).
START_POSTURE = "StandZero"
NAOQI_FORMAT = "naodyn-naoqi-angleInterpolation"
TABLE_FORMAT = "naodyn-joint-table"
WEBOTS_HEADER = "#WEBOTS_MOTION,V1.0"

_GRID_PER_S = 1000  # grid steps per second; times are computed as step / _GRID_PER_S (exact decimal ms)
_HYP = NAMES.index("LHipYawPitch"), NAMES.index("RHipYawPitch")


# --------------------------------------------------------------------------------------------------------------
# The motion: time, support, NAOqi angles
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Motion:
    """A joint trajectory of NAO's legs: ``t`` (N,) s, strictly increasing; ``support`` (N,) "right"/"left";
    ``angles`` (N, 12) rad, columns :data:`NAMES` (NAOqi names and signs); ``source`` says where it came from."""

    t: np.ndarray
    support: np.ndarray
    angles: np.ndarray
    source: str

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or len(t) < 2:
            raise InvalidShape("t", t.shape, (max(len(np.atleast_1d(t)), 2),))
        _finite("t", t)
        if np.any(np.diff(t) <= 0):
            i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
            raise OutOfRange(f"t[{i}]", float(t[i]), f"> t[{i - 1}] = {t[i - 1]!r} s (strictly increasing times)")
        angles = np.asarray(self.angles, dtype=float)
        if angles.shape != (len(t), len(NAMES)):
            raise InvalidShape("angles", angles.shape, (len(t), len(NAMES)))
        _finite("angles", angles)
        support = np.broadcast_to(np.asarray(self.support, dtype=str), t.shape)
        for side in np.unique(support):
            validation.support(str(side))
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "support", support)

    @classmethod
    def from_theta(cls, t: object, theta: object, support: object, source: str) -> Motion:
        """A motion from thesis joint vectors θ1 … θ12 (N, 12, rad), each row in the chain of its support side,
        mapped to NAOqi angles by :func:`naodyn.joint_map` of that side (q_NAOqi = s_j · θ_j, digest §1.6)."""
        theta = np.asarray(theta, dtype=float)
        t = np.asarray(t, dtype=float)
        if theta.shape != (len(t), len(NAMES)):
            raise InvalidShape("theta", theta.shape, (len(t), len(NAMES)))
        sides = np.broadcast_to(np.asarray(support, dtype=str), t.shape)
        return cls(t, sides, to_naoqi_array(theta, sides), source)

    @classmethod
    def from_references(cls, refs: gait.References, source: str = "gait references") -> Motion:
        """The joint references of a walk (:func:`naodyn.gait.cycloid.references`)."""
        return cls.from_theta(refs.t, refs.q_ref, refs.support, source)

    @classmethod
    def from_result(cls, result: Result, signal: str = "q", source: str = "walk result") -> Motion:
        """A simulated walk: its simulated positions (``signal="q"``) or the references it tracked (``"q_ref"``)."""
        validation.choice("result signal", signal, ("q", "q_ref"))
        return cls.from_theta(result.t, getattr(result, signal), result.support, f"{source}, {signal}")

    def joint(self, name: str) -> np.ndarray:
        """The angle of one NAOqi leg joint over time (rad)."""
        validation.choice("NAOqi leg joint", name, NAMES)
        return self.angles[:, NAMES.index(name)]


def _finite(what: str, x: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(x.ravel()))
    if bad.size:
        raise NonFiniteValue(what, int(bad[0]), float(x.ravel()[bad[0]]))


# --------------------------------------------------------------------------------------------------------------
# Limit checks
# --------------------------------------------------------------------------------------------------------------


def check_hip_yaw_pitch(motion: Motion, tolerance: float = HYP_TOLERANCE) -> None:
    """Raise :class:`~naodyn.errors.HipYawPitchConflict` at the first sample where |LHipYawPitch − RHipYawPitch|
    exceeds ``tolerance`` (rad): one motor drives both (nao-facts §3.4)."""
    left, right = motion.angles[:, _HYP[0]], motion.angles[:, _HYP[1]]
    bad = np.flatnonzero(np.abs(left - right) > tolerance)
    if bad.size:
        i = int(bad[0])
        raise HipYawPitchConflict(float(motion.t[i]), float(left[i]), float(right[i]), tolerance)


def check_positions(motion: Motion) -> None:
    """Raise :class:`~naodyn.errors.JointLimitViolation` at the first sample with a joint outside its range
    (nao-facts §3.2), naming the joint that is furthest out there."""
    over = np.maximum(motion.angles - UPPER, LOWER - motion.angles)
    rows = np.flatnonzero((over > 0).any(axis=1))
    if rows.size:
        i = int(rows[0])
        j = int(np.argmax(over[i]))
        raise JointLimitViolation(NAMES[j], float(motion.t[i]), float(motion.angles[i, j]), (LOWER[j], UPPER[j]))


def required_time_scale(motion: Motion) -> float:
    """The smallest uniform slow-down factor at which no joint of the walk exceeds its velocity limit:
    max over samples and joints of |Δq/Δt| / v_max (finite differences of the dense motion; ≤ 1: it fits)."""
    speed = np.abs(np.diff(motion.angles, axis=0)) / np.diff(motion.t)[:, None]
    return float(np.max(speed / VELOCITY))


def lead_in_time(posture: object) -> float:
    """Lead-in (s) from the standing zero to ``posture`` (12 NAOqi angles, rad): LEAD_IN_SAFETY · max_j |q_j| / v_j,
    at least MIN_LEAD_IN, rounded up to 10 ms."""
    q = validation.vector("posture", posture, len(NAMES))
    fastest = LEAD_IN_SAFETY * float(np.max(np.abs(q) / VELOCITY))
    return max(MIN_LEAD_IN, math.ceil(round(fastest * 100, 9)) / 100)


def _time_scale(motion: Motion, time_scale: float | str) -> tuple[float, str]:
    if time_scale == "auto":
        needed = required_time_scale(motion)
        return max(1.0, math.ceil(round(needed * 1000, 9)) / 1000), "auto"
    valid = "'auto' or a finite factor > 0 (> 1 slows the walk down)"
    if isinstance(time_scale, (bool, str)) or not isinstance(time_scale, (int, float, np.floating, np.integer)):
        raise OutOfRange("time_scale", time_scale, valid)
    if not (math.isfinite(time_scale) and time_scale > 0):
        raise OutOfRange("time_scale", time_scale, valid)
    return float(time_scale), "fixed"


# --------------------------------------------------------------------------------------------------------------
# The played motion: lead-in + scaled walk on the 1 ms grid
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Playback:
    """The motion as the robot plays it, sampled every GRID seconds from the call (τ = 0, standing zero).

    ``tau`` (M,) s; ``angles`` (M, 12) rad, columns :data:`NAMES`; ``lead_index``: the sample at the end of the
    lead-in (the walk's initial posture, τ = ``lead_in``); ``time_scale``: walk time × factor = played time, and
    ``time_scale_mode`` "auto" or "fixed"; ``motion``: the walk it plays. Between grid samples the playback is
    linear, which reproduces the motion's own samples within :attr:`resampling_error`.
    """

    tau: np.ndarray
    angles: np.ndarray
    lead_index: int
    time_scale: float
    time_scale_mode: str
    motion: Motion

    @property
    def reference_tau(self) -> np.ndarray:
        """Played time (s after the call) of each sample of the motion: lead-in + scale · (t − t0)."""
        return self.lead_in + self.time_scale * (self.motion.t - self.motion.t[0])

    @property
    def resampling_error(self) -> float:
        """Largest |linear playback − motion| at the motion's own samples (rad; 0 when they fall on the grid)."""
        tau = self.reference_tau
        return max(
            interpolation_error(self.tau, self.angles[:, j], tau, self.motion.angles[:, j]) for j in range(len(NAMES))
        )

    def key_tolerance(self, tolerance: float) -> float:
        """The thinning tolerance on the grid that keeps keys within ``tolerance`` of the motion's own samples:
        tolerance − :attr:`resampling_error` (the triangle inequality; both errors are of piecewise-linear
        functions with knots on the grid, so they peak at grid samples)."""
        if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
            raise OutOfRange("tolerance", tolerance, "a finite angle > 0 rad")
        budget = tolerance - self.resampling_error
        if budget <= 0:
            raise OutOfRange(
                "tolerance",
                tolerance,
                f"> {self.resampling_error:.3e} rad, the error of resampling the motion on the {GRID * 1000:g} ms grid",
            )
        return budget

    @property
    def lead_in(self) -> float:
        """Lead-in time (s)."""
        return self.lead_index / _GRID_PER_S

    def commanded(self) -> np.ndarray:
        """The angles the motors receive (M, 12): RHipYawPitch replaced by LHipYawPitch (one motor, §3.4)."""
        out = self.angles.copy()
        out[:, _HYP[1]] = out[:, _HYP[0]]
        return out

    def commanded_reference(self) -> np.ndarray:
        """The motion's own samples as commanded (N, 12): RHipYawPitch replaced by LHipYawPitch."""
        out = self.motion.angles.copy()
        out[:, _HYP[1]] = out[:, _HYP[0]]
        return out


def play(
    motion: Motion,
    time_scale: float | str = 1.0,
    lead_in: float | None = None,
    hyp_tolerance: float = HYP_TOLERANCE,
) -> Playback:
    """Check a motion against NAO's limits and build its playback (module docstring, steps 1–4).

    Args:
        motion: the walk.
        time_scale: factor > 0 on the walk's time (> 1 slower), or ``"auto"``: the smallest factor ≥ 1 that
            keeps every joint within its velocity limit.
        lead_in: time (s) from the standing zero to the walk's initial posture; None: :func:`lead_in_time`.
        hyp_tolerance: largest accepted |LHipYawPitch − RHipYawPitch| (rad).

    Raises:
        HipYawPitchConflict, JointLimitViolation, VelocityLimitViolation, OutOfRange (bad option).
    """
    check_hip_yaw_pitch(motion, hyp_tolerance)
    check_positions(motion)
    scale, mode = _time_scale(motion, time_scale)
    q0 = motion.angles[0]
    n_lead = _lead_in_steps(q0, lead_in)
    n_walk = round(scale * (motion.t[-1] - motion.t[0]) * _GRID_PER_S)
    steps = np.arange(n_lead + n_walk + 1)
    walk_t = motion.t[0] + np.maximum(steps - n_lead, 0) / _GRID_PER_S / scale
    angles = np.empty((len(steps), len(NAMES)))
    angles[: n_lead + 1] = (steps[: n_lead + 1] / n_lead)[:, None] * q0
    for j in range(len(NAMES)):
        angles[n_lead:, j] = np.interp(walk_t[n_lead:], motion.t, motion.angles[:, j])
    pb = Playback(steps / _GRID_PER_S, angles, n_lead, scale, mode, motion)
    _check_velocities(pb)
    return pb


def _lead_in_steps(q0: np.ndarray, lead_in: float | None) -> int:
    if lead_in is None:
        return round(lead_in_time(q0) * _GRID_PER_S)
    fastest = float(np.max(np.abs(q0) / VELOCITY))
    valid = (
        f"a finite time >= {max(fastest, GRID):.3f} s (NAO's velocity limits from the standing zero), multiple of 1 ms"
    )
    if isinstance(lead_in, bool) or not isinstance(lead_in, (int, float)) or not math.isfinite(lead_in):
        raise OutOfRange("lead_in", lead_in, valid)
    steps = round(lead_in * _GRID_PER_S)
    if steps < 1 or steps / _GRID_PER_S < fastest:
        raise OutOfRange("lead_in", lead_in, valid)
    return steps


def _check_velocities(pb: Playback) -> None:
    """Raise VelocityLimitViolation where the walk part of a playback exceeds a velocity limit (grid speeds)."""
    walk = pb.angles[pb.lead_index :]
    if len(walk) < 2:
        return
    ratio = np.abs(np.diff(walk, axis=0)) * _GRID_PER_S / VELOCITY
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    if ratio[k, j] > 1 + 1e-12:
        i = pb.lead_index + int(k) + 1
        raise VelocityLimitViolation(
            NAMES[j],
            float(pb.tau[i]),
            float(ratio[k, j] * VELOCITY[j]),
            float(VELOCITY[j]),
            float(pb.time_scale * ratio[k, j]),
        )


# --------------------------------------------------------------------------------------------------------------
# Key thinning (piecewise-linear model)
# --------------------------------------------------------------------------------------------------------------


def _chord_error(t: np.ndarray, y: np.ndarray, i: int, j: int) -> float:
    """Largest |y − chord| over samples i … j of the straight line from sample i to sample j (all columns)."""
    w = (t[i : j + 1] - t[i]) / (t[j] - t[i])
    return float(np.max(np.abs(y[i] + w[:, None] * (y[j] - y[i]) - y[i : j + 1])))


def _thin_span(t: np.ndarray, y: np.ndarray, a: int, b: int, tolerance: float) -> list[int]:
    """Greedy keys a … b: from each key, the furthest next key whose chord stays within tolerance, found by
    doubling then bisection (every accepted chord is checked, so the result always meets the tolerance)."""
    keys, i = [a], a
    while i < b:
        good, bad, step = i + 1, None, 2
        while good < b:
            j = min(i + step, b)
            if _chord_error(t, y, i, j) > tolerance:
                bad = j
                break
            good, step = j, 2 * step
        while bad is not None and bad - good > 1:
            mid = (good + bad) // 2
            good, bad = (mid, bad) if _chord_error(t, y, i, mid) <= tolerance else (good, mid)
        keys.append(good)
        i = good
    return keys


def thin(t: object, y: object, tolerance: float = DEFAULT_TOLERANCE, breaks: tuple[int, ...] = ()) -> np.ndarray:
    """Indices of the keys of a sampled signal under the piecewise-linear model.

    ``t`` (N,) s, ``y`` (N,) or (N, m) (rad): the linear interpolation of y at the returned indices (first and
    last sample, every index in ``breaks``, and as few others as the greedy search finds) is within
    ``tolerance`` of y at every sample, in every column.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float).reshape(len(t), -1)
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
        raise OutOfRange("tolerance", tolerance, "a finite angle > 0 rad")
    bounds = sorted({0, len(t) - 1, *(int(b) for b in breaks)})
    keys = [0]
    for a, b in itertools.pairwise(bounds):
        keys.extend(_thin_span(t, y, a, b, tolerance)[1:])
    return np.asarray(keys)


def interpolation_error(t_keys: object, y_keys: object, t: object, y: object) -> float:
    """Largest |linear interpolation of the keys − y| over the samples (t, y) (rad)."""
    return float(np.max(np.abs(np.interp(t, t_keys, y_keys) - np.asarray(y))))


# --------------------------------------------------------------------------------------------------------------
# Reports
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ExportReport:
    """What an export wrote: path, format, dense sample count and duration (s; naoqi/webots: the played motion, on
    the 1 ms grid, lead-in included; csv/npz: the motion's samples); for naoqi/webots also the key counts by joint
    (webots: one count of pose rows, "all"), the lead-in (s), the time scale and its mode, the largest
    interpolation error and the tolerance (rad)."""

    path: Path
    format: str
    samples: int
    duration: float
    key_counts: dict[str, int] = field(default_factory=dict)
    lead_in: float | None = None
    time_scale: float | None = None
    time_scale_mode: str | None = None
    max_error: float | None = None
    tolerance: float | None = None

    def summary(self) -> list[str]:
        """Lines for the command line."""
        lines = [f"wrote {self.path} ({self.format}): {self.samples} samples, {self.duration:.3f} s"]
        if self.key_counts:
            counts = list(self.key_counts.values())
            keys = (
                f"{counts[0]} poses for all {len(NAMES)} joints"
                if self.format == "webots"
                else f"{sum(counts)} keys ({min(counts)}-{max(counts)} per joint, {len(counts)} joints)"
            )
            lines.append(
                f"  {keys}; interpolation error {self.max_error:.2e} rad <= tolerance {self.tolerance:.1e} "
                "rad (piecewise-linear model)"
            )
            lines.append(
                f"  lead-in {self.lead_in:.3f} s from {START_POSTURE}; time scale {self.time_scale:g} "
                f"({self.time_scale_mode})"
            )
        return lines


# --------------------------------------------------------------------------------------------------------------
# NAOqi angleInterpolation JSON
# --------------------------------------------------------------------------------------------------------------


def naoqi_document(pb: Playback, tolerance: float = DEFAULT_TOLERANCE) -> dict[str, Any]:
    """The NAOqi JSON document of a playback (see :func:`export_naoqi` for its fields)."""
    angle_lists, time_lists, counts, worst = [], [], {}, 0.0
    budget = pb.key_tolerance(tolerance)
    for name in NAOQI_JOINTS:
        j = NAMES.index(name)
        col = pb.angles[:, j]
        idx = thin(pb.tau, col, budget, breaks=(pb.lead_index,))[1:]  # τ = 0 is the start posture, not a key
        times = [int(i) / _GRID_PER_S for i in idx]
        angles = [float(col[i]) for i in idx]
        for tau, ref in ((pb.tau, col), (pb.reference_tau, pb.motion.angles[:, j])):
            worst = max(worst, interpolation_error([0.0, *times], [0.0, *angles], tau, ref))
        angle_lists.append(angles)
        time_lists.append(times)
        counts[name] = len(idx)
    return {
        "format": NAOQI_FORMAT,
        "version": 1,
        "call": "ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute)",
        "names": list(NAOQI_JOINTS),
        "angleLists": angle_lists,
        "timeLists": time_lists,
        "isAbsolute": True,
        "units": {"angleLists": "rad", "timeLists": "s after the call"},
        "start_posture": START_POSTURE,
        "lead_in_s": pb.lead_in,
        "time_scale": pb.time_scale,
        "time_scale_mode": pb.time_scale_mode,
        "interpolation_model": "piecewise-linear between keys, from the start posture at t = 0",
        "max_interpolation_error_note": "over the 1 ms playback grid and the motion's own samples",
        "tolerance_rad": tolerance,
        "max_interpolation_error_rad": worst,
        "key_counts": counts,
        "dense_samples": len(pb.tau),
        "duration_s": float(pb.tau[-1]),
        "RHipYawPitch": "not sent: one motor drives both hip yaw-pitch joints and NAOqi gives LHipYawPitch priority",
        "source": pb.motion.source,
        "naodyn": __version__,
    }


def export_naoqi(
    motion: Motion,
    path: str | Path,
    *,
    time_scale: float | str = 1.0,
    tolerance: float = DEFAULT_TOLERANCE,
    lead_in: float | None = None,
    hyp_tolerance: float = HYP_TOLERANCE,
) -> ExportReport:
    """Write the motion as the arguments of ``ALMotion.angleInterpolation`` (JSON) after :func:`play`'s checks.

    Fields: ``names`` (:data:`NAOQI_JOINTS`), ``angleLists`` (rad) and ``timeLists`` (s after the call, strictly
    increasing, the first at ``lead_in_s``: the walk's initial posture) per joint, ``isAbsolute`` = true; and
    ``start_posture`` (the posture to be in before the call), ``lead_in_s``, ``time_scale`` (+ ``_mode``),
    ``interpolation_model``, ``tolerance_rad``, ``max_interpolation_error_rad``, ``key_counts``, ``source``.
    NAOqi API: http://doc.aldebaran.com/1-14/naoqi/motion/control-joint-api.html (angleInterpolation).
    """
    pb = play(motion, time_scale, lead_in, hyp_tolerance)
    doc = naoqi_document(pb, tolerance)
    path = Path(path)
    path.write_text(json.dumps(doc, indent=1) + "\n")
    return ExportReport(
        path,
        "naoqi",
        len(pb.tau),
        float(pb.tau[-1]),
        doc["key_counts"],
        pb.lead_in,
        pb.time_scale,
        pb.time_scale_mode,
        doc["max_interpolation_error_rad"],
        tolerance,
    )


@dataclass(frozen=True, eq=False)
class NaoqiKeys:
    """A parsed NAOqi export: ``names``, per joint ``times`` (s after the call) and ``angles`` (rad),
    ``is_absolute``, and the whole JSON document as ``meta``."""

    names: tuple[str, ...]
    times: tuple[np.ndarray, ...]
    angles: tuple[np.ndarray, ...]
    is_absolute: bool
    meta: dict[str, Any]

    def sample(self, tau: object) -> np.ndarray:
        """The commanded angles (len(tau), n) at times τ (s after the call) under the piecewise-linear model,
        from the standing zero at τ = 0 (the start posture) and holding the last key."""
        tau = np.asarray(tau, dtype=float)
        return np.stack([np.interp(tau, [0.0, *t], [0.0, *a]) for t, a in zip(self.times, self.angles)], axis=1)


def read_naoqi(path: str | Path) -> NaoqiKeys:
    """Parse a file written by :func:`export_naoqi`; a malformed one raises :class:`InvalidExportFile`."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InvalidExportFile(f"{path}: not a readable JSON file ({exc})") from exc
    if not isinstance(doc, dict) or doc.get("format") != NAOQI_FORMAT:
        raise InvalidExportFile(f"{path}: not a naodyn NAOqi export (format {NAOQI_FORMAT!r})")
    names, angles, times = doc.get("names"), doc.get("angleLists"), doc.get("timeLists")
    if not (isinstance(names, list) and isinstance(angles, list) and isinstance(times, list)):
        raise InvalidExportFile(f"{path}: 'names', 'angleLists' and 'timeLists' must be lists")
    if not len(names) == len(angles) == len(times):
        raise InvalidExportFile(f"{path}: {len(names)} names, {len(angles)} angle lists, {len(times)} time lists")
    for name, a, t in zip(names, angles, times):
        if name not in NAOQI_JOINTS:
            raise InvalidExportFile(f"{path}: unknown joint {name!r}; valid: {', '.join(NAOQI_JOINTS)}")
        if not (isinstance(a, list) and isinstance(t, list) and len(a) == len(t) >= 1):
            raise InvalidExportFile(f"{path}: {name}: angle and time lists must be non-empty and of equal length")
        try:
            t_arr, a_arr = np.asarray(t, dtype=float), np.asarray(a, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidExportFile(f"{path}: {name}: angles and times must be numbers ({exc})") from exc
        if not (np.isfinite(t_arr).all() and np.isfinite(a_arr).all()):
            raise InvalidExportFile(f"{path}: {name}: angles and times must be finite")
        if t_arr[0] <= 0 or np.any(np.diff(t_arr) <= 0):
            raise InvalidExportFile(f"{path}: {name}: times must be > 0 s and strictly increasing")
    if doc.get("isAbsolute") is not True:
        raise InvalidExportFile(f"{path}: isAbsolute must be true")
    return NaoqiKeys(
        tuple(names),
        tuple(np.asarray(t, dtype=float) for t in times),
        tuple(np.asarray(a, dtype=float) for a in angles),
        True,
        doc,
    )


# --------------------------------------------------------------------------------------------------------------
# Webots .motion
# --------------------------------------------------------------------------------------------------------------


def _stamp(ms: int) -> str:
    """Webots time stamp MM:SS:mmm of a time in ms (minutes may exceed 99)."""
    return f"{ms // 60000:02d}:{ms // 1000 % 60:02d}:{ms % 1000:03d}"


def _parse_stamp(token: str) -> int:
    """ms of a Webots time stamp [[MM:]SS:]mmm, as Webots' motion.c reads it; -1 if malformed."""
    parts = token.split(":")
    if len(parts) > 3 or not all(p.isdigit() for p in parts):
        return -1
    v = [0] * (3 - len(parts)) + [int(p) for p in parts]
    return v[0] * 60000 + v[1] * 1000 + v[2]


def export_webots(
    motion: Motion,
    path: str | Path,
    *,
    time_scale: float | str = 1.0,
    tolerance: float = DEFAULT_TOLERANCE,
    lead_in: float | None = None,
    hyp_tolerance: float = HYP_TOLERANCE,
) -> ExportReport:
    """Write the motion as a Webots ``.motion`` file for the NAO model, after :func:`play`'s checks.

    Format (https://cyberbotics.com/doc/reference/motion; parser ``src/controller/c/motion.c`` of Webots): a
    header ``#WEBOTS_MOTION,V1.0,<joint names>``, then one row per pose ``MM:SS:mmm,<pose name>,<values>``, times
    strictly increasing, values in rad, linearly interpolated by Webots between poses. The joint names are the
    12 leg motors of Webots' NAO (NAOqi names, https://cyberbotics.com/doc/guide/nao); RHipYawPitch gets the
    LHipYawPitch value. The first pose (t = 0) is the standing zero, named ``StandZero;time_scale=…;lead_in_s=…;
    tolerance_rad=…`` (pose names are free labels, so the export's parameters live there); the next named
    ``WalkStart`` (the walk's initial posture, at the lead-in), the others ``Pose<k>``. The keys are thinned
    jointly: one set of rows for all joints, within ``tolerance`` (rad) for every joint.
    """
    pb = play(motion, time_scale, lead_in, hyp_tolerance)
    cmd, ref = pb.commanded(), pb.commanded_reference()
    idx = thin(pb.tau, cmd, pb.key_tolerance(tolerance), breaks=(pb.lead_index,))
    worst = max(
        interpolation_error(pb.tau[idx], cmd[idx, j], tau, y[:, j])
        for j in range(len(NAMES))
        for tau, y in ((pb.tau, cmd), (pb.reference_tau, ref))
    )
    first = f"{START_POSTURE};time_scale={pb.time_scale!r};lead_in_s={pb.lead_in!r};tolerance_rad={tolerance!r}"
    lines = [",".join([WEBOTS_HEADER, *NAMES])]
    for k, i in enumerate(idx):
        label = first if k == 0 else "WalkStart" if i == pb.lead_index else f"Pose{k + 1}"
        lines.append(",".join([_stamp(int(i)), label, *(f"{x:.9f}" for x in cmd[i])]))
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return ExportReport(
        path,
        "webots",
        len(pb.tau),
        float(pb.tau[-1]),
        {"all": len(idx)},
        pb.lead_in,
        pb.time_scale,
        pb.time_scale_mode,
        worst,
        tolerance,
    )


@dataclass(frozen=True, eq=False)
class WebotsMotion:
    """A parsed ``.motion`` file: joint ``names``, pose ``times`` (K,) s, ``pose_names``, ``values`` (K, n) rad."""

    names: tuple[str, ...]
    times: np.ndarray
    pose_names: tuple[str, ...]
    values: np.ndarray

    @property
    def meta(self) -> dict[str, float]:
        """The export parameters stored in the first pose name by :func:`export_webots` (empty if none)."""
        fields_ = self.pose_names[0].split(";")[1:]
        return {k: float(v) for k, v in (f.split("=", 1) for f in fields_ if "=" in f)}

    def sample(self, tau: object) -> np.ndarray:
        """Angles (len(tau), n) at times τ (s) by Webots' linear interpolation between poses."""
        return np.stack([np.interp(tau, self.times, self.values[:, j]) for j in range(len(self.names))], axis=1)


def read_webots(path: str | Path) -> WebotsMotion:
    """Parse a Webots ``.motion`` file with the checks of Webots' own parser (header, version, increasing times,
    one value per joint); ``*`` (undefined) values are not accepted. Errors raise :class:`InvalidExportFile`."""
    path = Path(path)
    try:
        lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidExportFile(f"{path}: not a readable text file ({exc})") from exc
    header = lines[0].split(",") if lines else []
    if header[:2] != WEBOTS_HEADER.split(",") or len(header) < 3:
        raise InvalidExportFile(f"{path}: first line must be '{WEBOTS_HEADER},<joint names>'")
    names = tuple(header[2:])
    times, labels, values = [], [], []
    for number, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        ms = _parse_stamp(cells[0])
        if ms < 0 or (times and ms <= times[-1]):
            raise InvalidExportFile(f"{path}, line {number}: time stamp {cells[0]!r} is malformed or not increasing")
        if len(cells) != len(names) + 2:
            raise InvalidExportFile(f"{path}, line {number}: {len(cells) - 2} values for {len(names)} joints")
        try:
            row = [float(c) for c in cells[2:]]
        except ValueError as exc:
            raise InvalidExportFile(f"{path}, line {number}: {exc}") from exc
        if not all(np.isfinite(row)):
            raise InvalidExportFile(f"{path}, line {number}: every joint value must be a finite angle (rad)")
        values.append(row)
        times.append(ms)
        labels.append(cells[1])
    if not times:
        raise InvalidExportFile(f"{path}: no pose")
    return WebotsMotion(names, np.asarray(times) / 1000, tuple(labels), np.asarray(values))


# --------------------------------------------------------------------------------------------------------------
# CSV and NPZ tables
# --------------------------------------------------------------------------------------------------------------

_CSV_COLUMNS = ["t [s]", "support", *(f"{n} [rad]" for n in NAMES)]


def export_csv(motion: Motion, path: str | Path) -> ExportReport:
    """Write the dense motion as CSV: comment lines (``#``: source, units), then the header ``t [s],support,
    <NAME> [rad] …`` (:data:`NAMES` order) and one row per sample (t to 1 µs, angles to 1 nrad). No limit check:
    the table is for analysis."""
    path = Path(path)
    with path.open("w", newline="") as f:
        f.write(f"# {TABLE_FORMAT} v1: {motion.source}\n")
        f.write("# time in s; leg joint angles in rad, NAOqi names and signs; support = support foot\n")
        writer = csv.writer(f)
        writer.writerow(_CSV_COLUMNS)
        for t, side, row in zip(motion.t, motion.support, motion.angles):
            writer.writerow([f"{t:.6f}", side, *(f"{x:.9f}" for x in row)])
    return ExportReport(path, "csv", len(motion.t), float(motion.t[-1] - motion.t[0]))


def read_csv(path: str | Path) -> Motion:
    """Parse a CSV written by :func:`export_csv` into a :class:`Motion`."""
    path = Path(path)
    try:
        text = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidExportFile(f"{path}: not a readable text file ({exc})") from exc
    source = text[0].split(": ", 1)[1] if text and text[0].startswith(f"# {TABLE_FORMAT}") else ""
    rows = list(csv.reader(ln for ln in text if not ln.startswith("#")))
    if not rows or rows[0] != _CSV_COLUMNS:
        raise InvalidExportFile(f"{path}: header must be {','.join(_CSV_COLUMNS)}")
    try:
        t = np.array([float(r[0]) for r in rows[1:]])
        angles = np.array([[float(x) for x in r[2:]] for r in rows[1:]])
    except (ValueError, IndexError) as exc:
        raise InvalidExportFile(f"{path}: {exc}") from exc
    return Motion(t, np.array([r[1] for r in rows[1:]]), angles, source)


def export_npz(motion: Motion, path: str | Path) -> ExportReport:
    """Write the dense motion as ``.npz`` (exactly at ``path``): ``t`` (N,) s, ``angles`` (N, 12) rad, ``names``
    (:data:`NAMES`), ``support`` (N,), ``units``, ``source``, ``format``, ``version``. No limit check."""
    path = Path(path)
    with path.open("wb") as f:
        np.savez_compressed(
            f,
            format=TABLE_FORMAT,
            version=1,
            t=motion.t,
            angles=motion.angles,
            names=np.array(NAMES),
            support=motion.support.astype(str),
            units=np.array(["t: s", "angles: rad"]),
            source=motion.source,
        )
    return ExportReport(path, "npz", len(motion.t), float(motion.t[-1] - motion.t[0]))


def read_npz(path: str | Path) -> Motion:
    """Parse an ``.npz`` written by :func:`export_npz` into a :class:`Motion`."""
    path = Path(path)
    arrays = read_arrays(path, InvalidExportFile)
    if str(arrays.get("format", "")) != TABLE_FORMAT:
        raise InvalidExportFile(f"{path}: not a naodyn joint table (format {TABLE_FORMAT!r})")
    if tuple(arrays.get("names", ())) != NAMES:
        raise InvalidExportFile(f"{path}: joint names must be {', '.join(NAMES)}")
    missing = [k for k in ("t", "support", "angles", "source") if k not in arrays]
    if missing:
        raise InvalidExportFile(f"{path}: missing array {missing[0]!r}")
    return Motion(arrays["t"], arrays["support"], arrays["angles"], str(arrays["source"]))


# --------------------------------------------------------------------------------------------------------------
# Command line: naodyn export naoqi|webots|csv|npz
# --------------------------------------------------------------------------------------------------------------


def add_export_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``export FORMAT [--gait SPEC | --result FILE] --out FILE [--time-scale auto|FACTOR]
    [--tolerance RAD] [--dt S] [--signal q|q_ref]`` on an argparse sub-parsers object; the parsed arguments run
    :func:`run_export` (``args.run(args)``)."""
    p = subparsers.add_parser(
        "export",
        help="write a walk for the real NAO (NAOqi JSON), Webots (.motion), or as a CSV/NPZ table",
        description="Export a walk, checked against NAO's joint and velocity limits (naoqi, webots).",
    )
    p.add_argument("format", metavar="FORMAT", help=f"one of {', '.join(FORMATS)}")
    p.add_argument(
        "--gait",
        help="table6.1, table7.1 or FILE.toml: export the gait's joint references "
        "(default table7.1, the thesis' robot experiment)",
    )
    p.add_argument("--result", help="RESULT.npz: export a simulated walk instead (see --signal)")
    p.add_argument("--signal", help="with --result: q (simulated positions, default) or q_ref (its references)")
    p.add_argument("--out", required=True, type=Path, help="output file")
    p.add_argument(
        "--time-scale",
        help="naoqi/webots: slow-down factor > 0, or auto (smallest that fits the velocity limits); default 1",
    )
    p.add_argument("--tolerance", help=f"naoqi/webots: key thinning tolerance in rad (default {DEFAULT_TOLERANCE})")
    p.add_argument("--dt", help="with --gait: sampling period of the references in s (default 0.001)")
    p.set_defaults(run=run_export)
    return p


def _number(option: str, text: str, valid: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise OutOfRange(option, text, valid) from None
    if not (math.isfinite(value) and value > 0):
        raise OutOfRange(option, text, valid)
    return value


def _motion_from_args(args: argparse.Namespace) -> Motion:
    if args.result is not None:
        if args.gait is not None:
            raise OutOfRange("--gait", args.gait, "omitted when --result is given (one source per export)")
        if args.dt is not None:
            raise OutOfRange("--dt", args.dt, "omitted with --result (a result has its own sampling)")
        signal = "q" if args.signal is None else args.signal
        return Motion.from_result(Result.load(args.result), signal, source=f"result {args.result}")
    if args.signal is not None:
        raise OutOfRange("--signal", args.signal, "omitted with --gait (it selects a --result signal)")
    spec = "table7.1" if args.gait is None else args.gait
    dt = 0.001 if args.dt is None else _number("--dt", args.dt, "a sampling period > 0 s")
    refs = gait.references(gait.parameters(spec), dt)
    return Motion.from_references(refs, source=f"gait {spec}, references every {dt:g} s ({refs.model})")


def run_export(args: argparse.Namespace) -> int:
    """The ``naodyn export`` command: build the motion, export it, print what was written (and the time scale)."""
    validation.choice("export format", args.format, FORMATS)
    if args.format in ("csv", "npz") and (args.time_scale is not None or args.tolerance is not None):
        option = "--time-scale" if args.time_scale is not None else "--tolerance"
        raise OutOfRange(option, args.time_scale or args.tolerance, "omitted for csv/npz (they write the dense motion)")
    time_scale: float | str = 1.0
    if args.time_scale is not None:
        time_scale = (
            "auto"
            if args.time_scale == "auto"
            else _number("--time-scale", args.time_scale, "auto or a factor > 0 (> 1 slows the walk down)")
        )
    tolerance = (
        DEFAULT_TOLERANCE if args.tolerance is None else _number("--tolerance", args.tolerance, "an angle > 0 rad")
    )
    motion = _motion_from_args(args)
    if args.format == "csv":
        report = export_csv(motion, args.out)
    elif args.format == "npz":
        report = export_npz(motion, args.out)
    else:
        writer = export_naoqi if args.format == "naoqi" else export_webots
        report = writer(motion, args.out, time_scale=time_scale, tolerance=tolerance)
        if report.time_scale_mode == "auto":
            print(f"time scale {report.time_scale:g} (auto: the walk slowed uniformly to fit NAO's velocity limits)")
    for line in report.summary():
        print(line)
    return 0


__all__ = [
    "DEFAULT_TOLERANCE",
    "FORMATS",
    "NAMES",
    "NAOQI_JOINTS",
    "ExportReport",
    "Motion",
    "NaoqiKeys",
    "Playback",
    "WebotsMotion",
    "add_export_parser",
    "check_hip_yaw_pitch",
    "check_positions",
    "export_csv",
    "export_naoqi",
    "export_npz",
    "export_webots",
    "interpolation_error",
    "lead_in_time",
    "naoqi_document",
    "play",
    "read_csv",
    "read_naoqi",
    "read_npz",
    "read_webots",
    "required_time_scale",
    "run_export",
    "thin",
]
