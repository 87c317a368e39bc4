"""The order of convergence of the chain loop's integrators (naodyn.sim.lockstep): classical RK4 is fourth order,
explicit Euler first order, on the first 0.2 s of the Table 6.1 walk tracked by a soft PD + gravity.

The oracle is the same run at a 4× or 8× smaller dt (the loop's own result, but at a step where its error is
negligible against the one measured): the order p is log2 of the ratio of the errors at dt and dt/2. The gains are
the thesis K_p, K_v / 1000, so RK4 is stable at 2 ms (at 4 ms it is not: 2.9e-2 rad error) and the error is
smooth in dt. The references are sampled at each dt from the analytic gait, so they carry no step error of their
own; RK4's half-step references are quintic Hermite (fifth order), below RK4's own error.
"""

from __future__ import annotations

from dataclasses import fields, replace
from functools import cache

import numpy as np

from naodyn import gait
from naodyn.control import joint_space as control
from naodyn.sim import simulate
from naodyn.sim.result import Result

#: The run's length (s): 100 RK4 steps at 2 ms.
SPAN = 0.2


@cache
def head(dt: float) -> gait.References:
    """The Table 6.1 walk's references for t < SPAN (one support phase), sampled every dt."""
    full = gait.references(gait.TABLE_6_1, dt=dt)
    rows = full.t < SPAN - dt / 2
    arrays = {f.name: getattr(full, f.name) for f in fields(full) if isinstance(getattr(full, f.name), np.ndarray)}
    return replace(full, **{k: a[rows] for k, a in arrays.items() if a.shape[:1] == rows.shape})


def soft(model):
    return control.PDGravity(model, kp=np.array(control.THESIS_KP) / 1000, kv=np.array(control.THESIS_KV) / 1000)


def error(run: Result, reference: Result, dt: float, dt_ref: float) -> float:
    """max |q − q_reference| over the run's samples (on the reference's grid: every dt/dt_ref-th sample)."""
    stride = int(round(dt / dt_ref))
    return float(np.abs(run.q - reference.q[::stride][: len(run)]).max())


def order(integrator: str, dts: tuple[float, float], dt_ref: float) -> float:
    reference = simulate(head(dt_ref), soft, integrator="rk4")
    coarse, fine = (error(simulate(head(dt), soft, integrator=integrator), reference, dt, dt_ref) for dt in dts)
    return float(np.log2(coarse / fine))


def test_rk4_is_fourth_order():
    """Errors 9.9e-9 rad at 2 ms and 4.6e-10 at 1 ms against 0.25 ms: p = 4.44 (at 1 → 0.5 ms it is 4.2, the
    dt⁵ term still adding). The reference's own error is ~4.6e-10 / 4⁴ ≈ 2e-12, 0.4 % of the smaller error.
    Tolerance: half an order below 4 (3.5), and above up to 5, the local order, which the global error cannot
    exceed. A first-order error in the position update (dt²/7 instead of dt²/6 for the (a1 + a2 + a3) term: p = 1.1)
    or in the velocity update fails it."""
    p = order("rk4", (2e-3, 1e-3), 2.5e-4)
    assert 3.5 < p < 5.0, p


def test_explicit_euler_is_first_order():
    """Explicit Euler at 1 ms and 0.5 ms against RK4 at 0.25 ms (whose error, ~2e-12, is far below Euler's 7.1e-4
    and 3.6e-4 rad): p = 1.0003, asserted between 0.5 and 1.5 (first order, half an order either side). A
    second-order step would give 2; a step that drops part of dt·a (v += 0.9·dt·a: an inconsistent scheme) 0.2."""
    p = order("explicit-euler", (1e-3, 5e-4), 2.5e-4)
    assert 0.5 < p < 1.5, p
