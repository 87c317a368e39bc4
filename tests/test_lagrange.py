"""naodyn.dynamics.symbolic.lagrange: the thesis' Euler–Lagrange model, derived symbolically, against Pinocchio.

Relative errors are max |symbolic − Pinocchio| over the states, divided by the largest |Pinocchio value| of that
quantity over all joints and states (infinity norms over the batch; naodyn.dynamics.symbolic.crosscheck).
"""

from __future__ import annotations

from math import cos, sin

import example_robot_data
import numpy as np
import pinocchio as pin
import pytest
from conftest import robot

from naodyn import dynamics
from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import crosscheck, serial_chain, thesis
from naodyn.errors import InvalidShape, NaodynError, NonFiniteValue
from naodyn.models import dh


@pytest.fixture(scope="module")
def corrected():
    return {side: lagrange_cache.load(thesis.thesis_chain(side)) for side in ("right", "left")}


@pytest.mark.parametrize("support", ["right", "left"])
def test_corrected_model_equals_pinocchio(support, corrected):
    """tau, M, C, G at 200 seeded random states per support side, relative error <= 1e-9."""
    states = crosscheck.random_states(200, 12, seed=3)
    errors = crosscheck.compare(corrected[support], robot("thesis-legs", support), states)
    for quantity, e in errors.items():
        assert e.worst_relative <= 1e-9, quantity


def test_thesis_chain_from_params_equals_the_urdf_chain(corrected):
    """Two routes to the same model: params + dh (thesis_chain) and the URDF's joints and inertias (pinocchio_chain)."""
    from_urdf = lagrange_cache.load(
        serial_chain.pinocchio_chain(robot("thesis-legs", "right").model, "thesis-legs-urdf")
    )
    rng = np.random.default_rng(5)
    for _ in range(50):
        q, v, a = rng.uniform(-3, 3, 12), rng.uniform(-2, 2, 12), rng.uniform(-10, 10, 12)
        ours = corrected["right"].tau(q, v, a)
        np.testing.assert_allclose(from_urdf.tau(q, v, a), ours, rtol=0, atol=1e-12 * np.abs(ours).max())


def erratum_errors(switch: str) -> dict[str, crosscheck.Errors]:
    _, variant = thesis.ERRATA[switch]
    model = lagrange_cache.load(thesis.thesis_chain("right", variant))
    return crosscheck.compare(model, robot("thesis-legs", "right"), crosscheck.random_states(50, 12, seed=11))


def joints(values: list[float], threshold: float) -> set[int]:
    """Joint numbers (1-based) whose error exceeds ``threshold``."""
    return {i + 1 for i, x in enumerate(values) if x > threshold}


ALL = set(range(1, 13))


def test_omega5_pairing_changes_only_what_moves_m4():
    """E-5: m4 (frame 9) paired with omega5. omega5 involves joints 1-5 only and omega9 joints 1-9, so the error is in
    joints 1-9 and nowhere in 10-12; V is untouched, so G is exact."""
    e = erratum_errors("omega5_for_m4")
    assert joints(e["tau"].relative, 1e-4) == set(range(1, 10))
    assert joints(e["tau"].relative, 1e-12) <= set(range(1, 10))
    assert joints(e["M"].relative, 1e-12) == set(range(1, 10))
    assert e["G"].worst_relative < 1e-12


def test_torso_com_from_pelvis_changes_only_the_support_leg():
    """E-6: the torso (m3, frame 6) CoM moved by r67 along z6. Joints 7-12 carry only m4-m6: exact there."""
    e = erratum_errors("torso_com_from_pelvis")
    assert joints(e["tau"].relative, 1e-12) == set(range(1, 7))
    assert joints(e["G"].relative, 1e-3) == set(range(1, 6))  # the shift is along the axis of joint 6: G6 unchanged
    assert e["G"].relative[5] < 1e-12


def test_height_along_z0_changes_only_gravity():
    """E-7: V measured along z0 (= x_M, forward). K is untouched: M and C are exact, G is wrong at every joint."""
    e = erratum_errors("height_along_z0")
    assert e["M"].worst_relative < 1e-12 and e["C"].worst_relative < 1e-12
    assert joints(e["G"].relative, 1e-3) == ALL


def test_swapped_free_leg_lengths_leave_the_ankle_statics():
    """E-3: d10 (in T_10^9) and d11 (in T_11^10) swapped move the free knee and ankle. The gravity lever arms of
    joints 11 and 12 start at o11 and o12 themselves, so G11 and G12 are exact; every other G is wrong."""
    e = erratum_errors("table_3_5_d10_d11")
    assert joints(e["G"].relative, 1e-12) == joints(e["G"].relative, 1e-4) == set(range(1, 11))
    assert joints(e["tau"].relative, 1e-3) >= set(range(1, 10))


