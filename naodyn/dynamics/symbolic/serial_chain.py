"""The chain description the Euler–Lagrange derivation (:func:`naodyn.dynamics.symbolic.lagrange.derive`) takes: a
fixed-base serial chain of frames T_j = T_{j−1} · P_j · Rot(axis_j, θ_j) (eqs. 3.1, 3.4) with rigid bodies on its
joints, from any modified-DH table (:func:`dh_chain`) or serial Pinocchio model (:func:`pinocchio_chain`); the
thesis chain is :func:`naodyn.dynamics.symbolic.thesis.thesis_chain`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TypeAlias

import numpy as np
import pinocchio as pin

from naodyn import validation
from naodyn.errors import NaodynError
from naodyn.models import dh, params

#: A number of a chain that the derivation (:func:`~naodyn.dynamics.symbolic.lagrange.derive`) can keep as a symbol:
#: ("placement" | "com" | "height", index, row).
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
    """A fixed-base serial chain: frame j = frame j−1 · ``placements[j−1]`` · motion of joint j about/along ``axes``
    (each a non-zero 3-vector in frame j's placement; only its direction counts: Rot(axis/|axis|, θ_j), eq. 3.4, and
    the shift θ_j·axis/|axis| of a prismatic joint — a zero or non-finite axis is refused).

    ``kinds[j]`` is "revolute" or "prismatic"; ``base`` is the pose of frame 0 in the world; gravity (m/s²) is a
    world vector. ``height_axis`` (world vector or None) replaces the height h_c = −gᵀp/|g| by p·height_axis —
    only for erratum E-7.

    ``free`` lists numbers (:data:`Slot`) that :func:`~naodyn.dynamics.symbolic.lagrange.derive` keeps as symbols, to
    be given their values only in the generated code: chains that differ in nothing else (the :meth:`family`) share
    one derivation.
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

    def __post_init__(self) -> None:
        for j, axis in enumerate(self.axes):
            norm = float(np.linalg.norm(validation.vector(f"axes[{j}]", axis, 3)))
            validation.real(f"|axes[{j}]| (the direction of joint {j + 1})", norm, low=0.0, low_open=True)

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
        derivation (:func:`~naodyn.dynamics.symbolic.lagrange.derive`), and differ only in the constants their
        generated code starts with."""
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
