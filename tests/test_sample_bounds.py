"""The bound of the reference-sample check of every simulation: two samples (one step of dt) is the shortest run —
accepted by the whole-body run (joint-space and QP), the chain run and a batch of one walk — and one sample is
refused with one line naming the count and the bound."""

from __future__ import annotations

from dataclasses import fields, replace
from functools import cache

import numpy as np
import pytest

from naodyn import gait
from naodyn.errors import OutOfRange
from naodyn.sim import Walk, simulate, simulate_batch

REFUSED = "number of reference samples = 1 is out of range; valid: an integer >= 2"


@cache
def head(n: int) -> gait.References:
    """The first n samples (1 ms apart) of a one-step Table 6.1 walk for nao-h25-legs."""
    full = gait.references(replace(gait.TABLE_6_1, steps=1), 1e-3, "nao-h25-legs")
    arrays = {f.name: getattr(full, f.name) for f in fields(full) if isinstance(getattr(full, f.name), np.ndarray)}
    return replace(full, **{k: a[:n] for k, a in arrays.items() if a.shape[:1] == full.t.shape})


@pytest.mark.parametrize("controller", ["pid", "qp"])
def test_a_whole_body_run_of_two_samples_is_accepted_and_one_is_refused(controller):
    """Two samples: a run of two rows on the references' times, starting at their first posture (the robot is
    placed there exactly: 0 rad), its references the references' NAOqi angles."""
    refs = head(2)
    r = simulate(refs, controller, model="nao-h25")
    assert r.t.tolist() == refs.t.tolist() and r.legs.shape == (2, 12)
    assert np.array_equal(r.legs[0], refs.q_naoqi[0]) and np.array_equal(r.legs_ref, refs.q_naoqi)
    assert np.isfinite(r.legs).all()
    with pytest.raises(OutOfRange) as info:
        simulate(head(1), controller, model="nao-h25")
    assert str(info.value) == REFUSED


def test_a_chain_run_and_a_batch_walk_of_two_samples_are_accepted_alike_and_one_is_refused():
    """The batch of one walk is the single run (the same loop): equal arrays."""
    single = simulate(head(2))
    batch = simulate_batch([Walk(head(2))])
    assert len(single) == 2 and np.array_equal(single.q, batch.results[0].q)
    with pytest.raises(OutOfRange) as info:
        simulate(head(1))
    assert str(info.value) == REFUSED
    with pytest.raises(
        OutOfRange, match=r"^walks\[0\]: reference samples = 1 is out of range; valid: an integer >= 2$"
    ):
        simulate_batch([Walk(head(1))])
