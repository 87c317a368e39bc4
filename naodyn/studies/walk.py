"""``naodyn walk``: the thesis' chapter 5–6 experiment end to end — pattern → IK → controller → dynamics.

:func:`run` builds the joint references of a gait (:mod:`naodyn.gait`), closes the loop with a controller on a leg
model (:mod:`naodyn.sim.chain`), and writes into one folder:

* ``summary.json`` — per joint θ1 … θ12: max and RMS tracking error, peak |τ| and its ratio to the NAO motor limit;
  the hip yaw-pitch defect max |θ6 + θ7| (:func:`naodyn.kinematics.hip_yaw_pitch_defect`; one motor: θ7 = −θ6,
  erratum E-11); the ZMP margin; wall time and real-time factor; the settings;
* ``tracking.png``, ``error.png``, ``torque.png`` (thesis figs. 6.9–6.44, one panel per joint) and ``zmp.png``;
* ``result.npz`` (:class:`naodyn.sim.result.Result`) and ``result.csv`` (the same rows as a table);
* ``walk.html`` — a standalone, offline Meshcat recording (:mod:`naodyn.viz.recording`), unless ``html=False``.

``summary.json`` also has a ``balance`` section (:class:`naodyn.studies.balance.Row`: ZMP margin to the support polygon,
peak τ/limit, tracking error, contact admissibility and its first failure). ``pattern="preview"`` walks the same
footsteps with Kajita's preview control (:mod:`naodyn.gait.preview`). ``model="nao-h25"`` runs the whole robot on its
soles (:mod:`naodyn.sim.wholebody`) and writes the same files (its ``result.npz`` also holds the floating-base state
and both soles' contacts, :class:`naodyn.sim.result.BodyState`), with a whole-body summary (:func:`wholebody_summary`).

The folder holds exactly one complete run: its ``summary.json`` lists every file of it under ``files``
(:func:`naodyn.fileio.outputs.atomic_folder` swaps the new folder in only when every file is written).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from naodyn import gait, kinematics, validation
from naodyn.errors import OutOfRange
from naodyn.fileio.outputs import MARKER, atomic_folder, write_text
from naodyn.models import load
from naodyn.sim import chain as sim
from naodyn.sim import wholebody
from naodyn.sim.result import Result
from naodyn.studies import balance
from naodyn.viz import plots


@dataclass(frozen=True)
class WalkSettings:
    """What to simulate: gait name or TOML path, model, controller, integrator, step dt (s), number of steps (None:
    the gait's own), effort saturation, an optional random initial-state perturbation (rad, seeded), and the pelvis
    pattern (``cycloidal``: the thesis' chapter 4; ``preview``: Kajita's ZMP preview control,
    :mod:`naodyn.gait.preview`)."""

    gait: str = "table6.1"
    model: str = "thesis-legs"
    controller: str = "pid"
    integrator: str = "auto"
    dt: float = 1e-3
    steps: int | None = None
    saturate: bool = False
    perturb: float = 0.0
    seed: int = 0
    pattern: str = "cycloidal"


#: The range of the simulation step dt (s): 10 µs to 10 ms.
DT_RANGE = (1e-5, 1e-2)
#: The largest random initial-posture offset (rad) of ``perturb``.
MAX_PERTURB = 0.1


def references(settings: WalkSettings, params: gait.GaitParameters | None = None) -> gait.References:
    """The joint references of the settings' gait — or of ``params`` when given (a sweep's varied parameters) — with
    ``steps`` overridden when given, sampled every dt; their number of samples is estimated first and refused beyond
    the cap (:func:`naodyn.studies.balance.reference_budget`).
    """
    validation.real("dt", settings.dt, low=DT_RANGE[0], high=DT_RANGE[1], unit="s")
    if settings.model == "nao-h25":
        validation.choice("whole-body controller", settings.controller, wholebody.CONTROLLERS)
        if settings.integrator not in ("auto", "implicit-pd"):
            raise OutOfRange("integrator", settings.integrator, "auto or implicit-pd for the whole-body model nao-h25")
        if settings.controller == "qp" and settings.saturate:
            raise OutOfRange("saturate", True, "off with the qp controller (its torques are within the limits)")
    elif settings.controller == "qp":
        raise OutOfRange("controller", "qp", f"a whole-body controller: with model nao-h25, not {settings.model}")
    params = gait.parameters(settings.gait) if params is None else params
    balance.reference_budget(params, settings.pattern, settings.dt, settings.steps)  # the sample cap, by arithmetic
    if settings.steps is not None:
        params = replace(params, steps=validation.integer("steps", settings.steps, low=1))
    return balance.pattern_references(params, settings.pattern, settings.model, settings.dt)


def perturbed(refs: gait.References, settings: WalkSettings) -> gait.References:
    """The references with a seeded random offset (uniform in ±perturb rad) on the first sample, where the
    simulation starts: the loop then has to recover from an initial error."""
    if settings.perturb == 0.0:
        return refs
    perturb = validation.real("perturb", settings.perturb, low=0.0, high=MAX_PERTURB, low_open=True, unit="rad")
    seed = validation.integer("seed", settings.seed, low=0)
    q = np.array(refs.q_ref)
    q[0] += np.random.default_rng(seed).uniform(-perturb, perturb, q.shape[1])
    return replace(refs, q_ref=q)  # the simulation starts from the first sample: a perturbed initial posture


def summary(result: Result, settings: WalkSettings, wall_seconds: float) -> dict:
    """The numbers of ``summary.json`` (SI units, angles in rad; margins also in mm)."""
    limits = {side: load(result.model, side).model.upperEffortLimit for side in validation.SUPPORTS}
    limit = np.where((result.support == "right")[:, None], limits["right"], limits["left"])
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
    (:func:`naodyn.studies.balance.chain_row`) — what ``naodyn walk`` reports and ``naodyn sweep`` reduces
    (:func:`metrics`)."""
    report = summary(result, settings, wall_seconds)
    report["balance"] = balance.chain_row(settings.gait, settings.pattern, refs, result).as_dict()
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


