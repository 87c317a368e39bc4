"""naodyn.sim.simulate on the chains (naodyn.sim.chain, naodyn.sim.lockstep), naodyn.dynamics.contact and
naodyn.control: the closed loop of fig. 5.1 on the Table 6.1 walk.

Tolerances are stated per test; "first step" runs use the walk's first single-support phase only (0 ≤ t < 1 s).
"""

from __future__ import annotations

import re
from dataclasses import fields, replace
from functools import cache

import numpy as np
import pinocchio as pin
import pytest
from conftest import robot

from naodyn import errors, gait
from naodyn.control import joint_space as control
from naodyn.dynamics import contact
from naodyn.errors import InvalidChoice, OutOfRange, SimulationDiverged
from naodyn.gait import preview
from naodyn.models import dh
from naodyn.sim import Walk, chain, simulate, simulate_batch
from naodyn.sim.integrators import ImplicitPD


@cache
def refs(dt: float = 1e-3) -> gait.References:
    return gait.references(gait.TABLE_6_1, dt=dt)


@cache
def first_step(dt: float) -> gait.References:
    """The first support phase of the Table 6.1 walk (t < 1 s), sampled every dt."""
    full = refs(dt)
    rows = full.step == 0
    return replace(
        full,
        **{
            f.name: getattr(full, f.name)[rows]
            for f in fields(full)
            if isinstance(getattr(full, f.name), np.ndarray) and getattr(full, f.name).shape[:1] == rows.shape
        },
    )


@cache
def run(controller: str = "pid", dt: float = 1e-3, integrator: str = "auto", saturate: bool = False):
    return simulate(refs(dt), controller, integrator=integrator, saturate=saturate)


def test_computed_torque_on_the_exact_model_tracks_to_1e_6():
    """RK4 with quintic-Hermite half-step references: measured 2.7e-11 rad over the whole walk."""
    r = run("computed-torque")
    assert np.abs(r.error).max() <= 1e-6
    assert r.controller == "computed-torque (rk4)"


def test_thesis_pid_tracks_the_table_6_1_walk():
    """Thesis gains, implicit-pd at 1 ms: the error stays below 4 mrad (measured 3.5 mrad, 3.0 mrad extrapolated
    to dt -> 0; the thesis only says its errors are small, figs. 6.21-6.32, which the OCR does not quantify)."""
    r = run("pid")
    assert np.abs(r.error).max() < 4e-3
    assert np.isfinite(r.tau).all() and r.controller == "pid (implicit-pd)"


def test_implicit_pd_converges_first_order_in_dt():
    """Halving dt from 1 ms changes the first-step PID response by < 0.5 mrad (measured 0.37), and the next halving
    by about half of that (first order: ratio 2 +- 0.5)."""
    runs = {dt: simulate(first_step(dt), "pid") for dt in (1e-3, 5e-4, 2.5e-4)}
    on_grid = {dt: r.q[:: int(round(1e-3 / dt))] for dt, r in runs.items()}
    n = min(len(x) for x in on_grid.values())
    d1 = np.abs(on_grid[1e-3][:n] - on_grid[5e-4][:n]).max()
    d2 = np.abs(on_grid[5e-4][:n] - on_grid[2.5e-4][:n]).max()
    assert d1 < 5e-4
    assert 1.5 < d1 / d2 < 2.5


def test_implicit_pd_agrees_with_small_step_rk4_where_both_are_stable():
    """Gains / 100 (RK4 is stable at 0.1 ms; with the thesis gains it would need ~1 µs): implicit-pd at 1 ms and
    0.5 ms against RK4 at 0.1 ms over the first step — within 1 mrad, halving with dt (measured 0.68, 0.34 mrad)."""

    def soft(model: pin.Model) -> control.PID:
        return control.PID(
            kp=np.array(control.THESIS_KP) / 100,
            kv=np.array(control.THESIS_KV) / 100,
            ki=np.array(control.THESIS_KI) / 100,
        )

    reference = simulate(first_step(1e-4), soft, integrator="rk4")
    gaps = []
    for dt in (1e-3, 5e-4):
        r = simulate(first_step(dt), soft)
        stride = int(round(dt / 1e-4))
        n = len(r)
        gaps.append(np.abs(r.q - reference.q[::stride][:n]).max())
    assert gaps[0] < 1e-3 and 1.6 < gaps[0] / gaps[1] < 2.4


