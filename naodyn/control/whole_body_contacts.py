"""The sole rows of the whole-body QP (:mod:`naodyn.control.whole_body`), fixed for the run: per sole the friction
pyramid inscribed in the cone, |f_x|, |f_y| ≤ μ' f_z with μ' = (1 − ε) μ/√2 (μ = 0.7, docs/sources.md#S-11), and the
CoP inside the sole rectangle of :func:`naodyn.models.nao_h25.sole_rectangle` shrunk by :data:`COP_MARGIN`; and the
map W of a sole wrench to its wrench about the rectangle's centre, moments scaled by :data:`WRENCH_LENGTH`, for the
internal-force term of the cost."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from naodyn.models import nao_h25

#: Distance (m) by which the CoP constraint keeps inside the sole rectangle, and the relative margin ε of the
#: friction pyramid: the solver's tolerance stays on the admissible side.
COP_MARGIN = 5e-4
FRICTION_MARGIN = 1e-3

#: Length (m) that scales a wrench's moment to a force in the internal-force term.
WRENCH_LENGTH = 0.05


def wrench_about_centre(side: str) -> NDArray[np.float64]:
    """W (6 × 6): the wrench (f, n) → (f, (n − c × f)/ℓ), c the centre of the sole rectangle, ℓ =
    :data:`WRENCH_LENGTH`."""
    x_lo, x_hi, y_lo, y_hi = nao_h25.sole_rectangle(side)
    c = np.array([(x_lo + x_hi) / 2, (y_lo + y_hi) / 2, 0.0])
    w = np.eye(6)
    w[3:, :3] = -pin.skew(c)
    w[3:] /= WRENCH_LENGTH
    return w


def contact_rows(side: str) -> NDArray[np.float64]:
    """The 8 rows C_s w ≤ 0 of one sole's wrench w = (f, n): friction pyramid (4), CoP in the shrunk
    rectangle (4)."""
    mu = (1.0 - FRICTION_MARGIN) * nao_h25.SOLE_FRICTION / np.sqrt(2.0)
    x_lo, x_hi, y_lo, y_hi = nao_h25.sole_rectangle(side)
    x_lo, x_hi, y_lo, y_hi = x_lo + COP_MARGIN, x_hi - COP_MARGIN, y_lo + COP_MARGIN, y_hi - COP_MARGIN
    rows = np.zeros((8, 6))
    rows[0, [0, 2]] = 1.0, -mu  # f_x ≤ μ' f_z
    rows[1, [0, 2]] = -1.0, -mu  # −f_x ≤ μ' f_z
    rows[2, [1, 2]] = 1.0, -mu
    rows[3, [1, 2]] = -1.0, -mu
    rows[4, [4, 2]] = -1.0, -x_hi  # −n_y ≤ x_hi f_z
    rows[5, [4, 2]] = 1.0, x_lo  # x_lo f_z ≤ −n_y
    rows[6, [3, 2]] = 1.0, -y_hi  # n_x ≤ y_hi f_z
    rows[7, [3, 2]] = -1.0, y_lo  # y_lo f_z ≤ n_x
    return rows
