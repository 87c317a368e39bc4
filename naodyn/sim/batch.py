"""K walks of one chain model in lockstep: the loop of :mod:`naodyn.sim.chain` vectorised over walks, its dynamics
by Pinocchio's OpenMP ``pin.abaInParallel`` (and ``pin.rneaInParallel`` for the gravity of PD + gravity).

Each :class:`Walk` has its own references (its gait, support-switch times and length), gain factors, initial state
(the first reference sample) and plant perturbation (mass factor, CoM offset: :func:`naodyn.sim.chain.perturb`).
:func:`simulate_batch` returns, per walk, the :class:`naodyn.sim.result.Result` that
``naodyn.sim.chain.simulate(model, walk.references, controller, integrator=…, gains=…, mass_factor=…,
com_offset=…)`` returns — equal to round-off (the tests hold it to 1e-9 rad) — or the error that stopped that walk
alone: :class:`~naodyn.errors.SimulationDiverged`, or the naodyn error of a support switch that cannot be made
(e.g. :class:`~naodyn.errors.NearSingular` at a stretched knee), as the single run raises it.

**Layout.** States, torques and gains are (K × 12) arrays, one row per walk; their transposes are the (12 × K)
Fortran-ordered arrays Pinocchio's parallel algorithms take, one column per walk. The controller laws are evaluated
for all walks at once, element-wise in the single loop's order (PID eq. 5.1; PD + gravity), so each walk gets the
same floating-point operations as in :func:`naodyn.sim.chain.simulate` but the ABA's.

**Per-walk models.** ``pin.abaInParallel`` evaluates column i with the model of the OpenMP *thread* that runs it
(pool entry ``omp_get_thread_num()``, static schedule), not with entry i: a pool holds one model per thread. Walks
differ in their models — the support side, the perturbation, the implicit-PD armature D = dt·K_v + dt²·K_p of their
gains, and the gravity direction of their current support world —, so the batch is cut into groups of T columns
(T threads), each group with its own pool whose entry j is the current model of the group's walk j; one
``abaInParallel(T, pool, …)`` call per group gives every walk its own model. :func:`_thread_map_ok` checks that the
OpenMP runtime maps columns to entries so (once per process); where it does not, the groups have one column.
A support switch replaces the walk's pool entry by its chain of the other side (a copy into the pool, a few µs).
The threads of one call wait for each other at its end, once per group and step, for one ABA (~3 µs) of work each:
on two cores that another process also uses, 2 threads measured 6–30× slower than 1 (K = 64 and 128, one-step
walks), on idle cores up to 1.6× faster (3.3 against 5.2 µs per walk-step at K = 64), so the default is one
thread (benchmarks/bench_sweep.py measures both), and a sweep uses its cores with one process per core
(:mod:`naodyn.sweeps.cluster`). The support wrenches of the Results run on the same threads, one ``rneaInParallel``
call per support phase.

**Events.** A walk's switch (:func:`naodyn.kinematics.change_support`, world and gravity, the PID integral reset, as
in the single loop) and its end are handled at that walk only. A walk that diverges (|θ̇|² ≥ ``max_velocity``²,
or non-finite) is stopped alone and reported; a stopped or finished walk's row keeps being advanced from a benign
state (its reference at rest) until the batch ends — cheaper than reshaping the batch — and its samples are dropped.

Run: integrators ``implicit-pd`` (default), ``semi-implicit`` and ``explicit-euler``; controllers ``pid`` and
``pd-gravity``. Refused with :class:`~naodyn.errors.NotBatched`: ``rk4`` and ``computed-torque`` (its default
integrator): RK4 needs four dynamics evaluations per step at Hermite half-step references per walk, and computed
torque a per-walk RNEA at each of them; neither is vectorised here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import cast

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from naodyn import kinematics, validation
from naodyn.control import joint_space as control
from naodyn.control.base import Reference
from naodyn.errors import NaodynError, NotBatched, OutOfRange, diverged
from naodyn.gait import References
from naodyn.models import CHAIN_MODELS, load
from naodyn.sim import chain
from naodyn.sim.integrators import ImplicitPD
from naodyn.sim.result import Result

BATCH_CONTROLLERS = ("pid", "pd-gravity")
BATCH_INTEGRATORS = ("implicit-pd", "semi-implicit", "explicit-euler")
#: Calls of ``progress`` every this many steps.
PROGRESS_EVERY = 200


@dataclass(frozen=True)
class Walk:
    """One walk of a batch: its references (θ on the chain model, as :func:`naodyn.sim.chain.simulate` takes; the
    first sample is its initial state, so an initial error is a perturbed first sample), factors on the
    controller's (K_p, K_v, K_i), a factor on every link's mass and rotational inertia (same density) and an offset
    (m) added to every link's CoM in its link frame. Ranges: :func:`naodyn.sim.chain.perturbation`."""

    references: References
    gains: tuple[float, float, float] = (1.0, 1.0, 1.0)
    mass_factor: float = 1.0
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@cache
def _thread_map_ok(threads: int) -> bool:
    """Whether ``pin.abaInParallel(threads, pool, …)`` on ``threads`` columns evaluates column j with pool entry j
    (the static OpenMP schedule: one column per thread): probed with entries of different armature."""
    base = load("thesis-legs", "right").model
    pool = pin.ModelPool(base, threads)
    models = pool.getModels()
    for j in range(threads):
        m = base.copy()
        m.armature = np.full(m.nv, 0.1 * (j + 1))
        models[j] = m
    q = np.zeros((base.nq, threads), order="F")
    tau = np.ones((base.nv, threads), order="F")
    a = np.zeros((base.nv, threads), order="F")
    pin.abaInParallel(threads, pool, q, q, tau, a)
    for j in range(threads):
        m = base.copy()
        m.armature = np.full(m.nv, 0.1 * (j + 1))
        if not np.allclose(a[:, j], pin.aba(m, m.createData(), q[:, j], q[:, j], tau[:, j]), rtol=1e-12, atol=0):
            return False
    return True


