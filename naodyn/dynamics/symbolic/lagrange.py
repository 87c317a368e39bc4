"""The thesis' Euler–Lagrange model (section 3.5), derived symbolically, turned into fast numeric functions.

The derivation follows the thesis' own route, eqs. 3.15–3.54, on a :class:`SerialChain` (the thesis chain of
:mod:`naodyn.models.dh`, any modified-DH table, or any serial Pinocchio model):

1. frames by products of the elementary transforms, T_j = T_{j−1} · P_j · Rot(axis_j, θ_j) (eqs. 3.1, 3.4);
2. CoM positions p_c = T_n · ^n l_c (eq. 3.16), with ^n l_c and ^n I_c rotated from the world-oriented tables by
   eq. 3.15 and eqs. 3.43–3.44 (done in :func:`thesis_chain`);
3. velocities v_c = ṗ_c (eqs. 3.23–3.28) and angular velocities ω_j = ω_{j−1} + θ̇_j · R_j·axis_j (eq. 3.29);
4. K = Σ_c ½ m_c v_cᵀv_c + ½ ω_{n_c}ᵀ (R_n ^nI_c R_nᵀ) ω_{n_c} (eq. 3.42), V = Σ_c m_c g h_c (eq. 3.51), L = K − V;
5. τ_i = d/dt ∂L/∂θ̇_i − ∂L/∂θ_i (eq. 3.53), written τ = M(θ)θ̈ + C(θ, θ̇) + G(θ) (eq. 3.54) with
   M_ij = ∂²K/∂θ̇_i∂θ̇_j, C = Σ_k (∂²K/∂θ̇∂θ_k) θ̇_k − ∂K/∂θ and G = ∂V/∂θ.

Every intermediate is a symbol of a :class:`~naodyn.dynamics.symbolic.program.Program`; the derivatives of step 5 are
taken through that program (reverse mode for ∂/∂θ and ∂/∂θ̇, forward mode for d/dt), never by expanding whole
expressions. The result is a :class:`LagrangianModel` of generated Python functions, cached on disk
(:mod:`naodyn.dynamics.symbolic.cache`).

**Errata.** ``variant=AS_CORRECTED`` (default) is the model as docs/thesis.md#dynamics states it precisely;
:class:`Errata` switches each dynamics-changing erratum of the printed thesis back on, one switch each
(``AS_PRINTED`` turns all of them on):

=========================  =====  ===============================================  ==========================
switch                     where  what the printed thesis does                     measured effect on τ
=========================  =====  ===============================================  ==========================
``eq_3_1_sign``            E-2    eq. 3.1 with +r_j sin α_j in entry (2, 4):       25 %; G exact at 7–12
                                  moves joint 7 (r7 = r67) and the free leg
``table_3_5_d10_d11``      E-3    free thigh d10 = 102.9 mm, free tibia            0.3 %; G exact at 11, 12
                                  d11 = 100 mm (swapped)
``omega5_for_m4``          E-5    eq. 3.42 pairs m4 (frame 9) with ω5              0.6 %; none at 10–12, G exact
``torso_com_from_pelvis``  E-6    Table 3.8's torso vector applied from P          10 %; none at 7–12
                                  (Table 3.1's o6) instead of the hip centre
``height_along_z0``        E-7    eqs. 3.45–3.51 take h_c along z0 (forward)       77 %; M and C exact
=========================  =====  ===============================================  ==========================

"Measured effect": the largest |τ_printed − τ_Pinocchio| over 100 random states (θ ∈ [−π, π], θ̇ ∈ [−2, 2] rad/s,
θ̈ ∈ [−10, 10] rad/s²) relative to the largest |τ| there, right support; "exact" means equal to round-off.
``naodyn check`` reports them joint by joint, and ``notebooks/02_dynamics_crosscheck`` plots them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from functools import cache
from math import isclose
from typing import TypeAlias

import numpy as np
import pinocchio as pin
import sympy as sp

from naodyn import validation
from naodyn.dynamics.symbolic.program import Program
from naodyn.errors import NaodynError
from naodyn.models import dh, params

# ----------------------------------------------------------------------------------------------------------------
# The chain description the derivation takes
# ----------------------------------------------------------------------------------------------------------------


#: A number of a chain that :func:`derive` can keep as a symbol: ("placement" | "com" | "height", index, row).
Slot: TypeAlias = tuple[str, int, int]


@dataclass(frozen=True, eq=False)
class Body:
    """A rigid body on joint ``joint`` (1-based): mass (kg), CoM (m) and inertia about the CoM (kg·m²) in that
    joint's frame. ``omega_joint`` is the joint whose angular velocity eq. 3.42 pairs with it (normally ``joint``)."""

    joint: int
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    omega_joint: int | None = None
    name: str = ""


