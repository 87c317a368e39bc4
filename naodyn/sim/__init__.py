"""Closed-loop simulation with Pinocchio: :func:`simulate` one walk, :func:`simulate_batch` many in lockstep
(``run``), on the support-rooted chain (``chain``, its loop ``lockstep`` and its model pools ``pools``) or the
floating-base NAO on its soles (``wholebody``, its result ``wholebody_result``), their shared implicit-PD step
(``integrators``) and the one walk result they return (``result``).

The entry points are imported on first use (``naodyn.sim.simulate``), so that importing one submodule (e.g.
``naodyn.sim.result``) does not load the whole-body QP's solver.
"""

from __future__ import annotations

from typing import Any

_ENTRY = ("Batch", "Walk", "simulate", "simulate_batch")


def __getattr__(name: str) -> Any:
    if name in _ENTRY:
        from naodyn.sim import run

        return getattr(run, name)
    raise AttributeError(f"module 'naodyn.sim' has no attribute {name!r}")
