"""Every number of ``sweep.json`` and the metrics of ``sweep.csv`` recomputed independently: the counts, the best and
the worst walk and the parameters' influence from the CSV rows (parsed here with :mod:`csv`), the spec's hash with
:mod:`hashlib` over the canonical JSON the docstring of ``Spec.hash`` documents, and each row's metrics from a
single walk of that sample (``naodyn.sim.simulate``, not the sweep's batch) with NumPy.

The sweep: Table 6.1's walk, one step at 5 ms, on a grid of f_c (one value the gait refuses) × K_p factor, six
walks in this process (``--scheduler inline``).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
from oracle_tools import EFFORT_LIMITS, MU, box_margin, corners, hull_margin, level_placement, theta_names
from scipy.stats import spearmanr

from naodyn import gait, sim
from naodyn.studies import walk
from naodyn.sweeps import run as sweep
from naodyn.sweeps import spec as sweep_spec
from naodyn.viz import plots

SPEC = """walk = { gait = "table6.1", model = "thesis-legs", controller = "pid", steps = 1, dt = 0.005 }
samples = { method = "grid" }
[vary]
"gait.f_c" = [0.005, 0.03, 0.05]
"gains.kp" = [0.5, 2.0]
"""
#: The grid's values, first key slowest (README: "grid: the product").
F_C, KP = (0.005, 0.03, 0.05), (0.5, 2.0)

#: Relative round-off of a mean / RMS over the walk's 401 samples (401·eps); the max and min are exact.
SUM_RTOL = 401 * np.finfo(float).eps


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """(sweep.json, sweep.csv rows as dicts, spec file path) of the sweep, its figure left out (not a number)."""
    tmp = tmp_path_factory.mktemp("sweep")
    (tmp / "spec.toml").write_text(SPEC, encoding="utf-8")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sweep.figure, "sweep_figure", lambda *args: Path(args[-1]).write_bytes(b""))
        mp.setattr(plots, "result_figure", lambda *args: None)
        sweep.run(sweep_spec.load(tmp / "spec.toml"), tmp / "out", "inline")
    report = json.loads((tmp / "out" / "sweep.json").read_text())
    with (tmp / "out" / "sweep.csv").open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return report, rows


def test_rows_are_the_grid_in_sample_order(swept):
    _, rows = swept
    grid = [(f, k) for f in F_C for k in KP]
    assert [int(r["sample"]) for r in rows] == list(range(len(grid)))
    assert [(float(r["gait.f_c [m]"]), float(r["gains.kp [factor]"])) for r in rows] == grid


def test_counts(swept):
    """walks, rejected (f_c = 5 mm is below the 12.1 mm the gait accepts), diverged and admissible, counted from the
    rows; both directions: the rejected count is not zero and the ran walks are not all rejected."""
    report, rows = swept
    rejected = [r for r in rows if r["rejected"]]
    assert report["walks"] == len(rows) == 6
    assert report["rejected"] == len(rejected) == 2
    assert all(float(r["gait.f_c [m]"]) == 0.005 for r in rejected)
    assert report["diverged"] == sum(r["diverged"] == "True" for r in rows) == 0
    assert report["admissible"] == sum(r["admissible"] == "True" for r in rows)
    assert report["walks_run"] + report["walks_reused"] == 6 and report["walks_reused"] == 0


def test_best_and_worst_walk(swept):
    """The best walk has the smallest max_abs_error_rad of the walks that ran, the worst the largest — recomputed
    from the rows; they are different walks with different errors, so a report that swaps them fails."""
    report, rows = swept
    ran = [r for r in rows if r["max_abs_error_rad"]]
    errors = [float(r["max_abs_error_rad"]) for r in ran]
    best, worst = ran[int(np.argmin(errors))], ran[int(np.argmax(errors))]
    assert min(errors) < max(errors)
    for got, want in ((report["best"], best), (report["worst"], worst)):
        assert got["sample"] == int(want["sample"])
        assert got["max_abs_error_rad"] == float(want["max_abs_error_rad"])
        assert got["gait.f_c [m]"] == float(want["gait.f_c [m]"])
        assert got["gains.kp [factor]"] == float(want["gains.kp [factor]"])
    assert report["best"]["max_abs_error_rad"] < report["worst"]["max_abs_error_rad"]
    # physics says which: a stiffer P term tracks better (same f_c: K_p x2 beats K_p x0.5)
    assert report["best"]["gains.kp [factor]"] == 2.0 and report["worst"]["gains.kp [factor]"] == 0.5


def test_influence_is_the_spearman_correlation(swept):
    """|Spearman ρ| of each parameter with max_abs_error_rad over the walks that ran (SciPy's ``spearmanr``),
    strongest first; ρ of 4 ranked pairs is exact in float64 up to a few ulp."""
    report, rows = swept
    ran = [r for r in rows if r["max_abs_error_rad"]]
    err = [float(r["max_abs_error_rad"]) for r in ran]
    rho = {p: spearmanr([float(r[p]) for r in ran], err).statistic for p in ("gait.f_c [m]", "gains.kp [factor]")}
    assert report["influence_on"] == "max_abs_error_rad"
    assert [p for p, _ in report["influence"]] == sorted(rho, key=lambda p: -abs(rho[p]))
    for p, value in report["influence"]:
        assert math.isclose(value, rho[p], rel_tol=1e-12, abs_tol=1e-12), p


def test_hash_is_sha256_of_the_canonical_spec(swept, tmp_path):
    """``hash`` = SHA-256 of the spec as canonical JSON (sorted keys, no spaces); the spec recorded is the file's
    (its walk and grid), and another spec (one value changed) has another hash."""
    report, _ = swept
    spec = report["spec"]
    text = json.dumps(spec, sort_keys=True, separators=(",", ":"))
    assert report["hash"] == hashlib.sha256(text.encode("utf-8")).hexdigest()
    assert spec["walk"]["dt"] == 0.005 and spec["walk"]["steps"] == 1 and spec["samples"]["method"] == "grid"
    assert spec["vary"] == [["gait.f_c", list(F_C)], ["gains.kp", list(KP)]]
    (tmp_path / "other.toml").write_text(SPEC.replace("2.0]", "3.0]"), encoding="utf-8")
    assert sweep_spec.load(tmp_path / "other.toml").hash != report["hash"]


def _metrics(f_c: float, kp: float) -> dict[str, float | bool]:
    """The metrics of one sample from a single walk's arrays: the largest |θ_d − θ| (rad), the largest per-joint
    RMS error, the peak |τ| / limit of the motor each θ_j is in that row (docs/sources.md S-1), the smallest ZMP
    margin (mm) to the references' support polygon (the support sole; both soles' hull in double support) and the
    contact's admissibility (f_z > 0, ZMP inside, ‖f_t‖ ≤ μ f_z)."""
    settings = walk.WalkSettings(steps=1, dt=0.005)
    params = gait.parameters("table6.1")
    from dataclasses import replace

    refs = walk.references(settings, replace(params, f_c=f_c))
    result = sim.simulate(refs, "pid", model="thesis-legs", gains=(kp, 1.0, 1.0))
    err = result.q_ref - result.q
    limit = np.vectorize(EFFORT_LIMITS.get)(theta_names(result.support))
    foot = np.asarray(refs.foot)
    double = (foot[:, 2] <= 1e-12) & (np.abs(np.asarray(refs.foot_velocity)).max(axis=1) <= 1e-12)
    margin = np.empty(len(result))
    for k in range(len(result)):
        side, ankle = str(refs.support[k]), np.asarray(refs.support_ankle)[k]
        if double[k]:
            other = "left" if side == "right" else "right"
            hull = np.vstack([corners(side, level_placement(ankle)), corners(other, level_placement(foot[k]))])
            margin[k] = hull_margin(result.zmp[k], hull)
        else:
            margin[k] = box_margin(side, result.zmp[k, 0] - ankle[0], result.zmp[k, 1] - ankle[1])
    f = result.wrench[:, :3]
    bad = (f[:, 2] <= 0) | ~(margin >= 0) | ~(np.hypot(f[:, 0], f[:, 1]) <= MU * f[:, 2])
    return {
        "max_abs_error_rad": float(np.abs(err).max()),
        "rms_error_rad": float(np.sqrt((err**2).sum(axis=0) / len(err)).max()),
        "peak_tau_to_limit": float((np.abs(result.tau) / limit).max()),
        "zmp_min_margin_mm": float(1e3 * margin.min()),
        "admissible": bool(not bad.any()),
    }


@pytest.mark.parametrize("sample", [2, 5])
def test_row_metrics_are_the_walks_own(swept, sample):
    """Two samples (f_c 30 mm, K_p x0.5; f_c 50 mm, K_p x2) against :func:`_metrics`. The batch steps the walks with
    the single loop's floating-point operations (README: a one-sample sweep is ``naodyn walk`` to 1e-12), so the
    arrays agree to round-off; the max and min of them are then exact to that, the RMS to 401 eps, the margin to
    1e-10 m (the ZMP's round-off, moment / f_z) — 1e-12 relative, or 1e-7 mm."""
    _, rows = swept
    row = rows[sample]
    want = _metrics(float(row["gait.f_c [m]"]), float(row["gains.kp [factor]"]))
    assert row["rejected"] == "" and row["diverged"] == "False"
    assert row["admissible"] == str(want["admissible"])
    for key in ("max_abs_error_rad", "rms_error_rad", "peak_tau_to_limit"):
        assert math.isclose(float(row[key]), want[key], rel_tol=1e-12), (key, row[key], want[key])
    assert math.isclose(float(row["zmp_min_margin_mm"]), want["zmp_min_margin_mm"], rel_tol=1e-12, abs_tol=1e-7)