@dataclass(frozen=True, eq=False)
class SerialChain:
    """A fixed-base serial chain: frame j = frame j−1 · ``placements[j−1]`` · motion of joint j about/along ``axes``.

    ``kinds[j]`` is "revolute" or "prismatic"; ``base`` is the pose of frame 0 in the world; gravity (m/s²) is a
    world vector. ``height_axis`` (world vector or None) replaces the height h_c = −gᵀp/|g| by p·height_axis —
    only for erratum E-7.

    ``free`` lists numbers (:data:`Slot`) that :func:`derive` keeps as symbols, to be given their values only in the
    generated code: chains that differ in nothing else (the :meth:`family`) share one derivation.
    """

    name: str
    base: np.ndarray
    placements: tuple[np.ndarray, ...]
    axes: tuple[np.ndarray, ...]
    kinds: tuple[str, ...]
    bodies: tuple[Body, ...]
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -params.GRAVITY]))
    height_axis: np.ndarray | None = None
    free: tuple[Slot, ...] = ()

    @property
    def dof(self) -> int:
        return len(self.placements)

    def up(self) -> np.ndarray:
        """The unit vector along which eq. 3.51 measures heights: −g/|g|, or ``height_axis`` (E-7)."""
        if self.height_axis is None:
            return -self.gravity / float(np.linalg.norm(self.gravity))
        return np.asarray(self.height_axis, dtype=float)

    def value(self, slot: Slot) -> float:
        """The number at ``slot``: ("placement", j, r) is entry r of the translation of ``placements[j]``,
        ("com", i, r) entry r of ``bodies[i].com``, ("height", 0, r) entry r of :meth:`up`, ("omega", i, j) the weight
        w_j of θ̇_j z_j in the angular velocity eq. 3.42 pairs with ``bodies[i]``, ω = Σ_j w_j θ̇_j z_j (eq. 3.29):
        1 for the joints up to its ``omega_joint`` (or ``joint``), else 0."""
        kind, i, r = slot
        if kind == "placement":
            return float(self.placements[i][r, 3])
        if kind == "com":
            return float(self.bodies[i].com[r])
        if kind == "omega":
            body = self.bodies[i]
            return 1.0 if 1 <= r <= (body.omega_joint or body.joint) else 0.0
        if kind == "height" and i == 0:
            return float(self.up()[r])
        raise NaodynError(f"{slot!r} is not a number of a chain that can be left free")

    def slots(self) -> tuple[Slot, ...]:
        """Every number that can be left free (see :meth:`value`)."""
        rows = range(3)
        return (
            tuple(("placement", j, r) for j in range(self.dof) for r in rows)
            + tuple(("com", i, r) for i in range(len(self.bodies)) for r in rows)
            + tuple(("height", 0, r) for r in rows)
            + tuple(("omega", i, j) for i in range(len(self.bodies)) for j in range(1, self.dof + 1))
        )

    def fingerprint(self) -> str:
        """Every number of the chain, printed exactly: the key of its derivation (with the engine version)."""
        return "|".join([self.name, self.family(), _exact(np.array([self.value(s) for s in self.free]))])

    def family(self) -> str:
        """The fingerprint without the name and the values of the ``free`` numbers: chains of one family have one
        derivation (:func:`derive`), and differ only in the constants their generated code starts with."""
        free = set(self.free)
        placements = []
        for j, p in enumerate(self.placements):
            entries = [repr(float(x)) for x in np.ravel(p)]
            for r in range(3):
                if ("placement", j, r) in free:
                    entries[4 * r + 3] = "*"
            placements.append(",".join(entries))
        parts = [_exact(self.base), *placements, *(_exact(a) for a in self.axes), *self.kinds, _exact(self.gravity)]
        if any(s[0] == "height" for s in self.free):
            up = ("*" if ("height", 0, r) in free else repr(self.value(("height", 0, r)) + 0.0) for r in range(3))
            parts.append("up:" + ",".join(up))  # + 0.0: −0.0 and 0.0 derive alike (both are folded to 0)
        else:
            parts.append("none" if self.height_axis is None else _exact(self.height_axis))
        for i, b in enumerate(self.bodies):
            com = ",".join("*" if ("com", i, r) in free else repr(float(b.com[r])) for r in range(3))
            omega = ",".join(
                "*" if ("omega", i, j) in free else repr(self.value(("omega", i, j))) for j in range(1, self.dof + 1)
            )
            parts += [str(b.joint), omega, repr(float(b.mass)), com, _exact(b.inertia)]
        parts.append("free:" + ";".join(f"{k}{i}.{r}" for k, i, r in self.free))
        return "|".join(parts)


