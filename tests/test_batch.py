"""naodyn.sim.batch: K walks in lockstep equal K single runs of naodyn.sim.chain.simulate (to 1e-9 rad), with
their own gaits, switch times, gains, initial errors and plant perturbations; a diverging walk stops alone; the
mass and CoM perturbation is checked against Pinocchio's own totals and a finite-difference gravity.

Walks are one step long (two support phases) at dt = 1 ms, some with a shorter single support so the switches fall
at different samples.
"""

from __future__ import annotations

import re
from dataclasses import replace
from functools import cache

import numpy as np
import pinocchio as pin
import pytest

from naodyn import gait, validation
from naodyn.errors import InvalidShape, NearSingular, NotBatched, OutOfRange, SimulationDiverged, TooLarge
from naodyn.models import load
from naodyn.sim import batch
from naodyn.sim import chain as sim


@cache
def walk_refs(t1: float = 0.5, f_c: float = 0.04, first: str = "right", error: float = 0.0) -> gait.References:
    """A one-step Table 6.1 walk with single support ``t1`` (s) and lateral shift ``f_c``; ``error`` (rad) added to
    every joint of the first sample (the initial state)."""
    refs = gait.references(replace(gait.TABLE_6_1, steps=1, T1=t1, f_c=f_c, first_support=first), dt=1e-3)
    if error:
        q = refs.q_ref.copy()
        q[0] += error * np.linspace(1.0, -1.0, q.shape[1])
        refs = replace(refs, q_ref=q)
    return refs


WALKS = [
    batch.Walk(walk_refs()),
    batch.Walk(walk_refs(0.6, 0.02, error=0.01), (1.5, 0.8, 1.2), 1.1, (0.01, -0.005, 0.002)),
    batch.Walk(walk_refs(0.8, first="left"), mass_factor=0.9, com_offset=(-0.01, 0.01, 0.0)),
    batch.Walk(walk_refs(0.5, 0.03, error=-0.005), gains=(0.7, 1.3, 1.0)),
]


def single(w: batch.Walk, controller: str, integrator: str):
    return sim.simulate(
        "thesis-legs",
        w.references,
        controller,
        integrator=integrator,
        gains=w.gains,
        mass_factor=w.mass_factor,
        com_offset=w.com_offset,
    )


@pytest.mark.parametrize(
    ("controller", "integrator", "threads"), [("pid", "auto", 2), ("pd-gravity", "implicit-pd", 1)]
)
def test_batch_equals_single_runs(controller: str, integrator: str, threads: int):
    """Measured: 4e-16 rad in q, 2e-14 N·m in τ."""
    walks = WALKS if controller == "pid" else [replace(w, gains=(w.gains[0], w.gains[1], 1.0)) for w in WALKS]
    results = batch.simulate_batch("thesis-legs", walks, controller, integrator, threads=threads)
    assert len({tuple(w.references.switches) for w in walks}) == 3  # switches at three different times
    for w, r in zip(walks, results):
        assert not isinstance(r, SimulationDiverged)
        s = single(w, controller, "implicit-pd")
        assert r.q.shape == s.q.shape
        assert np.abs(r.q - s.q).max() <= 1e-9
        assert np.abs(r.v - s.v).max() <= 1e-7
        assert np.abs(r.tau - s.tau).max() <= 1e-6
        assert np.allclose(r.zmp, s.zmp, atol=1e-9, equal_nan=True)
        assert r.controller == s.controller


def test_a_diverging_walk_stops_alone():
    """Explicit Euler: the thesis gains diverge within a few ms (as in the single loop), gains 2e-4 times theirs
    do not; the diverged walk gets the single run's error, the others their single results."""
    soft = (2e-4, 2e-4, 1.0)
    walks = [
        batch.Walk(walk_refs(), soft),
        batch.Walk(walk_refs(0.6), (1.0, 1.0, 1.0)),
        batch.Walk(walk_refs(0.8, first="left"), (3e-4, 2e-4, 1.0), mass_factor=1.05),
    ]
    results = batch.simulate_batch("thesis-legs", walks, "pd-gravity", "explicit-euler", threads=2)
    assert isinstance(results[1], SimulationDiverged)
    with pytest.raises(SimulationDiverged) as alone:
        single(walks[1], "pd-gravity", "explicit-euler")
    assert (results[1].time, results[1].joint) == (alone.value.time, alone.value.joint)
    for i in (0, 2):
        r, s = results[i], single(walks[i], "pd-gravity", "explicit-euler")
        assert not isinstance(r, SimulationDiverged)
        assert np.abs(r.q - s.q).max() <= 1e-9


