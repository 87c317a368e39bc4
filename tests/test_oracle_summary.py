"""Every number of ``summary.json`` recomputed independently — from the run's saved arrays (``result.npz``) with
NumPy, from the dynamics with Pinocchio, and from the figures as docs/sources.md states them (tests/oracle_tools.py)
— never by calling the function that produced it.

Runs: Table 6.1's walk, one step, every 5 ms (``naodyn walk --steps 1 --dt 0.005``): on the thesis chain with the
thesis PID (and ``--compare``), and on the whole robot ``nao-h25``, cycloidal with the PID and preview with the QP.
The figures are not numbers: they are replaced by empty files so the runs take seconds (the folder's list of files
is still checked by the run).

Tolerances: the oracles compute the same quantities by other algorithms on the same float64 arrays, so they differ
by round-off only. Round-off of an O(n) rigid-body algorithm (RNEA, centroidal momentum) is a few ulp of the largest
generalized force in it, ≤ 1e-13 N·m here (measured 1e-14); each tolerance below says what it bounds.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from oracle_tools import (
    EFFORT_LIMITS,
    EFFORT_SOURCE,
    FOOT_HEIGHT,
    LEG_JOINTS,
    MU,
    SOLE_SOURCE,
    box_margin,
    corners,
    ground_zmp,
    hull_margin,
    level_placement,
    theta_names,
    to_naoqi,
)

import naodyn
from naodyn import sim
from naodyn.control import whole_body_tasks
from naodyn.models import params
from naodyn.sim.result import Result
from naodyn.studies import walk
from naodyn.viz import plots

ROOT = Path(__file__).resolve().parents[1]
#: The walks' step (s) and the samples of the cycloidal one: Table 6.1's one step (2 s) every 5 ms.
DT, SAMPLES = 0.005, 401
#: Relative round-off of a sum, mean or norm of n float64 terms: n·eps, n ≤ 2000 samples (the preview walk has more).
SUM_RTOL = 2000 * np.finfo(float).eps
#: Round-off bound of RNEA / centroidal-momentum results against the saved torques and wrenches (N·m, N): a few
#: ulp of the largest force in the recursion (≤ 50 N: the 33 N weight, the implicit damping D·a); measured 1e-14.
DYNAMICS_ATOL = 1e-11


def _no_figure(*args: object) -> None:
    Path(str(args[-1])).write_bytes(b"")


def _walk(tmp: Path, settings: walk.WalkSettings, compare: bool = False) -> tuple[dict, Result]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(plots, "result_figure", _no_figure)
        mp.setattr(plots, "zmp_figure", _no_figure)
        walk.run(settings, tmp, html=False, compare=compare)
    return json.loads((tmp / "summary.json").read_text()), Result.load(tmp / "result.npz")


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    """The thesis chain's one-step walk with --compare: (summary, result, references)."""
    settings = walk.WalkSettings(steps=1, dt=DT)
    summary, result = _walk(tmp_path_factory.mktemp("chain"), settings, compare=True)
    return summary, result, walk.references(settings)


@pytest.fixture(
    scope="module",
    params=[("pid", "cycloidal"), ("pid", "preview"), ("qp", "preview")],
    ids=["pid", "pid-preview", "qp"],
)
def body(request, tmp_path_factory):
    """The whole robot's one-step walk: both patterns with the PID, the preview pattern with the QP (on the
    cycloidal walk it finds no torques within the limits from 0.72 s, README): (summary, result, references)."""
    controller, pattern = request.param
    settings = walk.WalkSettings(model="nao-h25", controller=controller, steps=1, dt=DT, pattern=pattern)
    summary, result = _walk(tmp_path_factory.mktemp(f"body-{controller}"), settings)
    return summary, result, walk.references(settings)


def close(got: float, want: float, rtol: float = SUM_RTOL, atol: float = 0.0) -> bool:
    return abs(got - want) <= atol + rtol * abs(want)


# ----------------------------------------------------------------------------------------------------------------
# The figures themselves
# ----------------------------------------------------------------------------------------------------------------


def test_the_limits_and_the_sole_are_the_sources_figures():
    """tests/oracle_tools.py's effort limits and sole box are the sentences of docs/sources.md (S-1, S-1c)."""
    text = " ".join((ROOT / "docs" / "sources.md").read_text(encoding="utf-8").split())
    assert EFFORT_SOURCE in text and SOLE_SOURCE in text
    assert len(EFFORT_LIMITS) == 12 and set(EFFORT_LIMITS) == set(LEG_JOINTS)