@dataclass(eq=False)
class _Group:
    """Columns ``lo`` … ``hi``−1 of the batch and the pools whose entry j holds walk lo+j's current models."""

    lo: int
    hi: int
    sim: pin.ModelPool
    gravity: pin.ModelPool | None  # PD + gravity: the controllers' (nominal) models
    views: tuple[NDArray[np.float64], ...] = field(default=())


@dataclass(eq=False)
class _WalkPlan:
    """One walk's chains, phases and bookkeeping."""

    refs: References
    chains: dict[str, chain._Chain]
    phases: list[tuple[int, int]]
    n: int
    world: NDArray[np.float64]
    worlds: list[tuple[int, NDArray[np.float64]]]
    error: NaodynError | None = None  # what stopped the walk: a divergence, or a support switch that failed
    active: bool = True


def simulate_batch(
    model: str,
    walks: Sequence[Walk],
    controller: str = "pid",
    integrator: str = "auto",
    saturate: bool = False,
    threads: int | None = None,
    max_velocity: float = 1000.0,
    progress: Callable[[int, int], None] | None = None,
) -> list[Result | NaodynError]:
    """Simulate ``walks`` on ``model`` ("thesis-legs" or "nao-h25-legs") in lockstep with ``controller``
    (:data:`BATCH_CONTROLLERS`) and ``integrator`` (:data:`BATCH_INTEGRATORS`; "auto": implicit-pd), on
    ``threads`` OpenMP threads (default 1: see the module docstring). Returns one entry per walk, in order: its
    Result, or the error that stopped it (module docstring). ``progress(done, total)`` is called every
    :data:`PROGRESS_EVERY` steps of the longest walk. All walks must share one sampling step; their lengths and
    support-switch times may differ. See the module docstring."""
    validation.choice("model", model, CHAIN_MODELS)
    if controller == "computed-torque":
        raise NotBatched("controller", controller, "its per-walk RNEA at RK4's stages is not vectorised")
    validation.choice("batched controller", controller, BATCH_CONTROLLERS)
    if integrator == "auto":
        integrator = "implicit-pd"
    if integrator == "rk4":
        raise NotBatched("integrator", integrator, "RK4's Hermite half-step references per walk are not vectorised")
    validation.choice("batched integrator", integrator, BATCH_INTEGRATORS)
    validation.choice("saturate", saturate, (True, False))
    limit = validation.real("max_velocity", max_velocity, low=0.0, low_open=True, unit="rad/s")
    threads = 1 if threads is None else validation.integer("threads", threads, low=1, high=256)
    walks = list(walks)
    validation.integer("number of walks", len(walks), low=1)
    for i, w in enumerate(walks):
        if not isinstance(w, Walk):
            raise OutOfRange(f"walks[{i}]", type(w).__name__, "a naodyn.sim.batch.Walk")
    perturbations = [chain.perturbation(w.gains, w.mass_factor, w.com_offset) for w in walks]
    for i, w in enumerate(walks):  # each walk's arrays are allocated apart: the cap applies to each, as to one run
        n = validation.integer(f"walks[{i}]: reference samples", len(w.references.t), low=3)
        validation.sample_budget(f"walk {i} of the batch ({model})", n, chain.BYTES_PER_SAMPLE)
    dt = float(walks[0].references.t[1] - walks[0].references.t[0])
    t0 = float(walks[0].references.t[0])
    for i, w in enumerate(walks):
        step = float(w.references.t[1] - w.references.t[0])
        if abs(step - dt) > 1e-12:
            raise OutOfRange(f"walks[{i}]: sampling step", step, f"{dt:g} s, as walks[0] (one time grid for the batch)")
        if abs(float(w.references.t[0]) - t0) > 1e-12:
            raise OutOfRange(f"walks[{i}]: start time", float(w.references.t[0]), f"{t0:g} s, as walks[0]")
    factory = control.controller_factory(controller)
    nominal = {side: load(model, side).model for side in validation.SUPPORTS}
    ankles = {side: _ankle(m) for side, m in nominal.items()}
    plans = [_plan(w, factory, dt, p, nominal, ankles) for w, p in zip(walks, perturbations)]
    batch = _Batch(plans, model, controller, integrator, saturate, threads, limit, dt)
    batch.run(progress)
    return [
        p.error
        if p.error is not None
        else chain._result(model, factory, integrator, dt, p.refs, *batch.outputs(i), threads)
        for i, p in enumerate(plans)
    ]