def varying(chains: Sequence[SerialChain]) -> tuple[Slot, ...]:
    """The slots (:meth:`SerialChain.slots`) whose numbers are not the same in all ``chains``."""
    first, *others = chains
    return tuple(s for s in first.slots() if any(c.value(s) != first.value(s) for c in others))


def _exact(a: np.ndarray) -> str:
    return ",".join(repr(float(x)) for x in np.ravel(a))


@dataclass(frozen=True)
class Errata:
    """One switch per dynamics-changing erratum of the printed thesis (see the module docstring)."""

    eq_3_1_sign: bool = False
    table_3_5_d10_d11: bool = False
    omega5_for_m4: bool = False
    torso_com_from_pelvis: bool = False
    height_along_z0: bool = False

    @property
    def label(self) -> str:
        on = [f.name for f in fields(self) if getattr(self, f.name)]
        return "as_corrected" if not on else ("as_printed" if len(on) == len(fields(self)) else "+".join(on))


AS_CORRECTED = Errata()
AS_PRINTED = Errata(*(True for _ in fields(Errata)))

#: Each erratum switch alone, with its erratum number (docs/errata.md).
ERRATA: dict[str, tuple[str, Errata]] = {
    "eq_3_1_sign": ("E-2", Errata(eq_3_1_sign=True)),
    "table_3_5_d10_d11": ("E-3", Errata(table_3_5_d10_d11=True)),
    "omega5_for_m4": ("E-5", Errata(omega5_for_m4=True)),
    "torso_com_from_pelvis": ("E-6", Errata(torso_com_from_pelvis=True)),
    "height_along_z0": ("E-7", Errata(height_along_z0=True)),
}


def thesis_chain(support: str = "right", variant: Errata = AS_CORRECTED) -> SerialChain:
    """The thesis model of docs/thesis.md#dynamics as a :class:`SerialChain`: the chain of docs/conventions.md#dh-chain,
    the six masses on frames 2, 3, 6, 9, 10, 12 with eqs. 3.15 and 3.43–3.44 applied, gravity along −z of the world — or
    a printed variant.

    The numbers that some erratum changes (the translations of T_7, T_10, T_11, the torso CoM, the height axis, the
    weights of θ̇_6 … θ̇_9 in the ω that eq. 3.42 pairs with m4) are left ``free``, in every variant: the corrected
    model and every variant of one support side are one :meth:`SerialChain.family`, one derivation."""
    validation.support(support)
    return replace(_thesis_chain(support, variant), free=_errata_slots(support))


@cache
def _errata_slots(support: str) -> tuple[Slot, ...]:
    """The numbers that differ between the corrected chain and any printed variant."""
    return varying([_thesis_chain(support, v) for v in (AS_CORRECTED, *(e for _, e in ERRATA.values()))])


