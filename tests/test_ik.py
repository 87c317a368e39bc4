"""naodyn.kinematics: closed-form + Newton IK, the velocity model (eqs. 3.11–3.14), limits, coupling, support change."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from naodyn import kinematics
from naodyn.errors import InvalidShape, NearSingular, NonFiniteValue, UnreachablePose
from naodyn.models import dh, params

SIDES = ("right", "left")


def random_reachable(rng: np.random.Generator, side: str, n: int) -> np.ndarray:
    """n joint vectors uniform inside NAO's limits with both knees bent >= 0.1 rad (non-trivial orientations:
    every joint moves, hip yaw-pitch included)."""
    m = kinematics.LegChain("thesis-legs", side).model
    q = rng.uniform(m.lowerPositionLimit, m.upperPositionLimit, size=(n, 12))
    for k in (2, 9):
        q[:, k] = np.maximum(q[:, k], 0.1)
    return q


@pytest.mark.parametrize("side", SIDES)
def test_fk_of_ik_reaches_500_random_targets(side, rng):
    """FK(IK(x)) = x to <= 1e-10 (m, rad) for 500 seeded targets per side; the principal closed-form branch alone
    to <= 1e-12; the solution is inside NAO's limits (one exists there: the generating θ)."""
    rob = kinematics.LegChain("thesis-legs", side)
    m = rob.model
    worst_cf = worst = 0.0
    for q in random_reachable(rng, side, 500):
        pa, pl = kinematics.forward(rob, q)
        cf = kinematics.closed_form(pa, pl, side)
        worst_cf = max(worst_cf, kinematics.residual(rob, cf, pa, pl))
        theta = kinematics.solve(pin.SE3(pa), pin.SE3(pl), side)
        worst = max(worst, kinematics.residual(rob, theta, pa, pl))
        assert np.all(theta >= m.lowerPositionLimit) and np.all(theta <= m.upperPositionLimit)
    assert worst_cf <= 1e-12
    assert worst <= 1e-10


def test_closed_form_is_vectorised_and_left_is_the_mirror_of_right(rng):
    """A stack of targets gives the stack of one-by-one solutions; the left chain's targets of the same θ are the
    mirrored right-chain targets (y → −y), so both chains solve them to the same θ (mirrored postures share θ)."""
    qs = random_reachable(rng, "right", 40)
    right, left = kinematics.LegChain("thesis-legs", "right"), kinematics.LegChain("thesis-legs", "left")
    pr = [kinematics.forward(right, q) for q in qs]
    pl = [kinematics.forward(left, q) for q in qs]
    stack = kinematics.closed_form(np.array([a for a, _ in pl]), np.array([b for _, b in pl]), "left")
    np.testing.assert_allclose(stack, [kinematics.closed_form(a, b, "right") for a, b in pr], atol=1e-12)
    # inside limits: the same θ
    np.testing.assert_allclose([kinematics.solve(a, b, "left") for a, b in pl], qs, atol=1e-9)
    s, d = np.diag([1.0, -1, 1, 1]), np.diag([1.0, 1, -1, 1])
    for (ra, rb), (la, lb) in zip(pr, pl):
        np.testing.assert_allclose(la, s @ ra @ d, atol=1e-14)
        np.testing.assert_allclose(lb, d @ rb @ s, atol=1e-14)


@pytest.mark.parametrize("side", SIDES)
def test_newton_refinement_converges_from_a_perturbed_guess(side, rng):
    rob = kinematics.LegChain("thesis-legs", side)
    for q in random_reachable(rng, side, 20):
        pa, pl = kinematics.forward(rob, q)
        theta = kinematics.refine(rob, q + rng.normal(scale=0.05, size=12), pa, pl)
        assert kinematics.residual(rob, theta, pa, pl) <= 1e-10


