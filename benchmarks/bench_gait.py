"""Timing of the gait references and of one IK solve; prints and writes benchmarks/results.json section "gait".

Run: ``python benchmarks/bench_gait.py``. Not a test: speed never fails CI.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from _timing import per_call_us, save, seconds

from naodyn import gait, kinematics


def main() -> None:
    rng = np.random.default_rng(1)
    rob = kinematics.LegChain("thesis-legs", "right")
    m = rob.model
    q = rng.uniform(m.lowerPositionLimit, m.upperPositionLimit)
    q[[2, 9]] = np.maximum(q[[2, 9]], 0.3)
    pa, pl = kinematics.forward(rob, q)
    stack_pa, stack_pl = kinematics.targets(
        "right", np.tile([0.0, -0.02, 0.245], (1000, 1)), np.tile([0.03, 0.05, 0.01], (1000, 1))
    )
    walk_61 = gait.TABLE_6_1
    walk_61_printed = replace(gait.TABLE_6_1, T1=5.0)  # the printed v_c = 6 mm/s (E-20)
    results = {
        "references_table_6_1_1kHz_s": seconds(lambda: gait.references(walk_61, 1e-3)),
        "references_table_6_1_1kHz_samples": int(round(walk_61.duration / 1e-3)) + 1,
        "references_table_6_1_printed_vc_1kHz_s": seconds(lambda: gait.references(walk_61_printed, 1e-3), repeat=3),
        "references_table_6_1_printed_vc_1kHz_samples": int(round(walk_61_printed.duration / 1e-3)) + 1,
        "ik_closed_form_us": per_call_us(lambda: kinematics.closed_form(pa, pl, "right"), number=500, repeat=7),
        "ik_closed_form_vectorised_us_per_target": per_call_us(
            lambda: kinematics.closed_form(stack_pa, stack_pl, "right"), number=5, repeat=7
        )
        / 1000,
        "ik_solve_refined_us": per_call_us(lambda: kinematics.solve(pa, pl, "right"), number=200, repeat=7),
        "ik_newton_from_perturbed_guess_us": per_call_us(
            lambda: kinematics.refine(rob, q + 0.05, pa, pl), number=100, repeat=7
        ),
    }
    for key, value in results.items():
        print(f"{key:48s} {value:.4g}" if isinstance(value, float) else f"{key:48s} {value}")
    save("gait", results)


if __name__ == "__main__":
    main()
