"""Numeric functions of a :func:`naodyn.dynamics.symbolic.lagrange.derive` result, generated once and cached on disk.

:func:`load` returns a :class:`LagrangianModel` for a :class:`~naodyn.dynamics.symbolic.lagrange.SerialChain`: it
looks for the generated functions in the cache, keyed by a SHA-256 of every number of the chain, the naodyn version
and :data:`ENGINE_VERSION` and source; on a miss it derives (about 6 s for the 12-joint thesis chain) and writes the
entry. Chains of one :meth:`~naodyn.dynamics.symbolic.lagrange.SerialChain.family` (the thesis chain and its
erratum variants, one support side) share one derivation per process, and :func:`prepare` derives independent
families (the two sides) in parallel processes.

**What is trusted, and why.** A cache entry is *data*, never code. It holds each function as a
:class:`~naodyn.dynamics.symbolic.program.StraightLine` — numbered registers, float constants and the closed set of
operations of :mod:`naodyn.dynamics.symbolic.program` (``+ - * /``, unary minus, a constant power, ``sin``,
``cos``, ``sqrt``) — read with :func:`json.loads` (no NaN or infinity). The Python text that is compiled is
written in this process by naodyn's own printer (:meth:`StraightLine.source`), which refuses every node outside that
grammar and every register read before it is defined; function and argument names come from naodyn
(:data:`SIGNATURES`), not from the entry. That text can only assign arithmetic to local names and return it, and it
runs in a namespace holding ``sin``, ``cos``, ``sqrt`` (``math``'s, or NumPy's for the batch functions) and empty
builtins. So whoever can write the cache folder can at worst make an entry compute wrong numbers; they cannot make
naodyn import, open, call or execute anything else. Nothing in the entry is ``exec``-ed, ``eval``-ed or unpickled.

Wrong numbers are caught by a check against an independent numeric evaluation of the same chain (NumPy forward
kinematics and Jacobians, :func:`reference_errors`): at one seeded random state K, V and M must agree to 1e-9, and
G, C and τ with finite differences of K and V to 1e-6, relative. It catches corruption and edits of any size that
matters, not an edit below those tolerances; against that, only our own files are read:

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
import math
import os
import stat
import tempfile
import time
import types
import warnings
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from naodyn import validation
from naodyn.dynamics.symbolic.lagrange import SerialChain, derive
from naodyn.dynamics.symbolic.program import StraightLine
from naodyn.errors import InvalidShape, UnusableCacheWarning
from naodyn.version import __version__

#: Bump when the format of a cache entry changes (2: straight-line data instead of Python source).
ENGINE_VERSION = 2

#: The ``format`` field of an entry.
FORMAT = "naodyn-lagrange-straight-line"

#: SHA-256 of the derivation's own source code (symbolic engine, Lagrangian, this module): any change to how the
#: model is derived makes every older cache entry stale, whether or not the version was bumped.
ENGINE_SOURCE_HASH = hashlib.sha256(
    b"".join((Path(__file__).parent / f).read_bytes() for f in ("program.py", "lagrange.py", "cache.py"))
).hexdigest()

#: Each generated function and the name prefixes of its argument vectors (θ, θ̇, θ̈), chosen here, not by an entry.
SIGNATURES: dict[str, tuple[str, ...]] = {
    "tau": ("q", "dq", "ddq"),
    "mass": ("q",),
    "coriolis": ("q", "dq"),
    "gravity": ("q",),
    "energy": ("q", "dq"),
}

#: Largest entry read (the 12-joint thesis chain's is about 1 MB).
MAX_ENTRY_BYTES = 64 * 2**20

_FUNCTIONS = tuple(SIGNATURES)


def _outputs(name: str, dof: int) -> int:
    return {"mass": dof * dof, "energy": 2}.get(name, dof)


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


@dataclass(frozen=True, eq=False)
class LagrangianModel:
    """τ = M(θ)θ̈ + C(θ, θ̇) + G(θ) (eq. 3.54) of one chain, as generated Python functions.

    ``source`` is the generated code (printed by naodyn from the straight-line data); ``build_seconds`` the time the
    derivation and code generation took (0 when loaded) — its family's derivation, shared by every chain of the
    family (:func:`family`), plus its own binding and compilation; ``loaded_from_cache`` tells which;
    ``operations`` counts the arithmetic of each function.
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
        named) only when the result is not finite or the arrays are not plain float vectors.
        """
        n = (self.dof,)
        if all(getattr(x, "shape", None) == n and getattr(x, "dtype", None) == np.float64 for x in (q, dq, ddq)):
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


def _compile(functions: dict[str, StraightLine], label: str) -> tuple[str, dict]:
    """(source, namespace) of ``functions``: the source printed from the straight-line data (which validates it),
    compiled once with only ``sin``, ``cos`` and ``sqrt`` in scope — ``math``'s; the ``_batch`` functions are the
    same code with NumPy's."""
    parts = [f"# generated by naodyn.dynamics.symbolic.lagrange (engine {ENGINE_VERSION}) for {label}\n"]
    parts += [functions[name].source(name, SIGNATURES[name]) for name in _FUNCTIONS]
    source = "\n".join(parts)
    ns: dict = {"__builtins__": {}, "cos": math.cos, "sin": math.sin, "sqrt": math.sqrt}
    batch_ns: dict = {"__builtins__": {}, "cos": np.cos, "sin": np.sin, "sqrt": np.sqrt}
    exec(compile(source, f"<naodyn.dynamics.symbolic {label}>", "exec"), ns)
    for name in _FUNCTIONS:
        ns[f"{name}_batch"] = types.FunctionType(ns[name].__code__, batch_ns, f"{name}_batch")
    return source, ns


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
    for name, (args, outputs) in specs.items():
        functions[name] = prog.compile(name, args, outputs, d.parameters).straight_line()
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
    source, ns = _compile(functions, chain.name)
    seconds = found.seconds + time.perf_counter() - start
    model = LagrangianModel(chain.name, chain.dof, source, dict(found.operations), seconds, False, None, ns)
    return model, functions