# ----------------------------------------------------------------------------------------------------------------
# The chain walk
# ----------------------------------------------------------------------------------------------------------------


def _phases(result: Result) -> list[tuple[int, int]]:
    bounds = np.flatnonzero(np.diff(result.step)) + 1
    return list(zip(np.r_[0, bounds].tolist(), np.r_[bounds, len(result)].tolist()))


def _frame(model: pin.Model, q: np.ndarray, name: str) -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId(name)].homogeneous


def chain_worlds(result: Result) -> list[np.ndarray]:
    """The world placement (4 × 4) of each support phase's chain, from Pinocchio FK alone: the first chain's world is
    the walk's; at a switch the new chain's support ankle is where the old chain's free ankle landed — the state
    reached from the last saved row by the semi-implicit Euler step (v⁺ = v + dt·a, q⁺ = q + dt·v⁺) — and both ankle
    frames are the same body's."""
    worlds, world = [], np.eye(4)
    for k0, k1 in _phases(result):
        worlds.append(world)
        if k1 < len(result):
            v = result.v[k1 - 1] + result.dt * result.a[k1 - 1]
            q = result.q[k1 - 1] + result.dt * v
            old = naodyn.load(result.model, str(result.support[k0])).model
            new = naodyn.load(result.model, str(result.support[k1])).model
            landed = _frame(old, q, "free_ankle") @ np.linalg.inv(_frame(new, np.zeros(new.nq), "support_ankle"))
            world = world @ landed
    return worlds


def test_chain_counts_and_tracking_errors(chain):
    summary, result, _ = chain
    assert summary["samples"] == len(result.t) == SAMPLES
    assert close(summary["duration_s"], result.t[-1] - result.t[0])
    err = result.q_ref - result.q
    for j, row in enumerate(summary["joints"]):
        assert row["joint"] == f"theta{j + 1}"
        assert row["max_abs_error_rad"] == np.abs(err[:, j]).max()  # a max of the same floats: exact
        assert close(row["rms_error_rad"], np.sqrt(np.sum(err[:, j] ** 2) / len(err)))
    defect = np.abs(result.q[:, 5] + result.q[:, 6]).max()  # one motor: θ7 = −θ6 (erratum E-11)
    assert close(summary["hip_yaw_pitch_max_defect_rad"], defect)


def test_chain_torques_against_the_nao_limits(chain):
    """Peak |τ| per θ_j and its ratio to the limit of the motor that θ_j is in each row (the support side decides:
    θ1 is RAnkleRoll in right support, LAnkleRoll in left), from docs/sources.md's figures."""
    summary, result, _ = chain
    names = theta_names(result.support)
    limit = np.vectorize(EFFORT_LIMITS.get)(names)
    for j, row in enumerate(summary["joints"]):
        assert row["peak_abs_tau_Nm"] == np.abs(result.tau[:, j]).max()
        assert row["motor_limit_Nm"] == limit[:, j].max()
        assert close(row["peak_tau_to_limit"], (np.abs(result.tau[:, j]) / limit[:, j]).max())
    assert summary["joints"][0]["motor_limit_Nm"] == 3.348  # θ1, an ankle roll: ratio A (S-1)


def test_chain_torques_are_the_dynamics_of_the_recorded_motion(chain):
    """RNEA on the recorded (q, v, a), with each phase's gravity in its chain frame (:func:`chain_worlds`), gives the
    recorded τ: the torque the joints received is the one that made the motion (the implicit-PD step's τ − D·a,
    not the controller's τ, which differs by D·a, D = dt·K_v + dt²·K_p ≈ 3 N·m·s²/rad). And the motion is the
    integrator's: v[k+1] = v[k] + dt·a[k] to round-off of the sum (|v| < 1 rad/s: 2 ulp = 4e-16 rad/s).

    The last row is left out: its a and τ repeat the row before (the run ends there)."""
    _, result, _ = chain
    g = np.array([0.0, 0.0, -params.GRAVITY])
    for (k0, k1), world in zip(_phases(result), chain_worlds(result)):
        model = naodyn.load(result.model, str(result.support[k0])).model
        data = model.createData()
        model.gravity = pin.Motion(world[:3, :3].T @ g, np.zeros(3))
        for k in range(k0, min(k1, len(result) - 1)):
            tau = pin.rnea(model, data, result.q[k], result.v[k], result.a[k])
            np.testing.assert_allclose(result.tau[k], tau, rtol=0, atol=DYNAMICS_ATOL, err_msg=f"row {k}")
        v = result.v[k0:k1]
        np.testing.assert_allclose(v[1:], v[:-1] + result.dt * result.a[k0 : k1 - 1], rtol=0, atol=1e-15)


