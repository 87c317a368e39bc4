"""Benchmark the closed loop (naodyn.sim.chain) and the whole default ``naodyn walk``.

    python benchmarks/bench_sim.py

Prints µs per simulated step of the stepping loop (support switches included, the wrench/ZMP post-processing
excluded) and its ratio to one bare ``pin.aba`` call in the same run, the real-time factor, and the wall time of
the whole default walk with plots and HTML; writes benchmarks/results.json (section "sim"). Budgets (issue 5):
<= 12 µs/step for an explicit loop, <= 25 µs/step for the thesis PID with its stable integration, default walk
<= 15 s.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
from _timing import per_call_us, save

import naodyn
from naodyn import gait
from naodyn.control import joint_space as control
from naodyn.sim import chain as sim
from naodyn.studies import walk


def loop_us_per_step(refs: gait.References, controller: object, integrator: str, repeat: int = 5) -> float:
    """Median µs per step of sim.simulate minus its post-processing (timed separately on the same result)."""
    totals, post = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = sim.simulate("thesis-legs", refs, controller, integrator=integrator)
        totals.append(time.perf_counter() - t0)
        chains = {s: sim._chain("thesis-legs", s, lambda m: control.PID(), 1e-3) for s in ("right", "left")}
        t0 = time.perf_counter()
        for side in ("right", "left"):
            rows = result.support == side
            sim.support_wrench(
                chains[side].analysis,
                chains[side].analysis_data,
                result.q[rows],
                result.v[rows],
                result.a[rows],
                chains[side].ankle,
            )
        post.append(time.perf_counter() - t0)
    return (statistics.median(totals) - statistics.median(post)) / (len(refs.t) - 1) * 1e6


def main() -> None:
    refs = gait.references(gait.TABLE_6_1, dt=1e-3)
    robot = naodyn.load("thesis-legs")
    m, d = robot.model, robot.data
    q, v, tau = refs.q_ref[100], refs.v_ref[100], np.full(12, 0.1)
    t_aba = per_call_us(lambda: pin.aba(m, d, q, v, tau))
    soft = lambda model: control.PDGravity(model, kp=np.full(12, 50.0), kv=np.full(12, 0.5))  # noqa: E731
    cases = {
        "computed torque, semi-implicit Euler (explicit loop)": ("computed-torque", "semi-implicit"),
        "PD + gravity, non-stiff gains, semi-implicit Euler": (soft, "semi-implicit"),
        "thesis PID, implicit-pd (stable for its gains)": ("pid", "implicit-pd"),
        "computed torque, RK4 (the 1e-6 rad tracking run)": ("computed-torque", "rk4"),
    }
    rows = {}
    print(f"closed loop on thesis-legs, Table 6.1 walk at 1 kHz ({len(refs.t)} samples); pin.aba = {t_aba:.2f} µs")
    for name, (ctrl, integrator) in cases.items():
        us = loop_us_per_step(refs, ctrl, integrator)
        rows[name] = {"us_per_step": us, "ratio_to_aba": us / t_aba, "real_time_factor": 1e3 / us}
        print(f"  {name:55s} {us:6.1f} µs/step  ({us / t_aba:4.1f}x aba, real-time factor {1e3 / us:5.0f})")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report, _ = walk.run(walk.WalkSettings(), Path(tmp))
        wall = time.perf_counter() - t0
    print(
        f"whole default naodyn walk (simulation, figures, CSV/NPZ, HTML): {wall:.1f} s wall "
        f"(summary: {report['wall_time_s']:.1f} s, real-time factor {report['real_time_factor']:.2f})"
    )
    save("sim", {"aba_us": t_aba, "loops": rows, "default_walk_wall_s": wall})


if __name__ == "__main__":
    main()
