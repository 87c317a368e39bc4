"""Benchmark the symbolic Euler–Lagrange model (naodyn.dynamics.symbolic.lagrange) on the 12-joint thesis chain.

    python benchmarks/bench_lagrange.py

Measures the cold derivation + code generation (no cache), the cached load, and one evaluation of
tau(theta, theta_dot, theta_ddot) against pin.rnea in the same run; writes benchmarks/results.json (section
"lagrange"). Budgets (issue 3): cold <= 120 s (aim 30 s), cached load <= 1 s, tau <= 100 µs.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time

import numpy as np
import pinocchio as pin
from _timing import paired_us, per_call_us, save

import naodyn
from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import thesis


def main() -> None:
    chain = thesis.thesis_chain("right")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["NAODYN_CACHE_DIR"] = tmp
        t0 = time.perf_counter()
        model = lagrange_cache.load(chain)
        cold = time.perf_counter() - t0
        loads = []
        for _ in range(5):
            t0 = time.perf_counter()
            cached = lagrange_cache.load(chain)
            loads.append(time.perf_counter() - t0)
            assert cached.loaded_from_cache
        warm = statistics.median(loads)
    robot = naodyn.load("thesis-legs")
    m, d = robot.model, robot.data
    rng = np.random.default_rng(0)
    q, v, a = rng.uniform(-1, 1, 12), rng.uniform(-2, 2, 12), rng.uniform(-10, 10, 12)
    t_tau, t_rnea = paired_us(lambda: model.tau(q, v, a), lambda: pin.rnea(m, d, q, v, a))
    t_mass = per_call_us(lambda: model.mass_matrix(q), number=500)
    t_crba = per_call_us(lambda: pin.crba(m, d, q))
    batch_q, batch_v, batch_a = (rng.uniform(-1, 1, (1000, 12)) for _ in range(3))
    t_batch = per_call_us(lambda: model.tau_batch(batch_q, batch_v, batch_a), number=3, repeat=5) / 1000
    print("symbolic Euler-Lagrange model of the thesis chain (12 joints, 6 masses)")
    print(f"  cold derivation + code generation: {cold:.1f} s   (operations: {model.operations})")
    print(f"  cached load:                       {warm * 1e3:.0f} ms")
    print(
        f"  tau(q, dq, ddq), one state:        {t_tau:.1f} µs   pin.rnea {t_rnea:.2f} µs   ratio {t_tau / t_rnea:.0f}"
    )
    print(f"  M(q), one state:                   {t_mass:.1f} µs   pin.crba {t_crba:.2f} µs")
    print(f"  tau, batch of 1000 (NumPy):        {t_batch:.2f} µs per state")
    save(
        "lagrange",
        {
            "cold_seconds": cold,
            "cached_load_seconds": warm,
            "tau_us": t_tau,
            "rnea_us": t_rnea,
            "tau_over_rnea": t_tau / t_rnea,
            "mass_us": t_mass,
            "crba_us": t_crba,
            "tau_batch_us_per_state": t_batch,
            "operations": model.operations,
        },
    )


if __name__ == "__main__":
    main()