def test_unreachable_targets_raise_with_the_distance_out_of_reach():
    """Pelvis 0.30 m above the support ankle: the support hip (50 mm below P along z_P, 45° inward) is
    0.30 − 0.05 m up and 0.05 m inward: out of reach by that distance − (d3 + d4)."""
    g = params.GEOMETRY
    pa, pl = kinematics.targets("right", [0.0, 0.0, 0.30], [0.0, g.d7, 0.0])
    hip = np.hypot(0.30 - 0.05, g.d7 - 0.05)
    with pytest.raises(UnreachablePose, match=r"support leg: .* out of reach by 0.04710\d m") as info:
        kinematics.solve(pa, pl, "right")
    assert info.value.excess == pytest.approx(hip - (g.d3 + g.d4), abs=1e-12)
    pa, pl = kinematics.targets("left", [0.0, 0.0, 0.24], [0.25, -g.d7, 0.0])  # free foot 0.25 m ahead
    with pytest.raises(UnreachablePose, match="free leg") as info:
        kinematics.solve(pa, pl, "left")
    free_hip = np.array([0.0, -0.05, 0.24 - 0.05])
    assert info.value.excess == pytest.approx(np.linalg.norm(free_hip - [0.25, -g.d7, 0.0]) - (g.d10 + g.d11))


def test_stretched_knee_is_reported_not_returned():
    """The zero pose (both knees straight) raises NearSingular carrying the solution; min_knee=0 accepts it."""
    rob = kinematics.LegChain("thesis-legs", "right")
    pa, pl = kinematics.forward(rob, np.zeros(12))
    with pytest.raises(NearSingular, match=r"support leg: knee angle .* valid: \|knee\| >= 0.034907 rad") as info:
        kinematics.solve(pa, pl, "right")
    np.testing.assert_allclose(info.value.theta, 0, atol=1e-6)
    theta = kinematics.solve(pa, pl, "right", min_knee=0.0)
    assert kinematics.residual(rob, theta, pa, pl) <= 1e-10


def test_bad_targets_name_the_argument():
    with pytest.raises(InvalidShape, match="pelvis_in_support"):
        kinematics.closed_form(np.eye(3), np.eye(4))
    bad = np.eye(4)
    bad[0, 3] = np.nan
    with pytest.raises(NonFiniteValue, match="foot_in_pelvis"):
        kinematics.closed_form(np.eye(4), bad)
    with pytest.raises(InvalidShape, match="theta"):
        kinematics.forward(kinematics.LegChain(), np.zeros(5))


def vee(skew: np.ndarray) -> np.ndarray:
    return np.array([skew[2, 1], skew[0, 2], skew[1, 0]])


def operational_by_finite_differences(rob, q, v, a, h=1e-5):
    """(ẋ_pel, ẋ_pie/pel) and their derivatives from central differences of FK along θ(t) = q + v t + a t²/2:
    independent of the Jacobians. Angular parts: ω = vee(Ṙ Rᵀ) of R_P (world) and of R_P^T R_F (in Σ_P)."""

    def x(t: float) -> tuple[np.ndarray, np.ndarray]:
        pa, pl = kinematics.forward(rob, q + v * t + a * t * t / 2)
        return pa, pl

    def velocity(t: float) -> np.ndarray:
        (pa0, pl0), (pa1, pl1) = x(t - h), x(t + h)
        out = []
        for m0, m1 in ((pa0, pa1), (pl0, pl1)):
            mid = (m0[:3, :3] + m1[:3, :3]) / 2
            omega = vee((m1[:3, :3] - m0[:3, :3]) / (2 * h) @ mid.T)
            out.append(np.concatenate([(m1[:3, 3] - m0[:3, 3]) / (2 * h), omega]))
        return np.concatenate(out)

    vel = velocity(0.0)
    acc = (velocity(h) - velocity(-h)) / (2 * h)
    return vel, acc


@pytest.mark.parametrize("side", SIDES)
def test_velocity_model_against_finite_differences(side, rng):
    """Eqs. 3.11–3.14 with operational vectors in the Jacobians' frames (E-17): θ̇ = J⁻¹ẋ recovers θ̇ to 1e-7 and
    θ̈ = J⁻¹(ẍ − J̇θ̇) recovers θ̈ to 1e-4 (relative to their size; finite-difference truncation and roundoff) when
    ẋ, ẍ come from finite differences of FK."""
    rob = kinematics.LegChain("thesis-legs", side)
    for q in random_reachable(rng, side, 10):
        v, a = rng.normal(size=12), rng.normal(size=12)
        xd, xdd = operational_by_finite_differences(rob, q, v, a)
        vel = kinematics.joint_velocities(rob, q, xd[:6], xd[6:])
        acc = kinematics.joint_accelerations(rob, q, v, xdd[:6], xdd[6:])
        assert np.abs(vel - v).max() <= 1e-7 * np.abs(v).max()
        assert np.abs(acc - a).max() <= 1e-4 * np.abs(a).max()
        pel, foot = kinematics.operational_velocities(rob, q, v)
        np.testing.assert_allclose(np.concatenate([pel, foot]), xd, atol=1e-7)