def _law(c: chain._Chain) -> control.PID | control.PDGravity:
    """The chain's controller as one of the batched laws (:data:`BATCH_CONTROLLERS` build only these)."""
    return cast("control.PID | control.PDGravity", c.controller)


def _pd_gravity(c: chain._Chain) -> control.PDGravity:
    return cast(control.PDGravity, c.controller)


def _ankle(model: pin.Model) -> NDArray[np.float64]:
    """The support ankle in the chain's own world (as :func:`naodyn.sim.chain._chain` finds it)."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    return data.oMf[model.getFrameId("support_ankle")].translation.copy()


def _plan(
    walk: Walk,
    factory: control.ControllerFactory,
    dt: float,
    perturbation: tuple[tuple[float, float, float], float, tuple[float, float, float]],
    nominal: dict[str, pin.Model],
    ankles: dict[str, NDArray[np.float64]],
) -> _WalkPlan:
    """The walk's two chains as :func:`naodyn.sim.chain._chain` builds them (from copies of the nominal models)."""
    gains, mass, offset = perturbation
    chains = {}
    for side, nom in nominal.items():
        sim = chain.perturb(nom.copy(), mass, offset)
        ctrl = control.scale_gains(factory(nom.copy()), gains)
        floating = chain.floating_twin(sim)
        chains[side] = chain._Chain(side, sim, sim.createData(), floating, ctrl, ankles[side], ImplicitPD(sim, dt))
    refs = walk.references
    n = len(refs.t)
    bounds = np.flatnonzero(np.diff(refs.step)) + 1
    phases = [(int(a), int(b)) for a, b in zip(np.r_[0, bounds], np.r_[bounds, n - 1])]
    return _WalkPlan(refs, chains, phases, n, np.eye(4), [])


