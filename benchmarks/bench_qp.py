"""The whole-body QP controller (naodyn.control.whole_body) in closed loop on the Table 6.1 preview walk (9 s at
1 kHz): µs per QP step (the whole step: Pinocchio terms, QP matrices, ProxQP update and solve; and ProxQP's solve
alone), in single and double support, and the walk's wall time against the PID on the same whole-body plant.
Goals (2 cores): a QP step ≤ 300 µs, the QP walk ≤ 3× the PID walk."""

from __future__ import annotations

import time

import numpy as np
from _timing import save, seconds

from naodyn import gait
from naodyn.control import whole_body
from naodyn.gait import patterns
from naodyn.sim import metrics, simulate

STEP_GOAL_US, WALK_GOAL_RATIO = 300.0, 3.0


def main() -> None:
    refs = patterns.pattern_references(gait.parameters("table6.1"), "preview", "nao-h25", 1e-3)
    double = gait.double_support(refs)
    pid_s = seconds(lambda: simulate(refs, "pid", model="nao-h25"), repeat=3)
    qp = whole_body.WholeBodyQP()
    start = time.perf_counter()
    result = simulate(refs, qp, model="nao-h25")
    qp_s = time.perf_counter() - start
    step, build, solve = (1e6 * np.array(x) for x in (qp.stats.step, qp.stats.build, qp.stats.solve))
    tau, limit = metrics.motor_torques(result)
    n = len(refs.t)
    data = {
        "qp_step_median_us": float(np.median(step)),
        "qp_step_p95_us": float(np.percentile(step, 95)),
        "qp_step_single_support_median_us": float(np.median(step[~double])),
        "qp_step_double_support_median_us": float(np.median(step[double])),
        "qp_build_median_us": float(np.median(build)),
        "qp_solve_median_us": float(np.median(solve)),
        "qp_solve_single_support_median_us": float(np.median(solve[~double])),
        "qp_solve_double_support_median_us": float(np.median(solve[double])),
        "qp_solve_max_us": float(solve.max()),
        "qp_iterations_median": float(np.median(qp.stats.iterations)),
        "qp_iterations_max": int(max(qp.stats.iterations)),
        "walk_samples": n,
        "qp_walk_seconds": qp_s,
        "pid_walk_seconds": pid_s,
        "qp_walk_ratio_to_pid": qp_s / pid_s,
        "qp_closed_loop_step_us": qp_s / n * 1e6,
        "qp_peak_tau_to_limit": float((np.abs(tau) / limit).max()),
        "qp_plant_mismatch": qp.stats.plant_mismatch,
        "qp_step_goal_us": STEP_GOAL_US,
        "qp_walk_ratio_goal": WALK_GOAL_RATIO,
    }
    save("qp", data)
    for key, value in data.items():
        print(f"{key:36s} {value:.4g}")
    median = data["qp_step_median_us"]
    verdict = "met" if median <= STEP_GOAL_US else "MISSED"
    print(f"QP step {median:.0f} µs median (goal ≤ {STEP_GOAL_US:.0f}): {verdict}")
    ratio = qp_s / pid_s
    verdict = "met" if ratio <= WALK_GOAL_RATIO else "MISSED"
    print(f"QP walk {ratio:.2f}× the PID walk (goal ≤ {WALK_GOAL_RATIO:g}×): {verdict}")


if __name__ == "__main__":
    main()
