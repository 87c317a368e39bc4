"""Benchmark batched simulation (naodyn.sim.simulate_batch) and the sweep (naodyn.sweeps) against single walks.

    python benchmarks/bench_sweep.py [--quick]

On thesis-legs, the Table 6.1 walk (5 s at 1 kHz), thesis PID with implicit PD, every walk with its own gain
factors (uniform in [0.8, 1.2], seeded) so every walk has its own models. Prints, measured in one run:

* µs per walk-step of the batch's stepping loop (``naodyn.sim.lockstep.Lockstep.run``: support switches included)
  and of the whole ``simulate_batch`` call (set-up and every walk's Result with its support wrench and ZMP
  included) at K = 1, 16, 64, 128 on 1 thread, the minimum and median of two runs, next to the single-walk loop
  (the same loop with K = 1, in ``naodyn.sim.simulate``)
  and the bare Pinocchio loop of bench_sim.py; 2 threads at K = 64 and 128 on the one-step walk (2000 steps: they
  are slow where another process holds a core); and the stepping loop on both cores: two processes, each a K = 64
  batch on 1 thread, at the same time (the walk-steps of both over the wall time of the slower);
* the 1000-walk sweep of the Table 6.1 walk (``gains.kp`` in [0.8, 1.2], ``model.mass`` in [0.9, 1.1],
  ``start.perturb`` in [0, 0.01] rad), measured end to end by ``naodyn.sweeps.run.run`` on a local cluster of two
  worker processes (references, simulation, each walk's metrics, the CSV, figure and JSON; cluster start included);
* the 64-walk sweep of the same spec, local cluster and inline, against 64 single walks — each its references,
  ``naodyn.sim.simulate`` and the metrics of ``naodyn walk`` (the single walk's time measured on 4 walks, times
  16), and also without the references (a caller who computed them once).

Goals (issue 13): <= 3 µs per walk-step at K >= 64 on 2 cores; the 1000-walk sweep <= 60 s on 2 cores; the 64-walk
sweep >= 4x faster than 64 single walks. Writes benchmarks/results.json (section "sweep"). ``--quick``: the one-step
walk, 100 walks instead of 1000 (the sweep time then scaled, printed as such). The load average is printed: other
processes on the cores slow everything here, the OpenMP threads of ``abaInParallel`` most.
"""

from __future__ import annotations

import multiprocessing
import os
import statistics
import sys
import tempfile
import time
from dataclasses import replace

import numpy as np
from _timing import save
from bench_sim import Bare, naodyn_loop

from naodyn import gait
from naodyn.control import joint_space as control
from naodyn.sim import Walk, lockstep, metrics, simulate, simulate_batch
from naodyn.sim.settings import WalkSettings, perturbed, references
from naodyn.sweeps import run as sweep
from naodyn.sweeps import spec


def walks(refs: gait.References, k: int, seed: int = 11) -> list[Walk]:
    rng = np.random.default_rng(seed)
    return [Walk(refs, gains=tuple(rng.uniform(0.8, 1.2, 3))) for _ in range(k)]  # type: ignore[arg-type]


def batch_run(refs: gait.References, k: int, threads: int) -> tuple[float, float]:
    """(seconds in the stepping loop, seconds of the whole simulate_batch call) for K walks."""
    inner = lockstep.Lockstep.run
    spent = [0.0]

    def timed(self, progress=None):
        t0 = time.perf_counter()
        inner(self, progress)
        spent[0] += time.perf_counter() - t0

    lockstep.Lockstep.run = timed  # type: ignore[method-assign]
    try:
        t0 = time.perf_counter()
        batch = simulate_batch(walks(refs, k), threads=threads)
        wall = time.perf_counter() - t0
    finally:
        lockstep.Lockstep.run = inner  # type: ignore[method-assign]
    assert not batch.errors, batch.errors
    return spent[0], wall


def _loop_in_process(args: tuple[gait.References, int]) -> tuple[float, float, float]:
    """(start, end, seconds in the loop) of one K-walk batch on 1 thread, in a worker process."""
    refs, k = args
    t0 = time.perf_counter()
    loop, _ = batch_run(refs, k, 1)
    return t0, time.perf_counter(), loop


def two_core_loop(refs: gait.References, k: int) -> float:
    """µs per walk-step of the stepping loop of two K-walk batches run at once by two processes (1 thread each):
    the walk-steps of both over the longer of the two loop times."""
    with multiprocessing.get_context("fork").Pool(2) as pool:
        done = pool.map(_loop_in_process, [(refs, k), (refs, k)])
    return max(loop for _, _, loop in done) / (2 * k * (len(refs.t) - 1)) * 1e6


def sweep_spec(settings: WalkSettings, count: int) -> spec.Spec:
    vary = {"gains.kp": (0.8, 1.2), "model.mass": (0.9, 1.1), "start.perturb": (0.0, 0.01)}
    return spec.Spec(
        settings, gait.TABLE_6_1, spec.Samples("random", count, 11), tuple(spec.Vary(k, v) for k, v in vary.items())
    )


def sweep_seconds(s: spec.Spec, scheduler: str) -> float:
    with tempfile.TemporaryDirectory() as folder:
        t0 = time.perf_counter()
        report, _ = sweep.run(s, os.path.join(folder, "out"), scheduler, workers=2 if scheduler == "local" else None)
        wall = time.perf_counter() - t0
    assert report["walks_run"] == s.count and report["diverged"] == 0, report
    return wall