def run(
    settings: WalkSettings,
    out: Path,
    html: bool = True,
    progress: Callable[[int, int], None] | None = None,
    recorder: Callable[[Result, Path], Path] | None = None,
    refs: gait.References | None = None,
    compare: bool = False,
) -> tuple[dict, dict[str, Path]]:
    """Simulate the walk and write every output file into ``out``; return (summary, name → path written).

    ``out`` ends up holding exactly this run's files (:func:`naodyn.fileio.outputs.atomic_folder`: they are written
    into a temporary sibling folder, swapped in for ``out`` when every file is complete); on any exception, Ctrl-C
    included, ``out`` stays as it was. An existing ``out`` must be empty or an earlier walk folder (with a
    ``summary.json``): any other folder raises :class:`~naodyn.errors.OutputNotWritable` and is left alone.

    ``recorder(result, path)`` writes the HTML recording (default: :func:`naodyn.viz.record_html`);
    ``refs`` are the settings' references when already computed (:func:`references`). ``compare`` adds the balance
    comparison (:func:`naodyn.studies.balance.compare`: Table 6.1 and 7.1 cycloidal against preview control, on the
    thesis masses, the real masses as a chain and the whole robot, with the settings' dt and steps) as
    ``comparison`` in the summary.
    """
    validation.choice("model", settings.model, balance.MODELS)
    start = time.perf_counter()
    refs = perturbed(references(settings) if refs is None else refs, settings)
    out = Path(out)
    with atomic_folder(out) as folder:
        if settings.model == "nao-h25":
            report, names = _run_wholebody(settings, folder, html, progress, recorder, refs, start)
        else:
            report, names = _run_chain(settings, folder, html, progress, recorder, refs, start)
        _write_summary(report, names, out, folder, settings, compare)
    return report, {name: out / name for name in report["files"]}


def _run_chain(
    settings: WalkSettings,
    folder: Path,
    html: bool,
    progress: Callable[[int, int], None] | None,
    recorder: Callable[[Result, Path], Path] | None,
    refs: gait.References,
    start: float,
) -> tuple[dict, list[str]]:
    """``run`` for a leg chain: simulate, write the result, figures and recording into ``folder``; return the
    summary (without its list of files) and the names of the files written."""
    result = sim.simulate(
        settings.model,
        refs,
        settings.controller,
        integrator=settings.integrator,
        saturate=settings.saturate,
        progress=progress,
    )
    names = write_result_files(result, folder, html, recorder)
    return chain_report(result, settings, refs, time.perf_counter() - start), names


