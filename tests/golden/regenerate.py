"""Write the reference results of ``tests/test_golden.py`` (run only when a change is meant to change results).

Usage: ``python tests/golden/regenerate.py`` from the repository root. Each case runs a ``naodyn`` command and keeps
its JSON report without wall times and file lists.
"""

from __future__ import annotations

import json
import tempfile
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


def produce(name: str, scratch: Path) -> object:
    """Run case ``name`` with its outputs in ``scratch`` and return its report, results only."""
    argv = [a.format(out=scratch) for a in CASES[name]]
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