def single_walk_seconds(settings: WalkSettings, s: spec.Spec, n: int) -> tuple[float, float]:
    """(seconds of the references, seconds of simulate + metrics) per single walk, means over ``n`` walks."""
    refs_s, sim_s = [], []
    for case in s.cases()[:n]:
        kp, mass, perturb = case.values
        w = replace(settings, perturb=perturb, seed=case.seed)
        t0 = time.perf_counter()
        refs = perturbed(references(w), w)
        t1 = time.perf_counter()
        result = simulate(refs, "pid", gains=(kp, 1.0, 1.0), mass_factor=mass)
        metrics.metrics(metrics.chain_report(result, w, refs, 0.0))
        refs_s.append(t1 - t0)
        sim_s.append(time.perf_counter() - t1)
    return statistics.mean(refs_s), statistics.mean(sim_s)


def main() -> None:
    quick = "--quick" in sys.argv
    settings = WalkSettings(steps=1) if quick else WalkSettings()
    refs = references(settings)
    short = references(WalkSettings(steps=1))
    steps = len(refs.t) - 1
    sizes = (1, 16, 64, 128)
    load = [os.getloadavg()[0]]
    print(
        f"thesis-legs, {'one-step' if quick else 'Table 6.1'} walk at 1 kHz ({steps} steps), thesis PID, "
        f"implicit-pd; load average {load[0]:.2f} on {os.cpu_count()} CPUs"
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
    print(f"  single-walk loop {single:6.2f} µs/step; bare Pinocchio loop {bare_step:6.2f} µs/step (medians of 3)")
    rows: dict[str, dict[str, float]] = {}
    print(f"  {'K':>4s} {'threads':>7s} {'loop µs/walk-step':>18s} {'end to end':>11s}  (min / median; loop vs single)")
    samples: dict[int, list[tuple[float, float]]] = {k: [] for k in sizes}
    for _ in range(2):  # the sizes alternate, so machine noise hits all alike
        for k in sizes:
            loop, wall = batch_run(refs, k, 1)
            samples[k].append((loop / (k * steps) * 1e6, wall / (k * steps) * 1e6))
    for k in sizes:
        loops, walls = [x[0] for x in samples[k]], [x[1] for x in samples[k]]
        rows[f"K={k},threads=1"] = {
            "loop_us_per_walk_step_min": min(loops),
            "loop_us_per_walk_step_median": statistics.median(loops),
            "end_to_end_us_per_walk_step_min": min(walls),
            "end_to_end_us_per_walk_step_median": statistics.median(walls),
        }
        print(
            f"  {k:4d} {1:7d} {min(loops):8.2f} / {statistics.median(loops):6.2f}"
            f" {min(walls):5.2f} / {statistics.median(walls):5.2f}  ({single / min(loops):.1f}x)"
        )
    short_steps = len(short.t) - 1
    for k in (64, 128):
        loop, wall = batch_run(short, k, 2)
        us, e2e = loop / (k * short_steps) * 1e6, wall / (k * short_steps) * 1e6
        rows[f"K={k},threads=2,one-step walk"] = {"loop_us_per_walk_step": us, "end_to_end_us_per_walk_step": e2e}
        print(f"  {k:4d} {2:7d} {us:18.2f} {e2e:11.2f}  (one run, the one-step walk of {short_steps} steps)")
    two_core = two_core_loop(refs, 64)
    print(f"  stepping loop on 2 cores (2 processes x K = 64, 1 thread each): {two_core:.2f} µs/walk-step (goal <= 3)")
    load.append(os.getloadavg()[0])

    count = 100 if quick else 1000
    t_sweep = sweep_seconds(sweep_spec(settings, count), "local")
    sweep_1000 = t_sweep * (1000 / count) * (5000 / steps)
    scaled = f" (measured {t_sweep:.1f} s for {count} one-step walks, scaled)" if quick else " (measured)"
    print(f"  1000-walk sweep, local cluster of 2 workers: {sweep_1000:.1f} s{scaled}; goal <= 60 s")
    load.append(os.getloadavg()[0])

    s64 = sweep_spec(settings, 64)
    t64_local = sweep_seconds(s64, "local")
    t64_inline = sweep_seconds(s64, "inline")
    refs_s, sim_s = single_walk_seconds(settings, s64, 4)
    single64, single64_shared = 64 * (refs_s + sim_s), 64 * sim_s
    print(
        f"  64 walks: sweep {t64_local:.1f} s (local, 2 workers), "
        f"{t64_inline:.1f} s (inline: 1 process, its cores as OpenMP threads); "
        f"64 single walks {single64:.1f} s (each: references {refs_s:.3f} s + simulate and metrics {sim_s:.3f} s; "
        f"4 measured x 16)"
    )
    print(
        f"    speed-up {single64 / t64_local:.1f}x local, {single64 / t64_inline:.1f}x inline (goal >= 4x); "
        f"against single walks sharing one reference: {single64_shared / t64_local:.1f}x local, "
        f"{single64_shared / t64_inline:.1f}x inline"
    )
    load.append(os.getloadavg()[0])
    print(f"  load average during the run: {', '.join(f'{x:.2f}' for x in load)}")
    save(
        "sweep",
        {
            "quick": quick,
            "load_average": load,
            "steps": steps,
            "single_us_per_step": single,
            "bare_us_per_step": bare_step,
            "batches": rows,
            "two_core_loop_us_per_walk_step_k64": two_core,
            "sweep_1000_walks_s": sweep_1000,
            "sweep_1000_measured": not quick,
            "sweep_64_local_s": t64_local,
            "sweep_64_inline_s": t64_inline,
            "single_walk_references_s": refs_s,
            "single_walk_simulate_and_metrics_s": sim_s,
            "single_64_s_extrapolated_from_4": single64,
            "speedup_64_local": single64 / t64_local,
            "speedup_64_inline": single64 / t64_inline,
            "speedup_64_local_shared_references": single64_shared / t64_local,
        },
    )


if __name__ == "__main__":
    main()
