"""Benchmark the symbolic models ``naodyn check`` needs: the thesis chain and its five erratum variants, each side.

    python benchmarks/bench_check.py

Measures, in a fresh cache folder and a fresh process, the cold derivation of all twelve chains as
``naodyn check`` loads them (``crosscheck.prepare`` of both sides, then ``load_all`` per side, as in
:mod:`naodyn.cli.check` and :func:`naodyn.dynamics.symbolic.crosscheck.check`), then the cached load of the same;
writes benchmarks/results.json (section "check"). Budgets (issue 13 §5): cold <= 30 s on 2 cores, cached load
<= 1 s per chain.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time

from _timing import save

import naodyn
from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import crosscheck, serial_chain

#: Issue 13 §5: every chain of a cold ``naodyn check``, derived in at most this many seconds.
GOAL_SECONDS = 30.0


def chains(side: str) -> list[serial_chain.SerialChain]:
    """The chains ``naodyn check`` loads for one support side, in its order."""
    return crosscheck.chains("thesis-legs", side, naodyn.load("thesis-legs", side))


def main() -> None:
    sides = ("right", "left")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["NAODYN_CACHE_DIR"] = tmp
        start = time.perf_counter()
        crosscheck.prepare("thesis-legs", list(sides))
        models = [m for side in sides for m in lagrange_cache.load_all(chains(side))]
        cold = time.perf_counter() - start
        assert not any(m.loaded_from_cache for m in models)
        families = len({c.family() for side in sides for c in chains(side)})
        loads = []
        for _ in range(3):
            start = time.perf_counter()
            cached = [m for side in sides for m in lagrange_cache.load_all(chains(side))]
            loads.append(time.perf_counter() - start)
            assert all(m.loaded_from_cache for m in cached)
        warm = statistics.median(loads)
    verdict = "within" if cold <= GOAL_SECONDS else "OVER"
    print(
        f"symbolic models of a cold `naodyn check`: {len(models)} chains, {families} derivations, {os.cpu_count()} CPUs"
    )
    print(f"  cold derivation, fresh cache:  {cold:.1f} s   ({verdict} the goal of {GOAL_SECONDS:.0f} s)")
    print(f"  cached load of all {len(models)}:       {warm:.2f} s   ({warm / len(models) * 1e3:.0f} ms per chain)")
    save(
        "check",
        {
            "chains": len(models),
            "derivations": families,
            "cpus": os.cpu_count(),
            "cold_seconds": cold,
            "goal_seconds": GOAL_SECONDS,
            "cached_load_seconds": warm,
        },
    )


if __name__ == "__main__":
    main()
