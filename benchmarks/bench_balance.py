"""Whole-body contact step (µs) against one pin.aba on the same model, and the cycloidal parameter search (s)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
from _timing import paired_us, per_call_us, save

from naodyn import gait
from naodyn.dynamics import floating_base
from naodyn.models import nao_h25
from naodyn.sim import simulate, wholebody
from naodyn.studies import balance


def main() -> None:
    refs = gait.references(replace(gait.TABLE_6_1, steps=1), 1e-3, "nao-h25-legs")
    body = floating_base.WholeBody()
    legs = wholebody.naoqi_references(refs)[0][0]
    q = body.configuration(legs, "right", pin.SE3(np.eye(3), np.array([0.0, -0.05, -nao_h25.FOOT_HEIGHT])))
    v = np.zeros(body.model.nv)
    body.set_contacts(q, ("right",))
    tau = body.standing_torques(q, ("right",))
    full_tau = np.zeros(body.model.nv)
    full_tau[body.leg_v] = tau
    dynamics, aba = paired_us(lambda: body.dynamics(q, v, tau), lambda: pin.aba(body.model, body.data, q, v, full_tau))
    import time

    start = time.perf_counter()
    result = simulate(refs, model="nao-h25")
    loop = (time.perf_counter() - start) / len(result.t) * 1e6
    search = balance.search()
    data = {
        "contact_dynamics_us": dynamics,
        "aba_us": aba,
        "ratio_to_aba": dynamics / aba,
        "closed_loop_step_us": loop,
        "closed_loop_ratio_to_aba": loop / aba,
        "constraint_dynamics_single_call_us": per_call_us(lambda: body._solve(q, v, full_tau)),
        "search_candidates": int(search.score.size),
        "search_seconds": search.seconds,
        "search_best_f_c_m": search.best.f_c,
        "search_best_T1_s": search.best.T1,
        "search_best_margin_m": search.best_score,
    }
    save("balance", data)
    for key, value in data.items():
        print(f"{key:36s} {value:.4g}")


if __name__ == "__main__":
    main()
