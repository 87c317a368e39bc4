"""How far the golden results move under rounding-level changes: the measurement behind the tolerances of
``tests/test_golden.py``.

Usage: ``python tests/golden/spread.py [CASE ...]`` from the repository root (all cases: about 25 minutes on 2 busy
cores). Each case of :data:`regenerate.CASES` runs again, each run in its own process, under

* a random offset of the initial posture of at most 1e-15 rad (``--perturb 1e-15 --seed S``, walk cases only): about
  9 ulp of a 0.5 rad joint angle, the size of the rounding differences another CPU or library build makes in the
  first step (they then recur at every step: the offset is the stand-in for them);
* ``NPY_DISABLE_CPU_FEATURES`` = every feature NumPy dispatches at run time (x86-64: X86_V3 X86_V4 AVX512_ICL
  AVX512_SPR, those the CPU lacks ignored): its AVX2/FMA/AVX-512 kernels off, its baseline (x86-64-v2) paths instead;
* ``OMP_NUM_THREADS`` and ``OPENBLAS_NUM_THREADS`` = 1, then 2;

and the deviation of every number of its report from the committed reference, |x - x_ref| / max(1, |x_ref|)
(:func:`regenerate.deviations`), is printed: per run the largest and where, per case the largest over its runs.
A perturbed run also reports its own ``settings.perturb`` and ``settings.seed``: those two are left out of its
comparison.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from numpy._core._multiarray_umath import __cpu_dispatch__  # what .ci/run disables too
from regenerate import CASES, deviations

HERE = Path(__file__).resolve().parent

#: The perturbed runs of a walk case: ``naodyn walk`` arguments.
PERTURBATIONS = [["--perturb", "1e-15", "--seed", str(seed)] for seed in (1, 2, 3, 4)]

#: The other SIMD and thread paths: environment variables of the run.
ENVIRONMENTS = [
    {"NPY_DISABLE_CPU_FEATURES": " ".join(__cpu_dispatch__)},
    {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
    {"OMP_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2"},
]

#: Settings a perturbed run reports as given (keys of its report's ``settings``), not results.
SETTINGS = {"perturb", "seed"}


def without_settings(report: object) -> object:
    """``report`` without the ``settings`` keys of :data:`SETTINGS`."""
    if not isinstance(report, dict) or not isinstance(report.get("settings"), dict):
        return report
    return {**report, "settings": {k: v for k, v in report["settings"].items() if k not in SETTINGS}}


def run(name: str, extra: list[str], env: dict[str, str]) -> object:
    """The report of case ``name`` with ``extra`` arguments under ``env``, made in a fresh process."""
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch) / "report.json"
        code = (
            f"import json, sys; from regenerate import produce; from pathlib import Path; "
            f"Path({str(out)!r}).write_text(json.dumps(produce({name!r}, Path({scratch!r}), {extra!r})))"
        )
        subprocess.run(
            [sys.executable, "-c", code], cwd=HERE, env={**os.environ, **env}, check=True, stdout=subprocess.DEVNULL
        )
        return json.loads(out.read_text(encoding="utf-8"))


def main(names: list[str]) -> None:
    for name in names or sorted(CASES):
        reference = json.loads((HERE / f"{name}.json").read_text(encoding="utf-8"))
        variants = [(" ".join(e), e, {}) for e in (PERTURBATIONS if CASES[name][0] == "walk" else [])]
        variants += [(" ".join(f"{k}={v}" for k, v in env.items()), [], env) for env in ENVIRONMENTS]
        worst = 0.0
        for label, extra, env in variants:
            report = run(name, extra, env)
            found = deviations(without_settings(report), without_settings(reference))
            largest = sorted(found, key=lambda d: -d[1])[:3] or [("", 0.0, "bit-identical")]
            worst = max(worst, largest[0][1])
            where = "; ".join(f"{gap:.3g} {how}" for _, gap, how in largest)
            print(f"{name} [{label}]: largest deviations {where}", flush=True)
        print(f"{name}: largest deviation over {len(variants)} runs {worst:.3g}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