def test_mass_and_com_perturbation_of_the_model():
    """perturb: total mass × f (computeTotalMass); the CoM moves by Σ m_i R_i δ / Σ m_i (centerOfMass); gravity
    torque × f for a mass factor alone, and for an offset the finite-difference gradient of the potential
    V = −Σ f·m_i g·p_i(q), p_i the shifted CoMs placed by forward kinematics alone."""
    nominal = load("thesis-legs", "right").model
    f, delta = 1.3, np.array([0.01, -0.02, 0.005])
    model = sim.perturb(nominal, f, tuple(delta))
    assert sim.perturb(nominal, 1.0, (0.0, 0.0, 0.0)) is nominal
    assert pin.computeTotalMass(model) == pytest.approx(f * pin.computeTotalMass(nominal), rel=1e-14)
    q = walk_refs().q_ref[300]
    data, nominal_data = model.createData(), nominal.createData()
    com, com_nominal = pin.centerOfMass(model, data, q), pin.centerOfMass(nominal, nominal_data, q)
    masses = np.array([i.mass for i in nominal.inertias])
    shift = sum(m * nominal_data.oMi[i].rotation @ delta for i, m in enumerate(masses)) / masses.sum()
    assert np.allclose(com - com_nominal, shift, atol=1e-14)
    scaled = sim.perturb(nominal, f, (0.0, 0.0, 0.0))
    g_nominal = pin.computeGeneralizedGravity(nominal, nominal.createData(), q)
    assert np.allclose(pin.computeGeneralizedGravity(scaled, scaled.createData(), q), f * g_nominal, atol=1e-12)

    def potential(x: np.ndarray) -> float:
        d = nominal.createData()
        pin.forwardKinematics(nominal, d, x)
        g = nominal.gravity.linear
        return -sum(f * m * g @ d.oMi[i].act(nominal.inertias[i].lever + delta) for i, m in enumerate(masses))

    h = 1e-6
    fd = np.array([(potential(q + h * e) - potential(q - h * e)) / (2 * h) for e in np.eye(len(q))])
    g_model = pin.computeGeneralizedGravity(model, data, q)
    assert np.allclose(g_model, fd, atol=1e-6)
    assert np.abs(g_model - f * g_nominal).max() > 1e-3  # the offset changes the gravity torque


def test_perturbations_change_the_walk_and_defaults_do_not():
    refs = walk_refs()
    base = sim.simulate("thesis-legs", refs)
    same = sim.simulate("thesis-legs", refs, gains=(1, 1, 1), mass_factor=1.0, com_offset=(0, 0, 0))
    assert np.array_equal(base.q, same.q)
    heavy = sim.simulate("thesis-legs", refs, mass_factor=1.2)
    shifted = sim.simulate("thesis-legs", refs, com_offset=(0.01, 0.0, 0.0))
    stiff = sim.simulate("thesis-legs", refs, gains=(2.0, 1.0, 1.0))
    for other in (heavy, shifted, stiff):
        assert np.abs(other.q - base.q).max() > 1e-6


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gains": (0.0, 1.0, 1.0)}, "gain factor on K_p = 0.0 is out of range; valid: (0, 100]"),
        ({"gains": (1.0, 101.0, 1.0)}, "gain factor on K_v = 101"),
        ({"mass_factor": 0.0}, "mass_factor = 0.0 is out of range; valid: (0, 10]"),
        ({"mass_factor": 11}, "mass_factor = 11"),
        ({"com_offset": (0.0, 0.2, 0.0)}, "com_offset[1] = 0.2 is out of range; valid: [-0.1, 0.1] m"),
    ],
)
def test_bad_perturbations_are_refused_by_both_loops(kwargs: dict, message: str):
    with pytest.raises(OutOfRange, match=re.escape(message)):
        sim.simulate("thesis-legs", walk_refs(), **kwargs)
    with pytest.raises(OutOfRange, match=re.escape(message)):
        batch.simulate_batch("thesis-legs", [batch.Walk(walk_refs(), **kwargs)])


