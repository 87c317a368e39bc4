"""What a walk reports: the numbers of ``summary.json`` for a chain run (:func:`summary`, :func:`chain_report`) and for
the whole robot (:func:`wholebody_summary`), its balance row (:class:`Row`: ZMP margin to the support polygon, peak
τ / motor limit, tracking error, contact admissibility and its first failure) and the headline numbers a sweep
reduces a chain walk to (:data:`METRICS`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from naodyn import gait, kinematics, validation
from naodyn.dynamics import contact
from naodyn.models import effort_limits, nao_h25
from naodyn.sim.result import Result
from naodyn.sim.settings import WalkSettings
from naodyn.sim.wholebody_result import WholeBodyResult, task_errors


@dataclass(frozen=True)
class Row:
    """One line of the comparison table (margins in m, torque ratio dimensionless, error in rad)."""

    gait: str
    pattern: str
    model: str
    zmp_min_margin: float
    zmp_mean_margin: float
    peak_tau_to_limit: float
    max_tracking_error: float
    admissible: bool
    first_failure: str | None

    def as_dict(self) -> dict:
        return {
            "gait": self.gait,
            "pattern": self.pattern,
            "model": self.model,
            "zmp_min_margin_mm": 1e3 * self.zmp_min_margin,
            "zmp_mean_margin_mm": 1e3 * self.zmp_mean_margin,
            "peak_tau_to_limit": self.peak_tau_to_limit,
            "max_tracking_error_rad": self.max_tracking_error,
            "admissible": self.admissible,
            "first_failure": self.first_failure,
        }


def sample_limits(result: Result) -> NDArray[np.float64]:
    """(N, 12) the torque limit (N·m) of each joint of a chain walk at each sample, in θ order of that sample's
    support chain (:func:`naodyn.models.effort_limits`)."""
    limits = {side: effort_limits(result.model, side) for side in validation.SUPPORTS}
    return np.where((result.support == "right")[:, None], limits["right"], limits["left"])


def chain_row(gait_name: str, pattern: str, refs: gait.References, result: Result) -> Row:
    """The :class:`Row` of a chain run (:func:`naodyn.sim.simulate` on ``refs``)."""
    model = result.model
    double = gait.double_support(refs)
    margin = contact.support_polygon_margin(result.zmp, refs.support, refs.support_ankle, refs.foot, double)
    limit = sample_limits(result)
    force = result.wrench[:, :3]
    fz = force[:, 2]
    bad = np.logical_or.reduce(list(contact.violations(fz, contact.tangential_force(force), margin).values()))
    failure = None
    if bad.any():
        k = int(np.argmax(bad))
        failure = (
            f"t = {result.t[k]:.3f} s (step {result.step[k]}), {result.support[k]} foot: "
            f"ZMP margin {1e3 * margin[k]:.2f} mm, f_z {fz[k]:.2f} N"
        )
    return Row(
        gait_name,
        pattern,
        model,
        float(np.nanmin(margin)),
        float(np.nanmean(margin)),
        float((np.abs(result.tau) / limit).max()),
        float(np.abs(result.error).max()),
        not bad.any(),
        failure,
    )


def motor_torques(result: WholeBodyResult) -> tuple[np.ndarray, np.ndarray]:
    """Motor torques (N, 11) and limits (11,) of a whole-body run, :data:`naodyn.models.nao_h25.MOTORS` order: the
    12 leg joints with the two hip yaw-pitch joints summed into their single motor (docs/sources.md#S-3f; S-1 effort
    limits)."""
    return nao_h25.motor_torques(result.tau_naoqi), nao_h25.efforts(nao_h25.MOTORS)


def wholebody_row(gait_name: str, pattern: str, result: WholeBodyResult) -> Row:
    """The :class:`Row` of a whole-body run (:func:`naodyn.sim.simulate` with ``model="nao-h25"``)."""
    tau, limit = motor_torques(result)
    return Row(
        gait_name,
        pattern,
        "nao-h25",
        float(np.nanmin(result.zmp_margin)),
        float(np.nanmean(result.zmp_margin)),
        float((np.abs(tau) / limit).max()),
        float(np.abs(result.error_naoqi).max()),
        bool(result.admissible.all()),
        None if result.failure is None else str(result.failure),
    )


def summary(result: Result, settings: WalkSettings, wall_seconds: float) -> dict:
    """The numbers of ``summary.json`` (SI units, angles in rad; margins also in mm)."""
    limits = {side: effort_limits(result.model, side) for side in validation.SUPPORTS}
    limit = sample_limits(result)
    ratio = np.abs(result.tau) / limit
    err = result.error
    margin = result.zmp_margin
    inside = np.isfinite(margin) & (margin > 0)
    duration = float(result.t[-1] - result.t[0])
    joints = []
    for j in range(result.q.shape[1]):
        joints.append(
            {
                "joint": f"theta{j + 1}",
                "max_abs_error_rad": float(np.abs(err[:, j]).max()),
                "rms_error_rad": float(np.sqrt(np.mean(err[:, j] ** 2))),
                "peak_abs_tau_Nm": float(np.abs(result.tau[:, j]).max()),
                "motor_limit_Nm": float(max(limits["right"][j], limits["left"][j])),
                "peak_tau_to_limit": float(ratio[:, j].max()),
            }
        )
    return {
        "settings": {**settings.__dict__, "controller_used": result.controller},
        "samples": len(result),
        "duration_s": duration,
        "joints": joints,
        "hip_yaw_pitch_max_defect_rad": float(np.abs(kinematics.hip_yaw_pitch_defect(result.q)).max()),
        "zmp": {
            "min_margin_mm": float(np.nanmin(margin) * 1e3),
            "mean_margin_mm": float(np.nanmean(margin) * 1e3),
            "fraction_inside_sole": float(inside.mean()),
            "samples_without_contact_force": int((~np.isfinite(margin)).sum()),
        },
        "wall_time_s": wall_seconds,
        "real_time_factor": duration / wall_seconds if wall_seconds > 0 else None,
    }


def chain_report(result: Result, settings: WalkSettings, refs: gait.References, wall_seconds: float) -> dict:
    """The ``summary.json`` numbers of a chain run (:func:`summary`) with its ``balance`` row
    (:func:`chain_row`) — what ``naodyn walk`` reports and ``naodyn sweep`` reduces
    (:func:`metrics`)."""
    report = summary(result, settings, wall_seconds)
    report["balance"] = chain_row(settings.gait, settings.pattern, refs, result).as_dict()
    return report


#: The headline numbers of a chain walk (:func:`metrics`): the columns of ``naodyn sweep``.
METRICS = ("max_abs_error_rad", "rms_error_rad", "peak_tau_to_limit", "zmp_min_margin_mm", "admissible")


def metrics(report: dict) -> dict[str, float | bool]:
    """The headline numbers of a chain walk's report (:func:`chain_report`), :data:`METRICS`: the largest
    |tracking error| of any joint (rad), the largest per-joint RMS error (rad), the peak |τ|/motor limit of any
    joint, the minimum ZMP margin to the support polygon (mm) and whether the contact stayed admissible throughout
    (the ``balance`` row)."""
    joints, row = report["joints"], report["balance"]
    return {
        "max_abs_error_rad": max(j["max_abs_error_rad"] for j in joints),
        "rms_error_rad": max(j["rms_error_rad"] for j in joints),
        "peak_tau_to_limit": max(j["peak_tau_to_limit"] for j in joints),
        "zmp_min_margin_mm": row["zmp_min_margin_mm"],
        "admissible": row["admissible"],
    }


def wholebody_controller(settings: WalkSettings) -> str:
    """How a whole-body run was controlled, as its result and summary say it."""
    how = "proxsuite QP" if settings.controller == "qp" else "implicit-pd"
    return f"{settings.controller} ({how}, whole body{', saturated' if settings.saturate else ''})"


def wholebody_summary(
    result: WholeBodyResult, settings: WalkSettings, wall_seconds: float, refs: gait.References
) -> dict:
    """The numbers of ``summary.json`` for the whole robot (``--model nao-h25``): per leg joint (NAOqi names) the
    tracking error and peak |τ| against the motor (the two hip yaw-pitch joints as their one motor), the CoM and
    swing-foot tracking errors (:func:`naodyn.sim.wholebody_result.task_errors`), the hip yaw-pitch defect, the ZMP
    margin to the support polygon, the contact admissibility and its first failure."""
    tau, limit = motor_torques(result)
    com_error, foot_error = task_errors(result, refs)
    err = result.error_naoqi
    duration = float(result.t[-1] - result.t[0])
    return {
        "settings": {**settings.__dict__, "controller_used": wholebody_controller(settings)},
        "samples": len(result.t),
        "duration_s": duration,
        "joints": [
            {
                "joint": n,
                "max_abs_error_rad": float(np.abs(err[:, j]).max()),
                "rms_error_rad": float(np.sqrt(np.mean(err[:, j] ** 2))),
            }
            for j, n in enumerate(result.joint_names)
        ],
        "motors": [
            {
                "motor": n,
                "peak_abs_tau_Nm": float(np.abs(tau[:, j]).max()),
                "motor_limit_Nm": float(limit[j]),
                "peak_tau_to_limit": float(np.abs(tau[:, j]).max() / limit[j]),
            }
            for j, n in enumerate(nao_h25.MOTORS)
        ],
        "tasks": {
            "com_max_error_mm": float(com_error.max() * 1e3),
            "com_rms_error_mm": float(np.sqrt(np.mean(com_error**2)) * 1e3),
            "swing_foot_max_error_mm": float(np.nanmax(foot_error) * 1e3) if np.isfinite(foot_error).any() else None,
        },
        "hip_yaw_pitch_max_defect_rad": float(np.abs(result.hip_yaw_pitch_defect).max()),
        "zmp": {
            "min_margin_mm": float(np.nanmin(result.zmp_margin) * 1e3),
            "mean_margin_mm": float(np.nanmean(result.zmp_margin) * 1e3),
            "fraction_inside_support": float((result.zmp_margin > 0).mean()),
        },
        "contact_admissible_fraction": float(result.admissible.mean()),
        "first_inadmissible": None
        if result.failure is None
        else {**result.failure.__dict__, "text": str(result.failure)},
        "balance": wholebody_row(settings.gait, settings.pattern, result).as_dict(),
        "wall_time_s": wall_seconds,
        "real_time_factor": duration / wall_seconds if wall_seconds > 0 else None,
    }
