"""The support-rooted leg chains of a walk (fig. 5.1's dynamic model): for each support side the simulated plant,
its controller, its free-flyer twin; the switch between them; and the walk's support wrench, ZMP and Result.

The loop itself — references → controller → ABA (eq. 3.54) → integrate twice, one walk or K in lockstep — is
:mod:`naodyn.sim.lockstep`; :func:`naodyn.sim.simulate` runs it.

**Support switching.** At the first sample of each step the free foot has landed: the state (θ, θ̇) of the old
chain is mapped to the new chain by :func:`naodyn.kinematics.change_support` — positions by FK/IK, velocities by the
leg Jacobians — so the world poses of the pelvis and both feet are continuous. The new chain's world is placed where
the foot actually landed (the product of the switches' transforms), and its gravity vector is expressed in that
frame (:meth:`Chain.set_gravity`), so a landing error of a few mrad of tilt is carried exactly, not rounded away. The
thesis does not say how it switched (reading R-4, docs/errata.md#R-4: each step a separate single-support episode);
naodyn follows that reading for the PID: its integral of the error restarts at zero at every switch, because joint i
of the new chain is another physical joint with other gains. The reference at the switch time in the old chain is
:func:`end_of_step_reference`.

**Support wrench and ZMP.** After the run, the ground reaction on the support foot and its moment about the support
ankle (:func:`support_wrench`) are the spatial force the ground transmits to the chain with its foot (the support
foot's own weight included: ``nao-h25-legs``; the thesis model has no foot mass): the first six RNEA torques of the
chain on a free-flyer base held at rest at the chain's world origin (:func:`floating_twin`), every sample of a
support phase in one ``pin.rneaInParallel`` call;
the contact model (:mod:`naodyn.dynamics.contact`) gives the zero-moment point on the sole plane (FootHeight below the
ankle, docs/sources.md#S-3a) and its signed margin to the sole rectangle (docs/sources.md#S-1c, > 0 inside).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import kinematics, validation
from naodyn.control import joint_space as control
from naodyn.control.base import Controller, ControllerFactory, Reference
from naodyn.dynamics import contact
from naodyn.errors import NaodynError
from naodyn.gait import References
from naodyn.models import nao_h25, params
from naodyn.sim.result import Result


@dataclass(eq=False)
class Chain:
    """The models of one support side: the simulated plant (``sim``; the loop copies it into its pools, with the
    implicit-PD armature), the controller (on its own, nominal model) and the free-flyer twin of the plant for the
    wrench analysis (:func:`floating_twin`), all with the gravity of the current step's world."""

    side: str
    sim: pin.Model
    sim_data: pin.Data
    floating: pin.Model
    controller: Controller
    ankle: NDArray[np.float64]  # the support ankle in the chain's own world (0, ∓d7, 0)

    def set_gravity(self, world_rotation: NDArray[np.float64]) -> None:
        g = world_rotation.T @ np.array([0.0, 0.0, -params.GRAVITY])
        for m in (self.sim, self.floating, getattr(self.controller, "model", None)):
            if m is not None:
                m.gravity = pin.Motion(g, np.zeros(3))


#: Valid ranges of the perturbations of a walk (:func:`naodyn.sim.simulate`, :class:`naodyn.sim.Walk`).
GAIN_FACTOR_RANGE = (0.0, 100.0)  # (0, 100]
MASS_FACTOR_RANGE = (0.0, 10.0)  # (0, 10]
MAX_COM_OFFSET = 0.1  # m, per component


def perturbation(
    gains: object, mass_factor: object, com_offset: object
) -> tuple[tuple[float, float, float], float, tuple[float, float, float]]:
    """The perturbations of one walk as floats, checked: gain factors on (K_p, K_v, K_i) each in (0, 100], a mass
    factor in (0, 10], a CoM offset (m, link frame) with every component in [−0.1, 0.1]."""
    g = validation.vector("gains (factors on K_p, K_v, K_i)", gains, 3)
    factors = tuple(
        validation.real(
            f"gain factor on {name}", float(x), low=GAIN_FACTOR_RANGE[0], high=GAIN_FACTOR_RANGE[1], low_open=True
        )
        for name, x in zip(("K_p", "K_v", "K_i"), g)
    )
    mass = validation.real(
        "mass_factor", mass_factor, low=MASS_FACTOR_RANGE[0], high=MASS_FACTOR_RANGE[1], low_open=True
    )
    c = validation.vector("com_offset (m)", com_offset, 3)
    offset = tuple(
        validation.real(f"com_offset[{i}]", float(x), low=-MAX_COM_OFFSET, high=MAX_COM_OFFSET, unit="m")
        for i, x in enumerate(c)
    )
    return cast("tuple[float, float, float]", factors), mass, cast("tuple[float, float, float]", offset)


