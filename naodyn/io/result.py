"""The result of a closed-loop walk: plain NumPy arrays, saved and loaded as one ``.npz`` file.

One row per sample. Joint arrays are θ1 … θ12 in thesis order, each row in the chain of that sample's support
side (``support``); world quantities are in the walk's world frame M (x forward, y left, z up, origin between the
feet at ankle height at the start), where the support ankle of each sample sits at ``support_ankle``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from naodyn.errors import NaodynError
from naodyn.io.files import NpzFields, read_arrays
from naodyn.io.outputs import atomic_file
from naodyn.models import CHAIN_MODELS, dh, nao_h25
from naodyn.validation import SUPPORTS

if TYPE_CHECKING:
    from naodyn.gait import References

#: Format version written into every result file.
FORMAT = 1


class InvalidResultFile(NaodynError, ValueError):
    """A file that is not a valid naodyn walk result: not a readable ``.npz``, a missing or damaged field, one of the
    wrong kind or shape, a non-finite or out-of-range value, another format version (the message names the file
    and the field)."""


@dataclass(frozen=True, eq=False)
class Result:
    """A simulated walk.

    ========================  =======  ====================================================================
    field                     shape    meaning (units)
    ========================  =======  ====================================================================
    ``t``                     (N,)     time (s)
    ``step``                  (N,)     step index
    ``support``               (N,)     "right" or "left": the support foot, i.e. the chain of that row
    ``support_ankle``         (N, 3)   world position of the support ankle (m)
    ``q``, ``v``, ``a``       (N, n)   joint positions, velocities, accelerations (rad, rad/s, rad/s²)
    ``tau``                   (N, n)   joint torques applied (N·m)
    ``q_ref``, ``v_ref``      (N, n)   references tracked (rad, rad/s)
    ``pelvis_ref``            (N, 3)   reference pelvis point P, world (m)
    ``foot_ref``              (N, 3)   reference free ankle, world (m)
    ``wrench``                (N, 6)   force (N) and moment (N·m) the support foot exerts on the ankle, world
                                       axes, moment about the support ankle
    ``zmp``                   (N, 3)   zero-moment point on the sole plane, world (m)
    ``zmp_margin``            (N,)     signed distance from the ZMP to the sole rectangle's edge (m; > 0 inside)
    ========================  =======  ====================================================================

    ``model``, ``controller`` and ``dt`` (s) say how it was made.
    """

    model: str
    controller: str
    dt: float
    t: np.ndarray
    step: np.ndarray
    support: np.ndarray
    support_ankle: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    q_ref: np.ndarray
    v_ref: np.ndarray
    pelvis_ref: np.ndarray
    foot_ref: np.ndarray
    wrench: np.ndarray
    zmp: np.ndarray
    zmp_margin: np.ndarray

    def __len__(self) -> int:
        return self.t.shape[0]

    @classmethod
    def from_references(cls, refs: References) -> Result:
        """The joint references as a walk that tracks them exactly, to view, plot or export a gait without
        simulating it: q, v, a = θ_d, θ̇_d, θ̈_d; no torque and no wrench (``controller = "reference"``); the ZMP at
        the support ankle's projection on the sole plane (FootHeight below the ankle) and its margin to the sole's
        edge. ``dt`` is the references' sampling step."""
        from naodyn.sim import contact  # the sole rectangle; sim imports this module, so not at the top

        n = len(refs.t)
        ankle = np.array(refs.support_ankle, dtype=float)
        support = np.array(refs.support)
        zmp = ankle - [0.0, 0.0, nao_h25.FOOT_HEIGHT]
        margin = np.empty(n)
        for side in SUPPORTS:
            margin[support == side] = contact.sole_margin(side, 0.0, 0.0)
        return cls(
            model=refs.model,
            controller="reference",
            dt=float(refs.t[1] - refs.t[0]),
            t=np.array(refs.t, dtype=float),
            step=np.array(refs.step),
            support=support,
            support_ankle=ankle,
            q=np.array(refs.q_ref),
            v=np.array(refs.v_ref),
            a=np.array(refs.a_ref),
            tau=np.zeros((n, 12)),
            q_ref=np.array(refs.q_ref),
            v_ref=np.array(refs.v_ref),
            pelvis_ref=np.array(refs.pelvis),
            foot_ref=np.array(refs.foot),
            wrench=np.zeros((n, 6)),
            zmp=zmp,
            zmp_margin=margin,
        )

    @property
    def error(self) -> np.ndarray:
        """Tracking error θ_d − θ (rad), (N, n)."""
        return self.q_ref - self.q

    def to_csv(self, path: str | Path) -> Path:
        """Write the rows as a CSV table: time, step, support, support ankle, θ, θ_d, τ (thesis order), ZMP and its
        margin; the unit of each column is in its header."""
        n = self.q.shape[1]
        header = ["t [s]", "step", "support", "support_ankle_x [m]", "support_ankle_y [m]", "support_ankle_z [m]"]
        header += [f"theta{j} [rad]" for j in range(1, n + 1)] + [f"theta{j}_ref [rad]" for j in range(1, n + 1)]
        header += [f"tau{j} [N m]" for j in range(1, n + 1)] + ["zmp_x [m]", "zmp_y [m]", "zmp_margin [m]"]
        numbers = np.column_stack([self.support_ankle, self.q, self.q_ref, self.tau, self.zmp[:, :2], self.zmp_margin])
        path = Path(path)
        with atomic_file(path) as tmp, tmp.open("w", encoding="utf-8") as f:
            f.write(",".join(header) + "\n")
            for t, k, side, row in zip(self.t, self.step, self.support, numbers):
                f.write(f"{t:.6f},{k},{side}," + ",".join(f"{x:.9g}" for x in row) + "\n")
        return path

    def save(self, path: str | Path) -> Path:
        """Write the result as a compressed ``.npz`` (the ``.npz`` suffix is added if missing)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(path.suffix + ".npz")
        arrays = {f.name: getattr(self, f.name) for f in fields(self)}
        with atomic_file(path) as tmp:
            np.savez_compressed(tmp, format=FORMAT, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Read a result written by :meth:`save`, every field checked (:func:`check_fields`); a file of another
        kind, or a damaged or altered one, raises :class:`InvalidResultFile` naming the file and the field."""
        path = Path(path)
        arrays = read_arrays(path, InvalidResultFile)
        if "format" not in arrays:
            raise InvalidResultFile(f"{path}: not a naodyn walk result (no 'format' field)")
        return cls(**check_fields(NpzFields(path, arrays, InvalidResultFile)))


