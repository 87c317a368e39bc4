"""naodyn.dynamics: eq. 3.54 on every model, cross-checked by independent computations.

Tolerances (absolute, on arrays whose entries are O(1e-4 … 10) in SI units):
  rnea = M a + C v + G                      1e-9 N·m
  aba(q, v, rnea(q, v, a)) = a              1e-9 (1 + |a|) rad/s²
  Ṁ − 2C skew, Ṁ by central differences     1e-8 kg·m²/s  (step 1e-6: truncation and round-off both ~1e-12)
  G = ∂V/∂q, V from naodyn.models.dh + params       1e-8 N·m      (central differences, step 1e-6)
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import MODEL_CASES, random_configuration, robot

from naodyn import dynamics
from naodyn.errors import InvalidShape, NonFiniteValue
from naodyn.models import dh, params

CASES = [(n, s, None) for n, s in MODEL_CASES] + [("thesis-legs", "right", True), ("nao-h25", "right", False)]
IDS = [f"{n}-{s}-{'coupled' if c else 'uncoupled' if c is False else 'default'}" for n, s, c in CASES]


@pytest.mark.parametrize("name,support,coupled", CASES, ids=IDS)
def test_equation_3_54_holds(name, support, coupled, rng):
    r = robot(name, support, coupled)
    m, d = r.model, r.data
    for _ in range(100):
        q = random_configuration(m, rng)
        v, a = rng.normal(size=m.nv), rng.normal(size=m.nv)
        mass = dynamics.mass_matrix(m, d, q)
        np.testing.assert_array_equal(mass, mass.T)
        assert np.linalg.eigvalsh(mass).min() > 0
        c = dynamics.coriolis_matrix(m, d, q, v)
        g = dynamics.gravity(m, d, q)
        tau = dynamics.inverse_dynamics(m, d, q, v, a)
        np.testing.assert_allclose(tau, mass @ a + c @ v + g, rtol=0, atol=1e-9)
        acc = dynamics.forward_dynamics(m, d, q, v, tau)
        assert np.abs(acc - a).max() <= 1e-9 * (1 + np.abs(a).max())
        h = 1e-6
        m_dot = (
            dynamics.mass_matrix(m, d, pin.integrate(m, q, h * v))
            - dynamics.mass_matrix(m, d, pin.integrate(m, q, -h * v))
        ) / (2 * h)
        skew = m_dot - 2 * c
        assert np.abs(skew + skew.T).max() <= 1e-8


def potential_energy(support: str, q: np.ndarray) -> float:
    """V = Σ m_c g z_M(p_c) (eq. 3.51 with the world vertical, E-7), from naodyn.models.dh and params — no URDF."""
    chain = dh.leg_chain(support)
    frames = chain.forward_kinematics(q)
    total = 0.0
    for mass in dh.lumped_masses(support):
        com, _ = dh.mass_in_frame(chain, mass)
        total += mass.mass * params.GRAVITY * (frames[mass.frame] @ np.r_[com, 1.0])[2]
    return total


@pytest.mark.parametrize("support", ["right", "left"])
def test_gravity_is_the_gradient_of_the_thesis_potential(support, rng):
    r = robot("thesis-legs", support)
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 12)
        grad = [
            (potential_energy(support, q + h * e) - potential_energy(support, q - h * e)) / (2 * h) for e in np.eye(12)
        ]
        np.testing.assert_allclose(dynamics.gravity(r.model, r.data, q), grad, rtol=0, atol=1e-8)


def test_static_gravity_torque_at_zero_matches_the_checked_values():
    """docs/thesis.md#values-gravity-zero: G(0) of the thesis model, N·m (3 decimals)."""
    r = robot("thesis-legs", "right")
    expected = [1.746, -0.006, -0.022, 0.000, -1.752, -0.000, -0.034, 0.013, -0.049, -0.069, -0.053, 0.007]
    np.testing.assert_allclose(dynamics.gravity(r.model, r.data, np.zeros(12)), expected, atol=5e-4)


def test_results_are_copies(rng):
    r = robot("thesis-legs")
    m, d = r.model, r.data
    q1, q2, v, a = (rng.normal(size=12) for _ in range(4))
    calls = [
        lambda q: dynamics.mass_matrix(m, d, q),
        lambda q: dynamics.coriolis_matrix(m, d, q, v),
        lambda q: dynamics.gravity(m, d, q),
        lambda q: dynamics.inverse_dynamics(m, d, q, v, a),
        lambda q: dynamics.forward_dynamics(m, d, q, v, a),
    ]
    for call in calls:
        first = call(q1)
        kept = first.copy()
        call(q2)
        np.testing.assert_array_equal(first, kept)


