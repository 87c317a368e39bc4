"""The numeric functions of a :func:`naodyn.dynamics.symbolic.lagrange.derive` result: τ = M(θ)θ̈ + C(θ, θ̇) + G(θ)
(eq. 3.54), M, C, G and the energies K (eq. 3.42) and V (eq. 3.51), compiled from straight-line data
(:class:`~naodyn.dynamics.symbolic.straight_line.StraightLine`) into a :class:`LagrangianModel`.

The Python text that is compiled is printed by naodyn's own printer (:meth:`StraightLine.source`) from the straight-line
data; function and argument names come from :data:`SIGNATURES`, and no other text — not a chain's name, a URDF's or a
user's — is written into it (names go in as data: :attr:`LagrangianModel.name`); the code runs in a namespace holding
only ``sin``, ``cos``, ``sqrt`` (``math``'s, or NumPy's for the batch functions) and empty builtins — why a cache entry
of :mod:`naodyn.dynamics.symbolic.cache` can at worst compute wrong numbers.
"""

from __future__ import annotations

import ast
import math
import types
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from naodyn import validation
from naodyn.dynamics.symbolic.straight_line import StraightLine
from naodyn.errors import InvalidShape, InvalidStraightLine

#: Each generated function and the name prefixes of its argument vectors (θ, θ̇, θ̈), chosen here, not by an entry.
SIGNATURES: dict[str, tuple[str, ...]] = {
    "tau": ("q", "dq", "ddq"),
    "mass": ("q",),
    "coriolis": ("q", "dq"),
    "gravity": ("q",),
    "energy": ("q", "dq"),
}

#: The generated functions, in the order of their source.
FUNCTIONS = tuple(SIGNATURES)


def outputs(name: str, dof: int) -> int:
    """The number of values the generated function ``name`` returns for a chain of ``dof`` joints."""
    return {"mass": dof * dof, "energy": 2}.get(name, dof)


@dataclass(frozen=True, eq=False)
class LagrangianModel:
    """τ = M(θ)θ̈ + C(θ, θ̇) + G(θ) (eq. 3.54) of one chain, as generated Python functions.

    ``source`` is the generated code (printed by naodyn from the straight-line data); ``build_seconds`` the time the
    derivation and code generation took (0 when loaded) — its family's derivation, shared by every chain of the
    family (:func:`naodyn.dynamics.symbolic.cache.family`), plus its own binding and compilation;
    ``loaded_from_cache`` tells which; ``operations`` counts the arithmetic of each function.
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


#: The first line of every generated source: a fixed comment. Nothing of a chain — its name, a URDF's ``<robot
#: name>``, a joint's — is ever written into the source; the model carries its name as data
#: (:attr:`LagrangianModel.name`, the cache entry's JSON ``chain``).
HEADER = "# generated by naodyn.dynamics.symbolic from straight-line data"

#: The file name of the compiled code (in tracebacks): fixed too.
FILENAME = "<naodyn.dynamics.symbolic generated>"


def compile_functions(functions: dict[str, StraightLine]) -> tuple[str, dict]:
    """(source, namespace) of ``functions``: :data:`HEADER`, then each function of :data:`FUNCTIONS` printed from
    its straight-line data (which validates it) under its name and argument prefixes of :data:`SIGNATURES` — no
    other text enters the source. It is parsed, checked to be those function definitions and nothing else, and
    compiled once with only ``sin``, ``cos`` and ``sqrt`` in scope — ``math``'s; the ``_batch`` functions are the same
    code with NumPy's."""
    parts = [HEADER + "\n"]
    parts += [functions[name].source(name, SIGNATURES[name]) for name in FUNCTIONS]
    source = "\n".join(parts)
    tree = ast.parse(source, FILENAME)
    defined = [node.name if isinstance(node, ast.FunctionDef) else type(node).__name__ for node in tree.body]
    if defined != list(FUNCTIONS):
        raise InvalidStraightLine(f"the generated source defines {defined!r:.200}, not exactly {list(FUNCTIONS)}")
    ns: dict = {"__builtins__": {}, "cos": math.cos, "sin": math.sin, "sqrt": math.sqrt}
    batch_ns: dict = {"__builtins__": {}, "cos": np.cos, "sin": np.sin, "sqrt": np.sqrt}
    exec(compile(tree, FILENAME, "exec"), ns)
    for name in FUNCTIONS:
        ns[f"{name}_batch"] = types.FunctionType(ns[name].__code__, batch_ns, f"{name}_batch")
    return source, ns
