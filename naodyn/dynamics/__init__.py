"""Rigid-body dynamics of naodyn's models: checked Pinocchio wrappers for M, C, G, RNEA and ABA (eq. 3.54), the
floating-base NAO on 6D sole contacts (:mod:`naodyn.dynamics.floating_base`), the sole contact model — CoP/ZMP from a
wrench, support-polygon margins, admissibility (:mod:`naodyn.dynamics.contact`) — and in
:mod:`naodyn.dynamics.symbolic` the thesis' Euler–Lagrange model (eqs. 3.52–3.53) derived symbolically to cross-check
them."""

from naodyn.dynamics.rigid_body import coriolis_matrix, forward_dynamics, gravity, inverse_dynamics, mass_matrix

__all__ = ["coriolis_matrix", "forward_dynamics", "gravity", "inverse_dynamics", "mass_matrix"]
