"""Size and time of the offline HTML recording of a walk; prints and writes benchmarks/results.json section "viz".

Budgets of issue 6: the default walk's (Table 6.1 at 1 kHz, 5 s) HTML ≤ 20 MB, recorded in ≤ 5 s on top of the
simulation. The walk recorded here tracks its references exactly (q = q_ref): the recording's cost depends only
on the walk's length and the frame rate, not on how the joint values came about.

Run: ``python benchmarks/bench_viz.py``. Not a test: speed never fails CI.
"""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

from _timing import save, seconds

from naodyn import gait, viz
from naodyn.sim.result import Result


def reference_walk(p: gait.GaitParameters, dt: float = 1e-3) -> Result:
    """The walk of gait parameters ``p`` as a Result that tracks its references exactly."""
    return Result.from_references(gait.references(p, dt))


def measure(name: str, walk: Result, folder: Path) -> dict[str, float]:
    path = folder / f"{name}.html"
    return {
        f"{name}_duration_s": float(walk.t[-1] - walk.t[0]),
        f"{name}_frames": len(viz.frame_rows(walk.t, viz.FPS)),
        f"{name}_record_html_s": seconds(lambda: viz.record_html(walk, path)),
        f"{name}_html_MB": path.stat().st_size / 1e6,
    }


def main() -> None:
    results: dict[str, float] = {"fps": viz.FPS}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        results["meshcat_server_start_stop_s"] = seconds(lambda: viz.MeshcatSession().close())
        results.update(measure("table_6_1_1kHz", reference_walk(gait.TABLE_6_1), folder))
        printed = replace(gait.TABLE_6_1, T1=5.0)  # the printed v_c = 6 mm/s (E-20): a 5 times longer walk
        results.update(measure("table_6_1_printed_vc_1kHz", reference_walk(printed), folder))
    for key, value in results.items():
        print(f"{key:42s} {value:10.3f}")
    save("viz", results)


if __name__ == "__main__":
    main()