def test_bad_batches_are_refused():
    w = batch.Walk(walk_refs())
    with pytest.raises(InvalidShape, match="gains"):
        batch.simulate_batch("thesis-legs", [batch.Walk(walk_refs(), gains=(1.0, 1.0))])  # type: ignore[arg-type]
    with pytest.raises(NotBatched, match="computed-torque"):
        batch.simulate_batch("thesis-legs", [w], "computed-torque")
    with pytest.raises(NotBatched, match="rk4"):
        batch.simulate_batch("thesis-legs", [w], integrator="rk4")
    with pytest.raises(OutOfRange, match="number of walks"):
        batch.simulate_batch("thesis-legs", [])
    with pytest.raises(OutOfRange, match=r"walks\[1\]"):
        batch.simulate_batch("thesis-legs", [w, walk_refs()])  # type: ignore[list-item]
    coarse = gait.references(replace(gait.TABLE_6_1, steps=1), dt=2e-3)
    with pytest.raises(OutOfRange, match="one time grid"):
        batch.simulate_batch("thesis-legs", [w, batch.Walk(coarse)])
    with pytest.raises(OutOfRange, match="threads"):
        batch.simulate_batch("thesis-legs", [w], threads=0)
    with pytest.raises(OutOfRange, match="no gain ki"):
        batch.simulate_batch("thesis-legs", [batch.Walk(walk_refs(), gains=(1.0, 1.0, 2.0))], "pd-gravity")


@pytest.mark.parametrize("controller", ["pid", "pd-gravity"])
def test_saturated_walks_equal_their_single_runs(controller: str):
    """Saturated thesis gains chatter at the torque limits, a chaotic run that amplifies a last-bit difference to
    O(1): the batch and the single loop use the same ABA (WORLD convention), so they still agree (measured: 0)."""
    walks = [batch.Walk(walk_refs(), mass_factor=0.95), batch.Walk(walk_refs(0.6, 0.02, first="left"))]
    results = batch.simulate_batch("thesis-legs", walks, controller, "implicit-pd", saturate=True)
    for w, r in zip(walks, results):
        s = sim.simulate(
            "thesis-legs", w.references, controller, integrator="implicit-pd", saturate=True, mass_factor=w.mass_factor
        )
        assert not isinstance(r, SimulationDiverged)
        assert np.abs(r.q - s.q).max() <= 1e-9


def test_a_walk_that_cannot_switch_support_stops_alone():
    """A soft walk whose knee stretches at its switch (NearSingular, as its single run raises) stops with that
    error; the other walk of the batch ends with its single result."""

    def refs(t1: float) -> gait.References:
        params = replace(gait.TABLE_6_1, steps=2, T1=t1, f_c=0.04, first_support="left")
        return gait.references(params, 2e-3, "thesis-legs")

    walks = [batch.Walk(refs(0.5)), batch.Walk(refs(0.7), mass_factor=0.8, com_offset=(-0.01, 0.01, 0.0))]
    results = batch.simulate_batch("thesis-legs", walks, "pd-gravity", "implicit-pd", saturate=True)
    with pytest.raises(NearSingular) as alone:
        sim.simulate(
            "thesis-legs",
            walks[1].references,
            "pd-gravity",
            integrator="implicit-pd",
            saturate=True,
            mass_factor=0.8,
            com_offset=(-0.01, 0.01, 0.0),
        )
    assert isinstance(results[1], NearSingular) and str(results[1]) == str(alone.value)
    good = sim.simulate("thesis-legs", walks[0].references, "pd-gravity", integrator="implicit-pd", saturate=True)
    assert np.abs(results[0].q - good.q).max() <= 1e-9


def test_the_sample_cap_applies_to_each_walk_as_to_a_single_run():
    """Each walk's arrays are allocated apart, so the cap bounds each walk (as one run), not the batch's sum: a sweep's
    success does not depend on its chunk size."""
    walks = [batch.Walk(walk_refs()), batch.Walk(walk_refs(0.6))]
    n = max(len(w.references.t) for w in walks)
    with validation.sample_cap(n):
        assert len(batch.simulate_batch("thesis-legs", walks, "pid")) == 2  # the sum, 2n, is beyond the cap
    with validation.sample_cap(n - 1), pytest.raises(TooLarge, match="walk 1 of the batch"):
        batch.simulate_batch("thesis-legs", [batch.Walk(walk_refs(0.5, 0.03)), walks[1]], "pid")
