"""Timing helpers shared by the benchmark scripts (not part of the naodyn package)."""

from __future__ import annotations

import json
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results.json"


def per_call_us(fn: Callable[[], object], number: int = 2000, repeat: int = 15) -> float:
    """Median over ``repeat`` batches of the time per call (µs) of ``number`` calls."""
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - start) / number * 1e6)
    return statistics.median(samples)


def seconds(fn: Callable[[], object], repeat: int = 5) -> float:
    """Median wall time (s) of ``repeat`` calls after one warm-up call."""
    fn()
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def paired_us(ours: Callable[[], object], bare: Callable[[], object], rounds: int = 7) -> tuple[float, float]:
    """Interleave the two measurements (ours, bare, ours, …) so machine noise hits both alike; medians in µs."""
    a, b = [], []
    for _ in range(rounds):
        a.append(per_call_us(ours, repeat=3))
        b.append(per_call_us(bare, repeat=3))
    return statistics.median(a), statistics.median(b)


def save(section: str, data: dict) -> None:
    """Merge one benchmark's results into benchmarks/results.json under ``section``."""
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    results[section] = {
        "machine": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        **data,
    }
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
