"""The symbolic model of a small chain (two links, derived in about 2 s): LagrangianModel.tau_batch against the
single-state τ, the compiled namespace, the cache's reference check at its tolerances, and the times and flags a
loaded or derived model reports (naodyn.dynamics.symbolic.cache and .generated). Fast: every test shares one
derivation (module fixture) except the timing test, which needs its own."""

from __future__ import annotations

import json
import math
import time
from dataclasses import replace
from decimal import Decimal

import numpy as np
import pytest
from test_cache import two_link

from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import generated
from naodyn.dynamics.symbolic.entry_files import Unusable
from naodyn.dynamics.symbolic.reference import reference_errors
from naodyn.errors import InvalidShape

EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def model() -> generated.LagrangianModel:
    return lagrange_cache.load(two_link(), cache=False)


def states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (n, 2)), rng.uniform(-2, 2, (n, 2)), rng.uniform(-10, 10, (n, 2))


# ----------------------------------------------------------------------------------------------------------------
# tau_batch
# ----------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 7])
def test_tau_batch_is_the_single_state_tau_of_each_row(model, n):
    """Row i of the batch is τ(q_i, dq_i, ddq_i) of the single-state function (itself checked against Pinocchio's
    RNEA in test_cache.py and against the numeric reference below). The same straight-line code, NumPy's sin and
    cos instead of math's: each of its operations rounds to within eps, so the rows agree to operations x eps of the
    torques' scale. n = 2 (= dof) and 7 catch a batch transposed or its length taken from the wrong axis."""
    q, dq, ddq = states(n, seed=n)
    batch = model.tau_batch(q, dq, ddq)
    single = np.array([model.tau(q[i], dq[i], ddq[i]) for i in range(n)])
    assert batch.shape == (n, 2) and batch.dtype == np.float64
    scale = np.abs(single).max()
    np.testing.assert_allclose(batch, single, rtol=0, atol=model.operations["tau"] * EPS * scale)
    assert np.abs(single[:, 0] - single[:, 1]).max() > 1e-3  # the two joints' torques differ: a swap would show


def test_tau_batch_of_lists_and_of_unsigned_integers_is_that_of_their_values(model):
    """Any array-like of numbers is taken as float64: unsigned integers are not negated modulo 256 (-1 as 255), as
    they would be by the generated code's unary minus on a uint8 array."""
    q = np.array([[1, 2], [3, 0], [0, 1]], dtype=np.uint8)
    dq = np.array([[2, 1], [0, 3], [1, 1]], dtype=np.uint8)
    ddq = np.array([[5, 0], [1, 2], [7, 3]], dtype=np.uint8)
    expected = np.array([model.tau(q[i].astype(float), dq[i].astype(float), ddq[i].astype(float)) for i in range(3)])
    scale = np.abs(expected).max()
    tolerance = model.operations["tau"] * EPS * scale  # as above
    np.testing.assert_allclose(model.tau_batch(q, dq, ddq), expected, rtol=0, atol=tolerance)
    np.testing.assert_allclose(model.tau_batch(q.tolist(), dq.tolist(), ddq.tolist()), expected, rtol=0, atol=tolerance)


def test_tau_batch_of_a_resting_chain_is_its_gravity(model):
    """At rest (dq = ddq = 0) τ = G(q) (eq. 3.54), for every row."""
    q, _, _ = states(4, seed=11)
    zeros = np.zeros((4, 2))
    expected = np.array([model.gravity(row) for row in q])
    np.testing.assert_allclose(
        model.tau_batch(q, zeros, zeros), expected, rtol=0, atol=model.operations["tau"] * EPS * np.abs(expected).max()
    )


@pytest.mark.parametrize("bad", ["q", "dq", "ddq"])
@pytest.mark.parametrize(
    ("shape", "expected"), [((5, 3), (5, 2)), ((3, 1), (3, 2)), ((2,), (2, 2)), ((5, 2, 1), (5, 2)), ((), (0, 2))]
)
def test_tau_batch_names_the_array_of_the_wrong_shape(model, bad, shape, expected):
    """The error names the bad argument, its shape and the (rows, dof) expected: its own row count, this dof."""
    arrays = {"q": np.zeros((5, 2)), "dq": np.zeros((5, 2)), "ddq": np.zeros((5, 2))}
    arrays[bad] = np.zeros(shape)
    with pytest.raises(InvalidShape) as caught:
        model.tau_batch(arrays["q"], arrays["dq"], arrays["ddq"])
    assert (caught.value.what, caught.value.shape, caught.value.expected) == (bad, shape, expected)
    assert str(caught.value) == f"{bad} has shape {shape}; expected shape {expected}"


