"""The closed loop of fig. 5.1: references → controller → dynamic model (Pinocchio ABA) → integrate twice.

:func:`simulate` runs a whole walk on the support-rooted leg chain of each step, switching chains at every step.

**Integrators** (fixed step ``dt``):

* ``implicit-pd`` (default for the PID and PD + gravity): semi-implicit Euler with the controller's PD terms taken
  at the new state, D = dt·K_v + dt²·K_p folded into the joint armature of a simulation copy of the model, so
  ``pin.aba`` solves (M(q) + D)·a = τ(q + dt·v, v) − n(q, v) — :class:`naodyn.sim.integrators.ImplicitPD`, the step
  the whole-body loop uses too. Stable at 1 ms for the thesis gains; first-order accurate.
* ``semi-implicit``: the same step with the torque at the current state, D = 0 — the cheapest loop.
* ``explicit-euler``: q⁺ = q + dt·v, v⁺ = v + dt·a.
* ``rk4`` (default for computed torque): classical Runge–Kutta on (q, v); the reference at the half step is the
  quintic Hermite interpolation of the two samples (:func:`_hermite_midpoint`).

**Support switching.** At the first sample of each step the free foot has landed: the state (θ, θ̇) of the old
chain is mapped to the new chain by :func:`naodyn.kinematics.change_support` — positions by FK/IK, velocities by the leg
Jacobians — so the world poses of the pelvis and both feet are continuous. The new chain's world is placed where the
foot actually landed (the product of the switches' transforms), and its gravity vector is expressed in that frame, so a
landing error of a few mrad of tilt is carried exactly, not rounded away. The thesis does not say how it switched
(reading R-4, docs/errata.md#R-4: each step a separate single-support episode); naodyn follows that reading for the PID:
its integral of the error restarts at zero at every switch, because joint i of the new chain is another physical joint
with other gains.

**Divergence.** A non-finite or runaway velocity (the speed ‖θ̇‖, the 2-norm over the joints, above ``max_velocity``,
default 1000 rad/s) stops the run with :class:`naodyn.errors.SimulationDiverged`, naming the time, the speed and the
fastest joint.

**Support wrench and ZMP.** After the run, the ground reaction on the support foot and its moment about the support
ankle (:func:`support_wrench`) are the spatial force the ground transmits to the chain with its foot (the support
foot's own weight included: ``nao-h25-legs``; the thesis model has no foot mass): the first six RNEA torques of the
chain on a free-flyer base held at rest at the chain's world origin (:func:`floating_twin`), every sample of a
support phase in one ``pin.rneaInParallel`` call;
the contact model (:mod:`naodyn.dynamics.contact`) gives the zero-moment point on the sole plane (FootHeight below the
ankle, docs/sources.md#S-3a) and its signed margin to the sole rectangle (docs/sources.md#S-1c, > 0 inside).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import kinematics, validation
from naodyn.control import joint_space as control
from naodyn.control.base import Controller, ControllerFactory, Reference, torque_writer
from naodyn.dynamics import contact
from naodyn.errors import OutOfRange, diverged
from naodyn.gait import References
from naodyn.models import CHAIN_MODELS, load, nao_h25, params
from naodyn.sim.integrators import ImplicitPD
from naodyn.sim.result import Result

INTEGRATORS = ("implicit-pd", "semi-implicit", "explicit-euler", "rk4")


@dataclass(eq=False)
class _Chain:
    """The models of one support side: a simulation copy (with the implicit armature of ``step``), one for the
    controller and the free-flyer twin of the plant for the wrench analysis (:func:`floating_twin`), all with the
    gravity of the current step's world."""

    side: str
    sim: pin.Model
    sim_data: pin.Data
    floating: pin.Model
    controller: Controller
    ankle: NDArray[np.float64]  # the support ankle in the chain's own world (0, ∓d7, 0)
    step: ImplicitPD  # the implicit-pd step on ``sim`` (armature zero for the other integrators)

    def set_gravity(self, world_rotation: NDArray[np.float64]) -> None:
        g = world_rotation.T @ np.array([0.0, 0.0, -params.GRAVITY])
        for m in (self.sim, self.floating, getattr(self.controller, "model", None)):
            if m is not None:
                m.gravity = pin.Motion(g, np.zeros(3))


#: Valid ranges of the perturbations of :func:`simulate` (and of :class:`naodyn.sim.batch.Walk`).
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