def test_explicit_euler_with_the_thesis_gains_stops_with_a_clear_error():
    for integrator in ("explicit-euler", "semi-implicit"):
        match = r"diverged at t = 0\.00\d+ s: speed \|\|velocity \(rad/s\)\|\| = \S+ over all joints \(limit 1000\)"
        with pytest.raises(SimulationDiverged, match=match) as info:
            simulate(first_step(1e-3), "pid", integrator=integrator)
        e = info.value
        assert e.time < 0.01 and 1 <= e.joint <= 12 and e.norm > 1000 and abs(e.value) >= e.norm / 12**0.5


def test_a_divergence_names_the_speed_and_the_fastest_joint():
    """The check is on the speed ||v|| (2-norm): when no single joint passes the limit, the error still names the
    fastest joint and the speed, and a non-finite entry is named first."""
    v = np.array([0.1, -0.2, 0.3, -0.9, 0.5, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0])
    e = errors.diverged(1.5, "velocity (rad/s)", v, 1.0)
    assert (e.joint, e.value, round(e.norm, 12)) == (4, -0.9, round(float(np.linalg.norm(v)), 12))
    assert "speed ||velocity (rad/s)|| = 1.16619 over all joints (limit 1), the fastest joint 4 at -0.9" in str(e)
    v[7] = np.nan
    assert errors.diverged(1.5, "velocity (rad/s)", v, 1.0).joint == 8


