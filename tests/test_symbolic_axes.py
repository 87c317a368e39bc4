"""naodyn.dynamics.symbolic: a joint axis of any non-zero length is its direction (Rodrigues' rotation about
axis/|axis|, eq. 3.4; a prismatic shift along it), and a zero or non-finite axis is refused in one line.

Oracles: closed forms of the planar 2R arm (M, C, G of the textbook two-link arm) and of a vertical slider (M = m,
G = m g) — the derivation of the same chains with unit axes is not used."""

from __future__ import annotations

from dataclasses import replace
from math import cos, sin

import numpy as np
import pytest

from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import serial_chain
from naodyn.errors import InvalidShape, NonFiniteValue, OutOfRange
from naodyn.models import dh, params

#: The generated code evaluates the same sums as the closed forms in another order: a few ulp of the O(1) terms
#: (|M| < 0.3 kg·m², |C| < 2, |G| < 8 N·m at these states), with margin: 1e-13 absolute.
ATOL = 1e-13


def _arm(axes: tuple[np.ndarray, np.ndarray]) -> serial_chain.SerialChain:
    """A planar 2R arm in the world's vertical x-z plane (joints about z0, horizontal), its axes ``axes``."""
    rows = [dh.DHJoint(0.0, 0.0, 0.0, 0.0), dh.DHJoint(0.0, 0.4, 0.0, 0.0)]
    bodies = [
        serial_chain.Body(1, 1.3, np.array([0.2, 0, 0]), np.diag([0, 0.02, 0.02])),
        serial_chain.Body(2, 0.7, np.array([0.15, 0, 0]), np.diag([0, 0.01, 0.01])),
    ]
    return replace(serial_chain.dh_chain("planar-2R-axes", rows, bodies, dh.rot_x(np.pi / 2)), axes=axes)


def test_a_revolute_axis_of_any_length_is_its_direction():
    """Axes 2·z and 0.5·z: M, C, G, τ are the textbook arm's M = [[a + 2b c2, d + b c2], [d + b c2, d]],
    C = [−b s2 (2 q̇1 q̇2 + q̇2²), b s2 q̇1²], G from the CoMs. An axis used unnormalised (Rodrigues' formula with
    |u| ≠ 1 is no rotation) gives another M."""
    model = lagrange_cache.load(_arm((np.array([0.0, 0, 2.0]), np.array([0.0, 0, 0.5]))), cache=False)
    l1, m1, m2, c1, c2, i1, i2 = 0.4, 1.3, 0.7, 0.2, 0.15, 0.02, 0.01
    a = i1 + i2 + m1 * c1**2 + m2 * (l1**2 + c2**2)
    b, dd, g = m2 * l1 * c2, i2 + m2 * c2**2, params.GRAVITY
    rng = np.random.default_rng(18)
    for _ in range(10):
        q, v, acc = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
        cq2, sq2 = cos(q[1]), sin(q[1])
        mass = np.array([[a + 2 * b * cq2, dd + b * cq2], [dd + b * cq2, dd]])
        cor = np.array([-b * sq2 * (2 * v[0] * v[1] + v[1] ** 2), b * sq2 * v[0] ** 2])
        grav = g * np.array([(m1 * c1 + m2 * l1) * cos(q[0]) + m2 * c2 * cos(q[0] + q[1]), m2 * c2 * cos(q[0] + q[1])])
        np.testing.assert_allclose(model.mass_matrix(q), mass, rtol=0, atol=ATOL)
        np.testing.assert_allclose(model.coriolis(q, v), cor, rtol=0, atol=ATOL)
        np.testing.assert_allclose(model.gravity(q), grav, rtol=0, atol=ATOL)
        np.testing.assert_allclose(model.tau(q, v, acc), mass @ acc + cor + grav, rtol=0, atol=ATOL)


def _slider(axis: object) -> serial_chain.SerialChain:
    """One prismatic joint along ``axis`` carrying 0.9 kg."""
    body = serial_chain.Body(1, 0.9, np.zeros(3), np.diag([1e-3, 1e-3, 1e-3]))
    return serial_chain.SerialChain("slider-axis", np.eye(4), (np.eye(4),), (axis,), ("prismatic",), (body,))


def test_a_prismatic_axis_of_any_length_is_its_direction():
    """Along 3·z (up): M = m and G = m g whatever the position; τ = m (a + g). Along the unnormalised axis M would
    be 9 m."""
    model = lagrange_cache.load(_slider(np.array([0.0, 0.0, 3.0])), cache=False)
    m, g = 0.9, params.GRAVITY
    for q, v, a in ((0.0, 0.0, 0.0), (0.3, -1.2, 2.5), (-2.0, 4.0, -9.0)):
        assert abs(model.mass_matrix(np.array([q]))[0, 0] - m) <= ATOL
        assert abs(model.gravity(np.array([q]))[0] - m * g) <= ATOL
        assert abs(model.tau(np.array([q]), np.array([v]), np.array([a]))[0] - m * (a + g)) <= ATOL


@pytest.mark.parametrize(
    ("axis", "error", "line"),
    [
        ((0.0, 0.0, 0.0), OutOfRange, "|axes[0]| (the direction of joint 1) = 0.0 is out of range; valid: > 0"),
        ((0.0, np.nan, 1.0), NonFiniteValue, None),
        ((0.0, 1.0), InvalidShape, None),
    ],
)
def test_a_zero_or_bad_axis_is_refused_in_one_line(axis, error, line):
    with pytest.raises(error) as info:
        _slider(np.array(axis))
    text = str(info.value)
    assert "axes[0]" in text and "\n" not in text
    assert line is None or text == line