def _chain(
    model: str,
    side: str,
    factory: ControllerFactory,
    dt: float,
    gains: tuple[float, float, float] = (1.0, 1.0, 1.0),
    mass_factor: float = 1.0,
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> _Chain:
    """The chain of one side: the plant (``sim``, and its free-flyer twin ``floating`` for the wrenches) with the
    walk's mass and CoM perturbation, the controller (gains times ``gains``) on the nominal model — a model error is
    the plant's, not the controller's."""
    sim, ctrl_model = (load(model, side).model for _ in range(2))
    sim = perturb(sim, mass_factor, com_offset)
    controller = control.scale_gains(factory(ctrl_model), gains)
    data = sim.createData()
    pin.framesForwardKinematics(sim, data, np.zeros(sim.nq))
    ankle = data.oMf[sim.getFrameId("support_ankle")].translation.copy()
    return _Chain(side, sim, data, floating_twin(sim), controller, ankle, ImplicitPD(sim, dt))


def _default_integrator(controller: Controller) -> str:
    """implicit-pd where the controller has stiff PD terms, else rk4."""
    return "rk4" if np.all(controller.implicit_gain(1e-3) == 0) else "implicit-pd"


#: Memory of a chain simulation per step (bytes: q, v, a, τ, the world placements, the contact wrench and ZMP; the
#: peak measured at 1 kHz, rounded up), for the estimate of :func:`naodyn.validation.sample_budget`.
#: The convention of every ABA call (``pin.aba(..., WORLD)``): the one ``pin.abaInParallel`` uses, so a batched walk
#: (:mod:`naodyn.sim.batch`) gets the single run's floating-point operations, even where a chaotic (saturated) run
#: would amplify a last-bit difference; it is also the faster of the two here.
WORLD = pin.Convention.WORLD

BYTES_PER_SAMPLE = 1_200


def simulate(
    model: str,
    references: References,
    controller: str | ControllerFactory = "pid",
    dt: float | None = None,
    integrator: str = "auto",
    saturate: bool = False,
    max_velocity: float = 1000.0,
    progress: Callable[[int, int], None] | None = None,
    gains: tuple[float, float, float] = (1.0, 1.0, 1.0),
    mass_factor: float = 1.0,
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> Result:
    """Track ``references`` (sampled every ``dt``, from :func:`naodyn.gait.references`) on ``model``
    ("thesis-legs" or "nao-h25-legs") with ``controller`` (a name of :data:`naodyn.control.joint_space.CONTROLLERS`
    or a factory model → :class:`naodyn.control.base.Controller`); see the module docstring. ``saturate`` clips τ at
    the NAO effort limits (off, as in the thesis). ``progress(done, total)`` is called at the end of each support
    phase. Returns a
    :class:`naodyn.sim.result.Result`. References of more samples than the cap of
    :func:`naodyn.validation.sample_budget` are refused (:class:`~naodyn.errors.TooLarge`) before anything is
    allocated.

    Perturbations (:func:`perturbation` for the ranges; the defaults change nothing): ``gains`` multiply the
    controller's (K_p, K_v, K_i) — a factor ≠ 1 on a gain the controller does not have is refused —, ``mass_factor``
    every link's mass and rotational inertia, and ``com_offset`` (m) is added to every link's CoM (:func:`perturb`).
    The mass factor and the CoM offset act on the simulated plant only — the controller's model (PD + gravity,
    computed torque) stays nominal, so they are model errors —; the gain factors act on the controller (and on the
    implicit-PD damping D that follows from its gains)."""
    validation.choice("model", model, CHAIN_MODELS)
    t = np.asarray(references.t)
    n = validation.integer("number of reference samples", t.shape[0], low=2)
    validation.sample_budget(f"the {model} simulation", n, BYTES_PER_SAMPLE)
    step_dt = float(t[1] - t[0])
    if dt is not None and abs(validation.real("dt", dt, unit="s") - step_dt) > 1e-12:
        raise OutOfRange("dt", dt, f"the references' sampling step, {step_dt:g} s")
    validation.real("max_velocity", max_velocity, low=0.0, low_open=True, unit="rad/s")
    factors, mass, offset = perturbation(gains, mass_factor, com_offset)
    factory = control.controller_factory(controller) if isinstance(controller, str) else controller
    chains = {side: _chain(model, side, factory, step_dt, factors, mass, offset) for side in validation.SUPPORTS}
    first = chains[str(references.support[0])]
    if integrator == "auto":
        integrator = _default_integrator(first.controller)
    validation.choice("integrator", integrator, INTEGRATORS)
    validation.choice("saturate", saturate, (True, False))

    nj = references.q_ref.shape[1]
    out = {k: np.zeros((n, nj)) for k in ("q", "v", "a", "tau")}
    world = np.eye(4)
    worlds = np.empty((n, 4, 4))
    q, v = np.array(references.q_ref[0]), np.array(references.v_ref[0])
    bounds = np.flatnonzero(np.diff(references.step)) + 1
    starts, ends = np.r_[0, bounds], np.r_[bounds, n - 1]
    stepper = _STEPPERS[integrator]
    for k0, k1 in zip(starts, ends):
        chain = chains[str(references.support[k0])]
        chain.set_gravity(world[:3, :3])
        chain.controller.reset()
        if integrator == "implicit-pd":
            chain.step.engage(chain.controller)
        else:
            chain.step.release()
        last = int(k1) == n - 1
        end = (
            tuple(x[k1] for x in (references.q_ref, references.v_ref, references.a_ref))
            if last
            else _end_of_step_reference(references, int(k1), model)
        )
        q, v = stepper(chain, references, int(k0), int(k1), end, q, v, step_dt, out, saturate, max_velocity)
        worlds[k0:k1] = world
        if k1 < n - 1:
            change = kinematics.change_support(q, v, chain.side, model=model)
            world = world @ change.world
            q, v = change.theta, change.theta_dot
        if progress is not None:
            progress(int(k1), n - 1)
    out["q"][n - 1], out["v"][n - 1] = q, v
    out["a"][n - 1], out["tau"][n - 1] = out["a"][n - 2], out["tau"][n - 2]
    worlds[n - 1] = world
    return _result(model, factory, integrator, step_dt, references, out, worlds, chains)


def _end_of_step_reference(references: References, k1: int, model: str) -> Reference:
    """The reference at the switch time t_{k1} in the chain of the step that ends there (sample k1 already belongs
    to the next step's chain): the next chain's first reference mapped back by :func:`naodyn.kinematics.change_support`
    (exact θ_d, θ̇_d); θ̈_d extrapolated linearly from the last two samples (O(dt²), used by one step only)."""
    back = kinematics.change_support(
        references.q_ref[k1], references.v_ref[k1], str(references.support[k1]), model=model
    )
    a = 2.0 * references.a_ref[k1 - 1] - references.a_ref[k1 - 2]
    return back.theta, back.theta_dot, a


def _reference_after(references: References, k: int, k1: int, end: Reference) -> Reference:
    """The reference at t_{k+1} in the chain of sample k: the next sample, or ``end`` at the step's last step."""
    if k + 1 < k1:
        return references.q_ref[k + 1], references.v_ref[k + 1], references.a_ref[k + 1]
    return end


def _references_after(references: References, k0: int, k1: int, end: Reference) -> Reference:
    """:func:`_reference_after` for k = k0 … k1−1 at once: rows k0+1 … k1−1 of the references, then ``end``."""
    rows = (references.q_ref, references.v_ref, references.a_ref)
    return cast(Reference, tuple(np.concatenate([x[k0 + 1 : k1], np.asarray(e)[None]]) for x, e in zip(rows, end)))


def _euler_steps(
    chain: _Chain,
    refs: References,
    k0: int,
    k1: int,
    end: Reference,
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    dt: float,
    out: dict[str, NDArray[np.float64]],
    saturate: bool,
    max_velocity: float,
    mode: str,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Steps k0 … k1−1 of one support phase with an Euler-type integrator; fills ``out`` rows k0 … k1 (row k1 with
    the state reached, which the caller maps to the next chain) and returns that state (views of row k1).

    Per step, with θ_d(t_{k+1}) from :func:`_references_after` and D the engaged armature:

    * ``implicit-pd``: τ = τ_ctrl(q + dt·v, v; θ_d(t_{k+1})), a = ABA(q, v, τ) on M + D, applied τ − D·a, then
      v⁺ = v + dt·a, q⁺ = q + dt·v⁺ (:class:`ImplicitPD`'s predict, torque and advance, inlined);
    * ``semi-implicit``: τ = τ_ctrl(q, v; θ_d(t_k)), D = 0, the same v⁺, q⁺;
    * ``explicit-euler``: τ = τ_ctrl(q, v; θ_d(t_k)), q⁺ = q + dt·v, v⁺ = v + dt·a;

    then the controller's ``advance(dt, q⁺, θ_d(t_{k+1}))`` and the divergence check |v⁺|² < ``max_velocity``².
    The arithmetic is element-wise in the order written, into preallocated rows of ``out`` (no allocation per step
    but ABA's result)."""
    m, d, ctrl, step = chain.sim, chain.sim_data, chain.controller, chain.step
    implicit, explicit = mode == "implicit-pd", mode == "explicit-euler"
    limit, limit2 = m.upperEffortLimit, max_velocity**2
    aba, world, clip, advance_ctrl = pin.aba, WORLD, step.clip, ctrl.advance
    torque_into = torque_writer(ctrl)
    oq, ov, oa, otau = out["q"], out["v"], out["a"], out["tau"]
    oq[k0], ov[k0] = q, v
    after = _references_after(refs, k0, k1, end)
    if implicit:
        times, targets = refs.t[k0:k1] + dt, after
    else:
        times, targets = refs.t[k0:k1], (refs.q_ref[k0:k1], refs.v_ref[k0:k1], refs.a_ref[k0:k1])
    damping = step.damping
    work, predicted = np.empty(m.nv), np.empty(m.nq)
    rows = zip(range(k0, k1), times, zip(*targets), zip(*after), oq[k0 + 1 : k1 + 1], ov[k0 + 1 : k1 + 1])
    for k, tk, ref, nxt, q_new, v_new in rows:
        tau = otau[k]
        if implicit:
            np.multiply(v, dt, predicted)
            predicted += q
            torque_into(tau, tk, predicted, v, ref)
        else:
            torque_into(tau, tk, q, v, ref)
        if saturate:
            tau[:] = clip(tau, limit)
            damping = step.damping
        a = aba(m, d, q, v, tau, world)
        oa[k] = a
        if implicit:
            np.multiply(damping, a, work)
            tau -= work
            if saturate:
                np.clip(tau, -limit, limit, tau)
        if explicit:
            np.multiply(v, dt, work)
            np.add(q, work, q_new)
            np.multiply(a, dt, work)
            np.add(v, work, v_new)
        else:
            np.multiply(a, dt, work)
            np.add(v, work, v_new)
            np.multiply(v_new, dt, work)
            np.add(q, work, q_new)
        q, v = q_new, v_new
        advance_ctrl(dt, q, nxt)
        if not v.dot(v) < limit2:
            raise diverged(float(refs.t[k] + dt), "velocity (rad/s)", v, max_velocity)
    return q, v


def _rk4_steps(
    chain: _Chain,
    refs: References,
    k0: int,
    k1: int,
    end: Reference,
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    dt: float,
    out: dict[str, NDArray[np.float64]],
    saturate: bool,
    max_velocity: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Classical RK4 on (q, v) for steps k0 … k1−1 (half-step reference: see the module docstring)."""
    m, d, ctrl = chain.sim, chain.sim_data, chain.controller
    t, qr, vr, ar = refs.t, refs.q_ref, refs.v_ref, refs.a_ref
    limit = m.upperEffortLimit

    def accel(
        time: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Reference
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        tau = ctrl.torque(time, q, v, ref)
        if saturate:
            tau = np.clip(tau, -limit, limit)
        return pin.aba(m, d, q, v, tau, WORLD), tau

    for k in range(k0, k1):
        out["q"][k], out["v"][k] = q, v
        here = (qr[k], vr[k], ar[k])
        nxt = _reference_after(refs, k, k1, end)
        mid = _hermite_midpoint(here, nxt, dt)
        a1, tau = accel(t[k], q, v, here)
        a2, _ = accel(t[k] + dt / 2, q + dt / 2 * v, v + dt / 2 * a1, mid)
        a3, _ = accel(t[k] + dt / 2, q + dt / 2 * (v + dt / 2 * a1), v + dt / 2 * a2, mid)
        a4, _ = accel(t[k] + dt, q + dt * (v + dt / 2 * a2), v + dt * a3, nxt)
        q = q + dt * v + dt**2 / 6 * (a1 + a2 + a3)
        v = v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        ctrl.advance(dt, q, nxt)
        if not v.dot(v) < max_velocity**2:
            raise diverged(float(t[k] + dt), "velocity (rad/s)", v, max_velocity)
        out["a"][k], out["tau"][k] = a1, tau
    return q, v


def _hermite_midpoint(here: Reference, nxt: Reference, dt: float) -> Reference:
    """The reference at the half step by quintic Hermite interpolation of (θ_d, θ̇_d, θ̈_d) between the two samples:
    errors O(dt⁶), O(dt⁵), O(dt⁴) in θ_d, θ̇_d, θ̈_d, so RK4 keeps its fourth order on sampled references."""
    (q0, v0, a0), (q1, v1, a1) = here, nxt
    q = 0.5 * (q0 + q1) + 5 * dt / 32 * (v0 - v1) + dt**2 / 64 * (a0 + a1)
    v = 15 / 8 * (q1 - q0) / dt - 7 / 16 * (v0 + v1) + dt / 32 * (a1 - a0)
    a = 1.5 * (v1 - v0) / dt - 0.25 * (a0 + a1)
    return q, v, a


_STEPPERS: dict[str, Callable[..., tuple[NDArray[np.float64], NDArray[np.float64]]]] = {
    "implicit-pd": partial(_euler_steps, mode="implicit-pd"),
    "semi-implicit": partial(_euler_steps, mode="semi-implicit"),
    "explicit-euler": partial(_euler_steps, mode="explicit-euler"),
    "rk4": _rk4_steps,
}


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


def _result(
    model: str,
    factory: ControllerFactory,
    integrator: str,
    dt: float,
    refs: References,
    out: dict[str, NDArray[np.float64]],
    worlds: NDArray[np.float64],
    chains: dict[str, _Chain],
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