def perturb(model: pin.Model, mass_factor: float, com_offset: tuple[float, float, float]) -> pin.Model:
    """``model`` with every body's mass and rotational inertia (about its CoM) times ``mass_factor`` (the same
    density) and ``com_offset`` added to its CoM (link frame): I_c → (f·m, c + δ, f·I_c). Unchanged (the same
    object) for factor 1 and zero offset; otherwise a copy, the input untouched."""
    if mass_factor == 1.0 and not any(com_offset):
        return model
    out = model.copy()
    offset = np.asarray(com_offset, dtype=float)
    for i, inertia in enumerate(model.inertias):
        out.inertias[i] = pin.Inertia(mass_factor * inertia.mass, inertia.lever + offset, mass_factor * inertia.inertia)
    return out


def build(
    nominal: dict[str, pin.Model],
    factory: ControllerFactory,
    perturbation: tuple[tuple[float, float, float], float, tuple[float, float, float]],
) -> dict[str, Chain]:
    """A walk's chains of both sides from the ``nominal`` models (copied): the plant (``sim``, and its free-flyer
    twin ``floating`` for the wrenches) with the walk's mass and CoM perturbation (:func:`perturbation`'s
    (gains, mass factor, CoM offset)), the controller (gains times the factors) on the nominal model — a model error
    is the plant's, not the controller's."""
    gains, mass, offset = perturbation
    chains = {}
    for side, nom in nominal.items():
        sim = perturb(nom.copy(), mass, offset)
        controller = control.scale_gains(factory(nom.copy()), gains)
        chains[side] = Chain(side, sim, sim.createData(), floating_twin(sim), controller, ankle(nom))
    return chains