# ----------------------------------------------------------------------------------------------------------------
# The independent numeric check of an entry's results
# ----------------------------------------------------------------------------------------------------------------


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    u = axis / np.linalg.norm(axis)
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _numeric(chain: SerialChain, q: np.ndarray) -> tuple[float, np.ndarray]:
    """The potential V and the mass matrix M (K = ½ θ̇ᵀMθ̇) at θ, numerically: forward kinematics and geometric
    Jacobians in NumPy, no step shared with the symbolic derivation."""
    n = chain.dof
    rot, pos = chain.base[:3, :3], chain.base[:3, 3]
    frames_r, frames_o = [rot], [pos]
    axes, origins = np.zeros((n, 3)), np.zeros((n, 3))
    revolute = np.array([k == "revolute" for k in chain.kinds])
    for j in range(n):
        placement = chain.placements[j]
        pos = pos + rot @ placement[:3, 3]
        rot = rot @ placement[:3, :3]
        axis = np.asarray(chain.axes[j], dtype=float)
        axes[j] = rot @ (axis / np.linalg.norm(axis))
        origins[j] = pos
        if revolute[j]:
            rot = rot @ _rotation(axis, q[j])
        else:
            pos = pos + q[j] * axes[j]
        frames_r.append(rot)
        frames_o.append(pos)
    g_norm = float(np.linalg.norm(chain.gravity))
    up = -chain.gravity / g_norm if chain.height_axis is None else np.asarray(chain.height_axis, dtype=float)
    potential, mass = 0.0, np.zeros((n, n))
    for b in chain.bodies:
        r = frames_r[b.joint]
        p = frames_o[b.joint] + r @ b.com
        jv, jw = np.zeros((n, 3)), np.zeros((n, 3))  # rows: the velocity per unit rate of each joint
        jv[: b.joint] = np.where(
            revolute[: b.joint, None], np.cross(axes[: b.joint], p - origins[: b.joint]), axes[: b.joint]
        )
        w = b.omega_joint or b.joint
        jw[:w] = axes[:w] * revolute[:w, None]
        jw_local = jw @ r  # rows: Rᵀ·axis
        mass += b.mass * jv @ jv.T + jw_local @ b.inertia @ jw_local.T
        potential += b.mass * g_norm * float(up @ p)
    return potential, mass