# ----------------------------------------------------------------------------------------------------------------
# compile_functions
# ----------------------------------------------------------------------------------------------------------------


def test_the_namespace_holds_each_function_and_its_batch_twin_by_name(model):
    """compile_functions' namespace: each generated function under its name, and ``<name>_batch`` — the same code
    with NumPy's sin, cos, sqrt — whose own name says which it is (as introspection and profilers show it)."""
    ns = model._ns
    for name in generated.FUNCTIONS:
        assert ns[name].__name__ == name
        assert ns[f"{name}_batch"].__name__ == f"{name}_batch"
        assert ns[f"{name}_batch"].__code__ is ns[name].__code__
    assert model.source.startswith("# generated by naodyn.dynamics.symbolic.lagrange (engine 2) for cache-test\n")


def test_the_batch_twins_compute_what_the_single_functions_do(model):
    """Each _batch function, given one state as length-1 columns, returns the single function's values."""
    q, dq, ddq = (a[0] for a in states(1, seed=5))
    args = {"q": q, "dq": dq, "ddq": ddq}
    for name, signature in generated.SIGNATURES.items():
        single = np.array(model._ns[name](*(args[a].tolist() for a in signature)), dtype=float)
        batch = model._ns[f"{name}_batch"](*(args[a][:, None] for a in signature))
        batch = np.array([np.broadcast_to(np.asarray(v, dtype=float), (1,))[0] for v in batch])
        assert batch.shape == single.shape == (generated.outputs(name, 2),)
        tolerance = max(model.operations[name], 1) * EPS * max(np.abs(single).max(), 1e-300)  # as above
        np.testing.assert_allclose(batch, single, rtol=0, atol=tolerance, err_msg=name)


def test_outputs_counts_each_function_s_values():
    """τ, C, G: one per joint; M: dof x dof entries; energy: K and V."""
    assert [generated.outputs(name, 3) for name in generated.FUNCTIONS] == [3, 9, 3, 3, 2]


# ----------------------------------------------------------------------------------------------------------------
# The cache's reference check at its tolerances (1e-9 for K, V, M; 1e-6 for G, C, tau)
# ----------------------------------------------------------------------------------------------------------------


def scaled(model: generated.LagrangianModel, what: str, factor: float) -> generated.LagrangianModel:
    """``model`` with the quantity ``what`` (K, V, M, G, C or tau) multiplied by ``factor``."""
    ns = dict(model._ns)
    if what in ("K", "V"):
        real = ns["energy"]
        index = "KV".index(what)
        ns["energy"] = lambda q, dq: tuple(v * factor if i == index else v for i, v in enumerate(real(q, dq)))
    else:
        name = {"M": "mass", "G": "gravity", "C": "coriolis", "tau": "tau"}[what]
        real_fn = ns[name]
        ns[name] = lambda *args: tuple(v * factor for v in real_fn(*args))
    return replace(model, _ns=ns)


def test_the_untouched_model_is_accepted_well_within_the_tolerances(model):
    """The margin the boundary cases below rely on: exact quantities agree to rounding (< 1e-12, far below the
    1e-9 scaled in), differences to the central differences' truncation (< 1e-8, below the 1e-7 scaled in)."""
    errors = reference_errors(model, two_link())
    assert all(errors[w] < 1e-12 for w in "KVM"), errors
    assert all(errors[w] < 1e-8 for w in ("G", "C", "tau")), errors
    lagrange_cache._check_results(model, two_link())