def test_printed_eq_3_1_sign_moves_the_free_leg():
    """E-2: +r sin(alpha) in eq. 3.1 shifts joint 7 (the only joint with r != 0), and the whole free leg with it,
    rigidly. Gravity moments about joints 7-12 are unchanged (exact G there); the support leg's G and every
    torque in motion change."""
    e = erratum_errors("eq_3_1_sign")
    assert joints(e["G"].relative, 1e-12) == joints(e["G"].relative, 1e-1) == set(range(1, 7))
    assert joints(e["tau"].relative, 1e-3) == ALL


def test_as_printed_turns_every_switch_on():
    assert thesis.AS_PRINTED.label == "as_printed" and thesis.AS_CORRECTED.label == "as_corrected"
    assert all(getattr(thesis.AS_PRINTED, switch) for switch in thesis.ERRATA)
    printed = lagrange_cache.load(thesis.thesis_chain("right", thesis.AS_PRINTED))
    e = crosscheck.compare(printed, robot("thesis-legs", "right"), crosscheck.random_states(20, 12, seed=2))
    assert e["tau"].worst_relative > 1.0


def test_passivity_with_pinocchio_coriolis(corrected):
    """Mdot - 2C skew, Mdot by central differences (step 1e-6) of the symbolic M, C from Pinocchio: <= 1e-8."""
    r = robot("thesis-legs", "right")
    rng = np.random.default_rng(8)
    for _ in range(50):
        q, v = rng.uniform(-3, 3, 12), rng.uniform(-2, 2, 12)
        h = 1e-6
        m_dot = (corrected["right"].mass_matrix(q + h * v) - corrected["right"].mass_matrix(q - h * v)) / (2 * h)
        c = dynamics.coriolis_matrix(r.model, r.data, q, v)
        skew = m_dot - 2 * c
        assert np.abs(skew + skew.T).max() <= 1e-8
        np.testing.assert_allclose(corrected["right"].coriolis(q, v), c @ v, atol=1e-12)


def test_energy_is_conserved_in_a_torque_free_run(corrected):
    """Torque-free fall from near standing, RK4 on Pinocchio's ABA for 2 s: the symbolic K + V is constant to the
    integrator's accuracy. The thesis chain has six massless links, so the fall is violent (|theta_dot| reaches
    ~400 rad/s) and the 1 ms drift is ~0.016 J; it falls 16-fold when the step is halved (RK4 is 4th order), which
    shows it is integration error, not a model error. Bounds: drift(1 ms) < 0.03 J, ratio in [8, 32]. The
    symbolic K and V also equal Pinocchio's computeKineticEnergy / computePotentialEnergy along the run."""
    r = robot("thesis-legs", "right")
    m, d = r.model, r.data
    zero = np.zeros(12)

    def f(q, v):
        return v, pin.aba(m, d, q, v, zero)

    def run(dt: float) -> float:
        rng = np.random.default_rng(1)
        q, v = rng.uniform(-0.1, 0.1, 12), np.zeros(12)
        e0, drift = sum(corrected["right"].energy(q, v)), 0.0
        for step in range(int(round(2.0 / dt))):
            k1 = f(q, v)
            k2 = f(q + dt / 2 * k1[0], v + dt / 2 * k1[1])
            k3 = f(q + dt / 2 * k2[0], v + dt / 2 * k2[1])
            k4 = f(q + dt * k3[0], v + dt * k3[1])
            q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            kinetic, potential = corrected["right"].energy(q, v)
            drift = max(drift, abs(kinetic + potential - e0))
            if step % 100 == 0:
                assert kinetic == pytest.approx(pin.computeKineticEnergy(m, d, q, v), rel=1e-12, abs=1e-14)
                assert potential == pytest.approx(pin.computePotentialEnergy(m, d, q), rel=1e-12)
        return drift

    coarse, fine = run(1e-3), run(5e-4)
    assert coarse < 0.03
    assert 8 < coarse / fine < 32


