"""Write the reference results of ``tests/test_golden.py`` (run only when a change is meant to change results).

Usage: ``python tests/golden/regenerate.py`` from the repository root. Each case runs a ``naodyn`` command and keeps
its JSON report without wall times and file lists.
"""

from __future__ import annotations

import json
import math
import tempfile
from collections.abc import Sequence
from pathlib import Path

from naodyn import cli

#: Reference name -> the ``naodyn`` arguments that produce it (``{out}`` is a scratch folder).
CASES = {
    "walk_table6.1_thesis-legs_pid": ["walk", "--no-html", "--out", "{out}"],
    "walk_table6.1_nao-h25_preview": [
        "walk",
        "--model",
        "nao-h25",
        "--pattern",
        "preview",
        "--no-html",
        "--out",
        "{out}",
    ],
    "check_thesis-legs": ["check", "--json", "{out}/check.json"],
}

#: Keys that are not results: they change from run to run or with the files a run writes.
NOT_RESULTS = {"wall_time_s", "real_time_factor", "files", "build_seconds", "loaded_from_cache"}


def results_only(report: object) -> object:
    """``report`` without the keys of :data:`NOT_RESULTS`, at any depth."""
    if isinstance(report, dict):
        return {k: results_only(v) for k, v in report.items() if k not in NOT_RESULTS}
    if isinstance(report, list):
        return [results_only(v) for v in report]
    return report


def deviations(new: object, ref: object, where: str = "") -> list[tuple[str, float, str]]:
    """Every place where ``new`` and ``ref`` differ, as (where, deviation, how): a number by
    |new - ref| / max(1, |ref|) (relative for large values, absolute below 1, so that a rounding-noise figure such
    as a 1e-15 defect does not count as a large relative change), any other difference (a key or length missing,
    another string, a number against a non-number) by ``inf``."""
    if isinstance(ref, dict) and isinstance(new, dict):
        keys = sorted(set(new) ^ set(ref))
        found = [(where, math.inf, f"{where}: keys {keys} differ")] if keys else []
        return found + [d for k in sorted(ref.keys() & new.keys()) for d in deviations(new[k], ref[k], f"{where}.{k}")]
    if isinstance(ref, list) and isinstance(new, list):
        if len(new) != len(ref):
            return [(where, math.inf, f"{where}: length {len(new)} != {len(ref)}")]
        return [d for i, (a, b) in enumerate(zip(new, ref)) for d in deviations(a, b, f"{where}[{i}]")]
    numbers = (int, float)
    if (
        isinstance(ref, numbers)
        and isinstance(new, numbers)
        and not isinstance(ref, bool)
        and not isinstance(new, bool)
    ):
        gap = abs(new - ref) / max(1.0, abs(ref))
        gap = math.inf if math.isnan(gap) else gap  # NaN against a number: as far apart as a missing key
        return [(where, gap, f"{where}: {new!r} != {ref!r}")] if gap > 0.0 else []
    return [] if new == ref else [(where, math.inf, f"{where}: {new!r} != {ref!r}")]


def produce(name: str, scratch: Path, extra: Sequence[str] = ()) -> object:
    """Run case ``name`` (with the ``extra`` arguments) with its outputs in ``scratch``; its report, results only."""
    argv = [a.format(out=scratch) for a in CASES[name]] + list(extra)
    if cli.main(argv) not in (0, 1):  # check exits 1 when a tolerance fails: its report is still a result
        raise RuntimeError(f"naodyn {' '.join(argv)} failed")
    report = scratch / ("check.json" if argv[0] == "check" else "summary.json")
    return results_only(json.loads(report.read_text(encoding="utf-8")))


def main() -> None:
    here = Path(__file__).resolve().parent
    for name in CASES:
        with tempfile.TemporaryDirectory() as scratch:
            report = produce(name, Path(scratch))
        (here / f"{name}.json").write_text(json.dumps(report, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        print(f"wrote {here / name}.json")


if __name__ == "__main__":
    main()
