"""Torque-for-torque comparison of the symbolic Euler–Lagrange model with Pinocchio (``naodyn check``).

For each state (θ, θ̇, θ̈) the symbolic M, C, G, τ of :mod:`naodyn.dynamics.symbolic.lagrange` are compared with
Pinocchio's ``crba``, ``rnea(θ, θ̇, 0) − g``, ``computeGeneralizedGravity`` and ``rnea`` on the URDF model (through
:mod:`naodyn.dynamics`). Errors are reported per joint i:

* absolute: max over states of |x_sym,i − x_pin,i| (N·m; kg·m² for the row i of M);
* relative: that absolute error divided by the largest |x_pin| of the quantity over all joints and all states of
  the batch (its infinity norm over the batch), so that entries that happen to be near zero — a joint torque at
  rest, the Coriolis vector at the start of a walk — are not divided by ~0.

Random states: θ uniform in [−π, π], θ̇ uniform in [−2, 2] rad/s, θ̈ uniform in [−10, 10] rad/s² (the thesis walk
reaches 1.4 rad/s and 12 rad/s², docs/thesis.md#values-step-rates), from ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Protocol

import numpy as np
from pinocchio.robot_wrapper import RobotWrapper

from naodyn import dynamics, validation
from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import serial_chain, thesis
from naodyn.dynamics.symbolic.generated import LagrangianModel
from naodyn.models import loader as model_mod

QUANTITIES = ("M", "C", "G", "tau")

#: Default relative tolerance of the corrected model against Pinocchio (infinity norm, see the module docstring).
TOLERANCE = 1e-9


@dataclass(frozen=True)
class States:
    """A batch of joint states, arrays (N, dof)."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray

    def __len__(self) -> int:
        return self.q.shape[0]


#: Memory per state (bytes): θ, θ̇, θ̈ of the 12 joints, for the estimate of :func:`naodyn.validation.sample_budget`.
BYTES_PER_STATE = 3 * 12 * 8


def state_budget(count: object) -> int:
    """``count`` as a number of states: an integer >= 1 within the cap of :func:`naodyn.validation.sample_budget`."""
    count = validation.integer("number of states", count, low=1)
    return validation.sample_budget("the random states of the check", count, BYTES_PER_STATE)


def random_states(count: int, dof: int, seed: int = 0) -> States:
    """``count`` seeded random states (ranges in the module docstring); more than the sample cap are refused
    (:class:`~naodyn.errors.TooLarge`)."""
    count = state_budget(count)
    rng = np.random.default_rng(seed)
    return States(
        rng.uniform(-np.pi, np.pi, (count, dof)), rng.uniform(-2, 2, (count, dof)), rng.uniform(-10, 10, (count, dof))
    )


class Trajectory(Protocol):
    """What :func:`walk_states` reads of a walk's joint references (:class:`naodyn.gait.References` has it): per
    sample the support side and θ, θ̇, θ̈ (rad, rad/s, rad/s²) in that side's chain."""

    @property
    def support(self) -> np.ndarray: ...
    @property
    def q_ref(self) -> np.ndarray: ...
    @property
    def v_ref(self) -> np.ndarray: ...
    @property
    def a_ref(self) -> np.ndarray: ...


def walk_states(refs: Trajectory, support: str, stride: int = 10) -> States:
    """The reference states of a walk (``naodyn check``: Table 6.1 at 1 kHz) on one support side, every
    ``stride``-th sample."""
    rows = np.flatnonzero(refs.support == support)[::stride]
    return States(refs.q_ref[rows], refs.v_ref[rows], refs.a_ref[rows])


@dataclass(frozen=True)
class Errors:
    """Per-joint maximum absolute and relative errors of one quantity over a batch of states."""

    absolute: list[float]
    relative: list[float]

    @property
    def worst_relative(self) -> float:
        return max(self.relative)


def _pinocchio(robot: RobotWrapper, s: States, i: int) -> dict[str, np.ndarray]:
    m, d = robot.model, robot.data
    g = dynamics.gravity(m, d, s.q[i])
    return {
        "M": dynamics.mass_matrix(m, d, s.q[i]),
        "C": dynamics.inverse_dynamics(m, d, s.q[i], s.dq[i], np.zeros(m.nv)) - g,
        "G": g,
        "tau": dynamics.inverse_dynamics(m, d, s.q[i], s.dq[i], s.ddq[i]),
    }