def reference_errors(model: LagrangianModel, chain: SerialChain, seed: int = 0) -> dict[str, float]:
    """Relative errors of ``model`` against the numeric evaluation of ``chain`` at one seeded random state (θ in
    [−π, π], θ̇ in [−2, 2], θ̈ in [−10, 10]): K, V, M exactly; G = ∂V/∂θ, C = Ṁθ̇ − ∂K/∂θ and τ = Mθ̈ + C + G with
    central differences (step 1e-5). Each error is max |model − reference| divided by max |reference| of that
    quantity plus 1e-9 of the largest reference value of all (so that a zero quantity is compared absolutely)."""
    n = chain.dof
    rng = np.random.default_rng(seed)
    q, dq, ddq = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-10, 10, n)
    h = 1e-5
    potential, mass = _numeric(chain, q)
    gravity, dk_dq = np.zeros(n), np.zeros(n)
    for i in range(n):
        step = np.zeros(n)
        step[i] = h
        (v_plus, m_plus), (v_minus, m_minus) = _numeric(chain, q + step), _numeric(chain, q - step)
        gravity[i] = (v_plus - v_minus) / (2 * h)
        dk_dq[i] = 0.5 * dq @ (m_plus - m_minus) @ dq / (2 * h)
    m_dot = (_numeric(chain, q + h * dq)[1] - _numeric(chain, q - h * dq)[1]) / (2 * h)
    coriolis = m_dot @ dq - dk_dq
    reference = {
        "K": np.array([0.5 * dq @ mass @ dq]),
        "V": np.array([potential]),
        "M": mass,
        "G": gravity,
        "C": coriolis,
        "tau": mass @ ddq + coriolis + gravity,
    }
    k, v = model.energy(q, dq)
    got = {
        "K": np.array([k]),
        "V": np.array([v]),
        "M": model.mass_matrix(q),
        "G": model.gravity(q),
        "C": model.coriolis(q, dq),
        "tau": model.tau(q, dq, ddq),
    }
    largest = max(float(np.abs(r).max()) for r in reference.values())
    errors = {}
    for what, r in reference.items():
        diff = np.abs(got[what] - r).max()
        errors[what] = float(diff / (np.abs(r).max() + 1e-9 * largest)) if np.isfinite(diff) else math.inf
    return errors


#: Largest relative error of :func:`reference_errors` accepted: exact quantities, and finite differences.
EXACT_TOLERANCE, DIFFERENCE_TOLERANCE = 1e-9, 1e-6


def _check_results(model: LagrangianModel, chain: SerialChain) -> None:
    for what, error in reference_errors(model, chain).items():
        limit = EXACT_TOLERANCE if what in ("K", "V", "M") else DIFFERENCE_TOLERANCE
        if not error <= limit:
            raise _Unusable(f"its {what} differs from the numeric evaluation of the chain by {error:.1e} (relative)")


# ----------------------------------------------------------------------------------------------------------------
# Reading and writing entries
# ----------------------------------------------------------------------------------------------------------------


class _Unusable(Exception):
    """An entry not used; the message is the reason."""


class _UnusableFolder(_Unusable):
    """A cache folder not used (nothing is read from or written to it)."""


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISREG, "a regular file"),
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _require_ours(st: os.stat_result, what: str) -> None:
    """Refuse a file or folder not owned by the current user, or writable by group or others."""
    if st.st_uid != os.geteuid():
        raise _Unusable(f"the {what} is owned by uid {st.st_uid}, not by the current user (uid {os.geteuid()})")
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise _Unusable(f"the {what} is writable by group or others (mode {stat.S_IMODE(st.st_mode):04o})")


def _check_folder(folder: Path) -> bool:
    """True if ``folder`` is a usable cache folder, False if it does not exist; raises :class:`_Unusable`."""
    try:
        st = os.stat(folder)
    except (FileNotFoundError, NotADirectoryError):
        return False
    except OSError as e:
        raise _UnusableFolder(f"the folder cannot be examined ({e.strerror or e})") from None
    if not stat.S_ISDIR(st.st_mode):
        raise _UnusableFolder(f"the folder path is {_kind(st.st_mode)}, not a directory")
    try:
        _require_ours(st, "folder")
    except _Unusable as e:
        hint = ""
        if st.st_uid == os.geteuid():  # e.g. made by an older naodyn under umask 002: how to make it usable again
            hint = f"; if nobody else could ever write it, `chmod go-w {folder}` makes it usable"
        raise _UnusableFolder(f"{e}{hint}") from None
    return True