def write_result_files(
    result: Result, folder: Path, html: bool = True, recorder: Callable[[Result, Path], Path] | None = None
) -> list[str]:
    """Write a walk's ``result.npz``, ``result.csv``, figures (tracking, error, torque against the motor limits,
    ZMP) and, if ``html``, its recording ``walk.html`` into ``folder`` — the same files for a chain and a
    whole-body run; return their names."""
    result.save(folder / "result.npz")
    result.to_csv(folder / "result.csv")
    names = ["result.npz", "result.csv"]
    chain = "nao-h25-legs" if result.model == "nao-h25" else result.model
    limits = load(chain, "right").model.upperEffortLimit
    for kind in plots.RESULT_FIGURES:
        plots.result_figure(result, kind, limits if kind == "torque" else None, folder / f"{kind}.png")
        names.append(f"{kind}.png")
    plots.zmp_figure(result, folder / "zmp.png")
    names.append("zmp.png")
    if html:
        if recorder is None:
            from naodyn.viz.recording import record_html  # meshcat loads only when a recording is wanted

            recorder = record_html
        recorder(result, folder / "walk.html")
        names.append("walk.html")
    return names


def _write_summary(
    report: dict, names: list[str], out: Path, folder: Path, settings: WalkSettings, compare: bool
) -> None:
    """Add the comparison (if asked) and ``files`` (name → path in ``out`` of every file of the run, this
    ``summary.json`` included: exactly the files the folder holds), write ``summary.json`` into ``folder``."""
    if compare:
        report["comparison"] = [row.as_dict() for row in balance.compare(dt=settings.dt, steps=settings.steps)]
    report["files"] = {name: str(out / name) for name in [*names, MARKER]}
    write_text(folder / MARKER, json.dumps(report, indent=2) + "\n")
    found = sorted(p.name for p in folder.iterdir())
    if found != sorted(report["files"]):  # a writer that left another file, or none, is a bug
        raise RuntimeError(f"the walk folder holds {found}, its summary lists {sorted(report['files'])}")


def _wholebody_controller(settings: WalkSettings) -> str:
    """How a whole-body run was controlled, as its result and summary say it."""
    how = "proxsuite QP" if settings.controller == "qp" else "implicit-pd"
    return f"{settings.controller} ({how}, whole body{', saturated' if settings.saturate else ''})"


def wholebody_summary(
    result: wholebody.WholeBodyResult, settings: WalkSettings, wall_seconds: float, refs: gait.References
) -> dict:
    """The numbers of ``summary.json`` for the whole robot (``--model nao-h25``): per leg joint (NAOqi names) the
    tracking error and peak |τ| against the motor (the two hip yaw-pitch joints as their one motor), the CoM and
    swing-foot tracking errors (:func:`naodyn.sim.wholebody.task_errors`), the hip yaw-pitch defect, the ZMP margin
    to the support polygon, the contact admissibility and its first failure."""
    tau, limit = balance.motor_torques(result)
    com_error, foot_error = wholebody.task_errors(result, refs)
    motors = [n for n in result.joint_names if n != "RHipYawPitch"]
    err = result.error
    duration = float(result.t[-1] - result.t[0])
    return {
        "settings": {**settings.__dict__, "controller_used": _wholebody_controller(settings)},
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
            for j, n in enumerate(motors)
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
        "balance": balance.wholebody_row(settings.gait, settings.pattern, result).as_dict(),
        "wall_time_s": wall_seconds,
        "real_time_factor": duration / wall_seconds if wall_seconds > 0 else None,
    }


def _run_wholebody(
    settings: WalkSettings,
    folder: Path,
    html: bool,
    progress: Callable[[int, int], None] | None,
    recorder: Callable[[Result, Path], Path] | None,
    refs: gait.References,
    start: float,
) -> tuple[dict, list[str]]:
    """``run`` for ``nao-h25``: the whole-body contact simulation, written as the same files as a chain run
    (:func:`write_result_files`; the result's ``body`` holds the floating-base state and both soles)."""
    run = wholebody.simulate(refs, settings.controller, progress=progress, saturate=settings.saturate)
    result = Result.from_wholebody(run, refs, _wholebody_controller(settings))
    names = write_result_files(result, folder, html, recorder)
    return wholebody_summary(run, settings, time.perf_counter() - start, refs), names
