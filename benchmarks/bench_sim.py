"""Benchmark the closed loop (naodyn.sim.simulate: the lockstep loop with one walk) against a bare Pinocchio loop doing
the same work, and the whole default ``naodyn walk``.

    python benchmarks/bench_sim.py

For each case it prints µs per simulated step of naodyn's stepping loop (the time inside
``naodyn.sim.lockstep.Lockstep.run``, every support phase and switch; the chain set-up and the wrench/ZMP
post-processing excluded), the same for a bare Pinocchio Python loop written here without naodyn code (the same
controller law, the same integrator, the same Pinocchio calls, the trajectory recorded row by row as a user would),
their ratio measured in one run with the two alternated, and the ratio to one bare ``pin.aba`` call. The bare loop
starts each phase from naodyn's state there and is checked to reproduce naodyn's first phase to 1e-12 rad (so it
does the same work). Also the real-time factor and the wall time of the whole default walk with plots and HTML;
writes benchmarks/results.json (section "sim"). Budgets: the loop <= 1.2x the bare loop (issue 13 §1) for the
explicit loop (PD + gravity, semi-implicit Euler) and for the thesis PID with implicit PD; default walk <= 15 s.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
from _timing import per_call_us, save

import naodyn
from naodyn import gait
from naodyn.control import joint_space as control
from naodyn.sim import chain, lockstep, simulate
from naodyn.sim.settings import WalkSettings
from naodyn.studies import walk

DT = 1e-3
SOFT_KP, SOFT_KV = np.full(12, 50.0), np.full(12, 0.5)


def soft_pd_gravity(model: pin.Model) -> control.PDGravity:
    return control.PDGravity(model, kp=SOFT_KP, kv=SOFT_KV)


def naodyn_loop(refs: gait.References, controller: object, integrator: str) -> tuple[float, naodyn.Result]:
    """Seconds spent inside the stepping loop of one ``naodyn.sim.simulate`` run (all phases), and the result."""
    inner = lockstep.Lockstep.run
    spent = [0.0]

    def timed(self, progress=None):
        t0 = time.perf_counter()
        inner(self, progress)
        spent[0] += time.perf_counter() - t0

    lockstep.Lockstep.run = timed  # type: ignore[method-assign]
    try:
        result = simulate(refs, controller, integrator=integrator)
    finally:
        lockstep.Lockstep.run = inner  # type: ignore[method-assign]
    return spent[0], result


class Bare:
    """Bare Pinocchio loops on the phases of a naodyn result: plain models from ``naodyn.load`` (set up outside the
    timing), the next-reference rows of every phase prepared outside the timing as well."""

    def __init__(self, refs: gait.References, result: naodyn.Result):
        self.refs = refs
        n = len(refs.t)
        bounds = np.flatnonzero(np.diff(refs.step)) + 1
        self.phases = list(zip(np.r_[0, bounds], np.r_[bounds, n - 1]))
        self.models = {side: naodyn.load("thesis-legs", side).model for side in ("right", "left")}
        self.datas = {side: m.createData() for side, m in self.models.items()}
        self.gravity_datas = {side: m.createData() for side, m in self.models.items()}
        self.start = [(result.q[k0].copy(), result.v[k0].copy()) for k0, _ in self.phases]
        self.side = [str(refs.support[k0]) for k0, _ in self.phases]
        # θ_d at t_{k+1} for k0 … k1-1: naodyn's end-of-step reference at the switch (precomputed: setup)
        self.next_q, self.next_v = [], []
        for k0, k1 in self.phases:
            end = (
                (refs.q_ref[k1], refs.v_ref[k1])
                if k1 == n - 1
                else chain.end_of_step_reference(refs, int(k1), "thesis-legs")[:2]
            )
            self.next_q.append(np.vstack([refs.q_ref[k0 + 1 : k1], end[0]]))
            self.next_v.append(np.vstack([refs.v_ref[k0 + 1 : k1], end[1]]))
        self.out = {k: np.zeros((n, 12)) for k in ("q", "v", "a", "tau")}

    def pd_gravity_semi_implicit(self) -> None:
        """τ = G(q) + K_p(θ_d − q) + K_v(θ̇_d − v); a = aba; v += dt·a; q += dt·v."""
        qr, vr, dt = self.refs.q_ref, self.refs.v_ref, DT
        kp, kv = SOFT_KP, SOFT_KV
        Q, V, A, T = self.out["q"], self.out["v"], self.out["a"], self.out["tau"]
        for (k0, k1), (q, v), side in zip(self.phases, self.start, self.side):
            m, d, dg = self.models[side], self.datas[side], self.gravity_datas[side]
            m.armature = np.zeros(12)
            for k in range(k0, k1):
                tau = pin.computeGeneralizedGravity(m, dg, q) + kp * (qr[k] - q) + kv * (vr[k] - v)
                a = pin.aba(m, d, q, v, tau, pin.Convention.WORLD)
                Q[k], V[k], A[k], T[k] = q, v, a, tau
                v = v + dt * a
                q = q + dt * v

    def pid_implicit(self) -> None:
        """The thesis PID (eq. 5.1) with implicit PD: D = dt·K_v + dt²·K_p in the armature, the PD terms at
        (q + dt·v, v) and θ_d(t_{k+1}), a = aba, applied τ − D·a, v += dt·a, q += dt·v, ∫θ̃ += dt·θ̃(t_{k+1})."""
        dt = DT
        kp, kv = np.array(control.THESIS_KP, float), np.array(control.THESIS_KV, float)
        ki = np.array(control.THESIS_KI, float)
        damping = dt * kv + dt**2 * kp
        Q, V, A, T = self.out["q"], self.out["v"], self.out["a"], self.out["tau"]
        for (k0, k1), (q, v), side, nq, nv in zip(self.phases, self.start, self.side, self.next_q, self.next_v):
            m, d = self.models[side], self.datas[side]
            m.armature = damping
            integral = np.zeros(12)
            for k in range(k0, k1):
                i = k - k0
                tau = kp * (nq[i] - (q + dt * v))
                tau += kv * (nv[i] - v)
                tau += ki * integral
                a = pin.aba(m, d, q, v, tau, pin.Convention.WORLD)
                Q[k], V[k], A[k], T[k] = q, v, a, tau - damping * a
                v = v + dt * a
                q = q + dt * v
                integral += dt * (nq[i] - q)


CASES: dict[str, tuple[Callable[[pin.Model], object], str, str]] = {
    "PD + gravity, semi-implicit Euler (explicit loop)": (soft_pd_gravity, "semi-implicit", "pd_gravity_semi_implicit"),
    "thesis PID, implicit-pd": (lambda model: control.PID(), "implicit-pd", "pid_implicit"),
}


def compare(refs: gait.References, name: str, rounds: int = 7) -> dict[str, float]:
    """naodyn's stepping loop and the bare loop, alternated ``rounds`` times; medians in µs per step."""
    factory, integrator, method = CASES[name]
    steps = len(refs.t) - 1
    _, result = naodyn_loop(refs, factory, integrator)
    bare = Bare(refs, result)
    getattr(bare, method)()
    k1 = bare.phases[0][1]
    gap = float(np.abs(bare.out["q"][:k1] - result.q[:k1]).max())
    assert gap <= 1e-12, f"{name}: the bare loop departs from naodyn's first phase by {gap:.2e} rad"
    ours, theirs = [], []
    for _ in range(rounds):
        ours.append(naodyn_loop(refs, factory, integrator)[0] / steps * 1e6)
        t0 = time.perf_counter()
        getattr(bare, method)()
        theirs.append((time.perf_counter() - t0) / steps * 1e6)
    us, bare_us = statistics.median(ours), statistics.median(theirs)
    return {"us_per_step": us, "bare_us_per_step": bare_us, "ratio_to_bare": us / bare_us, "first_phase_gap": gap}