@pytest.mark.parametrize("side", SIDES)
def test_change_support_keeps_world_poses_and_velocities(side, rng):
    """At a switch with the landing foot at rest, the new chain's FK (mapped by ``world``) gives the same world
    poses of Σ_P (up to the constant frame change) and of both ankles, and the same twists; switching back
    returns the original state."""
    old = kinematics.LegChain("thesis-legs", side)
    other = "left" if side == "right" else "right"
    new = kinematics.LegChain("thesis-legs", other)
    fr = {n: old.model.getFrameId(n) for n in ("support_ankle", "pelvis", "free_ankle")}
    for q in random_reachable(rng, side, 10):
        pa, pl = kinematics.forward(old, q)
        pelvis_twist = rng.normal(scale=0.2, size=6)
        # free-ankle velocity relative to Σ_P that keeps the foot at rest in the world
        pin.framesForwardKinematics(old.model, old.data, q)
        p, f = old.data.oMf[fr["pelvis"]], old.data.oMf[fr["free_ankle"]]
        rt = p.rotation.T
        lever = f.translation - p.translation
        foot_rel = np.concatenate(
            [rt @ (-pelvis_twist[:3] - np.cross(pelvis_twist[3:], lever)), -rt @ pelvis_twist[3:]]
        )
        v = kinematics.joint_velocities(old, q, pelvis_twist, foot_rel)
        change = kinematics.change_support(q, v, side)
        assert change.support == other
        np.testing.assert_allclose(change.landing_velocity, 0, atol=1e-12)
        w = pin.SE3(change.world)
        for rob, theta, vel in ((old, q, v), (new, change.theta, change.theta_dot)):
            pin.forwardKinematics(rob.model, rob.data, theta, vel)
            pin.updateFramePlacements(rob.model, rob.data)

        def world(rob, name, mapped, w=w):
            fid = rob.model.getFrameId(name)
            pose = rob.data.oMf[fid]
            twist = pin.getFrameVelocity(rob.model, rob.data, fid, pin.LOCAL_WORLD_ALIGNED).vector
            if mapped:
                pose = w * pose
                twist = np.concatenate([w.rotation @ twist[:3], w.rotation @ twist[3:]])
            return pose, twist

        for old_name, new_name in (
            ("support_ankle", "free_ankle"),
            ("free_ankle", "support_ankle"),
            ("pelvis", "pelvis"),
        ):
            (p_old, t_old), (p_new, t_new) = world(old, old_name, False), world(new, new_name, True)
            np.testing.assert_allclose(p_new.translation, p_old.translation, atol=1e-12)
            np.testing.assert_allclose(t_new, t_old, atol=1e-12)
            if old_name != "pelvis":
                np.testing.assert_allclose(p_new.rotation, p_old.rotation, atol=1e-12)
            else:  # the same torso: a constant rotation between the two chains' pelvis frames
                np.testing.assert_allclose(
                    p_old.rotation.T @ p_new.rotation,
                    kinematics.upright_pelvis(side).T @ kinematics.upright_pelvis(other),
                    atol=1e-12,
                )
        back = kinematics.change_support(change.theta, change.theta_dot, other)
        np.testing.assert_allclose(back.theta, q, atol=1e-10)
        np.testing.assert_allclose(back.theta_dot, v, atol=1e-9)
        np.testing.assert_allclose((w * pin.SE3(back.world)).homogeneous, np.eye(4), atol=1e-12)


