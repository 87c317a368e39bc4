"""Numeric functions of a :func:`naodyn.dynamics.symbolic.lagrange.derive` result, generated once and cached on disk.

:func:`load` returns a :class:`LagrangianModel` for a :class:`~naodyn.dynamics.symbolic.lagrange.SerialChain`: it
looks for the generated code in the cache, keyed by a SHA-256 of every number of the chain, the naodyn version and
:data:`ENGINE_VERSION`; on a miss it derives (about 10 s for the 12-joint thesis chain) and writes the entry.
The key also covers the source code of the derivation itself, so an entry made by other code is never used.
An entry is trusted only if it parses, its key matches, the SHA-256 of its code matches the stored one, the code
compiles and defines every function, and τ at rest is finite; anything else (a corrupt, tampered or stale file)
is rebuilt and overwritten — atomically, so a crash cannot leave half a file.

Cache folder: ``$NAODYN_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/naodyn`` or ``~/.cache/naodyn``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from naodyn import __version__, validation
from naodyn.dynamics.symbolic.lagrange import SerialChain, derive
from naodyn.errors import InvalidShape

#: Bump when the format of a cache entry changes.
ENGINE_VERSION = 1

#: SHA-256 of the derivation's own source code (symbolic engine, Lagrangian, this module): any change to how the
#: model is derived makes every older cache entry stale, whether or not the version was bumped.
ENGINE_SOURCE_HASH = hashlib.sha256(
    b"".join((Path(__file__).parent / f).read_bytes() for f in ("program.py", "lagrange.py", "cache.py"))
).hexdigest()

_FUNCTIONS = ("tau", "mass", "coriolis", "gravity", "energy")


def cache_dir() -> Path:
    """The folder of the cache entries (created on first write)."""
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


@dataclass(frozen=True, eq=False)
class LagrangianModel:
    """τ = M(θ)θ̈ + C(θ, θ̇) + G(θ) (eq. 3.54) of one chain, as generated Python functions.

    ``source`` is the generated code; ``build_seconds`` the time the derivation and code generation took (0 when
    loaded); ``loaded_from_cache`` tells which; ``operations`` counts the arithmetic of each function.
    """

    name: str
    dof: int
    source: str
    operations: dict[str, int]
    build_seconds: float
    loaded_from_cache: bool
    path: Path | None
    _ns: dict = field(repr=False)

    def _vector(self, what: str, x: object) -> list[float]:
        return validation.vector(what, x, self.dof).tolist()

    def tau(self, q: object, dq: object, ddq: object) -> np.ndarray:
        """Joint torques of eq. 3.53 (N·m) at θ (rad), θ̇ (rad/s), θ̈ (rad/s²).

        Fast path: float arrays of the right length go straight in; the inputs are examined (and the bad one
        named) only when the result is not finite or the arrays are not plain vectors.
        """
        n = (self.dof,)
        if getattr(q, "shape", None) == n and getattr(dq, "shape", None) == n and getattr(ddq, "shape", None) == n:
            out = self._ns["tau"](q.tolist(), dq.tolist(), ddq.tolist())  # type: ignore[attr-defined]
            if math.isfinite(math.fsum(out)):
                return np.array(out)
        return np.array(self._ns["tau"](self._vector("q", q), self._vector("dq", dq), self._vector("ddq", ddq)))

    def mass_matrix(self, q: object) -> np.ndarray:
        """M(θ) = ∂²K/∂θ̇² (kg·m²)."""
        return np.array(self._ns["mass"](self._vector("q", q))).reshape(self.dof, self.dof)

    def coriolis(self, q: object, dq: object) -> np.ndarray:
        """The Coriolis–centrifugal vector C(θ, θ̇) of eq. 3.54 (N·m)."""
        return np.array(self._ns["coriolis"](self._vector("q", q), self._vector("dq", dq)))

    def gravity(self, q: object) -> np.ndarray:
        """G(θ) = ∂V/∂θ (N·m)."""
        return np.array(self._ns["gravity"](self._vector("q", q)))

    def energy(self, q: object, dq: object) -> tuple[float, float]:
        """Kinetic and potential energy (K of eq. 3.42, V of eq. 3.51), J."""
        k, v = self._ns["energy"](self._vector("q", q), self._vector("dq", dq))
        return float(k), float(v)

    def tau_batch(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """τ for a batch of states: arrays (N, dof) in, (N, dof) out (vectorised NumPy code)."""
        arrays = [np.asarray(a, dtype=float) for a in (q, dq, ddq)]
        for what, a in zip(("q", "dq", "ddq"), arrays):
            if a.ndim != 2 or a.shape[1] != self.dof:
                raise InvalidShape(what, a.shape, (a.shape[0] if a.ndim else 0, self.dof))
        out = self._ns["tau_batch"](*(a.T for a in arrays))
        return np.stack([np.broadcast_to(np.asarray(o, dtype=float), (arrays[0].shape[0],)) for o in out], axis=1)


def _namespace(source: str, path: str) -> dict:
    ns: dict = {"cos": math.cos, "sin": math.sin, "sqrt": math.sqrt}
    exec(compile(source, path, "exec"), ns)
    batch = {"cos": np.cos, "sin": np.sin, "sqrt": np.sqrt}
    exec(compile(source, path, "exec"), batch)
    for name in _FUNCTIONS:
        if name not in ns or f"{name}_batch" not in ns:
            raise ValueError(f"generated code lacks {name}")
        ns[f"{name}_batch"] = batch[f"{name}_batch"]
    return ns


def generate(chain: SerialChain) -> tuple[str, dict[str, int]]:
    """Derive the chain and generate the source of every function; return (source, operation counts)."""
    d = derive(chain)
    prog = d.program
    specs = {
        "tau": ((d.q, d.dq, d.ddq), d.tau),
        "mass": ((d.q,), [m for row in d.mass for m in row]),
        "coriolis": ((d.q, d.dq), d.coriolis),
        "gravity": ((d.q,), d.gravity),
        "energy": ((d.q, d.dq), (d.kinetic, d.potential)),
    }
    parts, ops = [f"# generated by naodyn.dynamics.symbolic.lagrange (engine {ENGINE_VERSION}) for {chain.name}\n"], {}
    for name, (args, outputs) in specs.items():
        fn = prog.compile(name, args, outputs)
        ops[name] = fn.operations
        parts += [fn.source(), fn.source(batch=True)]
    return "\n".join(parts), ops


def _build(chain: SerialChain) -> LagrangianModel:
    start = time.perf_counter()
    source, ops = generate(chain)
    ns = _namespace(source, f"<naodyn.dynamics.symbolic.lagrange {chain.name}>")
    return LagrangianModel(chain.name, chain.dof, source, ops, time.perf_counter() - start, False, None, ns)


def _read(chain: SerialChain, path: Path) -> LagrangianModel | None:
    """The cached model at ``path`` if it is sound for ``chain``, else None."""
    try:
        entry = json.loads(path.read_text(encoding="utf-8"))
        source = entry["source"]
        if entry["key"] != cache_key(chain) or hashlib.sha256(source.encode()).hexdigest() != entry["sha256"]:
            return None
        ns = _namespace(source, str(path))
        zero = [0.0] * chain.dof
        if not all(math.isfinite(x) for x in ns["tau"](zero, zero, zero)):
            return None
        return LagrangianModel(chain.name, chain.dof, source, dict(entry["operations"]), 0.0, True, path, ns)
    except (OSError, ValueError, KeyError, TypeError, SyntaxError, NameError):
        return None


def _write(model: LagrangianModel, chain: SerialChain, path: Path) -> None:
    entry = {
        "key": cache_key(chain),
        "naodyn": __version__,
        "engine": ENGINE_VERSION,
        "chain": chain.name,
        "build_seconds": model.build_seconds,
        "operations": model.operations,
        "sha256": hashlib.sha256(model.source.encode()).hexdigest(),
        "source": model.source,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        json.dump(entry, f)
    os.replace(tmp, path)


def load(chain: SerialChain, cache: bool = True) -> LagrangianModel:
    """The :class:`LagrangianModel` of ``chain``: from the cache when a sound entry exists, else derived (and
    written to the cache unless ``cache=False``)."""
    path = _path(chain)
    if cache:
        found = _read(chain, path)
        if found is not None:
            return found
    model = _build(chain)
    if cache:
        _write(model, chain, path)
        model = LagrangianModel(
            model.name, model.dof, model.source, model.operations, model.build_seconds, False, path, model._ns
        )
    return model