def main() -> None:
    refs = gait.references(gait.TABLE_6_1, dt=DT)
    robot = naodyn.load("thesis-legs")
    m, d = robot.model, robot.data
    q, v, tau = refs.q_ref[100], refs.v_ref[100], np.full(12, 0.1)
    t_aba = per_call_us(lambda: pin.aba(m, d, q, v, tau))
    print(f"closed loop on thesis-legs, Table 6.1 walk at 1 kHz ({len(refs.t)} samples); pin.aba = {t_aba:.2f} µs")
    print(f"  {'case':50s} {'naodyn':>8s} {'bare':>8s} {'ratio':>6s}  (µs/step; budget ratio <= 1.2)")
    rows = {}
    for name in CASES:
        row = compare(refs, name)
        row["ratio_to_aba"] = row["us_per_step"] / t_aba
        row["real_time_factor"] = 1e3 / row["us_per_step"]
        rows[name] = row
        print(
            f"  {name:50s} {row['us_per_step']:8.2f} {row['bare_us_per_step']:8.2f} {row['ratio_to_bare']:6.2f}"
            f"  ({row['ratio_to_aba']:.1f}x aba, real-time factor {row['real_time_factor']:.0f})"
        )
    for name, (ctrl, integrator) in {
        "computed torque, semi-implicit Euler": ("computed-torque", "semi-implicit"),
        "computed torque, RK4 (the 1e-6 rad tracking run)": ("computed-torque", "rk4"),
    }.items():
        us = statistics.median(naodyn_loop(refs, ctrl, integrator)[0] for _ in range(3)) / (len(refs.t) - 1) * 1e6
        rows[name] = {"us_per_step": us, "ratio_to_aba": us / t_aba}
        print(f"  {name:50s} {us:8.2f} {'':8s} {'':6s}  ({us / t_aba:.1f}x aba)")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report, _ = walk.run(WalkSettings(), Path(tmp))
        wall = time.perf_counter() - t0
    print(
        f"whole default naodyn walk (simulation, figures, CSV/NPZ, HTML): {wall:.1f} s wall "
        f"(summary: {report['wall_time_s']:.1f} s, real-time factor {report['real_time_factor']:.2f})"
    )
    save("sim", {"aba_us": t_aba, "loops": rows, "default_walk_wall_s": wall})


if __name__ == "__main__":
    main()
