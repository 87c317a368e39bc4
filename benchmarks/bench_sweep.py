"""Benchmark batched simulation (naodyn.sim.batch) against the single-walk loop and a bare Pinocchio loop.

    python benchmarks/bench_sweep.py [--quick]

On thesis-legs, the Table 6.1 walk (5 s at 1 kHz), thesis PID with implicit PD, every walk with its own gain
factors (uniform in [0.8, 1.2], seeded) so every walk has its own models. Prints, measured in one run:

* µs per walk-step of the batch's stepping loop (``_Batch.run``: support switches included, set-up and the
  per-walk wrench/ZMP post-processing excluded) at K = 1, 16, 64, 128 on 2 threads (and 1 thread), next to the
  single-walk loop (naodyn.sim.chain's stepper) and the bare Pinocchio loop of bench_sim.py;
* the wall time of whole batches (results included) per walk, and from it the 1000-walk sweep time — extrapolated
  from the measured K = 128 batch (1000/128 of its wall time; printed as such), on the faster of 1 and 2 threads;
* 64 batched walks against 64 single runs (the single run's wall time measured on 4 walks, times 16).

Goals (issue 13 §2): <= 3 µs per walk-step at K >= 64 on 2 cores; the 1000-walk sweep <= 60 s on 2 cores; 64
batched walks >= 4x faster than 64 single walks. Writes benchmarks/results.json (section "sweep"). ``--quick``
measures K = 1, 16, 64 on a one-step walk (for a loaded machine). The machine's load average is printed: the
OpenMP threads of ``abaInParallel`` wait for each other, so other processes on the cores slow the batch far more
than a single-threaded loop.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from dataclasses import replace

import numpy as np
from _timing import save
from bench_sim import Bare, naodyn_loop

from naodyn import gait
from naodyn.control import joint_space as control
from naodyn.sim import batch
from naodyn.sim import chain as sim


def walks(refs: gait.References, k: int, seed: int = 11) -> list[batch.Walk]:
    rng = np.random.default_rng(seed)
    return [batch.Walk(refs, gains=tuple(rng.uniform(0.8, 1.2, 3))) for _ in range(k)]  # type: ignore[arg-type]


def batch_run(refs: gait.References, k: int, threads: int) -> tuple[float, float]:
    """(seconds in the stepping loop, seconds of the whole simulate_batch call) for K walks."""
    inner = batch._Batch.run
    spent = [0.0]

    def timed(self, progress):
        t0 = time.perf_counter()
        inner(self, progress)
        spent[0] += time.perf_counter() - t0

    batch._Batch.run = timed  # type: ignore[method-assign]
    try:
        t0 = time.perf_counter()
        results = batch.simulate_batch("thesis-legs", walks(refs, k), threads=threads)
        wall = time.perf_counter() - t0
    finally:
        batch._Batch.run = inner  # type: ignore[method-assign]
    assert not any(isinstance(r, Exception) for r in results)
    return spent[0], wall


def main() -> None:
    quick = "--quick" in sys.argv
    refs = gait.references(replace(gait.TABLE_6_1, steps=1) if quick else gait.TABLE_6_1, dt=1e-3)
    steps = len(refs.t) - 1
    sizes = (1, 16, 64) if quick else (1, 16, 64, 128)
    print(
        f"thesis-legs, {'one-step' if quick else 'Table 6.1'} walk at 1 kHz ({steps} steps), thesis PID, "
        f"implicit-pd; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"
    )
    single_us, bare_us = [], []
    pid = lambda model: control.PID()  # noqa: E731
    _, result = naodyn_loop(refs, pid, "implicit-pd")
    bare = Bare(refs, result)
    for _ in range(3):
        single_us.append(naodyn_loop(refs, pid, "implicit-pd")[0] / steps * 1e6)
        t0 = time.perf_counter()
        bare.pid_implicit()
        bare_us.append((time.perf_counter() - t0) / steps * 1e6)
    single, bare_step = statistics.median(single_us), statistics.median(bare_us)
    print(f"  single-walk loop {single:6.2f} µs/step; bare Pinocchio loop {bare_step:6.2f} µs/step")
    rows: dict[str, dict[str, float]] = {}
    print(f"  {'K':>4s} {'threads':>7s} {'µs/walk-step':>13s} {'wall/walk s':>12s}  (loop vs single, vs bare)")
    for k in sizes:
        for threads in (2, 1):
            loop, wall = batch_run(refs, k, threads)
            us = loop / (k * steps) * 1e6
            rows[f"K={k},threads={threads}"] = {"us_per_walk_step": us, "wall_per_walk_s": wall / k}
            print(f"  {k:4d} {threads:7d} {us:13.2f} {wall / k:12.3f}  ({single / us:.1f}x, {bare_step / us:.1f}x)")
    k_big = sizes[-1]
    # the derived figures take the faster thread count of each batch (2 on idle cores; 1 when other processes
    # hold the cores and the OpenMP threads wait for each other)
    best = {k: min((1, 2), key=lambda th: rows[f"K={k},threads={th}"]["wall_per_walk_s"]) for k in sizes}
    wall_big = rows[f"K={k_big},threads={best[k_big]}"]["wall_per_walk_s"] * k_big
    sweep_1000 = wall_big * 1000 / k_big * (1.0 if not quick else 5000 / steps)
    t0 = time.perf_counter()
    for w in walks(refs, 4):
        sim.simulate("thesis-legs", w.references, "pid", gains=w.gains)
    single_wall = (time.perf_counter() - t0) / 4
    batch64 = rows[f"K=64,threads={best[64]}"]["wall_per_walk_s"] * 64
    speedup = single_wall * 64 / batch64
    print(
        f"  1000-walk sweep of the 5 s walk: {sweep_1000:.1f} s (extrapolated: 1000/{k_big} of the measured K = "
        f"{k_big} batch on {best[k_big]} thread(s){', scaled to 5000 steps' if quick else ''}; goal <= 60 s)"
    )
    print(
        f"  64 walks: batched {batch64:.1f} s on {best[64]} thread(s), "
        f"single runs {single_wall * 64:.1f} s (4 measured x 16): "
        f"{speedup:.1f}x (goal >= 4x)"
    )
    save(
        "sweep",
        {
            "quick": quick,
            "load_average": os.getloadavg()[0],
            "single_us_per_step": single,
            "bare_us_per_step": bare_step,
            "batches": rows,
            "sweep_1000_walks_s_extrapolated": sweep_1000,
            "batched_64_s": batch64,
            "single_64_s_extrapolated": single_wall * 64,
            "speedup_64": speedup,
            "threads_used_for_derived": {str(k): th for k, th in best.items()},
        },
    )


if __name__ == "__main__":
    main()