def world_poses(r, k: int) -> dict[str, np.ndarray]:
    """World positions of the pelvis point and both ankles at sample k, and their velocities (FK of that row's chain
    placed at its support ankle; the chains' worlds are level for the computed-torque run, tilt ~1e-11)."""
    rob = robot("thesis-legs", str(r.support[k]))
    m, d = rob.model, rob.data
    pin.forwardKinematics(m, d, r.q[k], r.v[k])
    pin.updateFramePlacements(m, d)
    offset = r.support_ankle[k] - d.oMf[m.getFrameId("support_ankle")].translation
    out = {}
    for name in ("pelvis", "support_ankle", "free_ankle"):
        fid = m.getFrameId(name)
        out[name] = d.oMf[fid].translation + offset
        out[name + "_v"] = pin.getFrameVelocity(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear
    return out


def test_state_is_continuous_across_support_switches():
    """At each switch the new support ankle is where the free ankle landed, the new free ankle where the support
    ankle was, and the pelvis moves on: positions continue within dt*|v| + 1e-6 m, velocities within 2e-3 m/s."""
    r = run("computed-torque")
    for k in refs().switches:
        before, after = world_poses(r, k - 1), world_poses(r, k)
        dt = r.dt
        pairs = (("pelvis", "pelvis"), ("free_ankle", "support_ankle"), ("support_ankle", "free_ankle"))
        for old, new in pairs:
            predicted = before[old] + dt * before[old + "_v"]
            assert np.abs(after[new] - predicted).max() < 1e-6, (k, old)
            assert np.abs(after[new + "_v"] - before[old + "_v"]).max() < 2e-3, (k, old)
        assert np.abs(after["support_ankle_v"]).max() < 1e-12  # the base does not move


def test_torques_with_the_exact_model_are_the_inverse_dynamics_of_the_references():
    """Computed torque: tau = rnea(q_ref, v_ref, a_ref) to 1e-6 N m; the peak |tau| of the first step match the
    docs/thesis.md#values-step-torques (T1 = 1 s, listing pattern) within 0.01 N m."""
    r = run("computed-torque")
    for k in range(0, len(r) - 1, 97):
        rob = robot("thesis-legs", str(r.support[k]))
        tau = pin.rnea(rob.model, rob.data, r.q_ref[k], r.v_ref[k], refs().a_ref[k])
        np.testing.assert_allclose(r.tau[k], tau, atol=1e-6)
    checked = [2.239, 0.702, 0.926, 0.219, 2.017, 0.161, 0.185, 0.280, 0.267, 0.133, 0.057, 0.007]
    np.testing.assert_allclose(np.abs(r.tau[r.step == 0]).max(axis=0), checked, atol=0.01)


def test_static_ground_reaction_is_the_weight_at_the_com():
    """Standing still (v = a = 0): ground force = total weight to 1e-12 relative, ZMP = CoM ground projection to
    1e-12 m — for the thesis chain (no foot mass) and the real-robot chain (foot mass on the base)."""
    rng = np.random.default_rng(0)
    for name in ("thesis-legs", "nao-h25-legs"):
        for side in ("right", "left"):
            m = robot(name, side).model
            d = m.createData()
            for _ in range(10):
                q = rng.uniform(-0.4, 0.4, 12)
                ankle = np.array([0.0, -0.05 if side == "right" else 0.05, 0.0])
                force, moment = chain.support_wrench(chain.floating_twin(m), q, np.zeros(12), np.zeros(12), ankle)
                total = sum(i.mass for i in m.inertias)
                np.testing.assert_allclose(force[0], [0, 0, total * 9.81], rtol=0, atol=1e-12 * total * 9.81)
                pin.centerOfMass(m, d, q)
                com = (pin.computeTotalMass(m) * d.com[0] + m.inertias[0].mass * m.inertias[0].lever) / total
                zmp = contact.zero_moment_point(force[0], moment[0], ankle, 0.04519)
                np.testing.assert_allclose(zmp[:2], com[:2], atol=1e-12)
                assert zmp[2] == pytest.approx(-0.04519)


def test_support_wrench_is_the_force_the_base_transmits_to_link_1_minus_the_foot_weight():
    """The free-flyer twin's base torques equal the fixed-base RNEA's data.f[1] (moved to the world by liMi[1]) minus
    the foot's weight at its CoM, to 1e-12 relative: both models and sides, a perturbed plant, a tilted gravity,
    random states — and the same on two threads as on one."""
    rng = np.random.default_rng(3)
    tilt = pin.rpy.rpyToMatrix(0.01, -0.02, 0.3)
    for name in ("thesis-legs", "nao-h25-legs"):
        for side in ("right", "left"):
            m = chain.perturb(robot(name, side).model, 1.1, (0.01, -0.005, 0.002))
            m.gravity = pin.Motion(tilt.T @ np.array([0.0, 0.0, -9.81]), np.zeros(3))
            d = m.createData()
            q, v, a = rng.normal(size=(3, 40, 12))
            ankle = np.array([0.0, -0.05 if side == "right" else 0.05, 0.0])
            twin = chain.floating_twin(m)
            force, moment = chain.support_wrench(twin, q, v, a, ankle)
            foot = m.inertias[0]
            weight = foot.mass * m.gravity.linear
            for k in range(len(q)):
                pin.rnea(m, d, q[k], v[k], a[k])
                f1 = d.liMi[1].act(d.f[1]).vector
                expected_force = f1[:3] - weight
                expected_moment = f1[3:] - np.cross(foot.lever, weight) - np.cross(ankle, expected_force)
                scale = np.abs(f1).max()
                np.testing.assert_allclose(force[k], expected_force, rtol=0, atol=1e-12 * scale)
                np.testing.assert_allclose(moment[k], expected_moment, rtol=0, atol=1e-12 * scale)
            assert all((x == y).all() for x, y in zip(chain.support_wrench(twin, q, v, a, ankle, 2), (force, moment)))


def test_sole_margin():
    assert contact.sole_margin("right", np.array(0.0), np.array(0.0)) == pytest.approx(0.038)  # inner edge 38 mm
    assert contact.sole_margin("left", np.array(0.1), np.array(0.0)) == pytest.approx(0.01)  # 10 mm from the toe
    assert contact.sole_margin("right", np.array(0.13), np.array(0.0)) == pytest.approx(-0.02)  # 20 mm past the toe
    assert contact.sole_margin("left", np.array(-0.047), np.array(0.05)) == pytest.approx(0.0)


def test_the_thesis_walk_is_not_balanced_on_the_fixed_foot():
    """The answer to the thesis' open question (ch. 8) for the fixed-foot model: the ZMP leaves the sole."""
    r = run("computed-torque")
    assert np.nanmin(r.zmp_margin) < -0.02
    assert np.isfinite(r.zmp_margin).all()


def test_saturation_keeps_torques_within_the_effort_limits():
    r = run("pid", saturate=True)
    for side in ("right", "left"):
        rows = r.support == side
        assert (np.abs(r.tau[rows]) <= robot("thesis-legs", side).model.upperEffortLimit + 1e-12).all()


def test_result_round_trip(tmp_path):
    r = run("pid")
    path = r.save(tmp_path / "walk")
    back = type(r).load(path)
    for f in fields(r):
        a, b = getattr(r, f.name), getattr(back, f.name)
        assert np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b, f.name


def test_bad_input():
    with pytest.raises(InvalidChoice, match="controller"):
        simulate(first_step(1e-3), "lqr")
    with pytest.raises(InvalidChoice, match="integrator"):
        simulate(first_step(1e-3), "pid", integrator="leapfrog")
    with pytest.raises(InvalidChoice, match="model"):
        simulate(first_step(1e-3), "pid", model="nao-h24")
    with pytest.raises(InvalidChoice, match=re.escape("unknown coupled 'yes'; valid choices: True, False")):
        simulate(first_step(1e-3), "pid", coupled="yes")  # type: ignore[arg-type]
    with pytest.raises(OutOfRange, match=r"dt = 0.002 is out of range; valid: the references' sampling step, 0.001 s"):
        simulate(first_step(1e-3), "pid", dt=2e-3)
    with pytest.raises(OutOfRange, match="Kp"):
        control.PID(kp=-np.ones(12))
    assert dh.N_JOINTS == 12


def first_phase_rows(r) -> np.ndarray:
    """The samples of a result's first support phase but its last (whose a and τ are copies of the previous row):
    the phase whose chain world is the reference frame itself, so the plant's gravity is the standard one."""
    rows = np.flatnonzero(r.step == r.step[0])
    return rows[:-1]


@pytest.mark.parametrize("saturate", [False, True])
def test_implicit_pd_applied_torque_satisfies_the_equations_of_motion(saturate: bool):
    """The recorded applied torque is the plant's inverse dynamics at the recorded state: τ_applied = M(q)a + n(q, v)
    (eq. 3.54) by pin.rnea on the plant without armature, every sample of the first support phase, single walk and
    batched walks (perturbed plants), saturated or not. A dropped −D·a leaves D·a ≈ 3·a N·m (thesis D ≈ 3
    N·m·s²/rad) in the residual.

    Tolerance: ABA solves (M + D)a = τ − n in O(n) Cholesky-like sweeps, so the residual of its a in M a + n − τ is a
    few ulps of the largest term summed, |τ| + |D·a| + |M a| + |n| (≤ ~1e3 N·m here); 1e-12 relative to that sum is
    ~5e3 ulps of headroom for 12 joints' accumulations and still 1e-9 of the D·a a dropped term leaves."""
    walks = [Walk(first_step(1e-3)), Walk(first_step(1e-3), gains=(1.3, 0.8, 1.0), mass_factor=1.1)]
    runs = [simulate(first_step(1e-3), "pid", saturate=saturate)]
    runs += list(simulate_batch(walks, "pid", saturate=saturate).results.values())
    for w, r in zip([walks[0], *walks], runs):
        m = chain.perturb(robot("thesis-legs", str(r.support[0])).model, w.mass_factor, w.com_offset)
        d = m.createData()
        for k in first_phase_rows(r)[::50]:
            expected = pin.rnea(m, d, r.q[k], r.v[k], r.a[k])
            damping = 1e-3 * np.array(control.THESIS_KV) * w.gains[1] + 1e-6 * np.array(control.THESIS_KP) * w.gains[0]
            scale = np.abs(r.tau[k]).sum() + np.abs(damping * r.a[k]).sum() + np.abs(expected).sum()
            assert np.abs(r.tau[k] - expected).max() <= 1e-12 * scale, k
            assert np.abs(damping * r.a[k]).max() > 1e-6 * scale  # the term a dropped −D·a would leave is visible
        if saturate:
            limit = m.upperEffortLimit
            assert (np.abs(r.tau) <= limit + 1e-12).all() and (np.abs(r.tau) >= limit - 1e-12).any()


def test_references_made_for_another_model_are_refused():
    """The preview walk's references of thesis-legs and nao-h25-legs differ by tens of mrad (their CoM offsets use
    their own masses), so a simulation refuses the other model's, single or batched, chain or whole body."""
    params = replace(gait.TABLE_6_1, steps=1)
    thesis = preview.references(params, 1e-3, "thesis-legs")
    real = preview.references(params, 1e-3, "nao-h25-legs")
    assert np.abs(thesis.q_ref - real.q_ref).max() > 0.03  # rad
    message = "the references' model (for a nao-h25-legs simulation) = 'thesis-legs' is out of range"
    with pytest.raises(OutOfRange, match=re.escape(message)):
        simulate(thesis, model="nao-h25-legs")
    with pytest.raises(OutOfRange, match=re.escape(message)):
        simulate_batch([Walk(real), Walk(thesis)], model="nao-h25-legs")
    with pytest.raises(OutOfRange, match=r"for a nao-h25 simulation\) = 'thesis-legs'.*'nao-h25-legs'"):
        simulate(thesis, model="nao-h25")
    with pytest.raises(OutOfRange, match=r"for a thesis-legs simulation\) = 'nao-h25-legs'"):
        simulate(real, model="thesis-legs")


def test_one_law_over_walks_is_each_walk_s_law_row_by_row():
    """control.stack: K walks' PIDs (and PD + gravity) as one law give, row by row, exactly each walk's own τ and
    error integral (the same element-wise operations); assign gives a row another controller's gains and restarts
    its integral (the support switch); mixed controllers are not stacked."""
    rng = np.random.default_rng(5)
    pids = [control.PID(kp=rng.uniform(1, 9, 12), kv=rng.uniform(1, 9, 12), ki=rng.uniform(1, 9, 12)) for _ in range(3)]
    law = control.stack(pids)
    assert isinstance(law, control.PID) and law.kp.shape == (3, 12)
    q, v, qd, vd, q_next = rng.normal(size=(5, 3, 12))
    for _ in range(2):
        law.advance(1e-3, q_next, (qd, vd, vd))
        for w, c in enumerate(pids):
            c.advance(1e-3, q_next[w], (qd[w], vd[w], vd[w]))
    tau = law.torque(0.0, q, v, (qd, vd, vd))
    for w, c in enumerate(pids):
        assert np.array_equal(tau[w], c.torque(0.0, q[w], v[w], (qd[w], vd[w], vd[w])))
    law.assign(1, control.PID())
    assert np.array_equal(law.kp[1], control.THESIS_KP) and not law.integral[1].any() and law.integral[0].any()
    models = [
        chain.perturb(robot("thesis-legs", side).model, f, (0.0, 0.0, 0.0))
        for side, f in (("right", 1.0), ("left", 1.2))
    ]
    pds = [control.PDGravity(m) for m in models]
    stacked = control.stack(pds)
    assert isinstance(stacked, control.PDGravity)
    tau = stacked.torque(0.0, q[:2], v[:2], (qd[:2], vd[:2], vd[:2]))
    for w, c in enumerate(pds):  # each row's G on its own walk's model
        assert np.array_equal(tau[w], c.torque(0.0, q[w], v[w], (qd[w], vd[w], vd[w])))
    assert control.stack([pids[0], pds[0]]) is None
    assert control.stack([pids[0], control.PID(integral_sign=-1.0)]) is None


def test_the_implicit_pd_step_over_walks_folds_each_walk_s_damping_into_its_model():
    """ImplicitPD on K models: D = dt·K_v + dt²·K_p per walk into that walk's armature; clip drops D on the clipped
    joints of that walk only and clips τ; τ − D·a and the semi-implicit update row by row."""
    models = [robot("thesis-legs", "right").model.copy() for _ in range(2)]
    step = ImplicitPD(models, 1e-3)
    soft = control.PID(kp=np.full(12, 100.0), kv=np.full(12, 10.0), ki=np.zeros(12))
    step.engage(control.PID(), row=0)
    step.engage(soft, row=1)
    thesis_d = 1e-3 * np.array(control.THESIS_KV, float) + 1e-6 * np.array(control.THESIS_KP, float)
    assert np.array_equal(models[0].armature, thesis_d) and np.array_equal(models[1].armature, np.full(12, 0.0101))
    limit = np.full((2, 12), 1.0)
    tau = np.zeros((2, 12))
    tau[1, 3] = 2.0
    step.clip(tau, limit)
    assert tau[1, 3] == 1.0 and models[1].armature[3] == 0.0 and models[1].armature[2] == 0.0101
    assert np.array_equal(models[0].armature, thesis_d)  # the other walk keeps its damping
    a = np.ones((2, 12))
    step.torque_into(tau, a, np.empty((2, 12)))
    assert tau[1, 3] == 1.0 and tau[1, 2] == -0.0101 and tau[0, 0] == -thesis_d[0]
    q, v = np.zeros((2, 12)), np.ones((2, 12))
    step.advance_into(q, v, a, np.empty((2, 12)))
    assert np.array_equal(v, np.full((2, 12), 1.001)) and np.array_equal(q, np.full((2, 12), 1e-3 * 1.001))
    step.release(1)
    assert not models[1].armature.any()