@pytest.mark.parametrize("what", ["K", "V", "M"])
def test_an_exact_quantity_off_by_1e_7_is_refused_and_by_1e_11_accepted(model, what):
    chain = two_link()
    with pytest.raises(Unusable, match=rf"^its {what} differs from the numeric evaluation of the chain by 1\.0e-07"):
        lagrange_cache._check_results(scaled(model, what, 1 + 1e-7), chain)
    lagrange_cache._check_results(scaled(model, what, 1 + 1e-11), chain)


@pytest.mark.parametrize("what", ["G", "C", "tau"])
def test_a_differenced_quantity_off_by_1e_5_is_refused_and_by_1e_7_accepted(model, what):
    chain = two_link()
    with pytest.raises(Unusable, match=rf"^its {what} differs from the numeric evaluation of the chain by 1\.0e-05"):
        lagrange_cache._check_results(scaled(model, what, 1 + 1e-5), chain)
    lagrange_cache._check_results(scaled(model, what, 1 + 1e-7), chain)


def test_a_non_finite_result_is_refused(model):
    with pytest.raises(Unusable, match=r"^its G differs .* by inf"):
        lagrange_cache._check_results(scaled(model, "G", math.inf), two_link())


# ----------------------------------------------------------------------------------------------------------------
# Times and flags of a derived, written and loaded model
# ----------------------------------------------------------------------------------------------------------------


def test_build_seconds_is_the_time_the_derivation_and_compilation_took(monkeypatch):
    """Bounded by the wall-clock time of the load around it: the family's derivation on the first load; a second
    chain of the same family takes the derivation's seconds plus its own binding and compilation."""
    monkeypatch.setattr(lagrange_cache, "_families", {})  # derive afresh
    chain = two_link("timed")
    start = time.perf_counter()
    first = lagrange_cache.load(chain, cache=False)
    first_wall = time.perf_counter() - start
    derived = lagrange_cache._families[chain.family()].seconds
    assert 0 < derived <= first.build_seconds <= first_wall
    start = time.perf_counter()
    second = lagrange_cache.load(chain, cache=False)
    second_wall = time.perf_counter() - start
    assert second_wall < derived  # not derived again
    assert derived < second.build_seconds <= derived + second_wall


def test_a_derived_model_is_not_from_the_cache_and_a_loaded_one_is(tmp_path, monkeypatch, model):
    """``loaded_from_cache`` is a bool (the dataclass's type): False when derived, whether or not it was written,
    True when read; a read model's build time is 0, and the entry records the derivation's."""
    monkeypatch.setenv("NAODYN_CACHE_DIR", str(tmp_path / "cache"))
    assert model.loaded_from_cache is False and model.path is None
    written = lagrange_cache.load(two_link())
    assert written.loaded_from_cache is False and written.path.is_file() and written.build_seconds > 0
    entry = json.loads(written.path.read_text())
    assert entry["build_seconds"] == written.build_seconds
    assert (entry["chain"], entry["dof"], entry["engine"]) == ("cache-test", 2, lagrange_cache.ENGINE_VERSION)
    assert entry["operations"] == written.operations == model.operations
    loaded = lagrange_cache.load(two_link())
    assert loaded.loaded_from_cache is True and loaded.build_seconds == 0.0 and loaded.path == written.path
    assert "loaded_from_cache=True" in repr(loaded) and "loaded_from_cache=False" in repr(written)


@pytest.mark.parametrize(
    "axis", [(0, 0, 1), (Decimal(0), Decimal(0), Decimal(1)), np.array([0.0, 0.0, 1.0], dtype=np.float32)]
)
def test_the_reference_reads_a_height_axis_as_the_derivation_does(model, axis):
    """SerialChain.up() reads ``height_axis`` as float64 whatever numbers it is given (ints, Decimals, float32), so
    the reference check must read it the same way or it would refuse every entry of such a chain. An axis equal to
    −g/|g| = e_z measures the heights gravity does: the gravity-derived model passes the check of that chain, to
    the same tolerances (1e-12 exact, 1e-8 differenced) as above."""
    chain = replace(two_link(), height_axis=axis)
    np.testing.assert_array_equal(chain.up(), [0.0, 0.0, 1.0])
    errors = reference_errors(model, chain)
    assert all(errors[w] < 1e-12 for w in "KVM"), errors
    assert all(errors[w] < 1e-8 for w in ("G", "C", "tau")), errors