def test_lists_are_accepted_and_external_forces_pass_through(rng):
    r = robot("thesis-legs")
    m, d = r.model, r.data
    q, v, a = (rng.normal(size=12) for _ in range(3))
    np.testing.assert_allclose(
        dynamics.inverse_dynamics(m, d, list(q), list(v), list(a)), dynamics.inverse_dynamics(m, d, q, v, a)
    )
    np.testing.assert_allclose(dynamics.mass_matrix(m, d, list(q)), dynamics.mass_matrix(m, d, q))
    fext = [pin.Force.Zero() for _ in range(m.njoints)]
    fext[12] = pin.Force(np.array([0, 0, 10.0]), np.zeros(3))
    tau = dynamics.inverse_dynamics(m, d, q, v, a, fext)
    pin.computeJointJacobians(m, d, q)
    jac = pin.getJointJacobian(m, d, 12, pin.LOCAL)
    np.testing.assert_allclose(tau, dynamics.inverse_dynamics(m, d, q, v, a) - jac.T @ fext[12].vector, atol=1e-12)
    np.testing.assert_allclose(dynamics.forward_dynamics(m, d, q, v, tau, fext), a, atol=1e-8)


CALLS = {
    "mass_matrix": (lambda m, d, q, v: dynamics.mass_matrix(m, d, q), False),
    "gravity": (lambda m, d, q, v: dynamics.gravity(m, d, q), False),
    "coriolis_matrix": (lambda m, d, q, v: dynamics.coriolis_matrix(m, d, q, v), True),
    "inverse_dynamics": (lambda m, d, q, v: dynamics.inverse_dynamics(m, d, q, v, v), True),
    "forward_dynamics": (lambda m, d, q, v: dynamics.forward_dynamics(m, d, q, v, v), True),
}


@pytest.mark.parametrize("function", CALLS)
@pytest.mark.parametrize("coupled", [False, True])
def test_bad_input_names_the_argument(function, coupled):
    call, takes_v = CALLS[function]
    r = robot("thesis-legs", "right", coupled)
    m, d = r.model, r.data
    good, zero_v = np.full(m.nq, 0.1), np.zeros(m.nv)
    with pytest.raises(InvalidShape, match=rf"q has shape \(13,\); expected shape \({m.nq},\)"):
        call(m, d, np.zeros(13), zero_v)
    with pytest.raises(InvalidShape, match=rf"q has shape \(2, {m.nq}\)"):
        call(m, d, np.zeros((2, m.nq)), zero_v)
    np.testing.assert_allclose(call(m, d, good[:, None], zero_v), call(m, d, good, zero_v))  # a column is fine
    for index in (0, 3, m.nq - 1):
        for value, text in ((np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf")):
            bad = good.copy()
            bad[index] = value
            with pytest.raises(NonFiniteValue, match=rf"q\[{index}\] = {text} is not finite"):
                call(m, d, bad, zero_v)
            if takes_v:
                bad_v = zero_v.copy()
                bad_v[index] = value
                with pytest.raises(NonFiniteValue, match=rf"v\[{index}\] = {text} is not finite"):
                    call(m, d, good, bad_v)


@pytest.mark.parametrize("function", CALLS)
@pytest.mark.parametrize(
    ("name", "coupled"), [("thesis-legs", False), ("nao-h25-legs", True), ("nao-h25", False), ("nao-h25", True)]
)
def test_a_non_finite_entry_anywhere_in_the_inputs_is_refused(function, name, coupled):
    """The fast paths test one entry of the result (and q₁ for M) on a single-root model (module docstring of
    naodyn.dynamics.rigid_body): a NaN or inf in any entry of q — the free flyer's position and quaternion
    included — or of v (also the acceleration or torque here) is still refused, naming the entry."""
    call, takes_v = CALLS[function]
    r = robot(name, "left", coupled)
    m, d = r.model, r.data
    good = pin.neutral(m) if name == "nao-h25" else np.full(m.nq, 0.1)
    good_v = np.linspace(-0.5, 0.5, m.nv)
    assert np.isfinite(call(m, d, good, good_v)).all()
    for value, text in ((np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf")):
        for index in range(m.nq):
            bad = good.copy()
            bad[index] = value
            with pytest.raises(NonFiniteValue, match=rf"q\[{index}\] = {text} is not finite"):
                call(m, d, bad, good_v)
        for index in range(m.nv if takes_v else 0):
            bad_v = good_v.copy()
            bad_v[index] = value
            with pytest.raises(NonFiniteValue, match=rf"v\[{index}\] = {text} is not finite"):
                call(m, d, good, bad_v)