def _symbolic(model: LagrangianModel, s: States, i: int) -> dict[str, np.ndarray]:
    return {
        "M": model.mass_matrix(s.q[i]),
        "C": model.coriolis(s.q[i], s.dq[i]),
        "G": model.gravity(s.q[i]),
        "tau": model.tau(s.q[i], s.dq[i], s.ddq[i]),
    }


def compare(model: LagrangianModel, robot: RobotWrapper, states: States) -> dict[str, Errors]:
    """Per-joint errors of M, C, G, τ of ``model`` against Pinocchio on ``robot`` over ``states``."""
    n = model.dof
    absolute = {k: np.zeros(n) for k in QUANTITIES}
    scale = dict.fromkeys(QUANTITIES, float(np.finfo(float).tiny))
    for i in range(len(states)):
        ours, ref = _symbolic(model, states, i), _pinocchio(robot, states, i)
        for k in QUANTITIES:
            diff = np.abs(ours[k] - ref[k])
            absolute[k] = np.maximum(absolute[k], diff.max(axis=1) if diff.ndim == 2 else diff)
            scale[k] = max(scale[k], float(np.abs(ref[k]).max()))
    return {k: Errors(absolute[k].tolist(), (absolute[k] / scale[k]).tolist()) for k in QUANTITIES}


@dataclass(frozen=True)
class CheckReport:
    """What ``naodyn check`` reports for one model and support side."""

    model: str
    support: str
    states: int
    seed: int
    tolerance: float
    errors: dict[str, Errors]
    build_seconds: float
    loaded_from_cache: bool
    errata: dict[str, dict[str, Errors]]
    walk: dict[str, Errors] | None = None
    walk_states: int = 0

    @property
    def passed(self) -> bool:
        checked = list(self.errors.values()) + (list(self.walk.values()) if self.walk else [])
        return all(e.worst_relative <= self.tolerance for e in checked)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["passed"] = self.passed
        return out


def symbolic_chain(name: str, support: str, robot: RobotWrapper):
    """The chain the symbolic derivation takes for a naodyn model: the thesis chain from params + dh for
    ``thesis-legs``; the URDF's own joints and inertias for ``nao-h25-legs``."""
    validation.choice("model", name, model_mod.CHAIN_MODELS)
    if name == "thesis-legs":
        return thesis.thesis_chain(support)
    return serial_chain.pinocchio_chain(robot.model, name=f"nao-h25-legs/{support}")


def chains(name: str, support: str, robot: RobotWrapper, errata: bool = True) -> list[serial_chain.SerialChain]:
    """The chains :func:`check` loads: the model's (:func:`symbolic_chain`), then, with ``errata`` and for
    ``thesis-legs``, each erratum variant of :data:`naodyn.dynamics.symbolic.thesis.ERRATA` in its order."""
    variants = thesis.ERRATA if errata and name == "thesis-legs" else {}
    return [symbolic_chain(name, support, robot)] + [thesis.thesis_chain(support, v) for _, v in variants.values()]


def prepare(name: str, supports: list[str], errata: bool = True) -> None:
    """Derive, in parallel processes, what :func:`check` of each support side will load and is not cached
    (:func:`naodyn.dynamics.symbolic.cache.prepare`): one family per side."""
    lagrange_cache.prepare([c for s in supports for c in chains(name, s, model_mod.load(name, s), errata)])


def check(
    name: str = "thesis-legs",
    support: str = "right",
    states: States | None = None,
    seed: int = 0,
    tolerance: float = TOLERANCE,
    errata: bool = True,
    along: States | None = None,
    count: int = 1000,
) -> CheckReport:
    """Compare the symbolic model of ``name`` with Pinocchio at ``states`` (default: ``count`` random states from
    ``seed``) and, when given, at the states ``along`` a walk (:func:`walk_states`); with ``errata``, also each
    printed-thesis erratum (thesis-legs only) against the same Pinocchio model, which measures its effect."""
    if states is None:
        state_budget(count)  # before the symbolic model is loaded (or derived)
    robot = model_mod.load(name, support)
    model, *printed = lagrange_cache.load_all(chains(name, support, robot, errata))  # one derivation per family
    batch = states if states is not None else random_states(count, model.dof, seed)
    effects = {switch: compare(m, robot, batch) for switch, m in zip(thesis.ERRATA, printed)}
    return CheckReport(
        name,
        support,
        len(batch),
        seed,
        tolerance,
        compare(model, robot, batch),
        model.build_seconds,
        model.loaded_from_cache,
        effects,
        None if along is None else compare(model, robot, along),
        0 if along is None else len(along),
    )