def test_hip_yaw_pitch_defect_uses_the_one_motor_sign():
    """E-11: the mirror-symmetric motion of the single motor is θ7 = −θ6 (defect 0); the thesis' θ7 = θ6 is not."""
    q = np.zeros((2, 12))
    q[0, 5], q[0, 6] = 0.3, -0.3
    q[1, 5], q[1, 6] = 0.3, 0.3
    np.testing.assert_allclose(kinematics.hip_yaw_pitch_defect(q), [0.0, 0.6], atol=1e-15)
    assert dh.HIP_YAW_PITCH_COUPLING == (6, 7, -1.0)


def test_limit_excursions_report_joint_time_and_amount():
    t = np.linspace(0, 1, 101)
    q = np.zeros((101, 12))
    q[:, 2] = 0.5
    q[40:61, 2] = 2.2 + 0.01 * np.sin(np.linspace(0, np.pi, 21))  # RKneePitch above 2.120198 rad
    support = np.where(t < 0.5, "right", "left")
    found = kinematics.limit_excursions(t, q, support)
    m_r, m_l = kinematics.LegChain("thesis-legs", "right").model, kinematics.LegChain("thesis-legs", "left").model
    assert [(e.joint, e.kind) for e in found] == [(3, "position"), (3, "position")]  # split at the support change
    first, second = found
    assert (first.name, first.t_start, first.t_end) == ("RKneePitch", 0.4, 0.49)
    assert (second.name, second.t_start, second.t_end, second.t_worst) == ("LKneePitch", 0.5, 0.6, 0.5)
    assert first.amount == pytest.approx(q[49, 2] - m_r.upperPositionLimit[2])
    assert second.amount == pytest.approx(2.21 - m_l.upperPositionLimit[2])
    v = np.zeros((101, 12))
    v[10, 0] = -5.0
    (fast,) = kinematics.limit_excursions(t, np.full((101, 12), 0.3) * [0, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0, 0], "right", v)
    assert (fast.kind, fast.joint, fast.t_worst) == ("velocity", 1, 0.1)
    assert fast.amount == pytest.approx(5.0 - m_r.upperVelocityLimit[0])


def test_velocity_model_reports_a_stretched_knee():
    from naodyn.errors import NearSingular

    rob = kinematics.LegChain("thesis-legs", "right")
    with pytest.raises(NearSingular):
        kinematics.joint_velocities(rob, np.zeros(12), np.zeros(6), np.zeros(6))
    with pytest.raises(NearSingular):
        kinematics.joint_accelerations(rob, np.zeros(12), np.zeros(12), np.zeros(6), np.zeros(6))


def test_limit_report_refuses_bad_labels_shapes_and_nan():
    from naodyn.errors import InvalidChoice, InvalidShape, NonFiniteValue

    t, q = np.linspace(0, 1, 5), np.zeros((5, 12))
    with pytest.raises(InvalidChoice, match="'Right'"):
        kinematics.limit_excursions(t, q, "Right")
    with pytest.raises(InvalidShape):
        kinematics.limit_excursions(t[:4], q, "right")
    q[2, 3] = np.nan
    with pytest.raises(NonFiniteValue, match=r"q\[2\]\[3\] = nan"):
        kinematics.limit_excursions(t, q, "right")


@pytest.mark.parametrize("side", ["right", "left"])
def test_ik_solves_a_yawed_pose_that_one_hip_motor_can_make(side):
    """theta7 = -theta6 = 0.2 (the one-motor relation, E-11): IK of the FK targets returns it, defect < 1e-10, and
    the NAOqi map gives LHipYawPitch == RHipYawPitch."""
    from naodyn.models import joint_map

    rob = kinematics.LegChain("thesis-legs", side)
    theta = np.array([0.05, -0.3, 0.6, -0.3, 0.05, -0.2, 0.2, -0.05, -0.3, 0.6, -0.3, 0.05])
    pa, pl = kinematics.forward(rob, theta)
    solved = kinematics.solve(pa, pl, side)
    assert abs(kinematics.hip_yaw_pitch_defect(solved[None])[0]) < 1e-10
    angles = joint_map(side).to_naoqi(solved)
    assert angles["LHipYawPitch"] == pytest.approx(angles["RHipYawPitch"], abs=1e-10)
