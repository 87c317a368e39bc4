"""Numeric functions of a :func:`naodyn.dynamics.symbolic.lagrange.derive` result, generated once and cached on disk.

:func:`load` returns a :class:`~naodyn.dynamics.symbolic.generated.LagrangianModel` for a
:class:`~naodyn.dynamics.symbolic.serial_chain.SerialChain`: it
looks for the generated functions in the cache, keyed by a SHA-256 of every number of the chain, the naodyn version
and :data:`ENGINE_VERSION` and source; on a miss it derives (about 6 s for the 12-joint thesis chain) and writes the
entry. Chains of one :meth:`~naodyn.dynamics.symbolic.serial_chain.SerialChain.family` (the thesis chain and its
erratum variants, one support side) share one derivation per process, and :func:`prepare` derives independent
families (the two sides) in parallel processes.

**What is trusted, and why.** A cache entry is *data*, never code. It holds each function as a
:class:`~naodyn.dynamics.symbolic.straight_line.StraightLine` — numbered registers, float constants and the closed set
of operations of :mod:`naodyn.dynamics.symbolic.straight_line` (``+ - * /``, unary minus, a constant power, ``sin``,
``cos``, ``sqrt``) — read with :func:`json.loads` (no NaN or infinity). The Python text that is compiled is written in
this process by naodyn's own printer (:meth:`StraightLine.source`), which refuses every node outside that grammar and
every register read before it is defined; function and argument names come from naodyn (:data:`SIGNATURES`), not from
the entry, and nothing of the chain (its name, from a URDF's ``<robot name>``, is data: the entry's ``chain``, the
model's ``name``) is written into it. That text can only assign arithmetic to local names and return it, and it runs in
a namespace holding ``sin``, ``cos``, ``sqrt`` (``math``'s, or NumPy's for the batch functions) and empty builtins. So
whoever can write the cache folder can at worst make an entry compute wrong numbers; they cannot make naodyn import,
open, call or execute anything else. Nothing in the entry is ``exec``-ed, ``eval``-ed or unpickled.

Wrong numbers are caught by a check against an independent numeric evaluation of the same chain (NumPy forward
kinematics and Jacobians, :func:`naodyn.dynamics.symbolic.reference.reference_errors`): at one seeded random state
K, V and M must agree to 1e-9, and G, C and τ with finite differences of K and V to 1e-6, relative. It catches
corruption and edits of any size that matters, not an edit below those tolerances; against that, only our own files
are read:

Which files are read, and how entries are written (:mod:`naodyn.dynamics.symbolic.entry_files`):

* the folder is created with mode 0700 and used only if it is a directory owned by the current user that neither
  group nor others can write (its ancestors are not checked: a folder under another user's writable folder is as
  safe as that user);
* an entry is read only if it is a regular file (``lstat``, then ``O_NOFOLLOW | O_NONBLOCK`` and ``fstat`` of the
  open file: a FIFO is never waited on, a symbolic link never followed) owned by the current user, not writable by
  group or others, and at most :data:`MAX_ENTRY_BYTES` long;
* it must name this chain's key, :data:`ENGINE_VERSION` and dof, and hold exactly the functions of
  :data:`SIGNATURES` with the right argument lengths and output counts.

Anything else — a folder that cannot be created or written or is refused, a non-regular file at the entry's path, an
entry that does not parse, is refused by the grammar, raises or computes wrong numbers — gives ONE
:class:`~naodyn.errors.UnusableCacheWarning` per :func:`load` naming the path and the reason; the model is derived in
memory and, where the folder is usable, the entry rewritten. A missing entry is a plain miss, without a warning.
Entries are written to a private temporary file in the same folder and moved into place with :func:`os.replace`
(atomic: a crash cannot leave half an entry); the temporary file is removed on any failure.

Cache folder: ``$NAODYN_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/naodyn`` or ``~/.cache/naodyn``.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from naodyn.dynamics.symbolic import entry_files, reference
from naodyn.dynamics.symbolic.entry_files import Unusable, UnusableFolder
from naodyn.dynamics.symbolic.generated import FUNCTIONS, SIGNATURES, LagrangianModel, compile_functions, outputs
from naodyn.dynamics.symbolic.lagrange import derive
from naodyn.dynamics.symbolic.serial_chain import SerialChain
from naodyn.dynamics.symbolic.straight_line import StraightLine
from naodyn.errors import UnusableCacheWarning
from naodyn.version import __version__

#: Bump when the format of a cache entry changes (2: straight-line data instead of Python source).
ENGINE_VERSION = 2

#: The ``format`` field of an entry.
FORMAT = "naodyn-lagrange-straight-line"

#: SHA-256 of the derivation's own source code (symbolic engine, chain description, thesis chain, Lagrangian,
#: generated functions, this module): any change to how the model is derived makes every older cache entry stale,
#: whether or not the version was bumped.
_SOURCES = ("program.py", "straight_line.py", "serial_chain.py", "thesis.py", "lagrange.py", "generated.py", "cache.py")
ENGINE_SOURCE_HASH = hashlib.sha256(b"".join((Path(__file__).parent / f).read_bytes() for f in _SOURCES)).hexdigest()


def cache_dir() -> Path:
    """The folder of the cache entries (created, mode 0700, on first write)."""
    if os.environ.get("NAODYN_CACHE_DIR"):
        return Path(os.environ["NAODYN_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "naodyn"


def cache_key(chain: SerialChain) -> str:
    """SHA-256 of the chain's numbers, the naodyn version and the engine (version and source)."""
    text = f"naodyn {__version__}|engine {ENGINE_VERSION} {ENGINE_SOURCE_HASH}|{chain.fingerprint()}"
    return hashlib.sha256(text.encode()).hexdigest()


