"""naodyn verify's servo targets from a Motion, a NAOqi export and a Webots export, against values set by hand.

A 0.5 s motion: both knees bend as 0.1·(1 − cos(2πt/0.5)) rad and every other joint moves as half of that (curves,
so the exports keep more than two keys of every joint),
right support for t < 0.25 s, left after. The exports start with the default 0.25 s lead-in (the robot moves to the
first posture), so their targets run from 0 to 0.75 s on the 1 ms grid: 751 ticks, the knees back at 0 rad at the end
and at their peak 0.2 rad at 0.25 + 0.25 = 0.5 s; the exports interpolate their thinned keys within their
DEFAULT_TOLERANCE (1e-3 rad: naodyn.io.thinning), so the angles are compared at that tolerance.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from naodyn.dynamics.floating_base import WholeBody
from naodyn.io import DEFAULT_TOLERANCE, Motion, export_naoqi, export_webots
from naodyn.models import nao_h25
from naodyn.models.nao_h25 import LEG_JOINTS
from naodyn.verification import inputs

KNEES = [LEG_JOINTS.index("LKneePitch"), LEG_JOINTS.index("RKneePitch")]
T = np.linspace(0.0, 0.5, 501)


def _motion() -> Motion:
    bend = 0.1 * (1 - np.cos(2 * np.pi * T / 0.5))
    angles = np.repeat(0.5 * bend[:, None], len(LEG_JOINTS), axis=1)
    angles[:, KNEES] = bend[:, None]
    return Motion(T, np.where(T < 0.25, "right", "left"), angles, "test")


def test_targets_of_a_motion_follow_its_samples_and_its_support():
    targets = inputs.from_motion(_motion(), "test")
    assert len(targets.t) == 501 and targets.t[-1] == pytest.approx(0.5, abs=1e-12)  # 1 ms grid, rounding only
    np.testing.assert_allclose(targets.angles[:, KNEES[0]], 0.1 * (1 - np.cos(2 * np.pi * targets.t / 0.5)), atol=1e-12)
    assert set(targets.support[:250]) == {"right"} and set(targets.support[250:]) == {"left"}  # switch at 0.25 s


@pytest.mark.parametrize("export, suffix", [(export_naoqi, "json"), (export_webots, "motion")])
def test_targets_of_an_export_span_the_lead_in_and_the_whole_motion(tmp_path, export, suffix):
    path = tmp_path / f"walk.{suffix}"
    export(_motion(), path)
    targets = inputs.read(path)
    assert len(targets.t) == 751 and targets.t[0] == 0.0 and targets.t[-1] == pytest.approx(0.75, abs=1e-12)
    knee = targets.angles[:, KNEES[0]]
    assert abs(knee[-1]) <= DEFAULT_TOLERANCE and abs(knee[500] - 0.2) <= DEFAULT_TOLERANCE


def test_a_first_posture_with_the_other_sole_below_the_floor_is_lifted_onto_it():
    """Support inferred (None), the right knee bent and the left leg straight: the left sole starts below the
    right one. The first support (right) stays the support at the first tick — the posture is lifted so that the
    left sole is on the floor, not switched onto the left sole —, the right sole stays above the world origin
    (x, y = 0: only z is lifted) and the walk does not start in double support (the right sole is in the air).
    Checked by forward kinematics of the returned configuration; round-off of FK on a < 1 m chain: 1e-12 m."""
    angles = np.zeros((3, len(LEG_JOINTS)))
    for name, value in (("RHipPitch", -0.4), ("RKneePitch", 0.8), ("RAnklePitch", -0.4)):
        angles[:, LEG_JOINTS.index(name)] = value
    targets = inputs.Targets(np.arange(3) * inputs.CONTROL_PERIOD, angles, None, "test", inputs.KINDS[".npz"])
    walk = inputs.kinematic_walk(targets)
    assert list(walk.support) == ["right"] * 3 and not walk.double_start
    wb = WholeBody(coupled=False)
    m, d = wb.model, wb.data
    pin.framesForwardKinematics(m, d, walk.q[0])
    right, left = (d.oMf[m.getFrameId(nao_h25.SOLE_FRAMES[s])] for s in ("right", "left"))
    assert np.abs(left.translation[2]) <= 1e-12  # on the floor
    assert right.translation[2] > 0.01  # the bent leg's sole, lifted by the depth the straight leg had
    assert np.abs(right.translation[:2]).max() <= 1e-12  # above the origin, not moved sideways
