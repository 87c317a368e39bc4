"""The symbolic cache's result check is two-sided: a cached function that computes wrong numbers in either direction
(a sign flip, x0.9, x1.1 of one output) is refused on load, and an edit far below the check's tolerance is not
(naodyn.dynamics.symbolic.cache, "Wrong numbers are caught by a check against an independent numeric evaluation").

The entry is edited as data (its straight-line outputs), so what is loaded is exactly the edited function; the
reference each load must reproduce is the same chain derived in memory, never cached.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import serial_chain
from naodyn.errors import UnusableCacheWarning
from naodyn.models import dh

#: A state where every output of the two-link chain is non-zero, for comparing loaded models with the reference.
STATE = ([0.3, -0.2], [1.0, 0.5], [0.1, 2.0])

#: The edits: how one output expression x of a cached function is replaced (valid grammar, valid JSON).
EDITS = {
    "sign-flipped": lambda x: ["neg", x],
    "x0.9": lambda x: ["prod", ["k", 0.9], "*", x],
    "x1.1": lambda x: ["prod", ["k", 1.1], "*", x],
}

#: (function, output index) edited: each torque, one mass-matrix entry (off-diagonal: symmetry broken too), one
#: gravity and one Coriolis term, and the potential energy (output 1 of ``energy``: K, V).
OUTPUTS = [("tau", 0), ("tau", 1), ("mass", 1), ("gravity", 1), ("coriolis", 0), ("energy", 1)]


def _chain(name: str = "oracle-cache") -> serial_chain.SerialChain:
    rows = [dh.DHJoint(np.pi / 2, 0.0, 0.0, 0.0), dh.DHJoint(0.0, 0.3, 0.0, 0.0)]  # a planar arm in a vertical plane
    bodies = [
        serial_chain.Body(1, 1.0, np.array([0.1, 0.0, 0.0]), np.eye(3) * 0.01),
        serial_chain.Body(2, 0.5, np.array([0.1, 0.02, 0.0]), np.eye(3) * 0.005),
    ]
    return serial_chain.dh_chain(name, rows, bodies)


@pytest.fixture(scope="module")
def reference() -> lagrange_cache.LagrangianModel:
    return lagrange_cache.load(_chain(), cache=False)


@pytest.fixture
def entry(tmp_path, monkeypatch):
    """A sound cache entry of the chain in a fresh folder: (chain, path, parsed entry)."""
    monkeypatch.setenv("NAODYN_CACHE_DIR", str(tmp_path / "cache"))
    chain = _chain()
    path = lagrange_cache.load(chain).path
    assert path is not None
    return chain, path, json.loads(path.read_text())


def _load(chain: serial_chain.SerialChain) -> tuple[lagrange_cache.LagrangianModel, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = lagrange_cache.load(chain)
    return model, [str(w.message) for w in caught if issubclass(w.category, UnusableCacheWarning)]


def _same(model: lagrange_cache.LagrangianModel, reference: lagrange_cache.LagrangianModel) -> None:
    np.testing.assert_array_equal(model.tau(*STATE), reference.tau(*STATE))
    np.testing.assert_array_equal(model.mass_matrix(STATE[0]), reference.mass_matrix(STATE[0]))
    np.testing.assert_array_equal(model.energy(*STATE[:2]), reference.energy(*STATE[:2]))


@pytest.mark.parametrize("function, output", OUTPUTS)
@pytest.mark.parametrize("edit", list(EDITS))
def test_a_wrong_cached_result_in_either_direction_is_refused(entry, reference, function, output, edit):
    """x0.9 and x1.1 move an output in opposite directions whatever its sign, and a sign flip moves it by twice its
    size: a one-sided check (model − reference > tol only) lets one of each pair through. Every edit is 10 % or
    more of a non-zero output, five orders above the check's 1e-6 relative tolerance."""
    chain, path, data = entry
    outputs = data["functions"][function]["outputs"]
    outputs[output] = EDITS[edit](outputs[output])
    path.write_text(json.dumps(data))
    model, warned = _load(chain)
    assert not model.loaded_from_cache, f"a {edit} {function}[{output}] was loaded from the cache"
    assert len(warned) == 1 and str(path) in warned[0], warned
    _same(model, reference)  # derived in memory instead: the right numbers


def test_an_edit_below_the_tolerance_is_accepted(entry, reference):
    """The other direction: the check does not refuse everything. τ₀ × (1 + 1e-12) is a relative change of 1e-12 of
    one torque, far below the 1e-6 relative tolerance of τ (finite differences of K and V in the reference), so the
    entry loads, and computes τ₀ within 1e-12 relative (plus round-off of the one extra product, 2 ulp)."""
    chain, path, data = entry
    outputs = data["functions"]["tau"]["outputs"]
    outputs[0] = ["prod", ["k", 1.0 + 1e-12], "*", outputs[0]]
    path.write_text(json.dumps(data))
    model, warned = _load(chain)
    assert model.loaded_from_cache and not warned, warned
    got, want = model.tau(*STATE)[0], reference.tau(*STATE)[0]
    assert got != want  # the edited entry is what was loaded
    assert abs(got - want) <= (1e-12 + 4 * np.finfo(float).eps) * abs(want)
