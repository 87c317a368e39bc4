"""Benchmark naodyn.dynamics against the bare Pinocchio calls it wraps, and naodyn.load.

    python benchmarks/bench_dynamics.py

Prints µs per call and the ratio naodyn / bare for M, C, G, RNEA and ABA on the thesis chain (right support),
the warm and cold load times, and writes them to benchmarks/results.json (section "dynamics"). Targets (issue 2):
ratio <= 1.2, warm load <= 0.2 s.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import pinocchio as pin
from _timing import paired_us, save

import naodyn
from naodyn import dynamics


def main() -> None:
    t0 = time.perf_counter()
    robot = naodyn.load("thesis-legs")
    cold = time.perf_counter() - t0
    warm = statistics.median(_timed(lambda: naodyn.load("thesis-legs")) for _ in range(20))
    warm_h25 = statistics.median(_timed(lambda: naodyn.load("nao-h25")) for _ in range(20))
    m, d = robot.model, robot.data
    rng = np.random.default_rng(0)
    q, v, a = rng.uniform(-1, 1, 12), rng.normal(size=12), rng.normal(size=12)
    tau = pin.rnea(m, d, q, v, a)
    cases = {
        "mass_matrix (crba)": (lambda: dynamics.mass_matrix(m, d, q), lambda: pin.crba(m, d, q)),
        "coriolis_matrix": (
            lambda: dynamics.coriolis_matrix(m, d, q, v),
            lambda: pin.computeCoriolisMatrix(m, d, q, v),
        ),
        "gravity": (lambda: dynamics.gravity(m, d, q), lambda: pin.computeGeneralizedGravity(m, d, q)),
        "inverse_dynamics (rnea)": (lambda: dynamics.inverse_dynamics(m, d, q, v, a), lambda: pin.rnea(m, d, q, v, a)),
        "forward_dynamics (aba)": (
            lambda: dynamics.forward_dynamics(m, d, q, v, tau),
            lambda: pin.aba(m, d, q, v, tau),
        ),
    }
    rows = {}
    print(f"naodyn.dynamics vs bare pin.* on thesis-legs (nv = 12), Pinocchio {pin.__version__}")
    print(f"{'function':26s} {'naodyn µs':>10s} {'bare µs':>10s} {'ratio':>7s}")
    for name, (ours, bare) in cases.items():
        t_ours, t_bare = paired_us(ours, bare)
        rows[name] = {"naodyn_us": t_ours, "bare_us": t_bare, "ratio": t_ours / t_bare}
        print(f"{name:26s} {t_ours:10.2f} {t_bare:10.2f} {t_ours / t_bare:7.2f}")
    coupled = naodyn.load("nao-h25")
    cm, cd = coupled.model, coupled.data
    cq = pin.neutral(cm)
    cv = rng.normal(size=cm.nv)
    t_fd = paired_us(
        lambda: dynamics.forward_dynamics(cm, cd, cq, cv, cv), lambda: pin.aba(robot.model, robot.data, q, v, tau)
    )[0]
    print(f"{'nao-h25 coupled fwd dyn':26s} {t_fd:10.2f}   (solve(M, tau - nle), nv = 17)")
    print(
        f"naodyn.load('thesis-legs'): cold {cold * 1e3:.1f} ms (first call, includes imports), "
        f"warm {warm * 1e3:.1f} ms; naodyn.load('nao-h25') warm {warm_h25 * 1e3:.1f} ms"
    )
    save(
        "dynamics",
        {
            "calls": rows,
            "coupled_forward_dynamics_us": t_fd,
            "load_cold_s": cold,
            "load_warm_s": warm,
            "load_warm_nao_h25_s": warm_h25,
        },
    )


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
