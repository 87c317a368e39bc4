"""The thesis' Euler–Lagrange model (section 3.5), derived symbolically, turned into fast numeric functions.

The derivation follows the thesis' own route, eqs. 3.15–3.54, on a
:class:`~naodyn.dynamics.symbolic.serial_chain.SerialChain` (the thesis chain of :mod:`naodyn.models.dh`, as corrected
or with its errata, :mod:`naodyn.dynamics.symbolic.thesis`; any modified-DH table; any serial Pinocchio model):

1. frames by products of the elementary transforms, T_j = T_{j−1} · P_j · Rot(axis_j, θ_j) (eqs. 3.1, 3.4);
2. CoM positions p_c = T_n · ^n l_c (eq. 3.16), with ^n l_c and ^n I_c rotated from the world-oriented tables by
   eq. 3.15 and eqs. 3.43–3.44 (done in :func:`naodyn.dynamics.symbolic.thesis.thesis_chain`);
3. velocities v_c = ṗ_c (eqs. 3.23–3.28) and angular velocities ω_j = ω_{j−1} + θ̇_j · R_j·axis_j (eq. 3.29);
4. K = Σ_c ½ m_c v_cᵀv_c + ½ ω_{n_c}ᵀ (R_n ^nI_c R_nᵀ) ω_{n_c} (eq. 3.42), V = Σ_c m_c g h_c (eq. 3.51), L = K − V;
5. τ_i = d/dt ∂L/∂θ̇_i − ∂L/∂θ_i (eq. 3.53), written τ = M(θ)θ̈ + C(θ, θ̇) + G(θ) (eq. 3.54) with
   M_ij = ∂²K/∂θ̇_i∂θ̇_j, C = Σ_k (∂²K/∂θ̇∂θ_k) θ̇_k − ∂K/∂θ and G = ∂V/∂θ.

Every intermediate is a symbol of a :class:`~naodyn.dynamics.symbolic.program.Program`; the derivatives of step 5 are
taken through that program (reverse mode for ∂/∂θ and ∂/∂θ̇, forward mode for d/dt), never by expanding whole
expressions. The result is a :class:`~naodyn.dynamics.symbolic.generated.LagrangianModel` of generated Python functions
(:mod:`naodyn.dynamics.symbolic.generated`), cached on disk (:mod:`naodyn.dynamics.symbolic.cache`).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import isclose

import numpy as np
import sympy as sp

from naodyn.dynamics.symbolic.program import Program
from naodyn.dynamics.symbolic.serial_chain import SerialChain


def _exact_number(x: float) -> sp.Expr:
    """A float as a SymPy number, exact where it is a simple multiple of √2/2, 1/2, 0 or 1 (keeps programs sparse)."""
    if abs(x) < 1e-14:
        return sp.Integer(0)
    for value, exact in (
        (1.0, sp.Integer(1)),
        (0.5, sp.Rational(1, 2)),
        (np.sqrt(0.5), sp.sqrt(2) / 2),
        (np.sqrt(3) / 2, sp.sqrt(3) / 2),
    ):
        if isclose(abs(x), value, rel_tol=0, abs_tol=1e-15):
            return exact if x > 0 else -exact
    return sp.Float(x, 17)


def _matrix(a: np.ndarray) -> sp.Matrix:
    return sp.Matrix(a.shape[0], a.shape[1] if a.ndim > 1 else 1, [_exact_number(x) for x in np.ravel(a)])


def _rotation(u: sp.Matrix, c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    """Rodrigues' rotation I + s K + (1 − c) K² about the unit axis u (K = [u]×) given cos and sin symbols."""
    k = sp.Matrix([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return sp.eye(3) + s * k + (1 - c) * (k * k)


@dataclass(frozen=True)
class Derivation:
    """The symbolic result: the program, its parameters (the chain's ``free`` numbers: symbol → this chain's value),
    and the symbols of θ, θ̇, θ̈ and of K, V, M, C, G, τ in it."""

    program: Program
    parameters: dict[sp.Symbol, float]
    q: tuple[sp.Symbol, ...]
    dq: tuple[sp.Symbol, ...]
    ddq: tuple[sp.Symbol, ...]
    kinetic: sp.Expr
    potential: sp.Expr
    mass: tuple[tuple[sp.Expr, ...], ...]
    coriolis: tuple[sp.Expr, ...]
    gravity: tuple[sp.Expr, ...]
    tau: tuple[sp.Expr, ...]


def derive(chain: SerialChain) -> Derivation:
    """Euler–Lagrange derivation of eqs. 3.15–3.54 on ``chain`` (see the module docstring for the steps)."""
    n = chain.dof
    q = tuple(sp.Symbol(f"q{i}", real=True) for i in range(n))
    dq = tuple(sp.Symbol(f"dq{i}", real=True) for i in range(n))
    ddq = tuple(sp.Symbol(f"ddq{i}", real=True) for i in range(n))
    prog = Program(q + dq + ddq)
    symbols = {slot: sp.Symbol(f"p{k}", real=True) for k, slot in enumerate(chain.free)}

    def numbers(kind: str, index: int, values: np.ndarray) -> sp.Matrix:
        """A 3-vector of the chain: its free entries as parameter symbols, the others as numbers."""
        return sp.Matrix([symbols.get((kind, index, r), _exact_number(values[r])) for r in range(3)])

    # 1. frames (eqs. 3.1, 3.4): R_j, o_j in the world, each entry an intermediate
    rot, pos = _matrix(chain.base[:3, :3]), _matrix(chain.base[:3, 3])
    frames_r, frames_o, axes_w = [rot], [pos], []
    for j in range(n):
        p_rot, p_pos = _matrix(chain.placements[j][:3, :3]), numbers("placement", j, chain.placements[j][:3, 3])
        axis = _matrix(np.asarray(chain.axes[j], dtype=float) / np.linalg.norm(chain.axes[j]))
        pos = sp.Matrix(prog.vector(pos + rot * p_pos))
        rot = rot * p_rot
        axes_w.append(sp.Matrix(prog.vector(rot * axis)))
        if chain.kinds[j] == "revolute":
            c, s = prog.let(sp.cos(q[j])), prog.let(sp.sin(q[j]))
            rot = rot * _rotation(axis, c, s)
        else:
            pos = sp.Matrix(prog.vector(pos + q[j] * axes_w[j]))
        rot = sp.Matrix(3, 3, prog.vector(rot))
        frames_r.append(rot)
        frames_o.append(pos)

    # 2.–3. CoM positions (eq. 3.16), their velocities (3.23–3.28), angular velocities (3.29)
    coms = [
        sp.Matrix(prog.vector(frames_o[b.joint] + frames_r[b.joint] * numbers("com", i, b.com)))
        for i, b in enumerate(chain.bodies)
    ]
    velocity = prog.forward({q[k]: dq[k] for k in range(n)}, only=[x for p in coms for x in p])
    omegas = [sp.zeros(3, 1)]
    for j in range(n):
        spin = dq[j] * axes_w[j] if chain.kinds[j] == "revolute" else sp.zeros(3, 1)
        omegas.append(sp.Matrix(prog.vector(omegas[-1] + spin)))

    # 4. energies (eqs. 3.42, 3.51) and the Lagrangian terms
    g_norm = float(np.linalg.norm(chain.gravity))
    up = numbers("height", 0, chain.up())
    kinetic, potential = [], []

    def angular(i: int) -> sp.Matrix:
        """ω paired with body i: ω_{omega_joint}, or with free weights ω_k + Σ_{j>k} w_j θ̇_j z_j (k below the first
        free weight), which is ω_{omega_joint} at the chain's own weights."""
        free = sorted(j for kind, body, j in chain.free if kind == "omega" and body == i)
        if not free:
            return omegas[chain.bodies[i].omega_joint or chain.bodies[i].joint]
        spins = [
            symbols.get(("omega", i, j), _exact_number(chain.value(("omega", i, j)))) * dq[j - 1] * axes_w[j - 1]
            for j in range(free[0], n + 1)
            if chain.kinds[j - 1] == "revolute"
        ]
        return sp.Matrix(prog.vector(omegas[free[0] - 1] + sum(spins, sp.zeros(3, 1))))

    for i, (b, p) in enumerate(zip(chain.bodies, coms)):
        v = sp.Matrix([prog.tangent(x, velocity) for x in p])
        w = angular(i)
        r = frames_r[b.joint]
        w_local = sp.Matrix(prog.vector(r.T * w))  # ωᵀ(R I Rᵀ)ω = (Rᵀω)ᵀ I (Rᵀω): eq. 3.43 without forming R I Rᵀ
        inertia = _matrix(b.inertia)
        kinetic.append(prog.let(sp.Rational(1, 2) * _exact_number(b.mass) * (v.T * v)[0]))
        kinetic.append(prog.let(sp.Rational(1, 2) * (w_local.T * inertia * w_local)[0]))
        potential.append(prog.let(_exact_number(b.mass * g_norm) * (up.T * p)[0]))
    k_total, v_total = prog.let(sp.Add(*kinetic)), prog.let(sp.Add(*potential))

    # 5. eq. 3.53: reverse sweeps for ∂K/∂θ̇, ∂K/∂θ, ∂V/∂θ; forward sweeps for d/dt and ∂/∂θ̇_j
    partials = prog.gradient(k_total, q + dq)
    dk_dq, dk_ddq = partials[:n], partials[n:]
    gravity = tuple(prog.gradient(v_total, q))
    time_deriv = prog.forward({**{q[k]: dq[k] for k in range(n)}, **{dq[k]: ddq[k] for k in range(n)}}, only=dk_ddq)
    tau = tuple(prog.let(prog.tangent(g, time_deriv) - kq + gv) for g, kq, gv in zip(dk_ddq, dk_dq, gravity))
    along_q = prog.forward({q[k]: dq[k] for k in range(n)}, only=dk_ddq)
    coriolis = tuple(prog.let(prog.tangent(g, along_q) - kq) for g, kq in zip(dk_ddq, dk_dq))
    mass = []
    for j in range(n):
        column = prog.forward({dq[j]: sp.Integer(1)}, only=dk_ddq)
        mass.append(tuple(prog.tangent(g, column) for g in dk_ddq))
    mass_rows = tuple(tuple(mass[j][i] for j in range(n)) for i in range(n))
    parameters = {symbols[slot]: chain.value(slot) for slot in chain.free}
    return Derivation(prog, parameters, q, dq, ddq, k_total, v_total, mass_rows, coriolis, gravity, tau)
