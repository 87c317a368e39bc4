"""naodyn.io.motion: a walk result's two signals as motions, and a motion too short to play, named."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

from naodyn import gait
from naodyn.errors import InvalidShape, OutOfRange
from naodyn.io import Motion
from naodyn.models.nao_h25 import LEG_JOINTS
from naodyn.sim.result import Result


def test_a_result_gives_its_simulated_and_its_reference_motion():
    """A references-only result tracks its references exactly (q = q_ref), so both signals are the gait's motion;
    the source says which signal it is."""
    refs = gait.references(replace(gait.TABLE_6_1, steps=1), 0.01, "thesis-legs")
    result = Result.from_references(refs)
    expected = Motion.from_references(refs).angles
    for signal in ("q", "q_ref"):
        motion = Motion.from_result(result, signal)
        np.testing.assert_array_equal(motion.angles, expected)
        assert motion.source == f"walk result, {signal}"  # the default source, then the signal


def test_a_motion_holds_float64_angles_and_text_sides_whatever_it_is_given():
    """Angles given in single precision or as integers, sides as a Python object array: the Motion holds the
    float64 angles (the values exactly: float32 and small integers are exact in float64) and text sides, as its
    fields are typed, so that every export computes in double precision."""
    t = np.array([0.0, 0.5, 1.0])
    sides = np.array(["right", "right", "left"], dtype=object)
    for given in (np.full((3, len(LEG_JOINTS)), 0.1, dtype=np.float32), np.zeros((3, len(LEG_JOINTS)), dtype=int)):
        motion = Motion(t, sides, given, "test")
        assert motion.angles.dtype == np.float64
        assert np.array_equal(motion.angles, given.astype(np.float64))
        assert motion.support.dtype.kind == "U" and list(motion.support) == list(sides)


def test_a_motion_needs_two_samples():
    with pytest.raises(InvalidShape, match=r"^t has shape \(1,\); expected shape \(2,\)"):
        Motion(np.zeros(1), "right", np.zeros((1, len(LEG_JOINTS))), "test")


@pytest.mark.parametrize(("t", "before"), [([0.0, 0.1, 0.1], "0.1"), ([0.0, 0.2, 0.1], "0.2")])
def test_a_repeated_or_earlier_time_is_named(t, before):
    """The whole line: both times printed as plain numbers (not numpy's ``np.float64(0.1)``)."""
    line = f"t[2] = 0.1 is out of range; valid: > t[1] = {before} s (strictly increasing times)"
    with pytest.raises(OutOfRange, match=f"^{re.escape(line)}$"):
        Motion(np.array(t), "right", np.zeros((3, len(LEG_JOINTS))), "test")


def test_angles_or_theta_of_the_wrong_shape_are_named():
    t = np.array([0.0, 0.1])
    with pytest.raises(InvalidShape, match=r"^angles has shape \(2, 11\); expected shape \(2, 12\)"):
        Motion(t, "right", np.zeros((2, 11)), "test")
    with pytest.raises(InvalidShape, match=r"^theta has shape \(2, 11\); expected shape \(2, 12\)"):
        Motion.from_theta(t, np.zeros((2, 11)), "right", "test")
