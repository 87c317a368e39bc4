"""The symbolic model of a small chain (two links, derived in about 2 s): LagrangianModel.tau_batch against the
single-state τ, the compiled namespace, the cache's reference check at its tolerances, and the times and flags a
loaded or derived model reports (naodyn.dynamics.symbolic.cache and .generated). Fast: every test shares one
derivation (module fixture) except the timing test, which needs its own."""

from __future__ import annotations

import errno
import json
import math
import os
import stat
import time
import warnings
from array import array
from dataclasses import replace
from decimal import Decimal
from pathlib import Path

import numpy as np
import pytest
from test_cache import two_link

import naodyn
from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import entry_files, generated, serial_chain
from naodyn.dynamics.symbolic.entry_files import Unusable
from naodyn.dynamics.symbolic.reference import reference_errors
from naodyn.errors import InvalidShape, NonFiniteValue, UnusableCacheWarning
from naodyn.models import dh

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
        assert ns[name].__code__.co_filename == generated.FILENAME  # fixed, never the chain's name
    # The source: the fixed header, then the functions; the chain's name is data (model.name), not source text.
    assert model.source.startswith(generated.HEADER + "\n") and model.name == "cache-test"
    assert "cache-test" not in model.source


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
    """The margin the boundary cases below rely on. K, V, M are computed two ways in float64: they agree to
    rounding, a few hundred operations x eps = 2.2e-16, so < 1e-12 (far below the 1e-9 scaled in). G, C, τ are
    compared with central differences of step h = 1e-5: truncation h² x (third derivative, O(1) for these unit-size
    links) ~ 1e-10, plus rounding eps x |V| / h ~ 1e-11, so < 1e-8 (below the 1e-7 scaled in)."""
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


# ----------------------------------------------------------------------------------------------------------------
# The cache's folder, entry names, entry layout and header checks (the two-link family derived once, above)
# ----------------------------------------------------------------------------------------------------------------


@pytest.fixture
def folder(tmp_path, monkeypatch, model):
    """A fresh cache folder for one test (``model``: the two-link family is derived, so a load only binds it)."""
    path = tmp_path / "cache"
    monkeypatch.setenv("NAODYN_CACHE_DIR", str(path))
    return path