def ankle(model: pin.Model) -> NDArray[np.float64]:
    """The support ankle (frame ``support_ankle``) in the chain's own world, at the zero posture."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    return data.oMf[model.getFrameId("support_ankle")].translation.copy()


#: Memory of a chain simulation per step (bytes: q, v, a, τ, the world placements, the contact wrench and ZMP; the
#: peak measured at 1 kHz, rounded up), for the estimate of :func:`naodyn.validation.sample_budget`.
BYTES_PER_SAMPLE = 1_200


@dataclass(eq=False)
class Plan:
    """One walk: its references, its chains of both sides (:func:`build`), its support phases
    (k0, k1) — steps k0 … k1−1, sample k1 the next phase's first —, the world placements of its phases and what
    stopped it (a divergence, or a support switch that failed)."""

    refs: References
    chains: dict[str, Chain]
    phases: list[tuple[int, int]] = field(init=False)
    n: int = field(init=False)
    world: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    worlds: list[tuple[int, NDArray[np.float64]]] = field(default_factory=list)
    error: NaodynError | None = None
    active: bool = True

    def __post_init__(self) -> None:
        self.n = len(self.refs.t)
        bounds = np.flatnonzero(np.diff(self.refs.step)) + 1
        self.phases = [(int(a), int(b)) for a, b in zip(np.r_[0, bounds], np.r_[bounds, self.n - 1])]


def end_of_step_reference(references: References, k1: int, model: str) -> Reference:
    """The reference at the switch time t_{k1} in the chain of the step that ends there (sample k1 already belongs
    to the next step's chain): the next chain's first reference mapped back by :func:`naodyn.kinematics.change_support`
    (exact θ_d, θ̇_d); θ̈_d extrapolated linearly from the last two samples (O(dt²), used by one step only)."""
    back = kinematics.change_support(
        references.q_ref[k1], references.v_ref[k1], str(references.support[k1]), model=model
    )
    a = 2.0 * references.a_ref[k1 - 1] - references.a_ref[k1 - 2]
    return back.theta, back.theta_dot, a


def after(references: References, k0: int, k1: int, end: Reference) -> Reference:
    """The reference at t_{k+1} in the chain of sample k, for k = k0 … k1−1 of one support phase: rows k0+1 … k1−1 of
    the references, then ``end`` (:func:`end_of_step_reference`, or the last sample)."""
    rows = (references.q_ref, references.v_ref, references.a_ref)
    return cast(Reference, tuple(np.concatenate([x[k0 + 1 : k1], np.asarray(e)[None]]) for x, e in zip(rows, end)))


# ----------------------------------------------------------------------------------------------------------------
# Support wrench, ZMP and the Result
# ----------------------------------------------------------------------------------------------------------------


def floating_twin(chain_model: pin.Model) -> pin.Model:
    """The chain on a free-flyer root joint: the base body (the support foot, the chain model's joint-0 inertia)
    carried by a free-flyer joint at the world origin, then the chain's joints with their placements and inertias, and
    the chain's gravity. At the base configuration (0, 0, 0, 0, 0, 0, 1) with zero base velocity and acceleration its
    kinematics are the chain's; the first six RNEA torques are then the spatial force (f, n_O) that holds the base:
    f = Σ_i m_i·(a_ci − g), n_O = Σ_i (c_i × m_i·(a_ci − g) + ḣ_i) over every body i, foot included (a_ci, c_i its CoM's
    acceleration and position, ḣ_i the rate of its angular momentum about c_i) — the ground reaction, world axes,
    moment about the origin (:func:`support_wrench`)."""
    twin = pin.Model()
    twin.name = chain_model.name
    base = twin.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "support_foot")
    twin.appendBodyToJoint(base, chain_model.inertias[0], pin.SE3.Identity())
    for i in range(1, chain_model.njoints):
        j = twin.addJoint(
            chain_model.parents[i] + 1, chain_model.joints[i], chain_model.jointPlacements[i], chain_model.names[i]
        )
        twin.appendBodyToJoint(j, chain_model.inertias[i], pin.SE3.Identity())
    twin.gravity = chain_model.gravity
    return twin


def support_wrench(
    floating: pin.Model, q: ArrayLike, v: ArrayLike, a: ArrayLike, ankle: NDArray[np.float64], threads: int = 1
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Ground reaction on the support foot (force N, moment N·m about the support ankle), chain-world axes, for
    states (N, n) — the rows of one support phase — of the chain whose free-flyer twin is ``floating``
    (:func:`floating_twin`, with that phase's gravity).

    RNEA on the twin at (q_b, θ) = ((0, 0, 0, 0, 0, 0, 1), q), (v_b, θ̇) = (0, v), (a_b, θ̈) = (0, a), all samples in one
    ``pin.rneaInParallel`` call on ``threads`` OpenMP threads, gives τ_b = (f, n_O): the force and the moment about the
    origin that the ground applies to the foot — the spatial force the base transmits to link 1 (``data.f[1]`` of the
    fixed-base RNEA) minus the foot's weight m₀·g at its CoM c₀; the moment about the ankle p is n_O − p × f."""
    q, v, a = (np.atleast_2d(x) for x in (q, v, a))
    n, nj = q.shape
    big_q = np.zeros((nj + 7, n), order="F")
    big_q[6] = 1.0
    big_q[7:] = q.T
    big_v, big_a = np.zeros((nj + 6, n), order="F"), np.zeros((nj + 6, n), order="F")
    big_v[6:], big_a[6:] = v.T, a.T
    tau = np.empty((nj + 6, n), order="F")
    pin.rneaInParallel(threads, pin.ModelPool(floating, threads), big_q, big_v, big_a, tau)
    force = tau[:3].T
    return force, tau[3:6].T - np.cross(ankle, force)


def result(
    model: str,
    integrator: str,
    dt: float,
    refs: References,
    out: dict[str, NDArray[np.float64]],
    worlds: NDArray[np.float64],
    chains: dict[str, Chain],
    threads: int = 1,
) -> Result:
    """The :class:`~naodyn.sim.result.Result` of a run: its rows ``out``, the chain-world placements ``worlds`` and,
    per support phase, the support wrench (:func:`support_wrench` on ``threads`` threads), ZMP and sole margin."""
    n = worlds.shape[0]
    force, moment, zmp_local, margin = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n)
    ankle = np.zeros((n, 3))
    bounds = np.flatnonzero(np.any(np.diff(worlds.reshape(n, 16), axis=0) != 0, axis=1)) + 1
    for i0, i1 in zip(np.r_[0, bounds], np.r_[bounds, n]):
        chain = chains[str(refs.support[i0])]
        chain.set_gravity(worlds[i0][:3, :3])
        force[i0:i1], moment[i0:i1] = support_wrench(
            chain.floating, out["q"][i0:i1], out["v"][i0:i1], out["a"][i0:i1], chain.ankle, threads
        )
        ankle[i0:i1] = chain.ankle
        zmp_local[i0:i1] = contact.zero_moment_point(force[i0:i1], moment[i0:i1], ankle[i0:i1], nao_h25.FOOT_HEIGHT)
        rel = zmp_local[i0:i1] - chain.ankle
        margin[i0:i1] = np.where(np.isfinite(rel[:, 0]), contact.sole_margin(chain.side, rel[:, 0], rel[:, 1]), np.nan)
    rot, pos = worlds[:, :3, :3], worlds[:, :3, 3]

    def to_world(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.einsum("nij,nj->ni", rot, x)

    name = getattr(chains["right"].controller, "name", type(chains["right"].controller).__name__)
    return Result(
        model=model,
        controller=f"{name} ({integrator})",
        dt=dt,
        t=np.asarray(refs.t, dtype=float).copy(),
        step=np.asarray(refs.step).copy(),
        support=np.asarray(refs.support).astype(str),
        support_ankle=to_world(ankle) + pos,
        q=out["q"],
        v=out["v"],
        a=out["a"],
        tau=out["tau"],
        q_ref=np.asarray(refs.q_ref).copy(),
        v_ref=np.asarray(refs.v_ref).copy(),
        pelvis_ref=np.asarray(refs.pelvis).copy(),
        foot_ref=np.asarray(refs.foot).copy(),
        wrench=np.concatenate([to_world(force), to_world(moment)], axis=1),
        zmp=to_world(zmp_local) + pos,
        zmp_margin=margin,
    )
