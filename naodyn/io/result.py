"""The result of a closed-loop walk: plain NumPy arrays, saved and loaded as one ``.npz`` file.

One row per sample. Joint arrays are θ1 … θ12 in thesis order, each row in the chain of that sample's support
side (``support``); world quantities are in the walk's world frame M (x forward, y left, z up, origin between the
feet at ankle height at the start), where the support ankle of each sample sits at ``support_ankle``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from naodyn.errors import NaodynError
from naodyn.io.files import read_arrays
from naodyn.io.outputs import atomic_file

#: Format version written into every result file.
FORMAT = 1


class InvalidResultFile(NaodynError, ValueError):
    """A file that is not a naodyn walk result (missing array, wrong shape, other format version)."""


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
        """Read a result written by :meth:`save`; a file of another kind raises :class:`InvalidResultFile`."""
        path = Path(path)
        arrays = read_arrays(path, InvalidResultFile)
        if int(arrays.get("format", -1)) != FORMAT:
            raise InvalidResultFile(f"{path}: not a naodyn walk result of format {FORMAT}")
        missing = [f.name for f in fields(cls) if f.name not in arrays]
        if missing:
            raise InvalidResultFile(f"{path}: missing array {missing[0]!r}")
        values: dict[str, Any] = {f.name: arrays[f.name] for f in fields(cls)}
        for name in ("model", "controller"):
            values[name] = str(values[name])
        values["dt"] = float(values["dt"])
        result = cls(**values)
        n = len(result)
        for f in fields(cls):
            value = getattr(result, f.name)
            if isinstance(value, np.ndarray) and value.ndim and value.shape[0] != n:
                raise InvalidResultFile(f"{path}: array {f.name!r} has {value.shape[0]} rows, t has {n}")
        return result