def _read_bytes(path: Path) -> bytes | None:
    """The entry's bytes, None if there is none; raises :class:`_Unusable` for anything but our own regular file."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as e:
        raise _Unusable(f"the entry cannot be examined ({e.strerror or e})") from None
    if not stat.S_ISREG(st.st_mode):
        raise _Unusable(f"the entry path is {_kind(st.st_mode)}, not a regular file")
    _require_ours(st, "entry")
    if st.st_size > MAX_ENTRY_BYTES:
        raise _Unusable(f"the entry is {st.st_size} bytes long, more than {MAX_ENTRY_BYTES}")
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as e:
        raise _Unusable(f"the entry cannot be opened ({e.strerror or e})") from None
    try:
        opened = os.fstat(fd)
        if not stat.S_ISREG(opened.st_mode) or (opened.st_dev, opened.st_ino) != (st.st_dev, st.st_ino):
            raise _Unusable("the entry was replaced while it was opened")
        _require_ours(opened, "entry")
        chunks, size = [], 0
        while chunk := os.read(fd, 1 << 20):
            size += len(chunk)
            if size > MAX_ENTRY_BYTES:
                raise _Unusable(f"the entry is longer than {MAX_ENTRY_BYTES} bytes")
            chunks.append(chunk)
        return b"".join(chunks)
    except OSError as e:
        raise _Unusable(f"the entry cannot be read ({e.strerror or e})") from None
    finally:
        os.close(fd)


def _no_constant(text: str) -> float:
    raise ValueError(f"{text} is not allowed in a cache entry")


def _parse(chain: SerialChain, raw: bytes) -> tuple[dict[str, StraightLine], dict[str, int]]:
    """The entry's functions and operation counts, its header checked against ``chain``."""
    entry = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    if not isinstance(entry, dict) or entry.get("format") != FORMAT:
        raise _Unusable(f"it is not a {FORMAT} entry")
    if entry.get("engine") != ENGINE_VERSION or entry.get("key") != cache_key(chain) or entry.get("dof") != chain.dof:
        raise _Unusable("its key, engine version or dof is not this chain's")
    ops, functions = entry.get("operations"), entry.get("functions")
    if not isinstance(ops, dict) or not isinstance(functions, dict):
        raise _Unusable("it lacks operations or functions")
    if set(ops) != set(_FUNCTIONS) or set(functions) != set(_FUNCTIONS):
        raise _Unusable(f"it does not hold exactly the functions {', '.join(_FUNCTIONS)}")
    if not all(type(v) is int and v >= 0 for v in ops.values()):
        raise _Unusable("its operation counts are not non-negative ints")
    lines = {
        name: StraightLine.from_json(functions[name], [chain.dof] * len(SIGNATURES[name]), _outputs(name, chain.dof))
        for name in _FUNCTIONS
    }
    return lines, {name: ops[name] for name in _FUNCTIONS}


def _read(chain: SerialChain, path: Path) -> LagrangianModel | None:
    """The cached model at ``path``; None on a miss; raises :class:`_Unusable` for an entry that is not used."""
    raw = _read_bytes(path)
    if raw is None:
        return None
    try:
        functions, ops = _parse(chain, raw)
        source, ns = _compile(functions, chain.name)
        model = LagrangianModel(chain.name, chain.dof, source, ops, 0.0, True, path, ns)
        _check_results(model, chain)
    except _Unusable:
        raise
    except RecursionError:
        raise _Unusable("it is nested too deeply") from None
    except Exception as e:  # anything the data makes the parser, validator, compiler or the check raise
        raise _Unusable(f"it was refused: {type(e).__name__}: {str(e)[:200]}") from None
    return model


def _make_folder(folder: Path) -> None:
    """Create the cache folder (mode 0700; missing parents with the default mode) unless it exists and is usable."""
    if _check_folder(folder):
        return
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        os.mkdir(folder, 0o700)
        os.chmod(folder, 0o700)  # the umask may have taken bits away; never more than 0700
    except FileExistsError:
        if not folder.is_dir():
            raise _UnusableFolder("the folder cannot be created (a file is in the way)") from None
    except OSError as e:
        raise _UnusableFolder(f"the folder cannot be created ({e.strerror or e})") from None
    if not _check_folder(folder):  # examine what is there now, e.g. made by a concurrent process meanwhile
        raise _UnusableFolder("the folder cannot be created")


def _write(model: LagrangianModel, functions: dict[str, StraightLine], chain: SerialChain, path: Path) -> None:
    """Write the entry atomically; raises :class:`_Unusable` (and leaves no temporary file) if it cannot."""
    entry = {
        "format": FORMAT,
        "engine": ENGINE_VERSION,
        "key": cache_key(chain),
        "naodyn": __version__,
        "chain": chain.name,
        "dof": chain.dof,
        "build_seconds": model.build_seconds,
        "operations": model.operations,
        "functions": {name: functions[name].to_json() for name in _FUNCTIONS},
    }
    data = json.dumps(entry, separators=(",", ":"), allow_nan=False).encode("utf-8")
    _make_folder(path.parent)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")  # mode 0600
    except OSError as e:
        raise _UnusableFolder(f"the folder is not writable ({e.strerror or e})") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            raise _Unusable(f"the entry cannot be written ({e.strerror or e})") from None
        raise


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
        _check_folder(path.parent)
        found = _read(chain, path)
        if found is not None:
            return found
    except _Unusable as e:
        problems.append(str(e))
        usable = not isinstance(e, _UnusableFolder)
    model, functions = _build(chain)
    if usable:
        try:
            _write(model, functions, chain, path)
            model = LagrangianModel(
                model.name, model.dof, model.source, model.operations, model.build_seconds, False, path, model._ns
            )
        except _Unusable as e:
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