@pytest.mark.parametrize("name", ["ur5", "panda", "double_pendulum"])
def test_general_engine_on_example_robot_data(name):
    r = example_robot_data.load(name)
    m = r.model
    if name == "panda":  # lock the two prismatic fingers (a branch): the 7-joint arm is serial
        m.lowerVelocityLimit = -m.upperVelocityLimit  # pin 4.1 sets +limit (docs/pinocchio.md#P-3)
        fingers = [m.getJointId(n) for n in m.names if "finger" in n]
        m = pin.buildReducedModel(m, fingers, pin.neutral(m))
    symbolic = lagrange_cache.load(serial_chain.pinocchio_chain(m, name))
    wrapper = pin.RobotWrapper(m)
    errors = crosscheck.compare(symbolic, wrapper, crosscheck.random_states(50, m.nv, seed=4))
    for quantity, e in errors.items():
        assert e.worst_relative <= 1e-9, (name, quantity)


def test_dh_table_engine_against_the_textbook_two_link_arm():
    """A planar 2R arm from a DH table (vertical plane, joints about z0 = horizontal), against the closed form
    M = [[a + 2b c2, d + b c2], [d + b c2, d]], C = [-b s2 (2 q1' q2' + q2'^2), b s2 q1'^2], G from the CoMs."""
    l1, m1, m2, c1, c2, i1, i2 = 0.4, 1.3, 0.7, 0.2, 0.15, 0.02, 0.01
    rows = [dh.DHJoint(0.0, 0.0, 0.0, 0.0), dh.DHJoint(0.0, l1, 0.0, 0.0)]
    bodies = [
        serial_chain.Body(1, m1, np.array([c1, 0, 0]), np.diag([0, i1, i1])),
        serial_chain.Body(2, m2, np.array([c2, 0, 0]), np.diag([0, i2, i2])),
    ]
    base = dh.rot_x(np.pi / 2)  # the arm's plane x0-y0 is the world's x-z plane: y0 = z_world (up)
    model = lagrange_cache.load(serial_chain.dh_chain("planar-2R", rows, bodies, base))
    a = i1 + i2 + m1 * c1**2 + m2 * (l1**2 + c2**2)
    b, dd, g = m2 * l1 * c2, i2 + m2 * c2**2, 9.81
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, v, acc = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
        cq2, sq2 = cos(q[1]), sin(q[1])
        mass = np.array([[a + 2 * b * cq2, dd + b * cq2], [dd + b * cq2, dd]])
        cor = np.array([-b * sq2 * (2 * v[0] * v[1] + v[1] ** 2), b * sq2 * v[0] ** 2])
        grav = g * np.array([(m1 * c1 + m2 * l1) * cos(q[0]) + m2 * c2 * cos(q[0] + q[1]), m2 * c2 * cos(q[0] + q[1])])
        np.testing.assert_allclose(model.mass_matrix(q), mass, atol=1e-14)
        np.testing.assert_allclose(model.coriolis(q, v), cor, atol=1e-14)
        np.testing.assert_allclose(model.gravity(q), grav, atol=1e-13)
        np.testing.assert_allclose(model.tau(q, v, acc), mass @ acc + cor + grav, atol=1e-13)


def test_bad_input(corrected):
    with pytest.raises(InvalidShape, match=r"q has shape \(11,\)"):
        corrected["right"].tau(np.zeros(11), np.zeros(12), np.zeros(12))
    with pytest.raises(InvalidShape, match=r"dq has shape"):
        corrected["right"].coriolis(np.zeros(12), np.zeros(3))
    with pytest.raises(NaodynError, match="JointModelFreeFlyer"):
        serial_chain.pinocchio_chain(robot("nao-h25").model)


def test_batch_evaluation_matches_single_states(corrected):
    s = crosscheck.random_states(30, 12, seed=9)
    batch = corrected["right"].tau_batch(s.q, s.dq, s.ddq)
    single = np.array([corrected["right"].tau(s.q[i], s.dq[i], s.ddq[i]) for i in range(30)])
    np.testing.assert_allclose(batch, single, rtol=0, atol=1e-13)


def test_tau_names_a_non_finite_input(corrected):
    q = np.zeros(12)
    q[7] = np.nan
    with pytest.raises(NonFiniteValue, match=r"q\[7\] = nan"):
        corrected["right"].tau(q, np.zeros(12), np.zeros(12))
    dq = np.zeros(12)
    dq[2] = np.inf
    with pytest.raises(NonFiniteValue, match=r"dq\[2\] = inf"):
        corrected["right"].tau(np.zeros(12), dq, np.zeros(12))
    np.testing.assert_allclose(
        corrected["right"].tau([0.0] * 12, [0.0] * 12, [0.0] * 12), corrected["right"].gravity(np.zeros(12))
    )