class _Batch:
    """The lockstep loop over the plans' walks (module docstring)."""

    def __init__(
        self,
        plans: list[_WalkPlan],
        model: str,
        controller: str,
        integrator: str,
        saturate: bool,
        threads: int,
        max_velocity: float,
        dt: float,
    ):
        self.plans, self.model, self.dt, self.max_velocity = plans, model, dt, max_velocity
        self.pid, self.saturate = controller == "pid", saturate
        self.implicit, self.explicit = integrator == "implicit-pd", integrator == "explicit-euler"
        k, nv = len(plans), plans[0].chains["right"].sim.nv
        self.n_max = max(p.n for p in plans)
        steps = self.n_max - 1
        # the reference the torque takes at step k (θ_d, θ̇_d) and θ_d(t_{k+1}) for the PID integral, (steps, K, nv)
        self.target_q, self.target_v = np.empty((steps, k, nv)), np.zeros((steps, k, nv))
        self.next_q = self.target_q if self.implicit else np.empty((steps, k, nv))
        self.events: dict[int, list[tuple[int, int]]] = {}
        ends: dict[tuple[int, str, bytes], Reference] = {}  # walks of one gait share their switches' end references
        for w, p in enumerate(plans):
            r = p.refs
            for k0, k1 in p.phases:
                if k1 == p.n - 1:
                    end = (r.q_ref[k1], r.v_ref[k1], r.a_ref[k1])
                else:  # keyed on every input of _end_of_step_reference
                    rows = (r.q_ref[k1], r.v_ref[k1], r.a_ref[k1 - 2 : k1])
                    key = (k1, str(r.support[k1]), b"".join(x.tobytes() for x in rows))
                    if key not in ends:
                        ends[key] = chain._end_of_step_reference(r, k1, model)
                    end = ends[key]
                after = chain._references_after(r, k0, k1, end)
                self.next_q[k0:k1, w] = after[0]
                if self.implicit:
                    self.target_v[k0:k1, w] = after[1]
                else:
                    self.target_q[k0:k1, w], self.target_v[k0:k1, w] = r.q_ref[k0:k1], r.v_ref[k0:k1]
                self.events.setdefault(k1 - 1, []).append((w, k1))
            self.target_q[p.n - 1 :, w] = self.next_q[p.n - 1 :, w] = r.q_ref[p.n - 1]  # a finished walk rests
        self.out = {x: np.zeros((self.n_max, k, nv)) for x in ("q", "v", "a", "tau")}
        self.q = np.array([p.refs.q_ref[0] for p in plans], dtype=float)
        self.v = np.array([p.refs.v_ref[0] for p in plans], dtype=float)
        self.tau, self.a, self.work = np.zeros((k, nv)), np.zeros((k, nv)), np.zeros((k, nv))
        self.predicted, self.gravity, self.zero = np.zeros((k, nv)), np.zeros((k, nv)), np.zeros((k, nv))
        self.integral, self.norm2 = np.zeros((k, nv)), np.zeros(k)
        ctrls = [_law(p.chains["right"]) for p in plans]
        self.kp = np.array([c.kp for c in ctrls])
        self.kv = np.array([c.kv for c in ctrls])
        self.ki = np.array([cast(control.PID, c)._ki_signed for c in ctrls]) if self.pid else self.zero
        self.engaged = np.array([c.implicit_gain(dt) for c in ctrls]) if self.implicit else np.zeros((k, nv))
        self.damping = self.engaged.copy()
        self.effort = np.zeros((k, nv))
        self.groups = self._groups(threads)
        self.slot = {w: (g, w - g.lo) for g in self.groups for w in range(g.lo, g.hi)}
        for w in range(k):
            self._start_phase(w, 0)

    def _groups(self, threads: int) -> list[_Group]:
        """Groups of ``threads`` consecutive walks, one column per thread (groups of one where the OpenMP runtime
        does not map columns to pool entries so)."""
        k = len(self.plans)
        size = threads if threads > 1 and _thread_map_ok(threads) else 1
        bounds: list[tuple[int, int]] = []
        for lo in range(0, k, size):
            hi = min(lo + size, k)
            if hi - lo > 1 and not _thread_map_ok(hi - lo):
                bounds.extend((w, w + 1) for w in range(lo, hi))
            else:
                bounds.append((lo, hi))
        return [self._group(lo, hi) for lo, hi in bounds]

    def _group(self, lo: int, hi: int) -> _Group:
        """The pools of walks lo … hi−1 (filled by :meth:`_start_phase`) and the column views of the state."""
        base = self.plans[0].chains["right"]
        gravity = None if self.pid else pin.ModelPool(_pd_gravity(base).model, hi - lo)
        x = self.predicted if self.implicit else self.q
        views = tuple(arr[lo:hi].T for arr in (self.q, self.v, self.tau, self.a, x, self.zero, self.gravity))
        return _Group(lo, hi, pin.ModelPool(base.sim, hi - lo), gravity, views)

    def _start_phase(self, w: int, phase: int) -> None:
        """As the single loop at a phase start: gravity of the walk's world, controller reset, armature engaged (or
        released); the walk's pool entries become its chain of this side."""
        p = self.plans[w]
        k0 = p.phases[phase][0]
        c = p.chains[str(p.refs.support[k0])]
        c.set_gravity(p.world[:3, :3])
        self.integral[w] = 0.0
        if self.implicit:
            c.step.engage(c.controller)
        else:
            c.step.release()
        self.damping[w] = self.engaged[w]
        self.effort[w] = c.sim.upperEffortLimit
        p.worlds.append((k0, p.world))
        g, j = self.slot[w]
        g.sim.getModels()[j] = c.sim
        g.sim.getDatas()[j] = c.sim_data
        if g.gravity is not None:
            g.gravity.getModels()[j] = _pd_gravity(c).model
            g.gravity.getDatas()[j] = _pd_gravity(c).data

    def run(self, progress: Callable[[int, int], None] | None) -> None:
        """Every step of the longest walk, for all walks at once (the single loop's arithmetic, row-wise)."""
        dt, limit2, pid, implicit, explicit, saturate = (
            self.dt,
            self.max_velocity**2,
            self.pid,
            self.implicit,
            self.explicit,
            self.saturate,
        )
        q, v, tau, a, work, predicted, integral = (
            self.q,
            self.v,
            self.tau,
            self.a,
            self.work,
            self.predicted,
            self.integral,
        )
        kp, kv, ki, damping, norm2 = self.kp, self.kv, self.ki, self.damping, self.norm2
        x = predicted if implicit else q
        oq, ov, oa, otau = self.out["q"], self.out["v"], self.out["a"], self.out["tau"]
        aba, rnea = pin.abaInParallel, pin.rneaInParallel
        groups = [(g.hi - g.lo, g.sim, g.gravity, g.views) for g in self.groups]
        steps = self.n_max - 1
        for k in range(steps):
            tq, tv, nq = self.target_q[k], self.target_v[k], self.next_q[k]
            oq[k], ov[k] = q, v
            if implicit:
                np.multiply(v, dt, predicted)
                predicted += q
            np.subtract(tq, x, tau)
            tau *= kp
            if pid:
                np.subtract(tv, v, work)
                work *= kv
                tau += work
                np.multiply(ki, integral, work)
                tau += work
            else:
                for size, _, pool, views in groups:
                    rnea(size, pool, views[4], views[5], views[5], views[6])
                tau += self.gravity
                np.subtract(tv, v, work)
                work *= kv
                tau += work
            if saturate:
                self._clip()
            for size, pool, _, views in groups:
                aba(size, pool, views[0], views[1], views[2], views[3])
            oa[k] = a
            if implicit:
                np.multiply(damping, a, work)
                tau -= work
                if saturate:
                    np.clip(tau, -self.effort, self.effort, tau)
            otau[k] = tau
            if explicit:
                np.multiply(v, dt, work)
                q += work
                np.multiply(a, dt, work)
                v += work
            else:
                np.multiply(a, dt, work)
                v += work
                np.multiply(v, dt, work)
                q += work
            if pid:
                np.subtract(nq, q, work)
                work *= dt
                integral += work
            np.einsum("ij,ij->i", v, v, out=norm2)
            if not norm2.max() < limit2:
                self._diverged(k)
            if k in self.events:
                self._events(k)
            if progress is not None and ((k + 1) % PROGRESS_EVERY == 0 or k + 1 == steps):
                progress(k + 1, steps)

    def _clip(self) -> None:
        """:meth:`ImplicitPD.clip` row-wise: τ clipped at the effort limits; a walk whose set of clipped joints
        changed gets its implicit damping (pool entry's armature) without them."""
        wanted = np.where(np.abs(self.tau) > self.effort, 0.0, self.engaged)
        for w in np.flatnonzero(np.any(wanted != self.damping, axis=1)):
            self.damping[w] = wanted[w]
            g, j = self.slot[int(w)]
            g.sim.getModel(j).armature = wanted[w]
        np.clip(self.tau, -self.effort, self.effort, self.tau)

    def _diverged(self, k: int) -> None:
        """Stop every walk whose velocity ran away at step k (the error the single loop raises), and set its row at
        rest at its reference so it no longer trips the check."""
        bad = np.flatnonzero(~(self.norm2 < self.max_velocity**2))
        for w in (int(i) for i in bad):
            p = self.plans[w]
            if p.active:
                p.error = diverged(float(p.refs.t[k] + self.dt), "velocity (rad/s)", self.v[w], self.max_velocity)
                p.active = False
            self.q[w], self.v[w], self.integral[w] = self.next_q[k, w], 0.0, 0.0

    def _events(self, k: int) -> None:
        """The walks whose phase ends after step k: a support switch (as the single loop), or the walk's end."""
        for w, k1 in self.events[k]:
            p = self.plans[w]
            if not p.active:
                continue
            if k1 == p.n - 1:
                self.out["q"][k1, w], self.out["v"][k1, w] = self.q[w], self.v[w]
                p.active = False
                continue
            phase = next(i for i, (_, b) in enumerate(p.phases) if b == k1)
            side = str(p.refs.support[p.phases[phase][0]])
            try:
                change = kinematics.change_support(self.q[w].copy(), self.v[w].copy(), side, model=self.model)
            except NaodynError as exc:  # this walk cannot switch (the single run raises the same): it stops alone
                p.error, p.active = exc, False
                self.q[w], self.v[w], self.integral[w] = self.next_q[k, w], 0.0, 0.0
                continue
            p.world = p.world @ change.world
            self.q[w], self.v[w] = change.theta, change.theta_dot
            self._start_phase(w, phase + 1)

    def outputs(self, w: int) -> tuple[dict[str, NDArray[np.float64]], NDArray[np.float64], dict[str, chain._Chain]]:
        """Walk w's rows of the run (``out``, ``worlds`` and ``chains`` as :func:`naodyn.sim.chain._result` takes)."""
        p = self.plans[w]
        n = p.n
        out = {x: arr[:n, w].copy() for x, arr in self.out.items()}
        out["a"][n - 1], out["tau"][n - 1] = out["a"][n - 2], out["tau"][n - 2]
        worlds = np.empty((n, 4, 4))
        for k0, world in p.worlds:
            worlds[k0:] = world
        return out, worlds, p.chains