def _path(chain: SerialChain) -> Path:
    safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in chain.name)[:60]
    return cache_dir() / f"{safe}-{cache_key(chain)[:16]}.json"


@dataclass(frozen=True)
class Family:
    """The generated functions of one :meth:`SerialChain.family`, their parameters not yet bound: straight-line data,
    operation counts, and the seconds the derivation and code generation took."""

    functions: dict[str, StraightLine]
    operations: dict[str, int]
    seconds: float

    def bind(self, chain: SerialChain) -> dict[str, StraightLine]:
        """The functions of ``chain``, a member of the family: its ``free`` numbers bound."""
        values = [chain.value(slot) for slot in chain.free]
        return {name: fn.bind(values) for name, fn in self.functions.items()}


#: The families derived in this process by :meth:`SerialChain.family`, at most :data:`FAMILIES_KEPT`, the oldest
#: dropped first.
_families: dict[str, Family] = {}
FAMILIES_KEPT = 8


def _remember(key: str, family: Family) -> None:
    while len(_families) >= FAMILIES_KEPT:
        del _families[next(iter(_families))]
    _families[key] = family


def derive_family(chain: SerialChain) -> Family:
    """Derive ``chain`` (its ``free`` numbers as parameters) and generate every function as straight-line data."""
    start = time.perf_counter()
    d = derive(chain)
    prog = d.program
    specs = {
        "tau": ((d.q, d.dq, d.ddq), d.tau),
        "mass": ((d.q,), [m for row in d.mass for m in row]),
        "coriolis": ((d.q, d.dq), d.coriolis),
        "gravity": ((d.q,), d.gravity),
        "energy": ((d.q, d.dq), (d.kinetic, d.potential)),
    }
    functions, ops = {}, {}
    for name, (args, values) in specs.items():
        functions[name] = prog.compile(name, args, values, d.parameters).straight_line()
        ops[name] = functions[name].operations
    return Family(functions, ops, time.perf_counter() - start)


def family(chain: SerialChain) -> Family:
    """The :class:`Family` of ``chain``, derived once per :meth:`SerialChain.family` and process: a chain whose
    family was derived before (e.g. an erratum variant after the corrected model) only needs its own ``free``
    numbers bound (:meth:`Family.bind`)."""
    key = chain.family()
    if key not in _families:
        _remember(key, derive_family(chain))
    return _families[key]


def _build(chain: SerialChain) -> tuple[LagrangianModel, dict[str, StraightLine]]:
    found = family(chain)
    start = time.perf_counter()
    functions = found.bind(chain)
    source, ns = compile_functions(functions)
    seconds = found.seconds + time.perf_counter() - start
    model = LagrangianModel(chain.name, chain.dof, source, dict(found.operations), seconds, False, None, ns)
    return model, functions


#: Largest relative error of :func:`~naodyn.dynamics.symbolic.reference.reference_errors` accepted: exact
#: quantities, and finite differences.
EXACT_TOLERANCE, DIFFERENCE_TOLERANCE = 1e-9, 1e-6


def _check_results(model: LagrangianModel, chain: SerialChain) -> None:
    for what, error in reference.reference_errors(model, chain).items():
        limit = EXACT_TOLERANCE if what in ("K", "V", "M") else DIFFERENCE_TOLERANCE
        if not error <= limit:
            raise Unusable(f"its {what} differs from the numeric evaluation of the chain by {error:.1e} (relative)")


def _no_constant(text: str) -> float:
    raise ValueError(f"{text} is not allowed in a cache entry")


