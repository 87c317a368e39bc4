"""Figures of the walking pattern and its joint references, after the thesis' figs. 6.3–6.8 (matplotlib).

Every function builds a ``matplotlib.figure.Figure`` directly (no pyplot, no GUI backend: safe headless and in
tests), returns it, and writes a PNG when given a ``path``. Axes carry their units (SI; angles in rad).

* :func:`pattern_figure` — the Cartesian pattern of chapter 4: pelvis point P and free ankle, x, y, z over time;
* :func:`joints_figure` — joint positions, velocities or accelerations of θ1 … θ6 (figs. 6.3, 6.5, 6.7) or
  θ7 … θ12 (figs. 6.4, 6.6, 6.8), over the whole walk or one step;
* :func:`thesis_figures` — all of them into a folder.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from naodyn import validation
from naodyn.dynamics import contact
from naodyn.fileio.outputs import atomic_file
from naodyn.gait import Pattern, References
from naodyn.models import joint_map, nao_h25, to_naoqi_array
from naodyn.sim.result import Result

#: Quantity name → (References attribute, axis label with unit).
QUANTITIES = {
    "position": ("q_ref", "θ (rad)"),
    "velocity": ("v_ref", "θ̇ (rad/s)"),
    "acceleration": ("a_ref", "θ̈ (rad/s²)"),
}

#: The thesis' figure numbers for (quantity, first joint).
THESIS_FIGURES = {
    ("position", 1): "6.3",
    ("position", 7): "6.4",
    ("velocity", 1): "6.5",
    ("velocity", 7): "6.6",
    ("acceleration", 1): "6.7",
    ("acceleration", 7): "6.8",
}


def _save(fig: Figure, path: str | Path | None) -> Figure:
    if path is not None:
        with atomic_file(path) as tmp:  # parent folders are made
            fig.savefig(tmp, dpi=110, format=Path(path).suffix[1:] or "png")
    return fig


def _switch_lines(ax: Axes, pat: Pattern | Result) -> None:
    for i in np.flatnonzero(np.diff(pat.step)) + 1:
        ax.axvline(pat.t[i], color="0.8", linewidth=0.8, zorder=0)


def _rows(pat: Pattern, step: int | None) -> np.ndarray:
    if step is None:
        return np.arange(len(pat.t))
    validation.choice("step", step, sorted(set(int(k) for k in pat.step)))
    return np.flatnonzero(pat.step == step)


def pattern_figure(pat: Pattern, path: str | Path | None = None) -> Figure:
    """The Cartesian pattern (world frame M): x, y, z (m) of the pelvis point P, the free ankle and the support
    ankle over time (s); step switches as grey lines (the chapter 4 laws, docs/thesis.md#ch-4)."""
    fig = Figure(figsize=(8, 7), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for i, (ax, axis) in enumerate(zip(axes, "xyz")):
        ax.plot(pat.t, pat.pelvis[:, i], label="pelvis P")
        ax.plot(pat.t, pat.foot[:, i], label="free ankle")
        ax.plot(pat.t, pat.support_ankle[:, i], ":", label="support ankle")
        ax.set_ylabel(f"{axis} (m)")
        _switch_lines(ax, pat)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize="small")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("Cycloidal walking pattern (chapter 4)")
    return _save(fig, path)


def joints_figure(
    refs: References,
    quantity: str = "position",
    first_joint: int = 1,
    step: int | None = None,
    path: str | Path | None = None,
) -> Figure:
    """θ, θ̇ or θ̈ of six joints (θ1 … θ6 with ``first_joint=1``, θ7 … θ12 with 7) over the walk or one ``step``.

    Thesis figs. 6.3/6.4 (positions), 6.5/6.6 (velocities), 6.7/6.8 (accelerations) show them per step; the joint
    values are those of each sample's support chain (thesis order).
    """
    validation.choice("quantity", quantity, QUANTITIES)
    validation.choice("first_joint", first_joint, (1, 7))
    attr, label = QUANTITIES[quantity]
    rows = _rows(refs, step)
    data = getattr(refs, attr)[rows]
    fig = Figure(figsize=(9, 7), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True).ravel()
    for ax, j in zip(axes, range(first_joint, first_joint + 6)):
        ax.plot(refs.t[rows], data[:, j - 1])
        ax.set_title(f"θ{j}", fontsize="medium")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if step is None:
            _switch_lines(ax, refs)
    for ax in axes[-2:]:
        ax.set_xlabel("t (s)")
    number = THESIS_FIGURES[(quantity, first_joint)]
    where = "whole walk" if step is None else f"step {step}, {refs.support[rows[0]]} support"
    fig.suptitle(f"Joint {quantity}s θ{first_joint}–θ{first_joint + 5} ({where}; thesis fig. {number})")
    return _save(fig, path)


def thesis_figures(refs: References, directory: str | Path, step: int | None = 0) -> dict[str, Path]:
    """Write the pattern and figs. 6.3–6.8 (of one step, or the whole walk with ``step=None``) as PNGs into
    ``directory``; return their paths by name (``"pattern"``, ``"fig_6_3"`` … ``"fig_6_8"``)."""
    directory = Path(directory)
    out = {"pattern": directory / "pattern.png"}
    pattern_figure(refs, out["pattern"])
    for (quantity, first), number in THESIS_FIGURES.items():
        name = "fig_" + number.replace(".", "_")
        out[name] = directory / f"{name}.png"
        joints_figure(refs, quantity, first, step, out[name])
    return out


# ----------------------------------------------------------------------------------------------------------------
# Closed-loop results: figs. 6.9–6.44 and the ZMP
# ----------------------------------------------------------------------------------------------------------------

#: Result figure → (thesis figures, y label) — one subplot per joint θ1 … θ12.
RESULT_FIGURES = {
    "tracking": ("6.9–6.20", "θ (rad)"),
    "error": ("6.21–6.32", "θ̃ = θ_d − θ (mrad)"),
    "torque": ("6.33–6.44", "τ (N·m)"),
}


def result_figure(
    result: Result, kind: str, limits: NDArray[np.float64] | None = None, path: str | Path | None = None
) -> Figure:
    """One panel per joint θ1 … θ12 over time (s): ``tracking`` θ_d and θ (rad, figs. 6.9–6.20), ``error``
    θ_d − θ (mrad, figs. 6.21–6.32) or ``torque`` τ (N·m, figs. 6.33–6.44, with the motor ``limits`` as dashed
    lines when given). ``result`` is a :class:`naodyn.sim.result.Result`; step switches are grey lines."""
    validation.choice("result figure", kind, RESULT_FIGURES)
    numbers, label = RESULT_FIGURES[kind]
    n = result.q.shape[1]
    motor = _hip_yaw_pitch_motor(result) if kind == "torque" and result.body is not None else {}
    fig = Figure(figsize=(13, 9), layout="constrained")
    axes = fig.subplots(4, 3, sharex=True).ravel()
    for j, ax in enumerate(axes[:n]):
        _switch_lines(ax, result)
        if kind == "tracking":
            ax.plot(result.t, result.q_ref[:, j], color="tab:blue", linewidth=1.6, label="θ_d")
            ax.plot(result.t, result.q[:, j], color="tab:pink", linewidth=0.9, label="θ")
        elif kind == "error":
            ax.plot(result.t, 1e3 * result.error[:, j], color="tab:red", linewidth=0.9)
        else:
            ax.plot(result.t, result.tau[:, j], color="tab:green", linewidth=0.9)
            if j in motor:
                ax.plot(result.t, motor[j], color="tab:purple", linewidth=0.9, label="motor τ_L + τ_R")
                ax.legend(fontsize=7)
            if limits is not None:
                for sign in (-1, 1):
                    ax.axhline(sign * limits[j], color="0.4", linestyle="--", linewidth=0.8)
        ax.set_title(f"θ{j + 1}", fontsize=9, loc="left")
        ax.tick_params(labelsize=8)
    for ax in axes[-3:]:
        ax.set_xlabel("t (s)")
    for ax in axes[::3]:
        ax.set_ylabel(label)
    if kind == "tracking":
        axes[0].legend(fontsize=8)
    fig.suptitle(f"{kind} — thesis figs. {numbers}; {result.model}, {result.controller}", fontsize=11)
    return _save(fig, path)


def _hip_yaw_pitch_motor(result: Result) -> dict[int, NDArray[np.float64]]:
    """The one hip yaw-pitch motor's torque τ_LHipYawPitch + τ_RHipYawPitch (N·m, docs/sources.md#S-3f) of a
    whole-body result, by the θ panel of each hip yaw-pitch joint, in that panel's sign (θ_j = s_j·q_NAOqi)."""
    motors = nao_h25.motor_torques(to_naoqi_array(result.tau, result.support))
    motor = motors[:, nao_h25.MOTORS.index("LHipYawPitch")]
    out: dict[int, NDArray[np.float64]] = {}
    for side in validation.SUPPORTS:
        rows = result.support == side
        jm = joint_map(side)
        for j, (name, sign) in enumerate(zip(jm.names, jm.signs)):
            if "HipYawPitch" in name:
                out.setdefault(j, np.empty(len(result.t)))[rows] = sign * motor[rows]
    return out


def zmp_figure(result: Result, path: str | Path | None = None) -> Figure:
    """The ZMP on the floor (x, y in m, world) with the sole rectangles it was checked against
    (docs/sources.md#S-1c), and its signed margin over time (mm, > 0 inside): the support sole of every phase for a
    chain run; every sole while in contact for a whole-body run (both soles in double support, where the margin is
    to their convex hull)."""
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    top, bottom = fig.subplots(1, 2, width_ratios=[1.3, 1])
    colors = {"right": "tab:blue", "left": "tab:orange"}
    bounds = np.r_[0, np.flatnonzero(np.diff(result.step)) + 1, len(result.t)]
    for i0, i1 in zip(bounds[:-1], bounds[1:]):
        side = str(result.support[i0])
        if result.body is None:
            ax, ay = result.support_ankle[i0, :2]
            x_lo, x_hi, y_lo, y_hi = nao_h25.sole_rectangle(side)
            xs = ax + np.array([x_lo, x_hi, x_hi, x_lo, x_lo])
            ys = ay + np.array([y_lo, y_lo, y_hi, y_hi, y_lo])
            top.plot(xs, ys, color=colors[side], linewidth=1)
        top.plot(result.zmp[i0:i1, 0], result.zmp[i0:i1, 1], color=colors[side], linewidth=1.2)
    if result.body is not None:
        for i, side in enumerate(validation.SUPPORTS):
            on = result.body.contact[:, i]
            for k in np.flatnonzero(on & ~np.r_[False, on[:-1]]):  # where each contact is made
                corners = contact.sole_corners(side, result.body.sole[k, i])
                top.fill(corners[:, 0], corners[:, 1], facecolor="none", edgecolor=colors[side], linewidth=1)
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.set_title("ZMP and support soles (blue: right, orange: left)", fontsize=10)
    _switch_lines(bottom, result)
    bottom.plot(result.t, 1e3 * result.zmp_margin, color="tab:purple", linewidth=1)
    bottom.axhline(0.0, color="k", linewidth=0.8)
    bottom.set_xlabel("t (s)")
    edge = "the sole edge" if result.body is None else "the support polygon"
    bottom.set_ylabel(f"ZMP margin to {edge} (mm)")
    return _save(fig, path)