#: The fields of a result by the number of columns of each row: n = the model's joints (12), or a fixed count.
_ROWS = {
    "support_ankle": (3, "world position of the support ankle, m"),
    "q": (None, "joint positions, rad"),
    "v": (None, "joint velocities, rad/s"),
    "a": (None, "joint accelerations, rad/s^2"),
    "tau": (None, "joint torques, N m"),
    "q_ref": (None, "reference joint positions, rad"),
    "v_ref": (None, "reference joint velocities, rad/s"),
    "pelvis_ref": (3, "reference pelvis point, world, m"),
    "foot_ref": (3, "reference free ankle, world, m"),
    "wrench": (6, "support foot force and moment, N and N m"),
}

#: Relative accuracy of ``dt`` as the sampling step of ``t``.
DT_RTOL = 1e-6


def check_fields(f: NpzFields) -> dict[str, Any]:
    """The fields of a saved result, checked: ``format`` the integer :data:`FORMAT`; ``model`` one of
    :data:`naodyn.models.CHAIN_MODELS`; ``controller`` text; ``dt`` a finite step > 0 s; ``t`` (N,) finite, strictly
    increasing, N >= 2, sampled every ``dt`` (within :data:`DT_RTOL`); ``step`` (N,) integers >= 0, never
    decreasing; ``support`` (N,) "right"/"left"; the joint arrays (N, 12) and the world ones (N, 3), ``wrench``
    (N, 6) finite; ``zmp`` (N, 3) and ``zmp_margin`` (N,) finite or NaN (NaN: no contact force to place the ZMP).
    Returns the keyword arguments of :class:`Result`."""
    version = f.integer("format", " (the format version of a naodyn walk result)")
    if version != FORMAT:
        raise f.fail("format", f"= {version}: this naodyn reads walk results of format {FORMAT}")
    dt = f.real("dt", low=0, low_open=True, unit="s")
    out: dict[str, Any] = {"model": f.text("model", CHAIN_MODELS), "controller": f.text("controller"), "dt": dt}
    t = f.times()
    n = t.shape[0]
    off = np.flatnonzero(np.abs(np.diff(t) - dt) > DT_RTOL * dt)
    if off.size:
        i = int(off[0])
        gap = float(t[i + 1] - t[i])
        raise f.fail("dt", f"= {dt!r} s is not the sampling step of t: t[{i + 1}] - t[{i}] = {gap!r} s")
    out["t"] = t
    step = f.get("step")
    if step.dtype.kind not in "iu":
        raise f.fail("step", f"must hold integers (step index); it has dtype {step.dtype}")
    step = f.reals("step", (n,), "step index, one per sample of t").astype(np.int64)
    if (step < 0).any() or (np.diff(step) < 0).any():
        i = int(np.flatnonzero(step < 0)[0]) if (step < 0).any() else int(np.flatnonzero(np.diff(step) < 0)[0]) + 1
        raise f.fail("step", f"has step[{i}] = {step[i]}; step indices are >= 0 and never decrease")
    out["step"] = step
    out["support"] = f.texts("support", (n,), SUPPORTS, "support foot, one per sample of t")
    joints = dh.N_JOINTS
    for name, (cols, meaning) in _ROWS.items():
        cols = joints if cols is None else cols
        where = f"N = {n} samples of t, {cols} columns: {meaning}"
        out[name] = f.reals(name, (n, cols), where)
    out["zmp"] = f.reals("zmp", (n, 3), f"N = {n} samples of t, 3 columns: zero-moment point, world, m", allow_nan=True)
    out["zmp_margin"] = f.reals("zmp_margin", (n,), "one per sample of t: ZMP margin, m", allow_nan=True)
    return out