def _thesis_chain(support: str, variant: Errata) -> SerialChain:
    geometry = params.GEOMETRY
    if variant.table_3_5_d10_d11:  # E-3: free thigh and tibia lengths as Table 3.5 prints them
        geometry = replace(
            geometry,
            d10=params.TABLE_3_5_PRINTED_MM["d10"] * params.MM,
            d11=params.TABLE_3_5_PRINTED_MM["d11"] * params.MM,
        )
    chain = dh.leg_chain(support, geometry)
    placements = []
    for joint in chain.joints:
        p = joint.placement()
        if variant.eq_3_1_sign and joint.r:  # E-2: +r sin(alpha) instead of -r sin(alpha) in entry (2, 4) of eq. 3.1
            p[1, 3] = -p[1, 3]
        placements.append(p)
    # eq. 3.15 / 3.43 use the zero-pose frames of the corrected chain (the tables are world-oriented at q = 0)
    bodies = []
    for m in dh.lumped_masses(support):
        com, inertia = dh.mass_in_frame(chain, m)
        if variant.torso_com_from_pelvis and m.frame == chain.pelvis_joint:  # E-6: o6 = P, r67 further along z6
            com = com + np.array([0.0, 0.0, chain.pelvis_offset])
        omega = 5 if (variant.omega5_for_m4 and m.index == 4) else None  # E-5
        bodies.append(Body(m.frame, m.mass, com, inertia, omega, m.name))
    height = chain.base[:3, 2].copy() if variant.height_along_z0 else None  # E-7: z0 = x_M for the listing's TMO
    name = f"thesis-legs/{support}/{variant.label}"
    n = dh.N_JOINTS
    return SerialChain(
        name,
        chain.base,
        tuple(placements),
        tuple(np.array([0.0, 0, 1]) for _ in range(n)),
        ("revolute",) * n,
        tuple(bodies),
        height_axis=height,
    )


def dh_chain(
    name: str,
    rows: Sequence[dh.DHJoint],
    bodies: Sequence[Body],
    base: np.ndarray | None = None,
    gravity: object = None,
) -> SerialChain:
    """A chain from any modified-DH table (:class:`naodyn.models.dh.DHJoint` rows, all revolute about z)."""
    g = np.array([0.0, 0.0, -params.GRAVITY]) if gravity is None else np.asarray(gravity, dtype=float)
    return SerialChain(
        name,
        np.eye(4) if base is None else np.asarray(base, dtype=float),
        tuple(r.placement() for r in rows),
        tuple(np.array([0.0, 0, 1]) for _ in rows),
        ("revolute",) * len(rows),
        tuple(bodies),
        g,
    )


_AXES = {"X": (1.0, 0, 0), "Y": (0, 1.0, 0), "Z": (0, 0, 1.0)}


def pinocchio_chain(model: pin.Model, name: str = "") -> SerialChain:
    """A chain from a fixed-base serial Pinocchio model (revolute or prismatic joints, each the child of the previous
    one), e.g. ``example_robot_data.load("ur5").model``. Masses on the universe (the base) are ignored, as in
    Pinocchio."""
    placements, axes, kinds, bodies = [], [], [], []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        short = joint.shortname()
        if model.parents[j] != j - 1 or joint.nq != 1 or joint.nv != 1:
            raise NaodynError(
                f"joint {model.names[j]!r} ({short}) is not a 1-dof joint of a serial chain; "
                "naodyn.dynamics.symbolic.lagrange takes serial chains of revolute or prismatic joints"
            )
        if short.startswith("JointModelR") and short[-1] in _AXES and "Unbounded" not in short:
            kind, axis = "revolute", np.array(_AXES[short[-1]])
        elif short == "JointModelRevoluteUnaligned":
            kind, axis = "revolute", np.array(joint.extract().axis)
        elif short.startswith("JointModelP") and short[-1] in _AXES:
            kind, axis = "prismatic", np.array(_AXES[short[-1]])
        elif short == "JointModelPrismaticUnaligned":
            kind, axis = "prismatic", np.array(joint.extract().axis)
        else:
            raise NaodynError(
                f"joint {model.names[j]!r} has type {short}; the symbolic model takes revolute and prismatic joints"
            )
        placements.append(model.jointPlacements[j].homogeneous)
        axes.append(axis)
        kinds.append(kind)
        inertia = model.inertias[j]
        if inertia.mass > 0:
            bodies.append(Body(j, inertia.mass, inertia.lever.copy(), inertia.inertia.copy(), None, model.names[j]))
    return SerialChain(
        name or model.name,
        np.eye(4),
        tuple(placements),
        tuple(axes),
        tuple(kinds),
        tuple(bodies),
        model.gravity.linear.copy(),
    )


# ----------------------------------------------------------------------------------------------------------------
# The derivation
# ----------------------------------------------------------------------------------------------------------------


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


def _rotation(axis: np.ndarray, c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    """Rodrigues' rotation about a unit axis given cos and sin symbols."""
    u = _matrix(np.asarray(axis, dtype=float) / np.linalg.norm(axis))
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
            rot = rot * _rotation(chain.axes[j], c, s)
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