def chain_oracle(result: Result) -> dict[str, np.ndarray]:
    """The chain's ground reaction, ZMP and sole margin from the centroidal dynamics of the recorded motion: the
    ground holds the chain at its support foot, so its wrench is the rate of the centroidal momentum minus gravity —
    f = ḣ_lin − m·g, moment about the CoM c: ḣ_ang, about the support ankle p: ḣ_ang + (c − p) × f (Pinocchio's
    ``computeCentroidalMomentumTimeVariation``; the thesis chain has no mass on its support foot) — in each phase's
    chain frame, rotated to the world; the ZMP on the sole plane FootHeight below the ankle; the margin to the box."""
    n = len(result)
    out = {"wrench": np.empty((n, 6)), "zmp": np.empty((n, 3)), "margin": np.empty(n), "ankle": np.empty((n, 3))}
    g = np.array([0.0, 0.0, -params.GRAVITY])
    for (k0, k1), world in zip(_phases(result), chain_worlds(result)):
        side = str(result.support[k0])
        model = naodyn.load(result.model, side).model
        assert model.inertias[0].mass == 0.0  # the thesis chain: nothing rests on the support foot itself
        data = model.createData()
        gc = world[:3, :3].T @ g
        model.gravity = pin.Motion(gc, np.zeros(3))
        ankle = _frame(model, np.zeros(model.nq), "support_ankle")[:3, 3]
        f, m = np.empty((k1 - k0, 3)), np.empty((k1 - k0, 3))
        for i, k in enumerate(range(k0, k1)):
            pin.computeCentroidalMomentumTimeVariation(model, data, result.q[k], result.v[k], result.a[k])
            f[i] = data.dhg.linear - data.mass[0] * gc
            m[i] = data.dhg.angular + np.cross(data.com[0] - ankle, f[i])
        rot, pos = world[:3, :3], world[:3, 3]
        zmp = ground_zmp(f, m, ankle, FOOT_HEIGHT)
        out["wrench"][k0:k1] = np.c_[f @ rot.T, m @ rot.T]
        out["zmp"][k0:k1] = zmp @ rot.T + pos
        out["margin"][k0:k1] = box_margin(side, zmp[:, 0] - ankle[0], zmp[:, 1] - ankle[1])
        out["ankle"][k0:k1] = rot @ ankle + pos
    return out