def test_the_cache_folder_follows_the_environment(tmp_path, monkeypatch):
    """$NAODYN_CACHE_DIR if set and not empty, else $XDG_CACHE_HOME/naodyn if set and not empty, else
    ~/.cache/naodyn (the module docstring)."""
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setenv("NAODYN_CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert lagrange_cache.cache_dir() == tmp_path / "mine"
    monkeypatch.setenv("NAODYN_CACHE_DIR", "")
    assert lagrange_cache.cache_dir() == tmp_path / "xdg" / "naodyn"
    monkeypatch.delenv("NAODYN_CACHE_DIR")
    assert lagrange_cache.cache_dir() == tmp_path / "xdg" / "naodyn"
    monkeypatch.setenv("XDG_CACHE_HOME", "")
    assert lagrange_cache.cache_dir() == tmp_path / "home" / ".cache" / "naodyn"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert lagrange_cache.cache_dir() == tmp_path / "home" / ".cache" / "naodyn"


@pytest.mark.parametrize(
    ("name", "stem"),
    [
        ("thesis right", "thesis_right"),
        ("../../etc/passwd", "______etc_passwd"),  # never outside the folder
        ("a-b_c.d", "a-b_c_d"),
        ("x" * 100, "x" * 60),
    ],
)
def test_an_entry_s_file_is_its_chain_s_name_made_safe_and_its_key(folder, name, stem):
    chain = replace(two_link(), name=name)
    path = lagrange_cache._path(chain)
    assert path.parent == folder
    assert path.name == f"{stem}-{lagrange_cache.cache_key(chain)[:16]}.json"


def one_cache_warning(caught) -> str:
    ours = [w for w in caught if issubclass(w.category, UnusableCacheWarning)]
    assert len(ours) == 1 and len(caught) == 1, [str(w.message) for w in caught]
    # stacklevel: the warning points at the caller of load, outside naodyn (here this file; under mutmut's
    # trampolines, mutmut's own file, which calls naodyn's functions), never at naodyn's cache module itself
    package = Path(naodyn.__file__).resolve().parent
    assert not Path(ours[0].filename).resolve().is_relative_to(package), ours[0].filename
    return str(ours[0].message)


def test_the_warning_of_a_refused_entry_says_why_and_that_it_was_rewritten(folder):
    path = lagrange_cache.load(two_link()).path
    os.chmod(path, 0o606)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = lagrange_cache.load(two_link())
    assert one_cache_warning(caught) == (
        f"naodyn cache entry {path} not used: the entry is writable by group or others (mode 0606); "
        "the model was derived in memory (the entry was rewritten)"
    )
    assert model.path == path and model.loaded_from_cache is False
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600


def test_the_warning_of_a_refused_folder_says_why_and_that_nothing_was_written(folder):
    folder.mkdir()
    os.chmod(folder, 0o770)
    path = lagrange_cache._path(two_link())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = lagrange_cache.load(two_link())
    assert one_cache_warning(caught) == (
        f"naodyn cache entry {path} not used: the folder is writable by group or others (mode 0770); if nobody "
        f"else could ever write it, `chmod go-w {folder}` makes it usable; the model was derived in memory "
        "(nothing was written)"
    )
    assert model.path is None and os.listdir(folder) == []


def test_a_write_that_fails_after_a_refused_entry_names_both_reasons(folder, monkeypatch):
    path = lagrange_cache.load(two_link()).path
    path.write_text("{}")

    def full(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(entry_files.os, "replace", full)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = lagrange_cache.load(two_link())
    assert one_cache_warning(caught) == (
        f"naodyn cache entry {path} not used: it is not a {lagrange_cache.FORMAT} entry; the entry cannot be "
        f"written ({os.strerror(errno.ENOSPC)}); the model was derived in memory (nothing was written)"
    )
    assert model.path is None and path.read_text() == "{}"


def test_the_entry_is_compact_json_of_the_documented_fields(folder, model):
    written = lagrange_cache.load(two_link())
    raw = written.path.read_bytes()
    entry = json.loads(raw)
    assert raw == json.dumps(entry, separators=(",", ":")).encode()  # compact: no spaces
    assert list(entry) == [
        "format", "engine", "key", "naodyn", "chain", "dof", "build_seconds", "operations", "functions",
    ]  # fmt: skip
    assert entry["format"] == "naodyn-lagrange-straight-line" and entry["naodyn"] == naodyn.__version__
    assert entry["key"] == lagrange_cache.cache_key(two_link()) and entry["build_seconds"] == written.build_seconds
    assert list(entry["functions"]) == list(generated.FUNCTIONS)


def reread(path: Path, edit) -> tuple[generated.LagrangianModel, list[str]]:
    """Edit the entry at ``path`` (a function of its dict), load it again: the model and the warnings' texts."""
    entry = json.loads(path.read_text())
    edit(entry)
    path.write_text(json.dumps(entry))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = lagrange_cache.load(two_link())
    return model, [str(w.message) for w in caught]


@pytest.mark.parametrize(
    ("field", "value"), [("engine", 1), ("engine", "2"), ("dof", 3), ("key", "0" * 64), ("format", "other")]
)
def test_an_entry_with_one_wrong_header_field_is_refused(folder, field, value):
    """Each of format, engine, key and dof is checked on its own (a wrong one alone is enough)."""
    path = lagrange_cache.load(two_link()).path
    model, texts = reread(path, lambda e: e.__setitem__(field, value))
    reason = (
        f"it is not a {lagrange_cache.FORMAT} entry"
        if field == "format"
        else "its key, engine version or dof is not this chain's"
    )
    assert len(texts) == 1 and f"not used: {reason}; the model" in texts[0], texts
    assert model.loaded_from_cache is False


@pytest.mark.parametrize(
    ("edit", "reason"),
    [
        (lambda e: e.__setitem__("operations", [1, 2]), "it lacks operations or functions"),
        (lambda e: e.pop("functions"), "it lacks operations or functions"),
        (
            lambda e: e["operations"].pop("mass"),
            "it does not hold exactly the functions tau, mass, coriolis, gravity, energy",
        ),
        (lambda e: e["operations"].__setitem__("extra", 1), "it does not hold exactly the functions"),
        (lambda e: e["operations"].__setitem__("gravity", -1), "its operation counts are not non-negative ints"),
        (lambda e: e["operations"].__setitem__("gravity", 5.0), "its operation counts are not non-negative ints"),
        (lambda e: e["operations"].__setitem__("gravity", True), "its operation counts are not non-negative ints"),
        (lambda e: e.__setitem__("functions", "x"), "it lacks operations or functions"),
    ],
)
def test_an_entry_with_wrong_operations_or_functions_is_refused(folder, edit, reason):
    path = lagrange_cache.load(two_link()).path
    model, texts = reread(path, edit)
    assert len(texts) == 1 and f"not used: {reason}" in texts[0], texts
    assert model.loaded_from_cache is False


def test_an_entry_whose_operation_count_is_zero_is_read(folder):
    """0 is a count (a function of constants has no operations): only negative or non-int counts are refused."""
    path = lagrange_cache.load(two_link()).path
    model, texts = reread(path, lambda e: e["operations"].__setitem__("gravity", 0))
    assert texts == [] and model.loaded_from_cache is True and model.operations["gravity"] == 0


def test_a_long_refusal_is_cut_to_200_characters(folder, monkeypatch):
    """An exception the entry makes the compiler (here: a planted one) raise is named with its first 200
    characters; the model is then compiled again, successfully, from the derivation."""
    path = lagrange_cache.load(two_link()).path
    real = lagrange_cache.compile_functions
    calls = []

    def failing_once(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise ValueError("y" * 500)
        return real(*args, **kwargs)

    monkeypatch.setattr(lagrange_cache, "compile_functions", failing_once)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = lagrange_cache.load(two_link())
    assert one_cache_warning(caught).startswith(
        f"naodyn cache entry {path} not used: it was refused: ValueError: {'y' * 200}; the model"
    )
    assert len(calls) == 2 and model.loaded_from_cache is False and model.source.startswith(generated.HEADER)


# ----------------------------------------------------------------------------------------------------------------
# The families kept, and prepare
# ----------------------------------------------------------------------------------------------------------------


def fake_family(tag: float) -> lagrange_cache.Family:
    return lagrange_cache.Family({}, {}, tag)


def test_at_most_eight_families_are_kept_the_oldest_dropped_first(monkeypatch):
    monkeypatch.setattr(lagrange_cache, "_families", {})
    for i in range(8):
        lagrange_cache._remember(f"f{i}", fake_family(i))
    assert list(lagrange_cache._families) == [f"f{i}" for i in range(8)]
    lagrange_cache._remember("f8", fake_family(8))
    lagrange_cache._remember("f9", fake_family(9))
    assert list(lagrange_cache._families) == [f"f{i}" for i in range(2, 10)]
    assert lagrange_cache._families["f9"].seconds == 9


def test_prepare_derives_nothing_for_one_family_one_worker_or_chains_with_entries(folder, monkeypatch):
    """Only two or more families without an entry, not derived in this process, with two or more workers, go to
    worker processes; here nothing does, so nothing is derived (a derivation would take seconds and be kept)."""
    monkeypatch.setattr(lagrange_cache, "_families", {})
    a, b = two_link("prep-a"), replace(two_link("prep-b"), free=(("com", 1, 1),))
    assert a.family() != b.family()
    lagrange_cache.prepare([a], workers=4)  # one family
    lagrange_cache.prepare([a, b], workers=1)  # one worker
    assert lagrange_cache._families == {}
    folder.mkdir(mode=0o700)
    lagrange_cache._path(b).write_text("{}")  # b has an entry (sound or not: load decides)
    lagrange_cache.prepare([a, b], workers=4)
    assert lagrange_cache._families == {}
    lagrange_cache._families[b.family()] = fake_family(0)  # b derived here already, a's entry absent
    lagrange_cache._path(b).unlink()
    lagrange_cache.prepare([a, b, a], workers=4)  # a twice: still one family
    assert list(lagrange_cache._families) == [b.family()]


def test_each_model_has_its_own_operation_counts(model):
    """A model's ``operations`` is its own dict: changing one model's does not change its family's or the next
    model's."""
    counts = dict(model.operations)
    first = lagrange_cache.load(two_link(), cache=False)
    first.operations["tau"] = -1
    second = lagrange_cache.load(two_link(), cache=False)
    assert second.operations == counts and model.operations == counts


class Recording:
    """A model that records the states reference_errors evaluates it at, and answers as ``model`` does."""

    def __init__(self, model: generated.LagrangianModel):
        self.model, self.calls = model, []

    def __getattr__(self, name: str):
        method = getattr(self.model, name)

        def recorded(*args):
            self.calls.append((name, [np.array(a, dtype=float) for a in args]))
            return method(*args)

        return recorded


def test_the_reference_state_is_seeded_and_spans_the_documented_ranges(model):
    """reference_errors evaluates every function at ONE state drawn from its seed (θ in [−π, π], θ̇ in [−2, 2], θ̈ in
    [−10, 10], its docstring): the same seed the same state and errors (seed 0 by default), another seed another
    state; over 100 seeds (200 draws of each) the draws stay inside each range and reach within 5 % of both ends
    (the chance that 200 uniform draws miss one end's 5 % is 0.95^200 < 4e-5; the seeds are fixed, so the test is
    repeatable)."""
    chain = two_link()
    states = []
    for seed in range(100):
        recording = Recording(model)
        errors = reference_errors(recording, chain, seed=seed)
        assert {name for name, _ in recording.calls} == {"energy", "mass_matrix", "gravity", "coriolis", "tau"}
        state = dict(zip(("q", "dq", "ddq"), next(args for name, args in recording.calls if name == "tau")))
        for name, args in recording.calls:  # every function at the same state
            for given, what in zip(args, generated.SIGNATURES["mass" if name == "mass_matrix" else name]):
                np.testing.assert_array_equal(given, state[what], err_msg=name)
        states.append(state)
        if seed == 0:
            assert errors == reference_errors(model, chain) == reference_errors(model, chain, seed=0)
    assert not np.array_equal(states[0]["q"], states[1]["q"])
    for what, bound in (("q", np.pi), ("dq", 2.0), ("ddq", 10.0)):
        drawn = np.concatenate([s[what] for s in states])
        assert drawn.shape == (200,)
        assert -bound <= drawn.min() < -0.9 * bound and 0.9 * bound < drawn.max() <= bound, what


@pytest.fixture(scope="module")
def flat() -> tuple[serial_chain.SerialChain, generated.LagrangianModel]:
    """A horizontal two-link arm (both axes vertical, the masses at height 0): G ≡ 0 and V ≡ 0."""
    rows = [dh.DHJoint(0.0, 0.0, 0.0, 0.0), dh.DHJoint(0.0, 0.3, 0.0, 0.0)]
    bodies = [
        serial_chain.Body(1, 1.0, np.array([0.1, 0, 0]), np.eye(3) * 0.01),
        serial_chain.Body(2, 0.5, np.array([0.1, 0.02, 0]), np.eye(3) * 0.005),
    ]
    chain = serial_chain.dh_chain("flat", rows, bodies)
    return chain, lagrange_cache.load(chain, cache=False)


def test_a_zero_quantity_is_compared_against_1e_9_of_the_largest_reference_value(flat):
    """G ≡ 0 here, so its error is |G_model| / (1e-9 x the largest reference value L) (the docstring: a zero
    quantity is compared absolutely). L is taken from the model's own values at the check's state, which agree with
    the reference's to 1e-6 relative — far inside the factor 10 either side of the 1e-6 limit used here: a G of
    1e-7 x 1e-9 L is accepted, one of 1e-5 x 1e-9 L refused."""
    chain, model = flat
    errors = reference_errors(model, chain)
    assert errors["G"] == 0.0 and errors["V"] == 0.0, errors
    recording = Recording(model)
    reference_errors(recording, chain)
    q, dq, ddq = next(args for name, args in recording.calls if name == "tau")
    largest = max(
        np.abs(model.mass_matrix(q)).max(),
        np.abs(model.tau(q, dq, ddq)).max(),
        np.abs(model.coriolis(q, dq)).max(),
        abs(model.energy(q, dq)[0]),
    )
    for size, refused in ((1e-7, False), (1e-5, True)):
        ns = dict(model._ns)
        ns["gravity"] = lambda q, g=size * 1e-9 * largest: (g, g)
        offset = replace(model, _ns=ns)
        assert reference_errors(offset, chain)["G"] == pytest.approx(size, rel=1e-6)  # the agreement of L, above
        if refused:
            with pytest.raises(Unusable, match=r"^its G differs"):
                lagrange_cache._check_results(offset, chain)
        else:
            lagrange_cache._check_results(offset, chain)


METHODS = {"tau": "tau", "mass_matrix": "mass", "coriolis": "coriolis", "gravity": "gravity", "energy": "energy"}


@pytest.mark.parametrize("method", list(METHODS))
def test_each_function_names_its_bad_argument(model, method):
    """A wrong length or a NaN in any argument of any single-state function is one naodyn error naming that
    argument (q, dq or ddq) — for plain lists and for float64 arrays (τ's fast path takes those)."""
    signature = generated.SIGNATURES[METHODS[method]]
    good = {"q": [0.3, -0.2], "dq": [1.0, 0.5], "ddq": [0.1, 2.0]}
    for bad in signature:
        for wrap in (list, np.array):
            args = {a: wrap(v) for a, v in good.items()}
            args[bad] = wrap([0.1, 0.2, 0.3])
            with pytest.raises(InvalidShape) as caught:
                getattr(model, method)(*(args[a] for a in signature))
            assert (caught.value.what, caught.value.shape, caught.value.expected) == (bad, (3,), (2,))
            args[bad] = wrap([0.1, math.nan])
            with pytest.raises(NonFiniteValue) as caught:
                getattr(model, method)(*(args[a] for a in signature))
            assert (caught.value.what, caught.value.index) == (bad, 1)


def test_the_single_state_functions_agree_with_each_other(model):
    """τ = M θ̈ + C + G (eq. 3.54) and K = ½ θ̇ᵀ M θ̇ (eq. 3.42) between the separately generated functions, to
    rounding: their operations x eps of the largest term."""
    q, dq, ddq = np.array([0.3, -0.2]), np.array([1.0, 0.5]), np.array([0.1, 2.0])
    mass, c, g = model.mass_matrix(q), model.coriolis(q, dq), model.gravity(q)
    k, v = model.energy(q, dq)
    assert isinstance(k, float) and isinstance(v, float)
    terms = np.abs(np.concatenate([mass @ ddq, c, g])).max()
    ops = sum(model.operations.values())
    np.testing.assert_allclose(model.tau(q, dq, ddq), mass @ ddq + c + g, rtol=0, atol=ops * EPS * terms)
    assert abs(k - 0.5 * dq @ mass @ dq) <= ops * EPS * abs(k)
    assert model.tau(q, dq, ddq).shape == (2,) and mass.shape == (2, 2)
    np.testing.assert_allclose(mass, mass.T, rtol=0, atol=ops * EPS * np.abs(mass).max())  # M symmetric


def test_tau_takes_any_vector_of_numbers_and_names_an_entry_that_is_none(model):
    """τ's fast path is only for float64 arrays of length dof; anything else goes through the validation: a
    memoryview of doubles (a shape, no dtype), an int array or an array of numeric strings is its float values,
    and an object array holding None is refused naming the entry."""
    q, dq, ddq = [0.3, -0.2], [1.0, 0.5], [0.1, 2.0]
    expected = model.tau(np.array(q), np.array(dq), np.array(ddq))
    np.testing.assert_array_equal(
        model.tau(memoryview(array("d", q)), memoryview(array("d", dq)), memoryview(array("d", ddq))), expected
    )
    strings = [np.array(x).astype(str) for x in (q, dq, ddq)]
    np.testing.assert_array_equal(model.tau(*strings), expected)
    np.testing.assert_array_equal(model.tau(q, dq, np.array([0, 2])), model.tau(q, dq, [0.0, 2.0]))
    objects = [np.array(x, dtype=object) for x in ([0.3, None], dq, ddq)]
    with pytest.raises(NonFiniteValue) as caught:
        model.tau(*objects)
    assert (caught.value.what, caught.value.index) == ("q", 1)
    with pytest.raises(InvalidShape) as caught:  # all three float64, all three too long
        model.tau(np.zeros(3), np.zeros(3), np.zeros(3))
    assert (caught.value.what, caught.value.shape, caught.value.expected) == ("q", (3,), (2,))
