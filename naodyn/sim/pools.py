"""Per-walk models for Pinocchio's parallel ABA: the walks of the lockstep loop (:mod:`naodyn.sim.lockstep`) cut into
groups of columns, each group with its own model pool.

**Per-walk models.** ``pin.abaInParallel`` evaluates column i with the model of the OpenMP *thread* that runs it
(pool entry ``omp_get_thread_num()``, static schedule), not with entry i: a pool holds one model per thread. Walks
differ in their models — the support side, the perturbation, the implicit-PD armature of their gains, and the
gravity direction of their current support world —, so the batch is cut into groups of T columns (T threads), each
group with its own pool whose entry j is the current model of the group's walk j. :func:`thread_map_ok` checks
that the OpenMP runtime maps columns to entries so (once per process); where it does not, the groups have one
column. The threads of one call wait for each other at its end, once per group and step, for one ABA (~3 µs) of
work each: on two cores that another process also uses, 2 threads measured 6–30× slower than 1, on idle cores up to
1.6× faster, so the default is one thread (benchmarks/bench_sweep.py measures both).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from naodyn.models import load


@cache
def thread_map_ok(threads: int) -> bool:
    """Whether ``pin.abaInParallel(threads, pool, …)`` on ``threads`` columns evaluates column j with pool entry j
    (the static OpenMP schedule: one column per thread): probed with entries of different armature."""
    base = load("thesis-legs", "right").model
    pool = pin.ModelPool(base, threads)
    models = pool.getModels()
    for j in range(threads):
        m = base.copy()
        m.armature = np.full(m.nv, 0.1 * (j + 1))
        models[j] = m
    q = np.zeros((base.nq, threads), order="F")
    tau = np.ones((base.nv, threads), order="F")
    a = np.zeros((base.nv, threads), order="F")
    pin.abaInParallel(threads, pool, q, q, tau, a)
    for j in range(threads):
        m = base.copy()
        m.armature = np.full(m.nv, 0.1 * (j + 1))
        if not np.allclose(a[:, j], pin.aba(m, m.createData(), q[:, j], q[:, j], tau[:, j]), rtol=1e-12, atol=0):
            return False
    return True


@dataclass(eq=False)
class Group:
    """Columns ``lo`` … ``hi``−1 and the pools whose entry j holds walk lo+j's current models."""

    lo: int
    hi: int
    sim: pin.ModelPool
    views: tuple[NDArray[np.float64], ...]  # q, v, τ, a of the columns, as abaInParallel takes them


def groups(model: pin.Model, state: tuple[NDArray[np.float64], ...], threads: int) -> list[Group]:
    """Groups of ``threads`` consecutive walks of ``state`` (q, v, τ, a: (K, n) arrays, one row per walk), one column
    per thread (groups of one where the OpenMP runtime does not map columns to pool entries so), each with a pool of
    copies of ``model`` (the loop puts each walk's current model in its entry)."""
    k = state[0].shape[0]
    size = threads if threads > 1 and thread_map_ok(threads) else 1
    bounds: list[tuple[int, int]] = []
    for lo in range(0, k, size):
        hi = min(lo + size, k)
        if hi - lo > 1 and not thread_map_ok(hi - lo):
            bounds.extend((w, w + 1) for w in range(lo, hi))
        else:
            bounds.append((lo, hi))
    out = []
    for lo, hi in bounds:
        views = tuple(arr[lo:hi].T for arr in state)
        out.append(Group(lo, hi, pin.ModelPool(model, hi - lo), views))
    return out