def _parse(chain: SerialChain, raw: bytes) -> tuple[dict[str, StraightLine], dict[str, int]]:
    """The entry's functions and operation counts, its header checked against ``chain``."""
    entry = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    if not isinstance(entry, dict) or entry.get("format") != FORMAT:
        raise Unusable(f"it is not a {FORMAT} entry")
    if entry.get("engine") != ENGINE_VERSION or entry.get("key") != cache_key(chain) or entry.get("dof") != chain.dof:
        raise Unusable("its key, engine version or dof is not this chain's")
    ops, functions = entry.get("operations"), entry.get("functions")
    if not isinstance(ops, dict) or not isinstance(functions, dict):
        raise Unusable("it lacks operations or functions")
    if set(ops) != set(FUNCTIONS) or set(functions) != set(FUNCTIONS):
        raise Unusable(f"it does not hold exactly the functions {', '.join(FUNCTIONS)}")
    if not all(type(v) is int and v >= 0 for v in ops.values()):
        raise Unusable("its operation counts are not non-negative ints")
    lines = {
        name: StraightLine.from_json(functions[name], [chain.dof] * len(SIGNATURES[name]), outputs(name, chain.dof))
        for name in FUNCTIONS
    }
    return lines, {name: ops[name] for name in FUNCTIONS}


def _read(chain: SerialChain, path: Path) -> LagrangianModel | None:
    """The cached model at ``path``; None on a miss; raises :class:`Unusable` for an entry that is not used."""
    raw = entry_files.read_bytes(path)
    if raw is None:
        return None
    try:
        functions, ops = _parse(chain, raw)
        source, ns = compile_functions(functions)
        model = LagrangianModel(chain.name, chain.dof, source, ops, 0.0, True, path, ns)
        _check_results(model, chain)
    except Unusable:
        raise
    except RecursionError:
        raise Unusable("it is nested too deeply") from None
    except Exception as e:  # anything the data makes the parser, validator, compiler or the check raise
        raise Unusable(f"it was refused: {type(e).__name__}: {str(e)[:200]}") from None
    return model


def _write(model: LagrangianModel, functions: dict[str, StraightLine], chain: SerialChain, path: Path) -> None:
    """Write the entry atomically; raises :class:`Unusable` (and leaves no temporary file) if it cannot."""
    entry = {
        "format": FORMAT,
        "engine": ENGINE_VERSION,
        "key": cache_key(chain),
        "naodyn": __version__,
        "chain": chain.name,
        "dof": chain.dof,
        "build_seconds": model.build_seconds,
        "operations": model.operations,
        "functions": {name: functions[name].to_json() for name in FUNCTIONS},
    }
    data = json.dumps(entry, separators=(",", ":"), allow_nan=False).encode("utf-8")
    entry_files.write_bytes(path, data)


def load(chain: SerialChain, cache: bool = True) -> LagrangianModel:
    """The :class:`LagrangianModel` of ``chain``: from the cache when a sound entry exists, else derived (and
    written to the cache unless ``cache=False``). A cache that cannot be used gives one
    :class:`~naodyn.errors.UnusableCacheWarning` and the model derived in memory (see the module docstring)."""
    if not cache:
        return _build(chain)[0]
    path = _path(chain)
    problems = []
    usable = True
    try:
        entry_files.check_folder(path.parent)
        found = _read(chain, path)
        if found is not None:
            return found
    except Unusable as e:
        problems.append(str(e))
        usable = not isinstance(e, UnusableFolder)
    model, functions = _build(chain)
    if usable:
        try:
            _write(model, functions, chain, path)
            model = LagrangianModel(
                model.name, model.dof, model.source, model.operations, model.build_seconds, False, path, model._ns
            )
        except Unusable as e:
            problems.append(str(e))
    if problems:
        rewritten = " (the entry was rewritten)" if model.path is not None else " (nothing was written)"
        warnings.warn(
            UnusableCacheWarning(
                f"naodyn cache entry {path} not used: {'; '.join(problems)}; the model was derived in memory{rewritten}"
            ),
            stacklevel=2,
        )
    return model


def prepare(chains: Sequence[SerialChain], workers: int | None = None) -> None:
    """Derive the families :func:`load` of ``chains`` would derive — those of chains without an entry file, not yet
    derived in this process — in up to ``workers`` processes (default: one per CPU), one family per process: the
    families are independent derivations, and only another process runs SymPy on another core. The workers derive
    and return straight-line data, nothing else; reading, checking and (atomically) writing the entries stays in
    this process, in :func:`load`. With one family or one worker, nothing is done here (:func:`load` derives)."""
    missing: dict[str, SerialChain] = {}
    for chain in chains:
        key = chain.family()
        if key not in _families and key not in missing and not _path(chain).exists():
            missing[key] = chain
    count = min(len(missing), workers or os.cpu_count() or 1)
    if count > 1:
        with ProcessPoolExecutor(count) as pool:
            for key, found in zip(missing, pool.map(derive_family, missing.values())):
                _remember(key, found)


def load_all(chains: Sequence[SerialChain], workers: int | None = None) -> list[LagrangianModel]:
    """:func:`load` of each chain, after :func:`prepare`."""
    prepare(chains, workers)
    return [load(chain) for chain in chains]
