"""naodyn.models.dh: the modified-DH transform of eq. 3.1 and the thesis leg chain (docs/conventions.md#dh-chain,
docs/thesis.md#values)."""

from __future__ import annotations

from math import cos, sin, sqrt

import numpy as np
import pytest

from naodyn.errors import InvalidChoice, InvalidShape, NonFiniteValue
from naodyn.models import dh, params


def test_transform_is_eq_3_1_with_the_khalil_kleinfinger_sign(rng):
    # Eq. 3.1 written out entry by entry (with -r sin(alpha) in row 2, erratum E-2), against the factor product.
    for _ in range(50):
        a, d, th, r = rng.uniform(-3, 3, 4)
        printed = np.array(
            [
                [cos(th), -sin(th), 0, d],
                [cos(a) * sin(th), cos(a) * cos(th), -sin(a), -r * sin(a)],
                [sin(a) * sin(th), sin(a) * cos(th), cos(a), r * cos(a)],
                [0, 0, 0, 1],
            ]
        )
        np.testing.assert_allclose(dh.transform(a, d, th, r), printed, atol=1e-15)


@pytest.mark.parametrize("support", ["right", "left"])
def test_zero_pose_is_nao_standing(support):
    """docs/thesis.md#values-zero-pose: hips 100 mm apart, legs vertical, P 252.9 mm above the ankles, both at
    ankle height."""
    chain = dh.leg_chain(support)
    f = chain.rest_frames()
    side = -1 if support == "right" else 1  # the support ankle is the right one for right support (y = -d7)
    o = f[:, :3, 3]
    np.testing.assert_allclose(o[0], [0, side * 0.05, 0], atol=1e-15)  # support ankle
    np.testing.assert_allclose(o[3], [0, side * 0.05, 0.1029], atol=1e-15)  # support knee
    np.testing.assert_allclose(o[4], [0, side * 0.05, 0.2029], atol=1e-15)  # support hip
    np.testing.assert_allclose(o[7], [0, -side * 0.05, 0.2029], atol=1e-15)  # free hip
    np.testing.assert_allclose(o[10], [0, -side * 0.05, 0.1029], atol=1e-15)  # free knee
    np.testing.assert_allclose(o[12], [0, -side * 0.05, 0.0], atol=1e-15)  # free ankle
    assert np.linalg.norm(o[7] - o[4]) == pytest.approx(0.100, abs=1e-15)
    pelvis = chain.pelvis(np.zeros(12))
    np.testing.assert_allclose(pelvis[:3, 3], [0, 0, 0.2529], atol=1e-15)
    assert params.GEOMETRY.pelvis_height == pytest.approx(0.2529, abs=1e-15)


def test_right_support_axes_and_pelvis_orientation_at_zero():
    """docs/thesis.md#values-zero-pose: z1..z12 at q = 0 and R_P^M = RotX(-45 deg) (the listing's t_ij)."""
    f = dh.leg_chain("right").rest_frames()
    h = sqrt(0.5)
    expected = [
        (1, 0, 0),
        (0, -1, 0),
        (0, -1, 0),
        (0, -1, 0),
        (-1, 0, 0),
        (0, h, h),
        (0, h, -h),
        (1, 0, 0),
        (0, 1, 0),
        (0, 1, 0),
        (0, 1, 0),
        (1, 0, 0),
    ]
    np.testing.assert_allclose(f[1:, :3, 2], expected, atol=1e-15)
    np.testing.assert_allclose(
        dh.leg_chain("right").pelvis(np.zeros(12))[:3, :3], dh.rot_x(-np.pi / 4)[:3, :3], atol=1e-15
    )


def test_lumped_mass_positions_at_zero_pose():
    """docs/thesis.md#values-com-zero: CoM positions of m1..m6 at q = 0 in M (mm, rounded to 0.1 mm there)."""
    expected_mm = {
        1: (3.7, -51.6, 38.7),
        2: (-3.7, -50.0, 169.7),
        3: (-4.8, 0.1, 330.2),
        4: (-3.4, 50.0, 169.7),
        5: (3.7, 51.5, 38.9),
        6: (24.9, 53.3, -32.1),
    }
    chain = dh.leg_chain("right")
    frames = chain.rest_frames()
    for m in dh.lumped_masses("right"):
        com, _ = dh.mass_in_frame(chain, m)
        world = frames[m.frame] @ np.r_[com, 1.0]
        np.testing.assert_allclose(world[:3] * 1e3, expected_mm[m.index], atol=0.051)
    assert sum(m.mass for m in params.LUMPED_MASSES) == pytest.approx(3.32666, abs=1e-12)


def test_left_chain_is_the_sagittal_mirror(rng):
    s, d = np.diag([1.0, -1, 1, 1]), np.diag([1.0, 1, -1, 1])
    right, left = dh.leg_chain("right"), dh.leg_chain("left")
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 12)
        np.testing.assert_allclose(left.forward_kinematics(q), s @ right.forward_kinematics(q) @ d, atol=1e-14)
        np.testing.assert_allclose(left.pelvis(q), s @ right.pelvis(q) @ d, atol=1e-14)


def test_left_masses_are_mirrored_in_their_frames():
    """Table 3.8/3.10 mirrored in the world, then eq. 3.15, equals the right-support values mirrored in frame n."""
    flip = np.diag([1.0, 1, -1])
    right, left = dh.leg_chain("right"), dh.leg_chain("left")
    for mr, ml in zip(dh.lumped_masses("right"), dh.lumped_masses("left")):
        cr, ir = dh.mass_in_frame(right, mr)
        cl, il = dh.mass_in_frame(left, ml)
        np.testing.assert_allclose(cl, flip @ cr, atol=1e-16)
        np.testing.assert_allclose(il, flip @ ir @ flip, atol=1e-16)


@pytest.mark.parametrize("support", ["right", "left"])
def test_crouch_and_sway_keep_pelvis_level_and_free_foot_down(support):
    """Reading R-5 (docs/errata.md#R-5): theta = (0,-a,2a,-a,0,0,0,0,-a,2a,-a,0) and the parallel sway keep both
    feet flat."""
    chain = dh.leg_chain(support)
    rest = chain.rest_frames()
    a, b = 0.3, 0.15
    crouch = np.array([0, -a, 2 * a, -a, 0, 0, 0, 0, -a, 2 * a, -a, 0])
    sway = np.zeros(12)
    sway[[0, 4, 7]], sway[11] = b, -b
    for q in (crouch, sway):
        f = chain.forward_kinematics(q)
        np.testing.assert_allclose(f[12][:3, :3], rest[12][:3, :3], atol=1e-14)  # free foot parallel to the floor
        assert abs(f[12][2, 3]) < 1e-14  # and on it
        np.testing.assert_allclose(chain.pelvis(q)[:3, :3], chain.pelvis(np.zeros(12))[:3, :3], atol=1e-14)
    drop = chain.pelvis(np.zeros(12))[2, 3] - chain.pelvis(crouch)[2, 3]
    assert drop == pytest.approx(0.2029 * (1 - cos(a)), abs=1e-5)  # 9.1 mm, docs/thesis.md#values-zero-pose


def test_bad_input():
    with pytest.raises(InvalidChoice, match="'up'.*'right', 'left'"):
        dh.leg_chain("up")
    chain = dh.leg_chain()
    with pytest.raises(InvalidShape, match=r"\(11,\).*\(12,\)"):
        chain.forward_kinematics(np.zeros(11))
    q = np.zeros(12)
    q[4] = np.nan
    with pytest.raises(NonFiniteValue, match=r"theta\[4\] = nan"):
        chain.forward_kinematics(q)