def test_chain_wrench_zmp_and_margin_from_the_centroidal_dynamics(chain):
    """The saved support wrench, ZMP and sole margin are the centroidal oracle's (:func:`chain_oracle`), and so are
    the summary's ZMP numbers. Tolerances: wrench to :data:`DYNAMICS_ATOL`; the ZMP is moment / f_z (f_z ≈ 33 N
    here, ≥ 20 N), so its round-off is DYNAMICS_ATOL·(1 + h + |r|)/f_z < 1e-12 m; 1e-10 m."""
    summary, result, _ = chain
    oracle = chain_oracle(result)
    assert (oracle["wrench"][:, 2] > 20.0).all()  # the chain always stands on its support foot
    np.testing.assert_allclose(result.support_ankle, oracle["ankle"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(result.wrench, oracle["wrench"], rtol=0, atol=DYNAMICS_ATOL)
    np.testing.assert_allclose(result.zmp, oracle["zmp"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(result.zmp_margin, oracle["margin"], rtol=0, atol=1e-10)
    margin = oracle["margin"]
    zmp = summary["zmp"]
    assert close(zmp["min_margin_mm"], 1e3 * margin.min(), atol=1e-7)
    assert close(zmp["mean_margin_mm"], 1e3 * margin.mean(), atol=1e-7)
    assert zmp["fraction_inside_sole"] == (margin > 0).mean()
    assert zmp["samples_without_contact_force"] == int((oracle["wrench"][:, 2] <= 0).sum()) == 0
    assert zmp["min_margin_mm"] < 0 < zmp["fraction_inside_sole"] < 1  # both sides of the sole edge are reached


def _double_support(refs) -> np.ndarray:
    """Rows where the reference free foot is on the ground and at rest (both soles carry the robot)."""
    return (np.asarray(refs.foot)[:, 2] <= 1e-12) & (np.abs(np.asarray(refs.foot_velocity)).max(axis=1) <= 1e-12)


def chain_balance(result: Result, refs) -> dict:
    """The ``balance`` row of a chain walk from its arrays: the ZMP's margin to the references' support polygon (the
    support sole around the reference support ankle, both soles' hull in double support), peak τ/limit, the largest
    tracking error, and the contact's admissibility (f_z > 0, ZMP inside, ‖f_t‖ ≤ μ f_z) and first failure."""
    double = _double_support(refs)
    margin = np.empty(len(result))
    for k in range(len(result)):
        side = str(refs.support[k])
        rel = result.zmp[k, :2] - np.asarray(refs.support_ankle)[k, :2]
        if double[k]:
            other = "left" if side == "right" else "right"
            soles = (
                corners(side, level_placement(refs.support_ankle[k])),
                corners(other, level_placement(refs.foot[k])),
            )
            margin[k] = hull_margin(result.zmp[k], np.vstack(soles))
        else:
            margin[k] = box_margin(side, rel[0], rel[1])
    f = result.wrench[:, :3]
    bad = (f[:, 2] <= 0) | ~(margin >= 0) | ~(np.hypot(f[:, 0], f[:, 1]) <= MU * f[:, 2])
    limit = np.vectorize(EFFORT_LIMITS.get)(theta_names(result.support))
    return {
        "margin": margin,
        "zmp_min_margin_mm": 1e3 * margin.min(),
        "zmp_mean_margin_mm": 1e3 * margin.mean(),
        "peak_tau_to_limit": (np.abs(result.tau) / limit).max(),
        "max_tracking_error_rad": np.abs(result.q_ref - result.q).max(),
        "admissible": not bad.any(),
        "first_failure_time": float(result.t[np.argmax(bad)]) if bad.any() else None,
        "double": double,
    }


def _same_balance(row: dict, oracle: dict) -> None:
    """A ``balance`` row (summary or comparison) against :func:`chain_balance` / :func:`body_balance`."""
    for key in ("zmp_min_margin_mm", "zmp_mean_margin_mm"):  # margins to 1e-10 m (the ZMP's round-off), in mm
        assert close(row[key], oracle[key], atol=1e-7), key
    for key in ("peak_tau_to_limit", "max_tracking_error_rad"):
        assert close(row[key], oracle[key]), key
    assert row["admissible"] is oracle["admissible"]
    if oracle["first_failure_time"] is None:
        assert row["first_failure"] is None
    else:
        assert re.match(rf"t = {oracle['first_failure_time']:.3f} s ", row["first_failure"]), row["first_failure"]


def test_chain_balance_row(chain):
    summary, result, refs = chain
    oracle = chain_balance(result, refs)
    assert oracle["double"].sum() >= 1  # the switch instant: the two-sole hull is used
    _same_balance(summary["balance"], oracle)
    assert summary["balance"]["model"] == "thesis-legs" and not summary["balance"]["admissible"]


@pytest.mark.parametrize(
    "gait, pattern, model",
    [
        (g, p, m)
        for g, p in (("table6.1", "preview"), ("table7.1", "cycloidal"))
        for m in ("thesis-legs", "nao-h25-legs")
    ]
    + [("table6.1", "cycloidal", "nao-h25-legs")],
)
def test_compare_chain_rows_are_their_walks(chain, gait, pattern, model):
    """Every chain row of ``--compare`` is the balance row recomputed (:func:`chain_balance`) from that walk's arrays:
    the gait, pattern and model the row names, the thesis PID, the comparison's dt and steps."""
    summary, _, _ = chain
    (row,) = [r for r in summary["comparison"] if (r["gait"], r["pattern"], r["model"]) == (gait, pattern, model)]
    settings = walk.WalkSettings(gait=gait, model=model, pattern=pattern, steps=1, dt=DT)
    refs = walk.references(settings)
    _same_balance(row, chain_balance(sim.simulate(refs, "pid", model=model), refs))


def test_wall_time_and_real_time_factor(chain, body):
    """The real-time factor is the simulated duration over the wall time, which is positive."""
    for summary in (chain[0], body[0]):
        assert summary["wall_time_s"] > 0
        assert close(summary["real_time_factor"], summary["duration_s"] / summary["wall_time_s"])


def test_compare_rows_are_the_walks_they_name(chain, body):
    """``--compare``'s rows for Table 6.1's cycloidal walk on the thesis chain, and for both patterns on the whole
    robot, are the balance rows recomputed from those walks' own arrays (the same gait, dt and steps as the
    comparison's)."""
    summary, result, refs = chain
    rows = {(r["gait"], r["pattern"], r["model"]): r for r in summary["comparison"]}
    assert len(rows) == 9 and set(m for *_, m in rows) == {"thesis-legs", "nao-h25-legs", "nao-h25"}
    _same_balance(rows["table6.1", "cycloidal", "thesis-legs"], chain_balance(result, refs))
    body_summary, body_result, _ = body
    settings = body_summary["settings"]
    if settings["controller"] == "pid":  # the comparison tracks with the PID
        _same_balance(rows["table6.1", settings["pattern"], "nao-h25"], body_balance(body_result))


# ----------------------------------------------------------------------------------------------------------------
# The whole robot
# ----------------------------------------------------------------------------------------------------------------


def _body_model() -> pin.Model:
    return naodyn.load("nao-h25", coupled=False).model


def _leg_columns(model: pin.Model) -> tuple[list[int], list[int]]:
    """The q and v indices of the 12 leg joints (NAOqi order) of the free-flyer model."""
    joints = [model.joints[model.getJointId(n)] for n in LEG_JOINTS]
    return [j.idx_q for j in joints], [j.idx_v for j in joints]


def motor_torques(result: Result) -> tuple[np.ndarray, list[str]]:
    """(N, 11) motor torques (N·m) and their names: the leg torques in NAOqi order, LHipYawPitch and RHipYawPitch
    summed into their one motor (docs/sources.md#S-3f), named LHipYawPitch."""
    tau = to_naoqi(result.tau, result.support)
    i, j = LEG_JOINTS.index("LHipYawPitch"), LEG_JOINTS.index("RHipYawPitch")
    keep = [c for c in range(12) if c != j]
    motors = tau[:, keep]
    motors[:, keep.index(i)] = tau[:, i] + tau[:, j]
    return motors, [LEG_JOINTS[c] for c in keep]


def test_body_torques_are_the_contact_dynamics_of_the_recorded_motion(body):
    """The whole robot's equation of motion on the recorded state: RNEA(q, v, a) = Sᵀτ + Σ J_soleᵀ f_sole + e·λ_c,
    with a = (v[k+1] − v[k])/dt (the semi-implicit Euler step the loop takes: exact to round-off, eps·|v|/dt ≈
    2e-13 rad/s² per unit velocity), the recorded sole wrenches (LOCAL frame of each sole in contact, Pinocchio's
    LOCAL Jacobians), the coupling torque λ_c on the hip yaw-pitch pair (+ on L, − on R) and the torso's six rows
    unactuated. The recorded τ is the torque that made the motion: the PID's τ − D·a (implicit PD) or the QP's.
    Tolerance: the acceleration round-off times the largest inertia row (≈ 5 kg) and the velocity (< 2), 2e-12, plus
    DYNAMICS_ATOL."""
    _, result, _ = body
    b = result.body
    model = _body_model()
    data = model.createData()
    _, legs_v = _leg_columns(model)
    soles = [model.getFrameId(name) for name in ("r_sole", "l_sole")]  # the order of the saved soles: right, left
    coupling = np.zeros(model.nv)
    coupling[legs_v[LEG_JOINTS.index("LHipYawPitch")]] = 1.0
    coupling[legs_v[LEG_JOINTS.index("RHipYawPitch")]] = -1.0
    tau_legs = to_naoqi(result.tau, result.support)
    worst_base, worst_legs = 0.0, 0.0
    for k in range(len(result) - 1):
        a = (b.v[k + 1] - b.v[k]) / result.dt
        generalized = pin.rnea(model, data, b.q[k], b.v[k], a) - b.coupling_torque[k] * coupling
        pin.computeJointJacobians(model, data, b.q[k])
        pin.updateFramePlacements(model, data)
        for i, frame in enumerate(soles):
            if b.contact[k, i]:
                jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL)
                generalized -= jac.T @ b.sole_wrench[k, i]
        worst_base = max(worst_base, float(np.abs(generalized[:6]).max()))
        worst_legs = max(worst_legs, float(np.abs(generalized[legs_v] - tau_legs[k]).max()))
    assert worst_base <= DYNAMICS_ATOL + 2e-12, worst_base
    assert worst_legs <= DYNAMICS_ATOL + 2e-12, worst_legs


def test_body_tracking_errors_and_hip_yaw_pitch(body):
    summary, result, refs = body
    b = result.body
    err = to_naoqi(result.q_ref - result.q, result.support, signed=False)  # |error| and RMS do not see the sign
    assert summary["samples"] == len(result.t) == len(refs.t)
    assert close(summary["duration_s"], result.t[-1] - result.t[0])
    for row, name, e in zip(summary["joints"], LEG_JOINTS, err.T):
        assert row["joint"] == name
        assert row["max_abs_error_rad"] == np.abs(e).max()
        assert close(row["rms_error_rad"], np.sqrt(np.sum(e**2) / len(e)))
    legs_q, _ = _leg_columns(_body_model())
    hyp = b.q[:, legs_q[LEG_JOINTS.index("LHipYawPitch")]] - b.q[:, legs_q[LEG_JOINTS.index("RHipYawPitch")]]
    assert close(summary["hip_yaw_pitch_max_defect_rad"], np.abs(hyp).max())
    assert summary["hip_yaw_pitch_max_defect_rad"] < 1e-12  # the coupling holds to round-off (deadbeat, one motor)


def test_body_motor_torques_against_the_nao_limits(body):
    summary, result, _ = body
    motors, names = motor_torques(result)
    assert [m["motor"] for m in summary["motors"]] == names
    for row, name, tau in zip(summary["motors"], names, motors.T):
        assert close(row["peak_abs_tau_Nm"], np.abs(tau).max())  # the hip yaw-pitch motor: a sum of two torques
        assert row["motor_limit_Nm"] == EFFORT_LIMITS[name]
        assert close(row["peak_tau_to_limit"], np.abs(tau).max() / EFFORT_LIMITS[name])
    if summary["settings"]["controller"] == "qp":
        # the QP keeps every motor within its limit: to ProxQP's absolute tolerance (eps_abs = 1e-9 N·m, over a
        # 3 N·m limit: 3e-10 relative)
        assert max(m["peak_tau_to_limit"] for m in summary["motors"]) <= 1.0 + 1e-9


def test_body_task_errors(body):
    """The swing sole's distance from the planned free foot (FootHeight below the reference free ankle) while it is
    off the ground; the CoM's distance from the reference CoM of the QP's task references (the input)."""
    summary, result, refs = body
    b = result.body
    rows = np.arange(len(result))
    free = np.where(result.support == "right", 1, 0)
    swing = ~b.contact[rows, free]
    planned = result.foot_ref - [0.0, 0.0, FOOT_HEIGHT]
    distance = np.linalg.norm(b.sole[rows, free, :3, 3] - planned, axis=1)[swing]
    assert swing.sum() > len(result) // 4  # most of the step is in the air
    assert close(summary["tasks"]["swing_foot_max_error_mm"], 1e3 * distance.max())
    model = _body_model()
    data = model.createData()
    com = np.array([pin.centerOfMass(model, data, q) for q in b.q])
    error = np.linalg.norm(com - whole_body_tasks.task_references(refs).com[:, 0], axis=1)
    assert close(summary["tasks"]["com_max_error_mm"], 1e3 * error.max(), rtol=1e-12)
    assert close(summary["tasks"]["com_rms_error_mm"], 1e3 * np.sqrt(np.mean(error**2)), rtol=1e-12)


def body_contacts(result: Result) -> dict:
    """The whole robot's ZMP, support-polygon margin and admissibility from the saved sole wrenches and placements:
    each sole's wrench to world axes and moments about the origin (f_w = R f, n_w = R n + p × f_w), their sum, its
    ZMP on the ground plane (the mean height of the soles in contact), the margin to the hull of the contact soles'
    boxes; admissible where single support's sole wrench (f_z > 0, CoP (−n_y/f_z, n_x/f_z) inside its box, ‖f_t‖ ≤
    μ f_z) or double support's total reaction (Σf_z > 0, ZMP inside the hull, ‖Σf_t‖ ≤ μ Σf_z) passes."""
    b = result.body
    rot, pos = b.sole[..., :3, :3], b.sole[..., :3, 3]
    f = np.einsum("nkij,nkj->nki", rot, b.sole_wrench[..., :3])
    n = np.einsum("nkij,nkj->nki", rot, b.sole_wrench[..., 3:]) + np.cross(pos, f)
    total_f, total_n = f.sum(axis=1), n.sum(axis=1)
    ground = (pos[..., 2] * b.contact).sum(axis=1) / b.contact.sum(axis=1)
    zmp = np.c_[(ground * total_f[:, 0] - total_n[:, 1]) / total_f[:, 2], (total_n[:, 0] + ground * total_f[:, 1])]
    zmp[:, 1] /= total_f[:, 2]
    sides = ("right", "left")
    margin = np.array(
        [
            hull_margin(zmp[k], np.vstack([corners(s, b.sole[k, i]) for i, s in enumerate(sides) if b.contact[k, i]]))
            for k in range(len(result))
        ]
    )
    failure = None
    ok = np.ones(len(result), dtype=bool)
    for k in range(len(result)):
        double = b.contact[k].all()
        if double:
            fz, ft, where, foot = total_f[k, 2], np.hypot(*total_f[k, :2]), margin[k], "both"
        else:
            i = int(np.flatnonzero(b.contact[k])[0])
            w = b.sole_wrench[k, i]
            fz, ft, foot = w[2], np.hypot(w[0], w[1]), sides[i]
            where = box_margin(sides[i], -w[4] / w[2], w[3] / w[2]) if w[2] > 0 else np.nan
        checks = {
            "normal force": (fz <= 0, fz, -fz),
            "centre of pressure": (fz > 0 and not where >= 0, where, -where),
            "friction": (fz > 0 and not ft <= MU * fz, ft / fz, ft - MU * fz),
        }
        bad = [(c, v, x) for c, (fail, v, x) in checks.items() if fail]
        ok[k] = not bad
        if bad and failure is None:
            condition, value, excess = bad[0]
            failure = {"time": result.t[k], "sample": k, "step": int(result.step[k]), "foot": foot}
            failure.update(condition=condition, value=value, excess=excess)
    return {"zmp": zmp, "margin": margin, "admissible": ok, "failure": failure}


def body_balance(result: Result) -> dict:
    contacts = body_contacts(result)
    motors, names = motor_torques(result)
    limits = np.array([EFFORT_LIMITS[n] for n in names])
    failure = contacts["failure"]
    return {
        "zmp_min_margin_mm": 1e3 * contacts["margin"].min(),
        "zmp_mean_margin_mm": 1e3 * contacts["margin"].mean(),
        "peak_tau_to_limit": (np.abs(motors) / limits).max(),
        "max_tracking_error_rad": np.abs(result.q_ref - result.q).max(),
        "admissible": bool(contacts["admissible"].all()),
        "first_failure_time": None if failure is None else float(failure["time"]),
    }


def test_body_zmp_admissibility_and_balance(body):
    """ZMP to 1e-10 m (moment / Σf_z with Σf_z ≈ 52 N: round-off ≪ 1e-12 m), margins likewise; the counts exact."""
    summary, result, _ = body
    oracle = body_contacts(result)
    np.testing.assert_allclose(result.zmp[:, :2], oracle["zmp"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(result.zmp_margin, oracle["margin"], rtol=0, atol=1e-10)
    margin = oracle["margin"]
    assert close(summary["zmp"]["min_margin_mm"], 1e3 * margin.min(), atol=1e-7)
    assert close(summary["zmp"]["mean_margin_mm"], 1e3 * margin.mean(), atol=1e-7)
    assert summary["zmp"]["fraction_inside_support"] == (margin > 0).mean()
    assert summary["contact_admissible_fraction"] == oracle["admissible"].mean()
    failure, first = oracle["failure"], summary["first_inadmissible"]
    if failure is None:
        assert first is None
    else:
        for key in ("time", "sample", "step", "foot", "condition"):
            assert first[key] == failure[key], key
        for key in ("value", "excess"):  # a CoP or force ratio: moment / force round-off, 1e-12 relative at most
            assert close(first[key], failure[key], rtol=1e-9), key
    _same_balance(summary["balance"], body_balance(result))
